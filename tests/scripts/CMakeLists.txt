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

# (test name, scripts/tests/FILE.py) => a unit test running that pytest file from the project's
# root with the build folder in ARMENV_BUILD_DIR (the module armenv and the binaries)
function(armenv_add_pytest name file)
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -E env ARMENV_BUILD_DIR=${PROJECT_BINARY_DIR}
      /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/${file}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS unit)
endfunction()

# scripts/tests/run_stages.sh, the stage runner of scripts/test.sh (skips reported and failing
# under CI, stages that leave processes running failing), and the stages' own skips (exit 77)
armenv_add_pytest(run_stages_py test_run_stages.py)

# the off-policy goal learners (SAC/TQC with HER) on a local point-mass goal env: they learn it,
# the future relabelling, checkpoint identity and buffer-size refusals (skips without torch)
armenv_add_pytest(offpolicy_her_py test_offpolicy_her.py)

# the HER scorecard (scripts/agents/scorecard.py): per-task budgets, the local backend's command
# lines, met / missed / not measured, its refusals, --report-only, and a tiny in-process run of
# two seeds at once (skips without the module armenv)
armenv_add_pytest(scorecard_py test_scorecard.py)

# the Python module armenv (tools/python) and the Gymnasium envs over it (backend="local"), in
# process: spec, determinism over threads and splits, send/recv, the errors, close, Gymnasium's
# checkers (skip without Gymnasium), a Gymnasium too old refused with one message
if(ARMENV_BUILD_PYTHON)
  armenv_add_pytest(python_module_py test_python_module.py)
  # the module's LCM client and pool (armenv.Lcm, Client, Pool) in process over memq://: the
  # C++ messages of bad input, forged and missing replies, close(), the GIL released
  armenv_add_pytest(net_module_py test_net_module.py)
  # the off-policy learners' demonstrations (--demos, --bc-weight) on the desk arm's lift in
  # process: the scripted policy through the Dict observations, the budget, the Q filter
  armenv_add_pytest(offpolicy_demos_py test_offpolicy_demos.py)
endif()

# a Gymnasium too old for the client (0.29) refused at import with one message
armenv_add_pytest(gymnasium_version_py test_gymnasium_version.py)
