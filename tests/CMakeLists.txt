# Integration tests of the lt3d binary: every command's help, exit codes, and end-to-end runs.
lt3d_add_test(MODULE cli
  SRCS
    cli_test.cc
    commands_cli_test.cc
    eval_cli_test.cc
    bad_input_test.cc
    resume_test.cc
    baseline_cli_test.cc
    synth_cli_test.cc
    reproduce_tracker_test.cc
    reproduce_external_test.cc
    reproduce_external_3d_test.cc
    reproduce_tapvid3d_test.cc
    reproduce_lsfodyssey_test.cc
    reproduce_suite_test.cc
    reproduce_shard_test.cc
  DEPS
    lt3d_core
    lt3d_loaders)
add_dependencies(lt3d_cli_test lt3d)
target_compile_definitions(lt3d_cli_test PRIVATE LT3D_BIN="$<TARGET_FILE:lt3d>")
# What the binary under test was built with (baseline_cli_test.cc expects chain-model to run).
if(TARGET lt3d_tracker)
  target_compile_definitions(lt3d_cli_test PRIVATE LT3D_HAVE_TRACKER=1 LT3D_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

# The CI guard of `lt3d reproduce`: the quick suite end to end, its metrics against the golden
# bundle in reports/golden/, and report.html opened in headless Chromium.
set(LT3D_QUICK_DIR ${PROJECT_BINARY_DIR}/reproduce_quick)
add_test(NAME cli/reproduce_quick
         COMMAND $<TARGET_FILE:lt3d> -q reproduce --quick --force --out ${LT3D_QUICK_DIR})
set_tests_properties(cli/reproduce_quick PROPERTIES FIXTURES_SETUP reproduce_quick TIMEOUT 1500)
add_test(NAME cli/reproduce_quick_matches_golden
         COMMAND $<TARGET_FILE:lt3d> compare ${PROJECT_SOURCE_DIR}/reports/golden/reproduce_quick.json
                 ${LT3D_QUICK_DIR}/results.json --tolerance ${PROJECT_SOURCE_DIR}/reports/golden/tolerance.json)
set_tests_properties(cli/reproduce_quick_matches_golden PROPERTIES FIXTURES_REQUIRED reproduce_quick)
add_test(NAME cli/report_in_chromium
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_report.sh ${LT3D_QUICK_DIR})
set_tests_properties(cli/report_in_chromium PROPERTIES FIXTURES_REQUIRED reproduce_quick TIMEOUT 300)
# Sharded reproduce through a real single-node Slurm (munged, slurmctld, slurmd as root): the quick
# suite as 2 shards and the afterok merge, compared with cli/reproduce_quick's unsharded output;
# then scripts/slurm/train.sbatch trains a tiny config on 2 srun tasks over c10d.
add_test(NAME slurm/reproduce_quick_sharded
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_reproduce.sh $<TARGET_FILE:lt3d> ${LT3D_QUICK_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm/reproduce_quick_sharded PROPERTIES FIXTURES_REQUIRED reproduce_quick TIMEOUT 540)
