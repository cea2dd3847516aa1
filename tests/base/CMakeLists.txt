# base/: text I/O, the input-file reader and the YAML loader, DH kinematics, MuJoCo handles and the
# collision prefilter
armenv_add_test(text_io_test SOURCES io/text_io_test.cc LIBS armenv_textio)
armenv_add_test(input_file_test SOURCES io/input_file_test.cc LIBS armenv_textio)
armenv_add_test(output_file_test SOURCES io/output_file_test.cc LIBS armenv_textio)
armenv_add_test(yaml_input_test SOURCES io/yaml_input_test.cc LIBS armenv_yaml)
armenv_add_test(kinematics_test SOURCES kinematics/kinematics_test.cc LIBS armenv_kinematics)
armenv_add_test(mujoco_handles_test SOURCES mujoco/mujoco_handles_test.cc LIBS armenv_core)
armenv_add_test(collision_prefilter_test SOURCES mujoco/collision_prefilter_test.cc LIBS armenv_core)
