# mien::avatar — glTF 2.0 avatars (tinygltf) with named morph targets, and
# VRM 0.x / 1.0 expressions. Needs glm and tinygltf only, so core-only builds
# take it too where both are found (the fuzz build fuzzes the loader).
add_library(mien_avatar STATIC avatar.cpp)
add_library(mien::avatar ALIAS mien_avatar)
target_include_directories(mien_avatar PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(mien_avatar PUBLIC glm::glm PRIVATE TinyGLTF::TinyGLTF)
# EXT_meshopt_compression is decoded with Debian's meshoptimizer when it is
# found (libmeshoptimizer-dev); without it such files are refused by name.
find_package(meshoptimizer CONFIG QUIET)
if(meshoptimizer_FOUND)
  target_link_libraries(mien_avatar PRIVATE meshoptimizer::meshoptimizer)
  target_compile_definitions(mien_avatar PUBLIC MIEN_HAVE_MESHOPT=1)
endif()
