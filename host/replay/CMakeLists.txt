# mien::replay — recordings (JSON lines) read back: the line reader on
# nlohmann-json and the timed replay source. Needs only the core and that
# header-only package, so core-only builds take it too where the package is
# found (the fuzz build fuzzes the reader).
add_library(mien_replay STATIC recording_reader.cpp replay_source.cpp)
add_library(mien::replay ALIAS mien_replay)
target_include_directories(mien_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(mien_replay PUBLIC mien::core PRIVATE nlohmann_json::nlohmann_json)
