#pragma once
// A source of 8-bit grey frames with capture timestamps. Camera drivers
// (V4L2, libcamera) hand out a zero-copy view of the Y plane; the file source
// hands out a view of its decoded frame. The view stays valid until the next
// call to next() or until the source is destroyed.

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "image/grey_view.h"
#include "wire/au_frame.h"

namespace mien {

struct Frame {
  GreyView grey;
  uint64_t captureTimeUs = 0;  // on the source's clock; files: index / fps
  uint32_t index = 0;          // 0-based count of frames delivered
};

enum class FrameStatus {
  Ok,     // a frame was delivered
  End,    // the source has no more frames (end of file)
  Error,  // the source failed; error() says why (it may recover when reopened)
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual FrameStatus next(Frame& out) = 0;
  // Nominal frame rate (0 if unknown), for pacing and timestamps.
  virtual double fps() const = 0;
  // What the source is, for logs: "file:clip.mp4 (640x480, 30 fps, 300 frames)".
  virtual std::string describe() const = 0;
  const std::string& error() const { return error_; }
  // What went wrong without stopping the source since the last call, one
  // line each (a file source skips an image it cannot decode, naming it).
  virtual std::vector<std::string> takeWarnings() { return std::move(warnings_); }
  // Frames the source knows it lost (a camera's sequence gaps); files: 0.
  virtual uint64_t droppedFrames() const { return 0; }
  // True when captureTimeUs is on CLOCK_MONOTONIC (a camera driver's
  // timestamp), so that capture-to-send latency can be measured from it.
  virtual bool monotonicTimestamps() const { return false; }

 protected:
  std::string error_;
  std::vector<std::string> warnings_;
};

// A source that knows what its frames show (the emulated camera, synth:):
// the device or a tool can record it beside its own output. Sources that
// have it also derive from this; find it with dynamic_cast.
class GroundTruthSource {
 public:
  virtual ~GroundTruthSource() = default;
  // The truth of the frame the last next() delivered (sequence = its index,
  // captureTimeUs = its timestamp); nullptr before the first frame.
  virtual const AuFrame* groundTruth() const = 0;
};

// What a camera is asked for; 0 / empty means "the camera's default". Files
// ignore it (their size and rate are the file's own).
struct CaptureOptions {
  int width = 0;
  int height = 0;
  double fps = 0;
  std::string pixelFormat;    // v4l2: GREY, YUYV, NV12, YU12, MJPG; empty: best available
  int frameTimeoutMs = 2000;  // a camera that gives no frame for this long is lost
};

// Opens a source from a spec:
//   file:PATH              a video file, a single image, or a folder of images (sorted by name)
//   file:PATH?repeat=N     play it N times (an image: N frames); also &fps=F to set the rate
//   v4l2:/dev/videoN, /dev/videoN, v4l2:N   a V4L2 capture node
//   libcamera:N, libcamera:ID              a libcamera camera by index or by id
//   synth:SCRIPT, synth:NAME               the emulated camera: a script file, or a bundled
//                                          config/scripts/NAME.toml (docs/emulated-camera.md)
// Returns nullptr and fills error with one clear line on failure.
std::unique_ptr<FrameSource> openFrameSource(const std::string& spec, std::string& error);
std::unique_ptr<FrameSource> openFrameSource(const std::string& spec, const CaptureOptions& options,
                                             std::string& error);

// Lists the cameras this machine has (V4L2 nodes with their formats, then
// libcamera cameras), one line each; an empty list when there are none.
std::vector<std::string> listCameras();

}  // namespace mien
