#pragma once
// mien-device's face detector: an OpenCV cascade from Debian's opencv-data
// (the core's pipeline asks for it through pipeline::FaceDetector, see
// device_pipeline.h). Runs only when tracking has no face: on a copy at most detectWidth wide
// (smaller is faster but misses faces below the cascade's window, 45 px for the default cascade, at
// that scale), largest face wins.

#include <memory>
#include <optional>
#include <string>

#include "image/grey_view.h"
#include "reference/face_box.h"

namespace cv {
class CascadeClassifier;
}

namespace mien {

class CascadeDetector {
 public:
  // Throws std::runtime_error with the path when the cascade cannot be loaded.
  explicit CascadeDetector(const std::string& cascadePath, int detectWidth = 640);
  ~CascadeDetector();

  // expectedWidth > 0: a face of about that width is sought (re-checking a
  // tracked face), so the search runs at a scale where it is ~2x the cascade
  // window instead of at full resolution.
  std::optional<reference::FaceBox> detect(const GreyView& frame, float expectedWidth = 0);

 private:
  std::unique_ptr<cv::CascadeClassifier> cascade_;
  int detectWidth_;
};

}  // namespace mien
