# mien-device's settings (config file and flags, device_config.h): std,
# toml++ and the links' spec parser only, so that core-only builds with toml++
# take it too and the fuzz build fuzzes it (tests/fuzz/fuzz_device_config.cpp).
set(MIEN_LANDMARK_MODEL_FILE "${PROJECT_BINARY_DIR}/models/landmarks68.mien"
  CACHE INTERNAL "The converted landmark model in the build tree")
add_library(mien_device_config STATIC device_config.cpp)
add_library(mien::device_config ALIAS mien_device_config)
target_include_directories(mien_device_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Its data (Candide-3, the models) is found at run time (config/data_dir.h).
target_link_libraries(mien_device_config PUBLIC mien::core mien::config mien::data_dir mien::link mien::leds)
if(MIEN_CORE_ONLY)
  return()
endif()

# The float reference stages (dlib's landmarks, the Ceres fits): one library,
# linked by the tools and tests that compare with them, and by mien-device's
# --landmarks dlib / --fit reference unless MIEN_DEVICE_REFERENCE is OFF.
add_library(mien_reference STATIC
  reference/direct_fit.cpp
  reference/dlib_landmarks.cpp
  reference/reference_stages.cpp
  reference/state_aware_reference.cpp)
add_library(mien::reference ALIAS mien_reference)
target_include_directories(mien_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_reference PUBLIC mien::core PRIVATE dlib::dlib Ceres::ceres)

option(MIEN_DEVICE_REFERENCE
  "mien-device links the float reference stages (--landmarks dlib, --fit reference)" ON)

# mien-device: the composition root (config -> camera -> pipeline -> link + recording).
find_package(Threads REQUIRED)
add_library(mien_device_lib STATIC
  background_verifier.cpp
  device_pipeline.cpp
  face_detector.cpp
  huge_page_memory.cpp
  device_stats.cpp)
add_library(mien::device_lib ALIAS mien_device_lib)
target_include_directories(mien_device_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mien_device_lib PUBLIC mien::device_config mien::core mien::camera mien::gpio
  mien::link mien::config Threads::Threads PRIVATE ${OpenCV_LIBS})
target_include_directories(mien_device_lib PRIVATE ${OpenCV_INCLUDE_DIRS})
if(MIEN_DEVICE_REFERENCE)
  target_link_libraries(mien_device_lib PUBLIC mien::reference)
  target_compile_definitions(mien_device_lib PRIVATE MIEN_HAVE_REFERENCE=1)
else()
  target_compile_definitions(mien_device_lib PRIVATE MIEN_HAVE_REFERENCE=0)
endif()
# The fixed-point tracker's model (BUILD/models/landmarks68.mien), converted
# from dlib's file at build time by tools/ (target mien_landmark_model);
# building the app builds it.
add_dependencies(mien_device_lib mien_landmark_model)

add_executable(mien-device device_main.cpp)
target_link_libraries(mien-device PRIVATE mien::device_lib mien::link)
