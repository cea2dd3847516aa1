armenv_add_test(flags_test SOURCES flags_test.cc LIBS armenv_cli)
