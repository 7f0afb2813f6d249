# mien-core-bench: the core's per-frame stages on a clip, each repeated on
# its own, for instruction counts under callgrind and qemu-aarch64
# (tools/board/instruction_budget.py, docs/board.md). Core only.
add_executable(mien-core-bench core_bench.cpp)
target_link_libraries(mien-core-bench PRIVATE mien::core)
# The recorded-landmarks reader the tests use (tests/reference, header only).
target_include_directories(mien-core-bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

