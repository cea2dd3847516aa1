armenv_add_test(text_io_test SOURCES text_io_test.cc LIBS armenv_textio)
