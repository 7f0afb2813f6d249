#include "forward/osf_packet.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include <opencv2/calib3d.hpp>

#include "fit/fit_model.h"
#include "fit/projection.h"
#include "forward/head_rotation.h"

namespace mien::forward {

namespace {

class Writer {
 public:
  explicit Writer(std::span<uint8_t, kOsfPacketSize> out) : out_(out) {}
  void u8(uint8_t v) { out_[at_++] = v; }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) out_[at_++] = uint8_t(v >> (8 * i));
  }
  void f32(double v) { u32(std::bit_cast<uint32_t>(float(v))); }
  // Writes a field already passed over, and goes on where it was.
  void f32At(std::size_t at, double v) {
    const std::size_t keep = at_;
    at_ = at;
    f32(v);
    at_ = keep;
  }
  void f64(double v) {
    const uint64_t b = std::bit_cast<uint64_t>(v);
    for (int i = 0; i < 8; ++i) out_[at_++] = uint8_t(b >> (8 * i));
  }
  std::size_t at() const { return at_; }

 private:
  std::span<uint8_t, kOsfPacketSize> out_;
  std::size_t at_ = 0;
};

struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
V3 operator*(double s, V3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
double norm(V3 a) {
  return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
}

// OpenSeeFace's matrix_to_quaternion (tracker.py), branch for branch, so that
// receivers see the same sign conventions as from its tracker: [x, y, z, w].
std::array<double, 4> osfQuaternion(const std::array<double, 9>& m) {
  auto M = [&](int r, int c) { return m[r * 3 + c]; };
  double t = 0;
  std::array<double, 4> q{};
  if (M(2, 2) < 0) {
    if (M(0, 0) > M(1, 1)) {
      t = 1 + M(0, 0) - M(1, 1) - M(2, 2);
      q = {t, M(0, 1) + M(1, 0), M(2, 0) + M(0, 2), M(1, 2) - M(2, 1)};
    } else {
      t = 1 - M(0, 0) + M(1, 1) - M(2, 2);
      q = {M(0, 1) + M(1, 0), t, M(1, 2) + M(2, 1), M(2, 0) - M(0, 2)};
    }
  } else {
    if (M(0, 0) < -M(1, 1)) {
      t = 1 - M(0, 0) - M(1, 1) + M(2, 2);
      q = {M(2, 0) + M(0, 2), M(1, 2) + M(2, 1), t, M(0, 1) - M(1, 0)};
    } else {
      t = 1 + M(0, 0) + M(1, 1) + M(2, 2);
      q = {M(1, 2) - M(2, 1), M(2, 0) - M(0, 2), M(0, 1) - M(1, 0), t};
    }
  }
  for (double& v : q) v *= 0.5 / std::sqrt(t);
  return q;
}

// The landmarks Candide-3 has no vertex for, each a blend of two mapped
// neighbours on its contour: the jaw points between the ones used, the
// brows' in-between points, the nose ridge and lower nose, the outer lip
// between corner and philtrum points, and the inner mouth corners (Candide's
// lips meet at the outer corners).
struct Blend {
  int landmark;
  int a;
  double wa;
  int b;
};
constexpr std::array<Blend, 22> kBlends = {{
    {1, 0, 2 / 3.0, 3},    {2, 0, 1 / 3.0, 3},    {4, 3, 0.5, 5},        {6, 5, 0.5, 7},
    {10, 9, 0.5, 11},      {12, 11, 0.5, 13},     {14, 13, 2 / 3.0, 16}, {15, 13, 1 / 3.0, 16},
    {18, 17, 0.5, 19},     {20, 19, 0.5, 21},     {23, 22, 0.5, 24},     {25, 24, 0.5, 26},
    {28, 27, 2 / 3.0, 30}, {29, 27, 1 / 3.0, 30}, {32, 31, 0.5, 33},     {34, 33, 0.5, 35},
    {49, 48, 0.5, 50},     {53, 52, 0.5, 54},     {55, 54, 0.5, 56},     {59, 58, 0.5, 48},
    {60, 48, 1.0, 48},     {64, 54, 1.0, 54},
}};

fit::Vec3f blend(const fit::Vec3f& a, double wa, const fit::Vec3f& b) {
  const float fa = float(wa), fb = float(1.0 - wa);
  return {fa * a.x + fb * b.x, fa * a.y + fb * b.y, fa * a.z + fb * b.z};
}

}  // namespace

OsfFaceModel::OsfFaceModel(const fit::CandideModel& model, const fit::AuBasis& aus,
                           const std::vector<fit::LandmarkVertex>& landmarks) {
  for (const fit::LandmarkVertex& lv : landmarks) {
    Point& p = points_[std::size_t(lv.landmark)];
    p.mapped = true;
    p.mean = model.vertices[std::size_t(lv.vertex)];
    for (std::size_t a = 0; a < kAuCount; ++a) p.au[a] = aus.au[a][std::size_t(lv.vertex)];
  }
  for (const Blend& b : kBlends) {
    Point& p = points_[std::size_t(b.landmark)];
    if (p.mapped) continue;  // a map that has a vertex for it: use that
    const Point& pa = points_[std::size_t(b.a)];
    const Point& pb = points_[std::size_t(b.b)];
    if (!pa.mapped || !pb.mapped) {
      throw std::runtime_error("OpenSeeFace points: landmark " + std::to_string(b.landmark) +
                               " is a blend of landmarks " + std::to_string(b.a) + " and " +
                               std::to_string(b.b) + ", and the landmark map has no vertex for " +
                               std::to_string(pa.mapped ? b.b : b.a));
    }
    p.mean = blend(pa.mean, b.wa, pb.mean);
    for (std::size_t a = 0; a < kAuCount; ++a) p.au[a] = blend(pa.au[a], b.wa, pb.au[a]);
  }
  for (std::size_t k = 0; k < points_.size(); ++k) {
    if (!points_[k].mapped && !std::any_of(kBlends.begin(), kBlends.end(), [&](const Blend& b) {
          return std::size_t(b.landmark) == k;
        })) {
      throw std::runtime_error("OpenSeeFace points: the landmark map has no vertex for landmark " +
                               std::to_string(k));
    }
  }
}

OsfFaceModel OsfFaceModel::load(const std::string& dir) {
  const std::string wfm = dir + "/candide3.wfm", auMap = dir + "/candide3_aus.txt",
                    lmMap = dir + "/candide3_landmarks.txt";
  const fit::CandideModel model = fit::parseCandide(fit::readTextFile(wfm), wfm);
  const fit::AuBasis aus = fit::buildAuBasis(model, fit::readTextFile(auMap), auMap);
  return OsfFaceModel(model, aus, fit::parseLandmarkMap(model, fit::readTextFile(lmMap), lmMap));
}

std::array<float, kOsfFeatureCount> osfFeatures(const AuFrame& f) {
  auto au = [&](Au a) { return f[a].toFloat(); };
  std::array<float, kOsfFeatureCount> x{};
  auto set = [&](OsfFeature k, float v) { x[std::size_t(k)] = v; };
  // OpenSeeFace's eye features are -1 closed, 0 usual, + wider: -LEC/-REC.
  set(OsfFeature::EyeLeft, -au(Au::LEC));
  set(OsfFeature::EyeRight, -au(Au::REC));
  // A frown (LBI/RBI) pulls the inner brow down: the slant it measures.
  // facetracker.py's feature is negative in a frown (measured side by side
  // with the real tracker on the same frames, issue 21).
  set(OsfFeature::EyebrowSteepnessLeft, -au(Au::LBI));
  set(OsfFeature::EyebrowSteepnessRight, -au(Au::RBI));
  // Brow height: the raiser/lowerer AU, up positive.
  set(OsfFeature::EyebrowUpDownLeft, au(Au::LBV));
  set(OsfFeature::EyebrowUpDownRight, au(Au::RBV));
  // Quirk (an arched brow) has no AU in Table I.
  set(OsfFeature::EyebrowQuirkLeft, 0.f);
  set(OsfFeature::EyebrowQuirkRight, 0.f);
  // Corner puller (+) / depressor (-), per side; facetracker.py's feature
  // is negative for a raised corner (measured side by side, issue 21;
  // OpenSeeExpression reads below -0.2 as "fun").
  set(OsfFeature::MouthCornerUpDownLeft, -au(Au::LCV));
  set(OsfFeature::MouthCornerUpDownRight, -au(Au::RCV));
  // The stretcher (+) moves both corners out, the pucker (-) in.
  set(OsfFeature::MouthCornerInOutLeft, au(Au::DCH));
  set(OsfFeature::MouthCornerInOutRight, au(Au::DCH));
  // The inner-lip gap opens with the jaw drop and with the upper lip raiser.
  set(OsfFeature::MouthOpen, std::clamp(au(Au::CJV) + au(Au::CLV), 0.f, 1.f));
  set(OsfFeature::MouthWide, au(Au::DCH));
  return x;
}

void encodeOsfPacket(const AuFrame& f, const OsfFaceModel& model, const OsfCamera& camera,
                     double timeSec, std::span<uint8_t, kOsfPacketSize> out) {
  std::fill(out.begin(), out.end(), uint8_t(0));
  Writer w(out);
  const bool face = f.facePresent();
  w.f64(timeSec);
  w.u32(uint32_t(f.deviceId));
  w.f32(camera.width);
  w.f32(camera.height);
  // Openness, 1 open and 0 closed, right eye first as OpenSeeFace sends it.
  w.f32(std::clamp(1.0 - f[Au::REC].toDouble(), 0.0, 1.0));
  w.f32(std::clamp(1.0 - f[Au::LEC].toDouble(), 0.0, 1.0));
  w.u8(face ? 1 : 0);
  const std::size_t fitErrorAt = w.at();
  w.f32(face ? 0.0 : 99999.0);  // the fit error, written below

  // The posed model points (Candide units, Candide axes), then pupils at the
  // eye centres (gaze is not tracked: straight ahead) and eyeball centres
  // behind them, as OpenSeeFace places them (0.385 x the corner distance).
  std::array<V3, 70> pts{};
  for (std::size_t k = 0; k < 66; ++k) {
    const OsfFaceModel::Point& p = model.points()[std::size_t(kOsfToDlib[k])];
    V3 v{p.mean.x, p.mean.y, p.mean.z};
    for (std::size_t a = 0; a < kAuCount; ++a) {
      v = v + f.au[a].toDouble() * V3{p.au[a].x, p.au[a].y, p.au[a].z};
    }
    pts[k] = v;
  }
  auto eye = [&](std::size_t outer, std::size_t inner, std::size_t pupil, std::size_t ball) {
    const V3 c = 0.5 * (pts[outer] + pts[inner]);
    const double d = norm(pts[outer] + (-1.0) * pts[inner]);
    pts[pupil] = c;
    pts[ball] = c + V3{0, 0, -0.385 * d};
  };
  eye(36, 39, 66, 68);  // the person's right eye
  eye(45, 42, 67, 69);  // left
  const V3 nose = pts[30];

  const std::array<double, 9> r =
      poseMatrix(f.pose.rx.toDouble(), f.pose.ry.toDouble(), f.pose.rz.toDouble());
  const double unit = fit::kModelUnitMm;
  // A model point (Candide units) in the camera frame (mm): R*(x, -y, -z)*100 + T.
  auto toCamera = [&](const V3& p) {
    const V3 m{p.x * unit, -p.y * unit, -p.z * unit};
    return V3{r[0] * m.x + r[1] * m.y + r[2] * m.z + f.pose.tx.toDouble(),
              r[3] * m.x + r[4] * m.y + r[5] * m.z + f.pose.ty.toDouble(),
              r[6] * m.x + r[7] * m.y + r[8] * m.z + f.pose.tz.toDouble()};
  };

  // OpenSeeFace's pose. Its camera lists the image row before the column
  // (S swaps the first two axes) and its model has x the person's right, y
  // up, z out of the face (Candide's with x negated). Its solvePnP settles on
  // the depth-mirrored solution: the model behind the camera (depth < 0),
  // which projects the same, with the rotation mirrored through the image
  // plane (Zc = diag(1, 1, -1)) to stay a rotation: Zc*S*R. Facing the camera
  // that is [[0,1,0],[1,0,0],[0,0,-1]], quaternion (+0.71, +0.71, 0, 0),
  // Euler (180, 0, +90), as the real tracker sends (side by side, issue 21).
  std::array<double, 9> osf{};
  for (int c = 0; c < 3; ++c) {
    osf[0 * 3 + c] = r[1 * 3 + c] + 0.0;  // + 0.0: no negative zeros on the wire
    osf[1 * 3 + c] = r[0 * 3 + c] + 0.0;
    osf[2 * 3 + c] = 0.0 - r[2 * 3 + c];
  }
  const auto q = osfQuaternion(osf);
  for (double v : q) w.f32(face ? v : 0.0);
  cv::Matx33d rq(osf.data()), rOut, qOut;
  const cv::Vec3d euler = face ? cv::RQDecomp3x3(rq, rOut, qOut) : cv::Vec3d();
  for (int i = 0; i < 3; ++i) w.f32(euler[i]);
  // Its translation is its model origin, the nose tip, in that mirrored
  // camera, -S*T, in its model's units.
  const V3 t = toCamera(nose);
  const double tUnit = kOsfUnitsPerCandidePose / unit;
  w.f32(face ? 0.0 - t.y * tUnit : 0.0);
  w.f32(face ? 0.0 - t.x * tUnit : 0.0);
  w.f32(face ? 0.0 - t.z * tUnit : 0.0);

  // Every point, projected with the device's camera.
  std::array<double, 68 * 2> uv{};
  std::array<bool, 68> seen{};
  const double focal = camera.focalPx(), cx = 0.5 * camera.width, cy = 0.5 * camera.height;
  for (std::size_t k = 0; k < 68 && face; ++k) {
    const V3 c = toCamera(pts[k]);
    if (!(c.z > fit::kMinDepthMm)) continue;
    uv[2 * k] = focal * c.x / c.z + cx;
    uv[2 * k + 1] = focal * c.y / c.z + cy;
    seen[k] = true;
  }
  const double conf = f.confidence / 255.0;
  // The fit error, as the tracker's: the RMS reprojection error in pixels.
  // The device's confidence is 1 - rms / (kOsfDeviceLostErrorRatio x the
  // landmarks' box diagonal) (firmware/core/pipeline/pipeline.cpp), so the
  // RMS comes back from it, the diagonal measured on the projected points.
  if (face) {
    double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
    for (std::size_t k = 0; k < 68; ++k) {
      if (!seen[k]) continue;
      x0 = std::min(x0, uv[2 * k]), x1 = std::max(x1, uv[2 * k]);
      y0 = std::min(y0, uv[2 * k + 1]), y1 = std::max(y1, uv[2 * k + 1]);
    }
    const double diag = x1 > x0 ? std::hypot(x1 - x0, y1 - y0) : 0.0;
    w.f32At(fitErrorAt, (1.0 - conf) * kOsfDeviceLostErrorRatio * diag);
  }
  for (std::size_t k = 0; k < 68; ++k) w.f32(seen[k] ? conf : 0.0);
  // OpenSeeFace sends (column, row) per point.
  for (std::size_t k = 0; k < 68; ++k) {
    w.f32(uv[2 * k]);
    w.f32(uv[2 * k + 1]);
  }
  // 3-D points as the tracker sends them: in its model (origin at the nose
  // tip, its size), as (x, -y, -z): Candide's (-x, -y, -z).
  const double pUnit = kOsfUnitsPerCandidePoints;
  for (std::size_t k = 0; k < 70; ++k) {
    const V3 p = pUnit * (pts[k] + (-1.0) * nose);
    w.f32(face ? 0.0 - p.x : 0.0);
    w.f32(face ? 0.0 - p.y : 0.0);
    w.f32(face ? 0.0 - p.z : 0.0);
  }
  for (float v : osfFeatures(f)) w.f32(v);
}

}  // namespace mien::forward
