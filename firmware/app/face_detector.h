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
  // window instead of at full resolution. When that finds none, a second,
  // closer look (the face ~3x the window, two neighbours enough) decides: a
  // face turned 25-30 degrees or rolled often fails the first, and one failed
  // re-check drops a face the tracker follows well (on the shared clips: 93
  // of 6629 frames without a face, 21 of them such drops and their
  // re-acquisition, against 72 with the second look).
  std::optional<reference::FaceBox> detect(const GreyView& frame, float expectedWidth = 0);

 private:
  // The cascade over `frame` resized by `scale` (<= 1), the largest face.
  std::optional<reference::FaceBox> search(const GreyView& frame, double scale, int minNeighbours);

  static constexpr int kNeighbours = 3;  // detectMultiScale's minNeighbors
  static constexpr double kCheckWindows = 2.0;
  static constexpr double kSecondLookWindows = 3.0;
  static constexpr int kSecondLookNeighbours = 2;

  std::unique_ptr<cv::CascadeClassifier> cascade_;
  int detectWidth_;
};

}  // namespace mien
