// mien-make-sequence: turns one photo into a short clip with small, smooth
// camera motion (shift, zoom, roll), as a folder of PNGs or a video file.
// The end-to-end test and the demo play it through mien-device. With --video
// it instead converts a clip to the given size (centre crop to the aspect
// ratio, then resize), for measuring the chain at standard resolutions.
// With --pgm a folder gets grey frame_NNNNN.pgm files instead of PNGs (what
// mien-core-bench reads: the core alone decodes no compressed image).
//
//   mien-make-sequence --image IN.png --out DIR|FILE.avi [--frames N]
//                      [--size WxH] [--shift PX] [--fps F] [--pgm]
//   mien-make-sequence --video IN.mp4 --out FILE.avi|DIR [--frames N] [--size WxH] [--pgm]

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

namespace {

[[noreturn]] void fail(const std::string& msg) {
  std::fprintf(stderr, "mien-make-sequence: %s\n", msg.c_str());
  std::exit(2);
}

// Frame k into the folder `out`: frame_NNNNN.png, or grey .pgm.
void writeFrame(const std::string& out, int k, const cv::Mat& frame, bool pgm) {
  char name[32];
  std::snprintf(name, sizeof name, "/frame_%05d.%s", k, pgm ? "pgm" : "png");
  cv::Mat grey;
  if (pgm) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  if (!cv::imwrite(out + name, pgm ? grey : frame)) fail("cannot write " + out + name);
}

void makeFolder(const std::string& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) fail("cannot create folder " + out + ": " + ec.message());
}

// A video file (out has an extension: MJPG into `writer`) or a folder of
// frames; true for a video.
bool openOutput(const std::string& out, double fps, int width, int height,
                cv::VideoWriter& writer) {
  if (!std::filesystem::path(out).has_extension()) {
    makeFolder(out);
    return false;
  }
  writer.open(out, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(width, height));
  if (!writer.isOpened()) fail("cannot write video " + out);
  return true;
}

int convertVideo(const std::string& in, const std::string& out, int frames, int width, int height,
                 bool pgm) {
  cv::VideoCapture cap(in);
  if (!cap.isOpened()) fail("cannot open video " + in);
  double fps = cap.get(cv::CAP_PROP_FPS);
  if (!(fps > 0 && fps < 1000)) fps = 30;
  cv::VideoWriter writer;
  const bool video = openOutput(out, fps, width, height, writer);
  cv::Mat frame, resized;
  int n = 0;
  while (n < frames && cap.read(frame) && !frame.empty()) {
    // Centre crop to the target aspect ratio, then resize.
    const double aspect = double(width) / height;
    cv::Rect crop(0, 0, frame.cols, frame.rows);
    if (double(frame.cols) / frame.rows > aspect) {
      crop.width = int(frame.rows * aspect);
      crop.x = (frame.cols - crop.width) / 2;
    } else {
      crop.height = int(frame.cols / aspect);
      crop.y = (frame.rows - crop.height) / 2;
    }
    cv::resize(frame(crop), resized, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    if (video) {
      writer.write(resized);
    } else {
      writeFrame(out, n, resized, pgm);
    }
    ++n;
  }
  std::printf("wrote %d frames (%dx%d) to %s\n", n, width, height, out.c_str());
  return n > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string image, inputVideo, out;
  int frames = 30, width = 640, height = 480;
  double shift = 6, fps = 30;
  bool pgm = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    if (a == "--image") {
      image = value();
    } else if (a == "--video") {
      inputVideo = value();
    } else if (a == "--out") {
      out = value();
    } else if (a == "--frames") {
      frames = std::atoi(value().c_str());
    } else if (a == "--size") {
      if (std::sscanf(value().c_str(), "%dx%d", &width, &height) != 2) fail("--size needs WxH");
    } else if (a == "--shift") {
      shift = std::atof(value().c_str());
    } else if (a == "--fps") {
      fps = std::atof(value().c_str());
    } else if (a == "--pgm") {
      pgm = true;
    } else {
      fail("unknown argument '" + a + "'");
    }
  }
  if ((image.empty() == inputVideo.empty()) || out.empty()) {
    fail("usage: --image IN | --video IN, --out DIR|FILE.avi [--frames N] [--size WxH]");
  }
  if (frames < 1 || width < 16 || height < 16 || width > 8192 || height > 8192 || !(fps > 0)) {
    fail("bad --frames, --size or --fps");
  }
  if (pgm && std::filesystem::path(out).has_extension()) fail("--pgm writes a folder, not " + out);
  if (!inputVideo.empty()) return convertVideo(inputVideo, out, frames, width, height, pgm);
  const cv::Mat src = cv::imread(image, cv::IMREAD_COLOR);
  if (src.empty()) fail("cannot read image " + image);

  cv::VideoWriter writer;
  const bool video = openOutput(out, fps, width, height, writer);
  // Fit the photo into the frame, then move it along smooth deterministic paths.
  const double base = std::min(double(width) / src.cols, double(height) / src.rows);
  for (int k = 0; k < frames; ++k) {
    const double t = 2 * M_PI * k / std::max(frames, 2);
    const double dx = shift * std::sin(t), dy = 0.6 * shift * std::sin(2 * t + 1);
    const double zoom = base * (1 + 0.02 * std::sin(3 * t)), roll = 2.0 * std::sin(t + 2);
    cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(src.cols / 2.f, src.rows / 2.f), roll, zoom);
    m.at<double>(0, 2) += width / 2.0 - src.cols / 2.0 + dx;
    m.at<double>(1, 2) += height / 2.0 - src.rows / 2.0 + dy;
    cv::Mat frame;
    cv::warpAffine(src, frame, m, cv::Size(width, height), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                   cv::Scalar(40, 40, 40));
    if (video) {
      writer.write(frame);
    } else {
      writeFrame(out, k, frame, pgm);
    }
  }
  std::printf("wrote %d frames (%dx%d) to %s\n", frames, width, height, out.c_str());
  return 0;
}
