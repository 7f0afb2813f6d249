#include "pipeline/stages.h"

namespace mien::pipeline {

namespace {

LandmarkResult fromTrack(const track::TrackResult& t) {
  return {t.found, t.landmarks, t.box};
}

}  // namespace

LandmarkResult TrackerStage::start(const GreyView& frame, const PixelBox& detected) {
  return fromTrack(tracker_.start(frame, detected));
}

LandmarkResult TrackerStage::track(const GreyView& frame) {
  return fromTrack(tracker_.track(frame));
}

PixelBox TrackerStage::trackedBox() const {
  return tracker_.boxFromLandmarks(tracker_.lastLandmarks());
}

FitOutput FitterStage::fit(const Landmarks68& landmarks, const PixelBox&, int width, int height,
                           const std::optional<FaceStates>& states, uint8_t known) {
  // The frame's own size where the options leave the camera open.
  const fixed::Q15_16 w{static_cast<double>(width)}, h{static_cast<double>(height)};
  const fit::PinholeCamera camera{
      camera_.focal.raw() > 0 ? camera_.focal : w,
      camera_.cx.raw() >= 0 ? camera_.cx : fixed::Q15_16::fromRaw(w.raw() / 2),
      camera_.cy.raw() >= 0 ? camera_.cy : fixed::Q15_16::fromRaw(h.raw() / 2)};
  const fit::FitResult r = fitter_.process(landmarks, width, height, camera, states, known);
  FitOutput out;
  out.ok = r.status == fit::FitStatus::Ok;
  out.au = r.au;
  out.pose = {r.pose.rx,
              r.pose.ry,
              r.pose.rz,
              r.pose.tx.as<fixed::Q12_3>(),
              r.pose.ty.as<fixed::Q12_3>(),
              r.pose.tz.as<fixed::Q12_3>()};
  out.rmsErrorPx = r.rmsErrorPx;
  out.faceDiagonalPx = r.faceDiagonalPx;
  return out;
}

}  // namespace mien::pipeline
