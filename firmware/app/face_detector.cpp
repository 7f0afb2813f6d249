#include "face_detector.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <stdexcept>

namespace mien {

CascadeDetector::CascadeDetector(const std::string& cascadePath, int detectWidth)
    : cascade_(std::make_unique<cv::CascadeClassifier>()), detectWidth_(detectWidth) {
  if (!cascade_->load(cascadePath)) {
    throw std::runtime_error("cannot load face cascade " + cascadePath +
                             " (Debian package opencv-data)");
  }
}

CascadeDetector::~CascadeDetector() = default;

std::optional<reference::FaceBox> CascadeDetector::detect(const GreyView& frame,
                                                          float expectedWidth) {
  if (frame.empty() || frame.width < 24 || frame.height < 24) return std::nullopt;
  const cv::Mat full(frame.height, frame.width, CV_8UC1, const_cast<uint8_t*>(frame.data),
                     size_t(frame.stride));
  double scale = frame.width > detectWidth_ ? double(detectWidth_) / frame.width : 1.0;
  if (expectedWidth > 0) {
    scale = std::min(scale, 2.0 * cascade_->getOriginalWindowSize().width / expectedWidth);
  }
  cv::Mat small;
  if (scale < 1.0) {
    cv::resize(full, small, cv::Size(), scale, scale, cv::INTER_AREA);
  } else {
    small = full;
  }
  cv::Mat eq;
  cv::equalizeHist(small, eq);
  std::vector<cv::Rect> faces;
  // The cascade's own window is the smallest face it can see.
  cascade_->detectMultiScale(eq, faces, 1.1, 3, 0, cascade_->getOriginalWindowSize());
  if (faces.empty()) return std::nullopt;
  const cv::Rect* best = &faces[0];
  for (const auto& f : faces) {
    if (f.area() > best->area()) best = &f;
  }
  return reference::FaceBox{float(best->x / scale), float(best->y / scale),
                            float(best->width / scale), float(best->height / scale)};
}

}  // namespace mien
