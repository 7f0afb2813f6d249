# Everything that touches a device or a socket.

# mien::link — UDP and serial transports for wire packets.
file(GLOB link_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/link/*.cpp)
add_library(mien_link STATIC ${link_sources})
add_library(mien::link ALIAS mien_link)
target_include_directories(mien_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_link PUBLIC mien::core)

# mien::camera — frame sources (file/replay, V4L2, libcamera, and synth: read
# from mien-synth-clip --stream, so that no GL library comes with them).
file(GLOB camera_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/camera/*.cpp)
list(REMOVE_ITEM camera_sources ${CMAKE_CURRENT_SOURCE_DIR}/camera/synth_source.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/camera/synth_script.cpp)
add_library(mien_camera STATIC ${camera_sources})
add_library(mien::camera ALIAS mien_camera)
target_include_directories(mien_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_camera PUBLIC mien::core PRIVATE ${OpenCV_LIBS})
target_include_directories(mien_camera PRIVATE ${OpenCV_INCLUDE_DIRS})
# V4L2 needs only the kernel headers; MJPEG frames go through libjpeg(-turbo);
# libcamera is Debian's 0.0.3 (pkg-config only, no CMake package).
find_package(JPEG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)
target_link_libraries(mien_camera PRIVATE JPEG::JPEG PkgConfig::LIBCAMERA)
# synth: runs the build's mien-synth-clip unless MIEN_SYNTH_CLIP or an
# installed one next to the program says otherwise.
target_compile_definitions(mien_camera PRIVATE
  MIEN_SYNTH_CLIP_PATH="${PROJECT_BINARY_DIR}/tools/mien-synth-clip")

# mien::synth — the emulated camera itself: the human avatar drawn with the
# renderer (DESIGN: the renderer is its own library, so this pulls in no
# host) from a TOML script (toml++); mien-synth-clip and the tests link it,
# mien-device does not.
find_package(tomlplusplus REQUIRED)
add_library(mien_synth STATIC camera/synth_source.cpp camera/synth_script.cpp)
add_library(mien::synth ALIAS mien_synth)
target_include_directories(mien_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_synth PUBLIC mien::camera mien::core
  PRIVATE mien::render tomlplusplus::tomlplusplus ${OpenCV_LIBS})
target_include_directories(mien_synth PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(mien_synth PRIVATE
  MIEN_DEFAULT_SCRIPT_DIR="${PROJECT_SOURCE_DIR}/config/scripts")

# mien::config — the strict TOML reading mien-device and mien-host share
# (config/toml_table.h: unknown keys refused, one-line ConfigError).
find_package(tomlplusplus REQUIRED)
add_library(mien_config STATIC config/args.cpp config/toml_table.cpp)
add_library(mien::config ALIAS mien_config)
target_include_directories(mien_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_config PUBLIC tomlplusplus::tomlplusplus)

# mien::gpio — status LEDs (libgpiod 1.6 lines, console, fake).
file(GLOB gpio_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gpio/*.cpp)
add_library(mien_gpio STATIC ${gpio_sources})
add_library(mien::gpio ALIAS mien_gpio)
target_include_directories(mien_gpio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_gpio PUBLIC mien::core PRIVATE PkgConfig::LIBGPIOD)
