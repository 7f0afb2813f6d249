// openFrameSource: picks the source from the spec's scheme.

#include "camera/frame_source.h"

#include <algorithm>
#include <cstdlib>

#include "camera/libcamera_source.h"
#include "camera/v4l2_source.h"

namespace mien {

std::unique_ptr<FrameSource> openFileSource(const std::string& body, std::string& error);
std::unique_ptr<FrameSource> openSynthSourceSpec(const std::string& body, std::string& error);

namespace {

// "v4l2:/dev/video0", "v4l2:0" and a bare "/dev/video0" all name a node.
std::string v4l2Path(const std::string& body) {
  char* end = nullptr;
  const long n = std::strtol(body.c_str(), &end, 10);
  if (!body.empty() && *end == '\0' && n >= 0) return "/dev/video" + body;
  return body;
}

}  // namespace

std::unique_ptr<FrameSource> openFrameSource(const std::string& spec, std::string& error) {
  return openFrameSource(spec, CaptureOptions{}, error);
}

std::unique_ptr<FrameSource> openFrameSource(const std::string& spec, const CaptureOptions& options,
                                             std::string& error) {
  if (spec.rfind("/dev/", 0) == 0) return openFrameSource("v4l2:" + spec, options, error);
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string body = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "file") return openFileSource(body, error);
  if (kind == "synth") return openSynthSourceSpec(body, error);
  if (kind == "v4l2") {
    if (body.empty()) {
      error = "v4l2 camera needs a node: v4l2:/dev/videoN";
      return nullptr;
    }
    v4l2::OpenOptions opt;
    opt.capture = options;
    return v4l2::openV4l2Source(v4l2Path(body), opt, v4l2::systemIo(), error);
  }
  if (kind == "libcamera") {
    return cam::openLibcameraSource(body.empty() ? "0" : body, options,
                                    std::max(options.frameTimeoutMs, 1), error);
  }
  error = "unknown camera '" + spec +
          "' (known: file:PATH, v4l2:/dev/videoN or /dev/videoN, libcamera:N or libcamera:ID, "
          "synth:SCRIPT)";
  return nullptr;
}

std::vector<std::string> listCameras() {
  std::vector<std::string> lines = v4l2::listV4l2Devices(v4l2::systemIo());
  for (std::string& l : cam::listLibcameraCameras()) lines.push_back(std::move(l));
  return lines;
}

}  // namespace mien
