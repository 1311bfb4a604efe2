# Integration tests of the lt3d binary: every command's help, exit codes, and end-to-end runs.
lt3d_add_test(MODULE cli
  SRCS
    cli_test.cc
    eval_cli_test.cc
  DEPS
    lt3d_core)
add_dependencies(lt3d_cli_test lt3d)
target_compile_definitions(lt3d_cli_test PRIVATE LT3D_BIN="$<TARGET_FILE:lt3d>")
