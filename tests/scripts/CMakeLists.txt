# checks of the repository's own files by scripts in scripts/, each with its self-test: tests/
# mirrors the source folders of check_layers.py (scripts/tests/check_test_layout.py), and the fuzz
# seeds are the committed inputs they were taken from (scripts/regen_fuzz_seeds.py)
add_test(NAME test_layout_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/tests/check_test_layout.py ${PROJECT_SOURCE_DIR})
add_test(NAME test_layout_self_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/tests/check_test_layout.py --self-test)
add_test(NAME fuzz_seeds_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/regen_fuzz_seeds.py --check ${PROJECT_SOURCE_DIR})
add_test(NAME fuzz_seeds_self_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/regen_fuzz_seeds.py --self-test)
set_tests_properties(test_layout_test test_layout_self_test fuzz_seeds_test fuzz_seeds_self_test
  PROPERTIES LABELS unit)
