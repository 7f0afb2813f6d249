# Every tests/fuzz/fuzz_<name>.cpp defines LLVMFuzzerTestOneInput for one
# parser of outside input. Normal builds link it with replay_main.cpp and run
# the committed corpus as a test; MIEN_FUZZ builds (clang) link libFuzzer and
# run a short fuzzing session as a test (label "fuzz").
file(GLOB fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(MIEN_FUZZ_SECONDS 20 CACHE STRING "Seconds of fuzzing per target in the fuzz test")
# Fuzzers of parsers outside the core name their library here; builds
# without it (MIEN_CORE_ONLY: the fuzz preset) skip them.
set(fuzz_libs_script mien::synth_script)
set(fuzz_libs_recording mien::replay)
set(fuzz_libs_device_config mien::device_config)
set(fuzz_libs_auth mien::link)
set(fuzz_libs_avatar mien::avatar)
foreach(src IN LISTS fuzzers)
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" short ${name})
  set(libs mien::core ${fuzz_libs_${short}})
  if(fuzz_libs_${short} AND NOT TARGET ${fuzz_libs_${short}})
    continue()
  endif()
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short})
  if(MIEN_FUZZ)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${libs})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    # New inputs go to the build tree; the committed corpus is only read.
    set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus_${short})
    file(MAKE_DIRECTORY ${work})
    add_test(NAME fuzz.${short}
      COMMAND ${name} -max_total_time=${MIEN_FUZZ_SECONDS} -print_final_stats=1 ${work} ${corpus})
    set_tests_properties(fuzz.${short} PROPERTIES LABELS "fuzz")
  else()
    add_executable(${name}_replay ${src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE ${libs})
    add_test(NAME fuzz_replay.${short} COMMAND ${name}_replay ${corpus})
    set_tests_properties(fuzz_replay.${short} PROPERTIES LABELS "core;fuzz-replay")
  endif()
endforeach()
