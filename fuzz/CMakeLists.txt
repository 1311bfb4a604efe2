# libFuzzer targets of the input parsers (see scripts/fuzz.sh). Needs clang; configure with
# -DLT3D_BUILD_FUZZ=ON -DLT3D_SANITIZE=address,undefined and CMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link
# so that the libraries under test carry the coverage instrumentation libFuzzer steers by.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LT3D_BUILD_FUZZ needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
endif()

set(LT3D_FUZZ_TARGETS
  fuzz_npy
  fuzz_npz
  fuzz_pfm
  fuzz_flo
  fuzz_kubric_metadata
  fuzz_flyingthings_camera
  fuzz_tapvid3d
  fuzz_prediction_hdf5)

foreach(target ${LT3D_FUZZ_TARGETS})
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE lt3d_core lt3d_loaders)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(lt3d_make_seed_corpus make_seed_corpus.cc)
target_link_libraries(lt3d_make_seed_corpus PRIVATE lt3d_core lt3d_synth)

add_custom_target(lt3d_fuzz DEPENDS ${LT3D_FUZZ_TARGETS} lt3d_make_seed_corpus)
