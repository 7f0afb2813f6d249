cmake_minimum_required(VERSION 3.25)
project(mien VERSION 0.1.0 LANGUAGES C CXX)

# MIEN_CORE_ONLY builds the std-only core and its tests, nothing that needs a
# package: the aarch64 cross build and the fuzz build use it.
option(MIEN_CORE_ONLY "Build only firmware/core and its tests" OFF)
option(MIEN_BUILD_TESTS "Build the tests" ON)
option(MIEN_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(MIEN_WERROR "Treat warnings as errors" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(MIEN_WERROR)
  add_compile_options(-Werror)
endif()
# Debian's hardening for the packages' programs (the package presets).
option(MIEN_HARDENING "Build with fortified sources, stack protector, full RELRO" OFF)
if(MIEN_HARDENING)
  add_compile_options(-D_FORTIFY_SOURCE=2 -fstack-protector-strong)
  add_link_options(-Wl,-z,relro,-z,now)
endif()
if(MIEN_FUZZ)
  # Instrument everything for coverage and sanitizers; the fuzz targets add
  # libFuzzer's main at link time.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Where the shared development data lives (optional: tests that need it skip).
set(MIEN_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Shared training/dev data")

# The build tree's data folder, BUILD/share/mien (drivers/config/data_dir.h):
# links to the shipped data in config/ and to BUILD/models (the converted
# landmark model), laid out as an install's PREFIX/share/mien is, so that the
# programs find their data the same way in both and no source path is
# compiled into them.
set(MIEN_BUILD_DATA_DIR ${PROJECT_BINARY_DIR}/share/mien)
file(MAKE_DIRECTORY ${MIEN_BUILD_DATA_DIR} ${PROJECT_BINARY_DIR}/models)
foreach(entry candide3.wfm candide3_aus.txt candide3_landmarks.txt states rig avatars scripts samples)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/config/${entry} ${MIEN_BUILD_DATA_DIR}/${entry} SYMBOLIC)
endforeach()
file(CREATE_LINK ${PROJECT_BINARY_DIR}/models ${MIEN_BUILD_DATA_DIR}/models SYMBOLIC)

add_subdirectory(firmware/core)
# Recordings read back (host/replay, on nlohmann-json): required for the host,
# built in core-only builds too when the package is there.
if(MIEN_CORE_ONLY)
  find_package(nlohmann_json 3 QUIET)
else()
  find_package(nlohmann_json 3 REQUIRED)
endif()
if(nlohmann_json_FOUND)
  add_subdirectory(host/replay)
endif()
# Avatars (host/avatar, on glm and tinygltf): core-only builds take the
# loader where both are found, for its fuzzer.
if(MIEN_CORE_ONLY)
  find_package(glm QUIET)
  find_package(TinyGLTF QUIET)
  if(glm_FOUND AND TinyGLTF_FOUND)
    add_subdirectory(host/avatar)
  endif()
endif()
# The other parsers of outside input (device config, emulated-camera
# scripts, authenticated packets) need toml++ and libsodium only: core-only
# builds take them where both are found.
if(MIEN_CORE_ONLY)
  find_package(tomlplusplus QUIET)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(SODIUM QUIET libsodium)
  endif()
  if(tomlplusplus_FOUND AND SODIUM_FOUND)
    add_subdirectory(drivers)
    add_subdirectory(firmware/app)
  endif()
endif()
# The board's instruction budget (tools/board): the core's stages alone, in
# every build, the aarch64 cross build included.
add_subdirectory(tools/board)
if(NOT MIEN_CORE_ONLY)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio objdetect)
  find_package(dlib REQUIRED)
  find_package(Ceres REQUIRED)
  add_subdirectory(drivers)
  add_subdirectory(firmware/app)
  add_subdirectory(host)
  add_subdirectory(tools)
  add_subdirectory(packaging)
endif()

if(MIEN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
