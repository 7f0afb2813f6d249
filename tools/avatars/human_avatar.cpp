#include "human_avatar.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "fit/candide_model.h"
#include "reference/direct_fit.h"
#include "reference/dlib_landmarks.h"
#include "face_detector.h"
#include "device_pipeline.h"
#include "render/renderer.h"
#include "rig/rig.h"

namespace mien::tools {

namespace {

// One Candide unit is reference::kModelUnitMm millimetres; glTF is metres.
constexpr float kMetresPerUnit = float(reference::kModelUnitMm) / render::kMmPerMetre;
// The texture keeps this much photo around the projected face, and is at most
// this many pixels on a side (the .glb stays small).
constexpr float kTextureMargin = 0.06f;
constexpr int kTextureMaxSide = 256;
constexpr int kJpegQuality = 90;

glm::vec3 toGlm(const fit::Vec3f& v) {
  return {v.x, v.y, v.z};
}

}  // namespace

avatar::Avatar makeHumanAvatar(const std::string& configDir, const std::string& photoPath,
                               HumanAvatarReport& report) {
  const ModelPaths paths = ModelPaths::fromConfigDir(configDir);
  const fit::CandideModel model =
      fit::parseCandide(fit::readTextFile(paths.candide), paths.candide);
  const fit::AuBasis basis = fit::buildAuBasis(model, fit::readTextFile(paths.auMap), paths.auMap);
  const auto landmarkMap =
      fit::parseLandmarkMap(model, fit::readTextFile(paths.landmarkMap), paths.landmarkMap);

  const cv::Mat photo = cv::imread(photoPath, cv::IMREAD_COLOR);
  if (photo.empty()) throw std::runtime_error("cannot read photo " + photoPath);
  cv::Mat grey;
  cv::cvtColor(photo, grey, cv::COLOR_BGR2GRAY);
  const GreyView view{grey.data, grey.cols, grey.rows, int(grey.step)};

  CascadeDetector detector(paths.cascade);
  reference::DlibLandmarks landmarks(paths.landmarkModel);
  const auto box0 = detector.detect(view);
  if (!box0) throw std::runtime_error("no face found in " + photoPath);
  reference::Landmarks lm = landmarks.predict(view, *box0);
  const reference::FaceBox box = landmarks.boxFromLandmarks(lm);
  lm = landmarks.predict(view, box);
  reference::DirectFit fitter(model, basis, landmarkMap, reference::Camera{});
  const reference::FitResult fit = fitter.fit(lm, box, grey.cols, grey.rows);
  report.rmsErrorPx = fit.rmsErrorPx;
  const auto& sigma = fitter.shapeCoefficients();

  // Neutral fitted shape (her identity), and the shape with her expression,
  // which is where her pixels are.
  const std::size_t n = model.vertices.size();
  std::vector<glm::vec3> neutral(n), posed(n);
  for (std::size_t i = 0; i < n; ++i) neutral[i] = toGlm(model.vertices[i]);
  for (std::size_t s = 0; s < model.shapeUnits.size(); ++s) {
    for (const auto& d : model.shapeUnits[s].deltas) {
      neutral[std::size_t(d.vertex)] += float(sigma[s]) * toGlm(d.delta);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    posed[i] = neutral[i];
    for (std::size_t a = 0; a < kAuCount; ++a) posed[i] += float(fit.au[a]) * toGlm(basis.au[a][i]);
  }

  render::Pose pose;
  pose.rotation = {float(fit.pose[0]), float(fit.pose[1]), float(fit.pose[2])};
  pose.translationMm = {float(fit.pose[3]), float(fit.pose[4]), float(fit.pose[5])};
  std::vector<glm::vec2> px(n);
  glm::vec2 lo(1e9f), hi(-1e9f);
  for (std::size_t i = 0; i < n; ++i) {
    px[i] = render::projectPoint(posed[i] * kMetresPerUnit, pose, render::Camera{}, grey.cols,
                                 grey.rows);
    lo = glm::min(lo, px[i]);
    hi = glm::max(hi, px[i]);
  }
  const glm::vec2 margin = (hi - lo) * kTextureMargin;
  const int x0 = std::max(0, int(std::floor(lo.x - margin.x)));
  const int y0 = std::max(0, int(std::floor(lo.y - margin.y)));
  const int x1 = std::min(photo.cols, int(std::ceil(hi.x + margin.x)));
  const int y1 = std::min(photo.rows, int(std::ceil(hi.y + margin.y)));
  if (x1 - x0 < 16 || y1 - y0 < 16) throw std::runtime_error("fitted face is outside the photo");
  const double scale = std::min(1.0, double(kTextureMaxSide) / std::max(x1 - x0, y1 - y0));
  cv::Mat crop;
  cv::resize(photo(cv::Rect(x0, y0, x1 - x0, y1 - y0)), crop, cv::Size(), scale, scale,
             cv::INTER_AREA);

  avatar::Avatar a;
  a.name = "human";
  for (auto nm : rig::kTargetNames) a.targetNames.emplace_back(nm);
  avatar::Primitive p;
  for (std::size_t i = 0; i < n; ++i) {
    p.positions.push_back(neutral[i] * kMetresPerUnit);
    // Pixel centres are at integers (OpenCV); texture coordinates at +0.5.
    p.uvs.emplace_back((px[i].x + 0.5f - float(x0)) / float(x1 - x0),
                       (px[i].y + 0.5f - float(y0)) / float(y1 - y0));
  }
  // Candide's triangles are wound either way; the renderer's normals (and
  // Blender's) need them consistent: each faces away from a point behind the
  // face mask.
  const glm::vec3 behind(0.f, 0.f, -1.f);
  for (const auto& t : model.triangles) {
    const glm::vec3 a = neutral[std::size_t(t[0])], b = neutral[std::size_t(t[1])],
                    c = neutral[std::size_t(t[2])];
    const bool flip = glm::dot(glm::cross(b - a, c - a), (a + b + c) / 3.f - behind) < 0.f;
    p.indices.push_back(uint32_t(t[0]));
    p.indices.push_back(uint32_t(flip ? t[2] : t[1]));
    p.indices.push_back(uint32_t(flip ? t[1] : t[2]));
  }
  for (std::size_t t = 0; t < rig::kTargetCount; ++t) {
    const rig::TargetDrive d = rig::kTargetDrives[t];
    std::vector<glm::vec3> delta(n);
    for (std::size_t i = 0; i < n; ++i) {
      delta[i] = d.sign * kMetresPerUnit * toGlm(basis.au[index(d.au)][i]);
    }
    p.targetPositions.push_back(std::move(delta));
  }
  p.texture = 0;
  a.primitives.push_back(std::move(p));

  avatar::Image im;
  im.width = crop.cols;
  im.height = crop.rows;
  std::vector<uchar> jpg;
  cv::imencode(".jpg", crop, jpg, {cv::IMWRITE_JPEG_QUALITY, kJpegQuality});
  im.encoded.assign(jpg.begin(), jpg.end());
  im.mimeType = "image/jpeg";
  a.images.push_back(std::move(im));
  report.textureWidth = crop.cols;
  report.textureHeight = crop.rows;
  return a;
}

}  // namespace mien::tools
