# Project macros: every module's CMakeLists.txt is a plain list built from these.
#
#   lt3d_add_library(NAME core SRCS a.cc b.cc DEPS Eigen3::Eigen)
#     -> target lt3d_core (static), alias lt3d::core, include root = repository root.
#   lt3d_add_test(MODULE core [TIMEOUT SECONDS] SRCS npy_test.cc DEPS lt3d_core)
#     -> executable lt3d_core_test; each Catch2 TEST_CASE becomes CTest test "core/<case>";
#        TIMEOUT bounds each case, for suites where a hang is the failure to catch.

function(lt3d_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS" ${ARGN})
  set(target lt3d_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SRCS})
  add_library(lt3d::${ARG_NAME} ALIAS ${target})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PUBLIC ${ARG_DEPS})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

function(lt3d_add_test)
  if(NOT LT3D_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "MODULE;TIMEOUT" "SRCS;DEPS" ${ARGN})
  set(target lt3d_${ARG_MODULE}_test)
  add_executable(${target} ${ARG_SRCS})
  target_link_libraries(${target} PRIVATE lt3d_test_main ${ARG_DEPS})
  target_compile_definitions(${target} PRIVATE
    LT3D_SHARED_DIR="${LT3D_SHARED_DIR}"
    LT3D_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    LT3D_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(properties)
  if(ARG_TIMEOUT)
    set(properties PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  endif()
  catch_discover_tests(${target}
    TEST_PREFIX "${ARG_MODULE}/"
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    ${properties})
endfunction()

function(lt3d_add_bench)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(lt3d_bench_${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(lt3d_bench_${ARG_NAME} PRIVATE ${ARG_DEPS})
endfunction()
