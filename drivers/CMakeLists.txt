# Everything that touches a device or a socket.
#
# First what needs no package but toml++ (the parsers of outside input and
# the links): core-only builds take these too when toml++ is there, so that
# the fuzz build fuzzes the device config and the emulated camera's scripts.

# mien::link — UDP and serial transports for wire packets, and their
# optional authentication (libsodium's MAC: Debian's libsodium-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
file(GLOB link_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/link/*.cpp)
add_library(mien_link STATIC ${link_sources})
add_library(mien::link ALIAS mien_link)
target_include_directories(mien_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_link PUBLIC mien::core PRIVATE PkgConfig::SODIUM)

# mien::config — the strict TOML reading mien-device and mien-host share
# (config/toml_table.h: unknown keys refused, one-line ConfigError).
find_package(tomlplusplus REQUIRED)
add_library(mien_config STATIC config/args.cpp config/toml_table.cpp)
add_library(mien::config ALIAS mien_config)
target_include_directories(mien_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_config PUBLIC tomlplusplus::tomlplusplus)

# mien::data_dir — where the shipped data is at run time (config/data_dir.h:
# $MIEN_DATA_DIR, PREFIX/share/mien of an install, or the build tree's
# share/mien); std only, no path compiled in.
add_library(mien_data_dir STATIC config/data_dir.cpp)
add_library(mien::data_dir ALIAS mien_data_dir)
target_include_directories(mien_data_dir PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# mien::synth_script — the emulated camera's script format (std + toml++).
add_library(mien_synth_script STATIC camera/synth_script.cpp)
add_library(mien::synth_script ALIAS mien_synth_script)
target_include_directories(mien_synth_script PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_synth_script PUBLIC mien::core PRIVATE tomlplusplus::tomlplusplus)

# mien::leds — the status LEDs' signals, patterns and the console and fake
# indicators (std only); mien::gpio adds libgpiod's lines.
add_library(mien_leds STATIC gpio/status_leds.cpp)
add_library(mien::leds ALIAS mien_leds)
target_include_directories(mien_leds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_leds PUBLIC mien::core)

if(MIEN_CORE_ONLY)
  return()
endif()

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
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)
# synth: runs mien-synth-clip from $MIEN_SYNTH_CLIP, next to the program, the
# build tree's tools/ or the PATH (camera/synth_pipe_source.cpp).
target_link_libraries(mien_camera PRIVATE JPEG::JPEG PkgConfig::LIBCAMERA mien::data_dir)

# mien::synth — the emulated camera itself: the human avatar drawn with the
# renderer (DESIGN: the renderer is its own library, so this pulls in no
# host) from a TOML script (toml++); mien-synth-clip and the tests link it,
# mien-device does not.
add_library(mien_synth STATIC camera/synth_source.cpp)
add_library(mien::synth ALIAS mien_synth)
target_include_directories(mien_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_synth PUBLIC mien::camera mien::synth_script mien::core
  PRIVATE mien::render mien::data_dir tomlplusplus::tomlplusplus ${OpenCV_LIBS})
target_include_directories(mien_synth PRIVATE ${OpenCV_INCLUDE_DIRS})

# mien::gpio — status LEDs on libgpiod 1.6 lines (the rest is mien::leds).
add_library(mien_gpio STATIC gpio/gpiod_indicator.cpp)
add_library(mien::gpio ALIAS mien_gpio)
target_include_directories(mien_gpio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_gpio PUBLIC mien::leds mien::core PRIVATE PkgConfig::LIBGPIOD)
