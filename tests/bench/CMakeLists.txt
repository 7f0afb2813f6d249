# Benchmarks (Google Benchmark): every tests/bench/bench_*.cpp is one binary.
# They report speed; no test asserts on time. Run: build/release/tests/bench/bench_NAME
find_package(benchmark REQUIRED)
file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS benches)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE mien::device_lib mien::reference mien::core ${OpenCV_LIBS}
    benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE MIEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MIEN_BINARY_DIR="${PROJECT_BINARY_DIR}" MIEN_SHARED_DATA="${MIEN_SHARED_DATA}")
endforeach()
if(TARGET bench_render)
  target_link_libraries(bench_render PRIVATE mien::render)
endif()
