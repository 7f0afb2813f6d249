# Test layers (DESIGN.md): unit tests per stage with reference comparisons,
# fuzz-corpus replays, end-to-end runs. Each tests/unit/<area>/test_*.cpp is
# one GoogleTest binary; every TEST becomes a CTest test.
if(MIEN_FUZZ)
  # The fuzz build runs the fuzzers only.
  add_subdirectory(fuzz)
  return()
endif()
if(CMAKE_CROSSCOMPILING)
  # Debian's libgtest-dev ships the sources: build them with the cross compiler.
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
  # googletest 1.12 defines the GTest:: aliases itself; older ones do not.
  if(NOT TARGET GTest::gtest_main)
    add_library(GTest::gtest_main ALIAS gtest_main)
    add_library(GTest::gmock ALIAS gmock)
  endif()
else()
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

set(MIEN_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)

# mien_add_unit_tests(<area> LIBS ... LABELS ...)
function(mien_add_unit_tests area)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${area}/test_*.cpp)
  foreach(src IN LISTS sources)
    get_filename_component(name ${src} NAME_WE)
    set(target ${area}_${name})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE
      MIEN_TEST_DATA="${MIEN_TEST_DATA}" MIEN_SHARED_DATA="${MIEN_SHARED_DATA}"
      MIEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MIEN_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS "${ARG_LABELS}" SKIP_RETURN_CODE 77)
  endforeach()
endfunction()

mien_add_unit_tests(core LIBS mien::core LABELS "core;unit")
add_subdirectory(fuzz)
# tools/board's bench on its synthetic model and frames, in every build (the
# aarch64 one under qemu): it runs, and every pass gives the same outputs.
add_test(NAME bench.core_bench_synthetic COMMAND mien-core-bench --synthetic 8 --repeat 3)
set_tests_properties(bench.core_bench_synthetic PROPERTIES LABELS "core;bench")

if(NOT MIEN_CORE_ONLY)
  mien_add_unit_tests(drivers LIBS mien::synth mien::camera mien::gpio mien::link mien::data_dir mien::core ${OpenCV_LIBS}
    LABELS "drivers;unit")
  mien_add_unit_tests(host LIBS mien::host_lib mien::core LABELS "host;unit")
  mien_add_unit_tests(app LIBS mien::device_lib mien::reference mien::core ${OpenCV_LIBS} LABELS "app;unit")
  add_subdirectory(e2e)
  add_subdirectory(tools)
  add_subdirectory(bench)
endif()
