// The file source: a video, a single image or a folder of images, decoded
// with OpenCV and converted to grey.

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "camera/frame_source.h"

namespace mien {

namespace {

namespace fs = std::filesystem;

bool isImagePath(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  for (const char* e :
       {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff", ".webp"}) {
    if (ext == e) return true;
  }
  return false;
}

struct FileOptions {
  std::string path;
  int repeat = 1;
  double fps = 0;  // 0: from the video, else 30
};

bool parseOptions(const std::string& body, FileOptions& opt, std::string& error) {
  const size_t q = body.find('?');
  opt.path = body.substr(0, q);
  if (opt.path.empty()) {
    error = "file source needs a path: file:PATH";
    return false;
  }
  if (q == std::string::npos) return true;
  std::string rest = body.substr(q + 1);
  size_t start = 0;
  while (start <= rest.size()) {
    size_t amp = rest.find('&', start);
    std::string kv = rest.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
    const size_t eq = kv.find('=');
    const std::string key = kv.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (key == "repeat") {
      auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), opt.repeat);
      if (ec != std::errc() || p != value.data() + value.size() || opt.repeat < 1) {
        error = "file source: repeat must be a whole number >= 1, not '" + value + "'";
        return false;
      }
    } else if (key == "fps") {
      char* end = nullptr;
      opt.fps = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !(opt.fps > 0 && opt.fps <= 1000)) {
        error = "file source: fps must be in (0, 1000], not '" + value + "'";
        return false;
      }
    } else {
      error = "file source: unknown option '" + key + "' (known: repeat, fps)";
      return false;
    }
    if (amp == std::string::npos) break;
    start = amp + 1;
  }
  return true;
}

class FileSource : public FrameSource {
 public:
  static std::unique_ptr<FileSource> open(const FileOptions& opt, std::string& error) {
    auto s = std::unique_ptr<FileSource>(new FileSource(opt));
    std::error_code ec;
    if (!fs::exists(opt.path, ec)) {
      error = "no such file or folder: " + opt.path;
      return nullptr;
    }
    if (fs::is_directory(opt.path, ec)) {
      for (const auto& e : fs::directory_iterator(opt.path, ec)) {
        if (e.is_regular_file() && isImagePath(e.path())) s->images_.push_back(e.path().string());
      }
      std::sort(s->images_.begin(), s->images_.end());
      if (s->images_.empty()) {
        error = "no images (png, jpg, bmp, pgm, ...) in folder " + opt.path;
        return nullptr;
      }
    } else if (isImagePath(opt.path)) {
      s->images_.push_back(opt.path);
    } else {
      if (!s->video_.open(opt.path, cv::CAP_ANY) || !s->video_.isOpened()) {
        error = "cannot open video " + opt.path + " (not a video OpenCV can decode)";
        return nullptr;
      }
      if (opt.fps == 0) {
        const double f = s->video_.get(cv::CAP_PROP_FPS);
        if (f > 0 && f <= 1000) s->fps_ = f;
      }
    }
    // Decode the first frame now, so that an unreadable file fails at open.
    if (!s->decode(error)) {
      if (error.empty()) error = "video " + opt.path + " has no frames";
      return nullptr;
    }
    s->primed_ = true;
    return s;
  }

  FrameStatus next(Frame& out) override {
    if (!primed_) {
      std::string err;
      if (!advance()) return FrameStatus::End;
      if (!decode(err)) {
        if (err.empty()) return FrameStatus::End;  // the video ran out
        error_ = err;
        return FrameStatus::Error;
      }
    }
    primed_ = false;
    out.grey = {grey_.data, grey_.cols, grey_.rows, int(grey_.step[0])};
    out.index = delivered_;
    out.captureTimeUs = uint64_t(double(delivered_) * 1e6 / fps_ + 0.5);
    ++delivered_;
    return FrameStatus::Ok;
  }

  double fps() const override { return fps_; }

  std::string describe() const override {
    std::string d = "file:" + opt_.path + " (";
    d += images_.empty() ? "video" : std::to_string(images_.size()) + " image(s)";
    d += ", " + std::to_string(grey_.cols) + "x" + std::to_string(grey_.rows);
    d += ", " + std::to_string(int(fps_ + 0.5)) + " fps";
    if (opt_.repeat > 1) d += ", repeat " + std::to_string(opt_.repeat);
    return d + ")";
  }

 private:
  explicit FileSource(const FileOptions& opt) : opt_(opt), fps_(opt.fps > 0 ? opt.fps : 30.0) {}

  // Moves to the next frame position; false at the very end.
  bool advance() {
    if (!images_.empty()) {
      if (++imageIndex_ >= images_.size()) {
        imageIndex_ = 0;
        if (++pass_ >= opt_.repeat) return false;
      }
      return true;
    }
    return true;  // video: decode() finds the end
  }

  bool decode(std::string& error) {
    cv::Mat img;
    // One image repeated is decoded once (no file read per frame).
    if (images_.size() == 1 && !grey_.empty()) return true;
    if (!images_.empty()) {
      // An image that cannot be decoded is skipped with one warning naming
      // it; a folder with none that can, or a single bad image, is an error.
      for (;;) {
        const std::string& path = images_[imageIndex_];
        // A file found bad once is not read again on the next pass.
        const bool knownBad =
            std::find(badImages_.begin(), badImages_.end(), path) != badImages_.end();
        if (!knownBad) img = cv::imread(path, cv::IMREAD_UNCHANGED);
        if (!img.empty()) break;
        if (images_.size() == 1) {
          error = "cannot decode image " + path;
          return false;
        }
        if (!knownBad) {
          badImages_.push_back(path);
          warnings_.push_back("skipping " + path + ": cannot decode it as an image");
        }
        if (badImages_.size() == images_.size()) {
          error = "no image in " + opt_.path + " can be decoded (" + path + " is one)";
          return false;
        }
        if (!advance()) return false;  // the last images were bad: the end
      }
    } else {
      if (!video_.read(img) || img.empty()) {
        if (++pass_ >= opt_.repeat) return false;
        video_.set(cv::CAP_PROP_POS_FRAMES, 0);
        if (!video_.read(img) || img.empty()) {
          error = "cannot rewind video " + opt_.path;
          return false;
        }
      }
    }
    if (img.depth() != CV_8U) img.convertTo(img, CV_8U, img.depth() == CV_16U ? 1.0 / 256 : 1.0);
    switch (img.channels()) {
      case 1:
        grey_ = img;
        break;
      case 3:
        cv::cvtColor(img, grey_, cv::COLOR_BGR2GRAY);
        break;
      case 4:
        cv::cvtColor(img, grey_, cv::COLOR_BGRA2GRAY);
        break;
      default:
        error = "unsupported channel count in " + opt_.path;
        return false;
    }
    return true;
  }

  FileOptions opt_;
  double fps_;
  std::vector<std::string> images_;
  std::vector<std::string> badImages_;  // skipped, each warned about once
  size_t imageIndex_ = 0;
  int pass_ = 0;
  cv::VideoCapture video_;
  cv::Mat grey_;
  uint32_t delivered_ = 0;
  bool primed_ = false;
};

}  // namespace

// The file: branch of openFrameSource (frame_source.cpp), `body` is what follows "file:".
std::unique_ptr<FrameSource> openFileSource(const std::string& body, std::string& error) {
  FileOptions opt;
  if (!parseOptions(body, opt, error)) return nullptr;
  return FileSource::open(opt, error);
}

}  // namespace mien
