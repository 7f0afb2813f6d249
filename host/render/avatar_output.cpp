#include "render/avatar_output.h"

#include <algorithm>
#include <exception>

#include "rig/rig.h"

namespace mien::render {

std::string AvatarOutput::describe() const {
  return (writer ? writer->describe() : context->describe()) + " (" + renderer->glDescription() +
         ")";
}

std::unique_ptr<AvatarOutput> openAvatarOutput(const std::string& mode, const std::string& avatar,
                                               const std::string& sideBySide, int w, int h,
                                               double videoFps, std::string& error) {
  auto out = std::make_unique<AvatarOutput>();
  // fullscreen: the window on the primary monitor (a kiosk's screen).
  const bool fullscreen = mode == "fullscreen";
  const bool window = mode == "window" || fullscreen;
  if (!sideBySide.empty() && window) {
    error = "--side-by-side needs --render offscreen:DIR or video:PATH";
    return nullptr;
  }
  if (!sideBySide.empty()) {
    out->input = InputVideo::open(sideBySide, error);
    if (!out->input) return nullptr;
  }
  try {
    out->puppet = std::make_unique<Puppet>(Puppet::load(avatar));
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
  if (window) {
    out->context = createWindowContext(w, h, "mien", fullscreen, error);
  } else if (mode.rfind("offscreen:", 0) == 0 && mode.size() > 10) {
    out->writer = openPngFolder(mode.substr(10), error);
    if (out->writer) out->context = createOffscreenContext(w, h, error);
  } else if (mode.rfind("video:", 0) == 0 && mode.size() > 6) {
    out->writer = openVideoFile(mode.substr(6), videoFps, error);
    if (out->writer) out->context = createOffscreenContext(w, h, error);
  } else {
    error = "--render needs window, fullscreen, offscreen:DIR or video:PATH, not '" + mode + "'";
    return nullptr;
  }
  if (!out->context) return nullptr;
  try {
    out->renderer = std::make_unique<Renderer>(*out->context, out->puppet->avatar());
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
  const int rw = out->renderer->width(), rh = out->renderer->height();
  out->params.pose = framingPose(out->puppet->avatar(), rw, rh, out->params.camera);
  out->avatarRgb.resize(std::size_t(rw) * std::size_t(rh) * 3);
  if (out->input) {
    out->inputWidth = out->input->widthAt(rh);
    out->inputRgb.resize(std::size_t(out->inputWidth) * std::size_t(rh) * 3);
    out->composed.resize(std::size_t(out->inputWidth + rw) * std::size_t(rh) * 3);
  }
  return out;
}

bool drawFrame(AvatarOutput& o, const AuFrame& frame) {
  const rig::AuValues au = rig::auValues(frame);
  o.params.weights = o.puppet->weights(o.mirror ? rig::mirrored(au) : au);
  o.params.uvTransforms = o.puppet->uvTransforms();
  // The avatar keeps its place on screen and turns the way the head turns
  // (mirrored: the nod kept, the turn and the tilt reversed).
  const float s = o.mirror ? -1.f : 1.f;
  o.params.pose.rotation = {frame.pose.rx.toFloat(), s * frame.pose.ry.toFloat(),
                            s * frame.pose.rz.toFloat()};
  o.renderer->draw(o.params);
  if (!o.writer) return true;
  const int w = o.renderer->width(), h = o.renderer->height();
  o.renderer->readRgb(o.avatarRgb);
  if (!o.input) return o.writer->write(o.avatarRgb, w, h);
  if (o.input->frameAt(frame.captureTimeUs, h, o.inputRgb) != o.inputWidth) {
    std::fill(o.inputRgb.begin(), o.inputRgb.end(), uint8_t(0));
  }
  composeSideBySide(o.inputRgb, o.inputWidth, o.avatarRgb, w, h, o.composed);
  return o.writer->write(o.composed, o.inputWidth + w, h);
}

}  // namespace mien::render
