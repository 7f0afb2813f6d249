#include "face_detector.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <stdexcept>

namespace mien {

CascadeDetector::CascadeDetector(const std::string& cascadePath, int detectWidth)
    : cascade_(std::make_unique<cv::CascadeClassifier>()), detectWidth_(detectWidth) {
  // Checked before OpenCV sees it: its own errors on a missing, empty or
  // zeroed file are internal assertion texts without the file's name.
  const std::string what = "face cascade " + cascadePath;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(cascadePath, ec)) {
    throw std::runtime_error("cannot read " + what + ": no such file (Debian package opencv-data)");
  }
  std::ifstream in(cascadePath, std::ios::binary);
  char head[64] = {};
  in.read(head, sizeof head);
  const std::string start(head, size_t(in.gcount()));
  if (start.find("<?xml") != 0 && start.find("<opencv_storage") != 0) {
    throw std::runtime_error(what + ": not an OpenCV cascade (" +
                             (start.empty() ? "an empty file" : "no XML header") + ")");
  }
  bool loaded = false;
  try {
    loaded = cascade_->load(cascadePath);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(what + ": not a valid OpenCV cascade (" + e.err + ")");
  }
  if (!loaded || cascade_->empty()) {
    throw std::runtime_error(what + ": not a valid OpenCV cascade");
  }
}

CascadeDetector::~CascadeDetector() = default;

std::optional<reference::FaceBox> CascadeDetector::search(const GreyView& frame, double scale,
                                                          int minNeighbours) {
  const cv::Mat full(frame.height, frame.width, CV_8UC1, const_cast<uint8_t*>(frame.data),
                     size_t(frame.stride));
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
  cascade_->detectMultiScale(eq, faces, 1.1, minNeighbours, 0, cascade_->getOriginalWindowSize());
  if (faces.empty()) return std::nullopt;
  const cv::Rect* best = &faces[0];
  for (const auto& f : faces) {
    if (f.area() > best->area()) best = &f;
  }
  return reference::FaceBox{float(best->x / scale), float(best->y / scale),
                            float(best->width / scale), float(best->height / scale)};
}

std::optional<reference::FaceBox> CascadeDetector::detect(const GreyView& frame,
                                                          float expectedWidth) {
  if (frame.empty() || frame.width < 24 || frame.height < 24) return std::nullopt;
  const double fullScale = frame.width > detectWidth_ ? double(detectWidth_) / frame.width : 1.0;
  if (expectedWidth <= 0) return search(frame, fullScale, kNeighbours);
  const double window = cascade_->getOriginalWindowSize().width;
  if (auto box =
          search(frame, std::min(fullScale, kCheckWindows * window / expectedWidth), kNeighbours)) {
    return box;
  }
  return search(frame, std::min(fullScale, kSecondLookWindows * window / expectedWidth),
                kSecondLookNeighbours);
}

}  // namespace mien
