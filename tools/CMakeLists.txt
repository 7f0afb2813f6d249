# Tools: demo data, model conversion, training, evaluation. Never linked into firmware.
add_executable(mien-make-sequence make_sequence.cpp)
target_link_libraries(mien-make-sequence PRIVATE ${OpenCV_LIBS})
target_include_directories(mien-make-sequence PRIVATE ${OpenCV_INCLUDE_DIRS})

# The landmark model: dlib's float file converted into the core's integer
# format in the build tree at build time (docs/landmark-model.md); not committed.
set(MIEN_DLIB_LANDMARK_MODEL /usr/share/dlib/shape_predictor_68_face_landmarks.dat
  CACHE FILEPATH "dlib's 68-point shape predictor (Debian libdlib-data)")
if(NOT MIEN_LANDMARK_MODEL_FILE)
  set(MIEN_LANDMARK_MODEL_FILE ${PROJECT_BINARY_DIR}/models/landmarks68.mien)
endif()
add_executable(mien-convert-landmarks landmark_model/convert_landmarks.cpp)
target_link_libraries(mien-convert-landmarks PRIVATE mien::core dlib::dlib)
add_custom_command(OUTPUT ${MIEN_LANDMARK_MODEL_FILE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/models
  COMMAND mien-convert-landmarks ${MIEN_DLIB_LANDMARK_MODEL} ${MIEN_LANDMARK_MODEL_FILE}
  DEPENDS mien-convert-landmarks ${MIEN_DLIB_LANDMARK_MODEL}
  COMMENT "Converting dlib's landmark model into ${MIEN_LANDMARK_MODEL_FILE}")
add_custom_target(mien_landmark_model ALL DEPENDS ${MIEN_LANDMARK_MODEL_FILE})

# Face-state training data and evaluation (tools/states/, docs/state-model.md).
add_executable(mien-states-features states/states_features.cpp)
target_link_libraries(mien-states-features PRIVATE mien::device_lib mien::reference mien::core ${OpenCV_LIBS})
target_include_directories(mien-states-features PRIVATE ${OpenCV_INCLUDE_DIRS})

# Avatars (config/avatars/*.glb): Candide-3 fitted to the astronaut photo with
# the device's reference stages, and two procedural faces.
add_executable(mien-make-avatars avatars/make_avatars.cpp avatars/human_avatar.cpp
  avatars/procedural_avatars.cpp)
target_link_libraries(mien-make-avatars PRIVATE mien::device_lib mien::reference mien::avatar mien::render
  mien::rig ${OpenCV_LIBS})
target_include_directories(mien-make-avatars PRIVATE ${OpenCV_INCLUDE_DIRS})
# It writes the committed avatars: its defaults are the source tree's config/.
target_compile_definitions(mien-make-avatars PRIVATE MIEN_DEFAULT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  MIEN_DEFAULT_AVATAR_DIR="${PROJECT_SOURCE_DIR}/config/avatars")
add_executable(mien-render-avatar avatars/render_avatar.cpp)
target_link_libraries(mien-render-avatar PRIVATE mien::render mien::core)

add_executable(mien-record-landmarks landmarks_record/record_landmarks.cpp)
target_link_libraries(mien-record-landmarks PRIVATE mien::device_lib mien::reference mien::camera)

# The emulated camera's clips: a script rendered to a video and its ground
# truth as JSON lines (docs/emulated-camera.md).
add_executable(mien-synth-clip synth/synth_clip.cpp)
target_link_libraries(mien-synth-clip PRIVATE mien::synth mien::camera mien::render mien::core)

# Direct vs state-aware fitting on known faces (paper §7.2).
add_executable(mien-fit-eval fit_eval/fit_eval.cpp)
target_link_libraries(mien-fit-eval PRIVATE mien::core ${OpenCV_LIBS})
target_include_directories(mien-fit-eval PRIVATE ${OpenCV_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mien-fit-eval PRIVATE MIEN_DEFAULT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# Tracking from the last frame's landmarks against the full cascade, on real
# clips (docs/landmark-model.md).
add_executable(mien-track-eval track_eval/track_eval.cpp)
target_link_libraries(mien-track-eval PRIVATE mien::device_lib mien::camera mien::core)
