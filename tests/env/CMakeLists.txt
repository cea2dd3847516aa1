armenv_add_test(mujoco_handles_test SOURCES mujoco_handles_test.cc LIBS armenv_core)
armenv_add_test(controllers_test SOURCES controllers_test.cc LIBS armenv_controllers)
armenv_add_test(render_test SOURCES render_test.cc LIBS armenv_render armenv_core Threads::Threads)
