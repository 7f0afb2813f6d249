#pragma once
// The avatar drawn per received frame (mien-host --render): a window, PNG
// frames or a video file, optionally beside the camera's own video.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "render/frame_output.h"
#include "render/gl_context.h"
#include "render/puppet.h"
#include "render/renderer.h"
#include "wire/au_frame.h"

namespace mien::render {

struct AvatarOutput {
  std::unique_ptr<GlContext> context;
  std::unique_ptr<Puppet> puppet;
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<FrameWriter> writer;  // offscreen / video
  std::unique_ptr<InputVideo> input;    // side by side
  DrawParams params;
  // The avatar acts as a mirror: the person's left side moves its right
  // (AUs swapped, rig::mirrored) and the turn and tilt reverse.
  bool mirror = false;
  std::vector<uint8_t> avatarRgb, inputRgb, composed;
  int inputWidth = 0;

  // Where it draws, for the start-up line.
  std::string describe() const;
};

// mode: window, offscreen:DIR or video:PATH; sideBySide: a video or "".
// nullptr with one clear line in `error` on failure.
std::unique_ptr<AvatarOutput> openAvatarOutput(const std::string& mode, const std::string& avatar,
                                               const std::string& sideBySide, int w, int h,
                                               double videoFps, std::string& error);

// Draws one received frame; false when the output cannot be written.
bool drawFrame(AvatarOutput& o, const AuFrame& frame);

}  // namespace mien::render
