armenv_add_test(flags_test SOURCES flags_test.cc LIBS armenv_cli)
armenv_add_test(render_cmd_test SOURCES render_cmd_test.cc LIBS armenv_render)
add_dependencies(render_cmd_test armenv)
