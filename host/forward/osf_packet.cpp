#include "forward/osf_packet.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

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

}  // namespace

OsfFaceModel::OsfFaceModel(const fit::CandideModel& model, const fit::AuBasis& aus,
                           const std::vector<fit::LandmarkVertex>& landmarks) {
  for (const fit::LandmarkVertex& lv : landmarks) {
    Point& p = points_[std::size_t(lv.landmark)];
    p.mapped = true;
    p.mean = model.vertices[std::size_t(lv.vertex)];
    for (std::size_t a = 0; a < kAuCount; ++a) p.au[a] = aus.au[a][std::size_t(lv.vertex)];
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
  // mien sends no fit residual: 0 (what OpenSeeFace reports for a perfect
  // fit) with a face, its failure value without.
  w.f32(face ? 0.0 : 99999.0);

  const std::array<double, 9> r =
      poseMatrix(f.pose.rx.toDouble(), f.pose.ry.toDouble(), f.pose.rz.toDouble());
  // OpenSeeFace's rotation takes its model (x the person's right, y up, z
  // out of the face) to camera axes listed row first (image row, column,
  // depth): -S*R with S swapping x and y, since mien's model axes are its
  // own with x negated and A*diag(-1,1,1) = -I.
  std::array<double, 9> osf{};
  for (int c = 0; c < 3; ++c) {
    osf[0 * 3 + c] = 0.0 - r[1 * 3 + c];  // 0 - x: no negative zeros on the wire
    osf[1 * 3 + c] = 0.0 - r[0 * 3 + c];
    osf[2 * 3 + c] = 0.0 - r[2 * 3 + c];
  }
  const auto q = osfQuaternion(osf);
  for (double v : q) w.f32(face ? v : 0.0);
  cv::Matx33d rq(osf.data()), rOut, qOut;
  const cv::Vec3d euler = face ? cv::RQDecomp3x3(rq, rOut, qOut) : cv::Vec3d();
  for (int i = 0; i < 3; ++i) w.f32(euler[i]);
  // Translation in model units (one Candide unit, 100 mm), row axis first.
  const double unit = fit::kModelUnitMm;
  w.f32(face ? f.pose.ty.toDouble() / unit : 0.0);
  w.f32(face ? f.pose.tx.toDouble() / unit : 0.0);
  w.f32(face ? f.pose.tz.toDouble() / unit : 0.0);

  // The posed model points (Candide units, Candide axes), then pupils at the
  // eye centres (gaze is not tracked: straight ahead) and eyeball centres
  // behind them, as OpenSeeFace places them (0.385 x the corner distance).
  std::array<V3, 70> pts{};
  std::array<bool, 70> valid{};
  for (std::size_t k = 0; k < 66; ++k) {
    const OsfFaceModel::Point& p = model.points()[std::size_t(kOsfToDlib[k])];
    if (!p.mapped) continue;
    V3 v{p.mean.x, p.mean.y, p.mean.z};
    for (std::size_t a = 0; a < kAuCount; ++a) {
      v = v + f.au[a].toDouble() * V3{p.au[a].x, p.au[a].y, p.au[a].z};
    }
    pts[k] = v;
    valid[k] = true;
  }
  auto eye = [&](int outer, int inner, int pupil, int ball) {
    if (!valid[std::size_t(outer)] || !valid[std::size_t(inner)]) return;
    const V3 c = 0.5 * (pts[std::size_t(outer)] + pts[std::size_t(inner)]);
    const double d = norm(pts[std::size_t(outer)] + (-1.0) * pts[std::size_t(inner)]);
    pts[std::size_t(pupil)] = c;
    pts[std::size_t(ball)] = c + V3{0, 0, -0.385 * d};
    valid[std::size_t(pupil)] = valid[std::size_t(ball)] = true;
  };
  eye(36, 39, 66, 68);  // the person's right eye
  eye(45, 42, 67, 69);  // left

  // Projection: camera point = R * (x, -y, -z) * 100 mm + T.
  std::array<double, 68 * 2> uv{};
  std::array<bool, 68> seen{};
  const double focal = camera.width, cx = 0.5 * camera.width, cy = 0.5 * camera.height;
  for (std::size_t k = 0; k < 68 && face; ++k) {
    if (!valid[k]) continue;
    const V3 m{pts[k].x * unit, -pts[k].y * unit, -pts[k].z * unit};
    const double X = r[0] * m.x + r[1] * m.y + r[2] * m.z + f.pose.tx.toDouble();
    const double Y = r[3] * m.x + r[4] * m.y + r[5] * m.z + f.pose.ty.toDouble();
    const double Z = r[6] * m.x + r[7] * m.y + r[8] * m.z + f.pose.tz.toDouble();
    if (!(Z > fit::kMinDepthMm)) continue;
    uv[2 * k] = focal * X / Z + cx;
    uv[2 * k + 1] = focal * Y / Z + cy;
    seen[k] = true;
  }
  const double conf = f.confidence / 255.0;
  for (std::size_t k = 0; k < 68; ++k) w.f32(seen[k] ? conf : 0.0);
  // OpenSeeFace sends (column, row) per point.
  for (std::size_t k = 0; k < 68; ++k) {
    w.f32(uv[2 * k]);
    w.f32(uv[2 * k + 1]);
  }
  // 3-D points in its model axes, sent as (x, -y, -z): Candide's (-x, -y, -z).
  for (std::size_t k = 0; k < 70; ++k) {
    const bool on = face && valid[k];
    w.f32(on ? -pts[k].x : 0.0);
    w.f32(on ? -pts[k].y : 0.0);
    w.f32(on ? -pts[k].z : 0.0);
  }
  for (float v : osfFeatures(f)) w.f32(v);
}

}  // namespace mien::forward
