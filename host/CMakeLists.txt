# mien-host: its settings (host_config), the run (host_run: receiver or
# replay -> recorder, forwarders, avatar) and the stream reports.
add_library(mien_host_lib STATIC host_config.cpp host_run.cpp receive/stream_report.cpp)
add_library(mien::host_lib ALIAS mien_host_lib)
target_include_directories(mien_host_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_host_lib PUBLIC mien::core mien::link mien::config mien::data_dir)

# mien::rig — AUs to the 16 blendshape weights and the 52 ARKit names (std only).
add_library(mien_rig STATIC rig/rig.cpp rig/arkit_map.cpp rig/target_binding.cpp
  rig/vrm_presets.cpp)
add_library(mien::rig ALIAS mien_rig)
target_include_directories(mien_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_rig PUBLIC mien::core)

# mien::avatar (host/avatar/CMakeLists.txt): glTF 2.0 and VRM avatars.
find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
add_subdirectory(avatar)

# mien::render — OSMesa offscreen and GLFW window over one GL 3.1 drawing
# path; knows nothing of receivers (the emulated camera and tools link it).
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(glfw3 REQUIRED)
add_library(mien_render STATIC render/renderer.cpp render/osmesa_context.cpp
  render/glfw_context.cpp render/frame_output.cpp render/puppet.cpp render/avatar_output.cpp
  render/expression_driver.cpp)
add_library(mien::render ALIAS mien_render)
target_include_directories(mien_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_render PUBLIC mien::avatar mien::rig mien::data_dir PRIVATE PkgConfig::OSMESA glfw ${OpenCV_LIBS})
target_include_directories(mien_render PRIVATE ${OpenCV_INCLUDE_DIRS})

# mien::forward — VMC (OSC via liblo), OpenSeeFace packets and CSV out of
# the host. (Recordings read back: mien::replay, host/replay/CMakeLists.txt.)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
add_library(mien_forward STATIC forward/vmc_forwarder.cpp forward/head_rotation.cpp
  forward/osf_packet.cpp forward/osf_forwarder.cpp forward/csv_writer.cpp
  forward/forward_spec.cpp)
add_library(mien::forward ALIAS mien_forward)
target_include_directories(mien_forward PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mien_forward PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mien_forward PUBLIC mien::rig mien::link mien::core
  PRIVATE PkgConfig::LIBLO ${OpenCV_LIBS})

add_executable(mien-host host_main.cpp)
target_link_libraries(mien-host PRIVATE mien::host_lib)

# Host tests (tests/unit/host) link mien::host_lib only: give them the rig,
# avatars and renderer through it.
target_link_libraries(mien_host_lib PUBLIC mien::rig mien::render mien::forward mien::replay)
