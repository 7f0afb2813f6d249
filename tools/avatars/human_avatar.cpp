#include "human_avatar.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "device_pipeline.h"
#include "face_detector.h"
#include "fit/candide_model.h"
#include "reference/direct_fit.h"
#include "reference/dlib_landmarks.h"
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

// An eye in Candide-3 (config/candide3.wfm: the corners and lid halves are
// dlib's 36-47 in config/candide3_landmarks.txt, the lid middles the other
// vertices AUV6 moves), in order from the outer corner to the inner one, and
// the landmarks of its lid margins in the same order.
struct Eye {
  rig::Target closing;        // EyeCloseLeft: the person's left eye (x > 0, the image's right)
  std::array<int, 5> upper;   // outer corner, upper lid outer / middle / inner, inner corner
  std::array<int, 3> lower;   // lower lid outer / middle / inner
  std::array<int, 6> margin;  // landmarks: outer corner, upper outer, upper inner,
                              // inner corner, lower inner, lower outer
};
constexpr std::array<Eye, 2> kEyes = {{
    {rig::Target::EyeCloseLeft, {20, 97, 21, 105, 23}, {99, 22, 107}, {45, 44, 43, 42, 47, 46}},
    {rig::Target::EyeCloseRight, {53, 98, 54, 106, 56}, {100, 55, 108}, {36, 37, 38, 39, 40, 41}},
}};
// The AU that closes an eye (LEC, REC).
constexpr Au closingAu(const Eye& eye) {
  return rig::kTargetDrives[rig::index(eye.closing)].au;
}
// The lid (Candide units): its top edge lies this far above the upper lid,
// its bottom edge, when closed, this far below the lower lid, and it reaches
// this far past each corner; it floats this far in front of the face.
constexpr float kLidAbove = 0.045f, kLidBelow = 0.03f, kLidPastCorner = 0.04f;
constexpr float kLidLift = 0.015f;
// The closed eye's lash line, this far from the upper lid margin towards the
// lower one.
constexpr float kLashLine = 0.7f;

// Her mouth at rest. The photo smiles with parted lips and teeth; the fit's
// AUs take back only part of it (its lip vertices land off her lips), so the
// neutral mesh still smiled. The lip vertices read the texture at her lip
// landmarks themselves, and the teeth between her inner lips are painted as
// the dark inside of a mouth: Candide's closed lips squeeze it to the line
// between them at rest, an open jaw shows it.
constexpr int kFirstMouthLandmark = 48;  // dlib 48-59 outer lip contour, 60-67 inner
constexpr double kMouthDark = 0.4;       // the inside: her lips' mean colour times this

// A point of the fitted face at rest (x, y of the neutral mesh, which faces
// the camera): its barycentric weights in the triangle that holds it, or in
// the nearest vertex when none does.
struct SurfacePoint {
  std::array<std::size_t, 3> v{};
  std::array<float, 3> w{};
};
SurfacePoint surfacePoint(const fit::CandideModel& model, const std::vector<glm::vec3>& neutral,
                          glm::vec2 q) {
  for (const auto& t : model.triangles) {
    const glm::vec2 a(neutral[std::size_t(t[0])]), b(neutral[std::size_t(t[1])]),
        c(neutral[std::size_t(t[2])]);
    const float d = (b.y - c.y) * (a.x - c.x) + (c.x - b.x) * (a.y - c.y);
    if (std::abs(d) < 1e-12f) continue;
    const float wa = ((b.y - c.y) * (q.x - c.x) + (c.x - b.x) * (q.y - c.y)) / d;
    const float wb = ((c.y - a.y) * (q.x - c.x) + (a.x - c.x) * (q.y - c.y)) / d;
    const float wc = 1.f - wa - wb;
    if (wa >= -1e-5f && wb >= -1e-5f && wc >= -1e-5f) {
      return {{std::size_t(t[0]), std::size_t(t[1]), std::size_t(t[2])}, {wa, wb, wc}};
    }
  }
  std::size_t best = 0;
  for (std::size_t i = 1; i < neutral.size(); ++i) {
    if (glm::distance(glm::vec2(neutral[i]), q) < glm::distance(glm::vec2(neutral[best]), q))
      best = i;
  }
  return {{best, best, best}, {1.f, 0.f, 0.f}};
}
template <typename T>
T at(const SurfacePoint& s, const std::vector<T>& values) {
  return s.w[0] * values[s.v[0]] + s.w[1] * values[s.v[1]] + s.w[2] * values[s.v[2]];
}

// The closed eye of the texture: the eye between its lid margins filled, each
// column blended from the lid skin above to the skin below, and a lash line
// drawn where the lids meet. In place, in a copy of the eye's neighbourhood.
void paintClosedEye(cv::Mat& img, const std::array<cv::Point2f, 6>& margin) {
  std::vector<cv::Point> poly;
  for (const auto& m : margin) poly.emplace_back(int(std::lround(m.x)), int(std::lround(m.y)));
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
  cv::fillConvexPoly(mask, poly, 255);
  // Past the margins by three texels: the lashes and the corners' white.
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
  auto median3 = [&](int x, int y0, int step) {
    std::array<cv::Vec3b, 3> v;
    for (int i = 0; i < 3; ++i)
      v[std::size_t(i)] = img.at<cv::Vec3b>(std::clamp(y0 + i * step, 0, img.rows - 1), x);
    cv::Vec3f m;
    for (int c = 0; c < 3; ++c) {
      std::array<uint8_t, 3> ch = {v[0][c], v[1][c], v[2][c]};
      std::sort(ch.begin(), ch.end());
      m[c] = ch[1];
    }
    return m;
  };
  cv::Mat filled = img.clone();
  for (int x = 0; x < img.cols; ++x) {
    int top = -1, bottom = -1;
    for (int y = 0; y < img.rows; ++y) {
      if (mask.at<uint8_t>(y, x)) {
        if (top < 0) top = y;
        bottom = y;
      }
    }
    if (top < 0) continue;
    const cv::Vec3f above = median3(x, top - 1, -1), below = median3(x, bottom + 1, 1);
    for (int y = top; y <= bottom; ++y) {
      const float f = float(y - top + 1) / float(bottom - top + 2);
      filled.at<cv::Vec3b>(y, x) = cv::Vec3b((1.f - f) * above + f * below);
    }
  }
  // Columns filled one by one leave stripes: smoothed, inside the mask only.
  cv::GaussianBlur(filled, filled, cv::Size(3, 3), 0.8);
  filled.copyTo(img, mask);
  // The lash line: corner, the closed lid between the margins, corner.
  std::vector<cv::Point> lash;
  constexpr int kShift = 4;  // sub-pixel bits for cv::polylines
  auto fixedPoint = [&](cv::Point2f p) {
    return cv::Point(int(std::lround(p.x * (1 << kShift))), int(std::lround(p.y * (1 << kShift))));
  };
  lash.push_back(fixedPoint(margin[0]));
  lash.push_back(fixedPoint(margin[1] + kLashLine * (margin[5] - margin[1])));
  lash.push_back(fixedPoint(margin[2] + kLashLine * (margin[4] - margin[2])));
  lash.push_back(fixedPoint(margin[3]));
  const cv::Scalar dark(40, 45, 55);  // BGR: dark brown lashes
  cv::polylines(img, lash, false, dark, 1, cv::LINE_AA, kShift);
}

// The inside of the mouth, in place: the inner lip contour (landmarks
// 60-67, and a texel past it: the teeth's edge) filled with the dark of a
// mouth, feathered over a texel.
void paintMouthInside(cv::Mat& img, const std::array<cv::Point2f, 20>& mouth) {
  auto polygon = [&](std::size_t from, std::size_t to) {
    std::vector<cv::Point> poly;
    for (std::size_t i = from; i < to; ++i) {
      poly.emplace_back(int(std::lround(mouth[i].x)), int(std::lround(mouth[i].y)));
    }
    cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, 255);
    return mask;
  };
  cv::Mat inside = polygon(12, 20);
  cv::dilate(inside, inside, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  cv::Mat lips = polygon(0, 12);
  lips.setTo(0, inside);
  const cv::Scalar dark = cv::mean(img, lips) * kMouthDark;
  cv::Mat alpha;
  inside.convertTo(alpha, CV_32F, 1.0 / 255);
  cv::GaussianBlur(alpha, alpha, cv::Size(5, 5), 1.0);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const float a = alpha.at<float>(y, x);
      cv::Vec3b& px = img.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        px[c] = cv::saturate_cast<uint8_t>((1.f - a) * float(px[c]) + a * float(dark[c]));
      }
    }
  }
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
  // The lip vertices read her lips where the landmarks found them.
  for (const auto& m : landmarkMap) {
    if (m.landmark < kFirstMouthLandmark) continue;
    const glm::vec2 at(lm[std::size_t(m.landmark)].x, lm[std::size_t(m.landmark)].y);
    report.lipShiftPx =
        std::max(report.lipShiftPx, double(glm::length(at - px[std::size_t(m.vertex)])));
    px[std::size_t(m.vertex)] = at;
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

  // The face's texture is the photo cropped, the inside of her mouth
  // painted; the lids' a closed-eye copy of each eye's neighbourhood in it.
  // Texel t of the crop is at photo pixel x0 + t / scale.
  auto texel = [&](glm::vec2 photoPx) {
    return glm::vec2((photoPx.x + 0.5f - float(x0)) * float(crop.cols) / float(x1 - x0),
                     (photoPx.y + 0.5f - float(y0)) * float(crop.rows) / float(y1 - y0));
  };
  // Landmark i in the crop's pixels (OpenCV's: centres at integers).
  auto cropPixel = [&](std::size_t i) {
    const glm::vec2 t = texel({lm[i].x, lm[i].y}) - glm::vec2(0.5f);
    return cv::Point2f(t.x, t.y);
  };
  std::array<cv::Point2f, 20> mouth;
  for (std::size_t k = 0; k < mouth.size(); ++k) mouth[k] = cropPixel(kFirstMouthLandmark + k);
  paintMouthInside(crop, mouth);
  std::vector<glm::vec2> texels(n);
  for (std::size_t i = 0; i < n; ++i) texels[i] = texel(px[i]);

  // Each eye's lid at rest (top edge) and closed (bottom edge), on the face.
  struct Lid {
    std::array<SurfacePoint, 5> top, bottom;  // on the neutral face
    cv::Rect box;                             // its texels, in the crop
    cv::Point atlas;                          // where the closed-eye copy of box is
  };
  std::array<Lid, 2> lids;
  int stripHeight = 0, stripX = 0;
  for (std::size_t e = 0; e < kEyes.size(); ++e) {
    const Eye& eye = kEyes[e];
    Lid& lid = lids[e];
    const float outward =
        neutral[std::size_t(eye.upper[0])].x > neutral[std::size_t(eye.upper[4])].x ? 1.f : -1.f;
    glm::vec2 lo(1e9f), hi(-1e9f);
    for (std::size_t k = 0; k < 5; ++k) {
      const glm::vec2 u(neutral[std::size_t(eye.upper[k])]);
      if (k == 0 || k == 4) {
        const glm::vec2 c = u + glm::vec2((k == 0 ? outward : -outward) * kLidPastCorner, 0.f);
        lid.top[k] = lid.bottom[k] = surfacePoint(model, neutral, c);
      } else {
        lid.top[k] = surfacePoint(model, neutral, u + glm::vec2(0.f, kLidAbove));
        lid.bottom[k] = surfacePoint(
            model, neutral,
            glm::vec2(neutral[std::size_t(eye.lower[k - 1])]) - glm::vec2(0.f, kLidBelow));
      }
      for (const SurfacePoint& q : {lid.top[k], lid.bottom[k]}) {
        lo = glm::min(lo, at(q, texels));
        hi = glm::max(hi, at(q, texels));
      }
    }
    const int bx0 = std::max(0, int(std::floor(lo.x)) - 2),
              by0 = std::max(0, int(std::floor(lo.y)) - 2);
    const int bx1 = std::min(crop.cols, int(std::ceil(hi.x)) + 2);
    const int by1 = std::min(crop.rows, int(std::ceil(hi.y)) + 2);
    lid.box = cv::Rect(bx0, by0, std::max(1, bx1 - bx0), std::max(1, by1 - by0));
    lid.atlas = cv::Point(stripX, 0);
    stripX += lid.box.width + 2;
    stripHeight = std::max(stripHeight, lid.box.height);
  }
  // The lids' texture, a second image: the face keeps the photo's texture
  // as it was (the same bytes, mip levels and coordinates: an open-eyed frame
  // is the same as without lids, byte for byte).
  cv::Mat atlas(stripHeight, stripX, crop.type(), cv::Scalar::all(0));
  for (std::size_t e = 0; e < kEyes.size(); ++e) {
    Lid& lid = lids[e];
    cv::Mat copy = crop(lid.box).clone();
    std::array<cv::Point2f, 6> margin;
    for (std::size_t k = 0; k < 6; ++k) {
      margin[k] = cropPixel(std::size_t(kEyes[e].margin[k])) - cv::Point2f(lid.box.tl());
    }
    paintClosedEye(copy, margin);
    copy.copyTo(atlas(cv::Rect(lid.atlas, lid.box.size())));
  }
  auto uvOf = [&](glm::vec2 t) {
    return glm::vec2(t.x / float(atlas.cols), t.y / float(atlas.rows));
  };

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
  // The targets; the eyes close with the lids, not by folding the mesh
  // (Candide's AUV6 squeezes the painted eye into a slit a tracker reads as
  // open), so the face's own eye-closing targets are left empty.
  for (std::size_t t = 0; t < rig::kTargetCount; ++t) {
    const rig::TargetDrive d = rig::kTargetDrives[t];
    std::vector<glm::vec3> delta(n);
    const bool closesAnEye = d.au == closingAu(kEyes[0]) || d.au == closingAu(kEyes[1]);
    for (std::size_t i = 0; i < n; ++i) {
      delta[i] =
          closesAnEye ? glm::vec3(0.f) : d.sign * kMetresPerUnit * toGlm(basis.au[index(d.au)][i]);
    }
    p.targetPositions.push_back(std::move(delta));
  }
  // The face's normals at rest, as the renderer computes them (area-weighted
  // over the triangles around each vertex), for the lids below.
  std::vector<glm::vec3> faceNormals(n, glm::vec3(0.f));
  for (std::size_t i = 0; i + 2 < p.indices.size(); i += 3) {
    const uint32_t ia = p.indices[i], ib = p.indices[i + 1], ic = p.indices[i + 2];
    const glm::vec3 fn =
        glm::cross(p.positions[ib] - p.positions[ia], p.positions[ic] - p.positions[ia]);
    faceNormals[ia] += fn;
    faceNormals[ib] += fn;
    faceNormals[ic] += fn;
  }
  for (auto& fn : faceNormals) fn = glm::normalize(fn);
  // The lids, a primitive of their own: a strip from corner to corner whose
  // bottom edge lies on its top edge at rest (no area: an open-eyed frame
  // draws nothing of it) and which the eye's closing target pulls down like a
  // blind, showing the closed eye. Its points sit on the face (moving with
  // its other targets), read the closed-eye copy where the face reads the
  // photo (its top edge has no seam) and keep the face's normals there (its
  // own flat strip would be lit brighter than the eye socket it covers).
  avatar::Primitive lidPrim;
  lidPrim.targetPositions.resize(rig::kTargetCount);
  for (std::size_t e = 0; e < kEyes.size(); ++e) {
    const Lid& lid = lids[e];
    const std::size_t closing = rig::index(kEyes[e].closing);
    const uint32_t first = uint32_t(lidPrim.positions.size());
    // Vertices: the five top points, then the three inner bottom ones.
    for (int row = 0; row < 2; ++row) {
      for (std::size_t k = row == 0 ? 0 : 1; k < (row == 0 ? 5u : 4u); ++k) {
        const SurfacePoint& top = lid.top[k];
        const SurfacePoint& bottom = lid.bottom[k];
        const glm::vec3 rest = at(top, neutral) + glm::vec3(0.f, 0.f, kLidLift);
        const glm::vec3 closed = at(bottom, neutral) + glm::vec3(0.f, 0.f, kLidLift);
        lidPrim.positions.push_back(rest * kMetresPerUnit);
        lidPrim.normals.push_back(glm::normalize(at(row == 0 ? top : bottom, faceNormals)));
        const glm::vec2 t = at(row == 0 ? top : bottom, texels) - glm::vec2(lid.box.x, lid.box.y) +
                            glm::vec2(lid.atlas.x, lid.atlas.y);
        lidPrim.uvs.push_back(uvOf(t));
        for (std::size_t tg = 0; tg < rig::kTargetCount; ++tg) {
          glm::vec3 d(0.f);
          for (std::size_t j = 0; j < 3; ++j) d += top.w[j] * p.targetPositions[tg][top.v[j]];
          if (tg == closing && row == 1) d += (closed - rest) * kMetresPerUnit;
          lidPrim.targetPositions[tg].push_back(d);
        }
      }
    }
    auto vertexAt = [&](int row, int k) {
      if (row == 0 || k == 0 || k == 4) return first + uint32_t(k);
      return first + 5u + uint32_t(k - 1);
    };
    auto closedAt = [&](uint32_t v) {
      return lidPrim.positions[v] + lidPrim.targetPositions[closing][v];
    };
    for (int k = 0; k < 4; ++k) {
      for (const std::array<uint32_t, 3> tri :
           {std::array<uint32_t, 3>{vertexAt(0, k), vertexAt(1, k + 1), vertexAt(0, k + 1)},
            std::array<uint32_t, 3>{vertexAt(0, k), vertexAt(1, k), vertexAt(1, k + 1)}}) {
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
        // Wound to face the camera (+z) when closed.
        const bool flip =
            glm::cross(closedAt(tri[1]) - closedAt(tri[0]), closedAt(tri[2]) - closedAt(tri[0])).z <
            0.f;
        lidPrim.indices.insert(lidPrim.indices.end(),
                               {tri[0], flip ? tri[2] : tri[1], flip ? tri[1] : tri[2]});
      }
    }
  }
  lidPrim.texture = 1;
  p.texture = 0;
  a.primitives.push_back(std::move(p));
  a.primitives.push_back(std::move(lidPrim));

  for (const cv::Mat* image : {&crop, &atlas}) {
    avatar::Image im;
    im.width = image->cols;
    im.height = image->rows;
    std::vector<uchar> jpg;
    cv::imencode(".jpg", *image, jpg, {cv::IMWRITE_JPEG_QUALITY, kJpegQuality});
    im.encoded.assign(jpg.begin(), jpg.end());
    im.mimeType = "image/jpeg";
    a.images.push_back(std::move(im));
  }
  report.textureWidth = crop.cols;
  report.textureHeight = crop.rows;
  return a;
}

}  // namespace mien::tools
