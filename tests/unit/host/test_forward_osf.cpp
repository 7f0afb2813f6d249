// The OpenSeeFace packet: layout checked byte for byte against hex written
// from the published field list (facetracker.py's packet building and
// OpenSee.cs's reader), the frame conventions against what VSeeFace's
// reader does with them, and the derived points against the geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "forward/osf_packet.h"

namespace {

using namespace mien;
using namespace mien::forward;

const OsfFaceModel& model() {
  static const OsfFaceModel m = OsfFaceModel::load(MIEN_SOURCE_DIR "/config");
  return m;
}

std::vector<uint8_t> hex(const std::string& s) {
  std::vector<uint8_t> out;
  for (std::size_t i = 0; i + 1 < s.size();) {
    if (s[i] == ' ') {
      ++i;
      continue;
    }
    out.push_back(uint8_t(std::stoi(s.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

std::vector<uint8_t> at(const std::array<uint8_t, kOsfPacketSize>& p, std::size_t off,
                        std::size_t n) {
  return {p.begin() + long(off), p.begin() + long(off + n)};
}

float f32(const std::array<uint8_t, kOsfPacketSize>& p, std::size_t off) {
  uint32_t b = uint32_t(p[off]) | uint32_t(p[off + 1]) << 8 | uint32_t(p[off + 2]) << 16 |
               uint32_t(p[off + 3]) << 24;
  float f;
  std::memcpy(&f, &b, 4);
  return f;
}

AuFrame frontal() {
  AuFrame f;
  f.deviceId = 258;
  f.captureTimeUs = 1'500'000;
  f.flags = frame_flags::kFacePresent;
  f[Au::LEC] = fixed::Q1_14(0.25);
  f[Au::REC] = fixed::Q1_14(0.5);
  f.pose.tz = fixed::Q12_3(600.0);
  f.confidence = 255;
  return f;
}

std::array<uint8_t, kOsfPacketSize> encode(const AuFrame& f) {
  std::array<uint8_t, kOsfPacketSize> p{};
  encodeOsfPacket(f, model(), OsfCamera{}, double(f.captureTimeUs) * 1e-6, p);
  return p;
}

TEST(OsfPacket, SizeAndOffsetsFollowThePublishedFieldList) {
  // 8 + 4 + 2*4 + 2*4 + 1 + 4 + 4*4 + 3*4 + 3*4 + 68*4 + 68*2*4 + 70*3*4 + 14*4
  EXPECT_EQ(kOsfPacketSize, 1785u);
  EXPECT_EQ(osf_offset::kConfidence, 73u);
  EXPECT_EQ(osf_offset::kPoints, 345u);
  EXPECT_EQ(osf_offset::kPoints3d, 889u);
  EXPECT_EQ(osf_offset::kFeatures, 1729u);
}

TEST(OsfPacket, HeaderBytesOfAFrontalFace) {
  const auto p = encode(frontal());
  // time 1.5 s (f64), id 258 (i32), 640.0f, 480.0f, right eye open 0.5,
  // left eye open 0.75, got 3-D 1, fit error 0.
  EXPECT_EQ(at(p, 0, 29), hex("00 00 00 00 00 00 f8 3f 02 01 00 00 00 00 20 44 00 00 f0 43"
                              " 00 00 00 3f 00 00 40 3f 01"));
  EXPECT_EQ(at(p, osf_offset::kFitError, 4), hex("00 00 00 00"));
  // Looking at the camera, OpenSeeFace's rotation is [[0,1,0],[1,0,0],[0,0,-1]]
  // (rows: image row, column, depth; its depth-mirrored solution): its
  // quaternion (x, y, z, w) is (sqrt(1/2), sqrt(1/2), 0, 0), as the real
  // tracker sends it for a face looking at the camera.
  EXPECT_EQ(at(p, osf_offset::kQuaternion, 16),
            hex("f3 04 35 3f f3 04 35 3f 00 00 00 00 00 00 00 00"));
  // Translation: the nose tip (its model's origin) at 600 mm minus the nose's
  // height over the Candide origin, as -S*T in its units (0.916 per 100 mm):
  // behind the mirrored camera, so negative depth.
  const fit::Vec3f nose = model().points()[30].mean;
  const double k = kOsfUnitsPerCandidePose / 100.0;
  EXPECT_NEAR(f32(p, osf_offset::kTranslation), -(-nose.y * 100.0) * k, 1e-5);  // row
  EXPECT_NEAR(f32(p, osf_offset::kTranslation + 4), -(nose.x * 100.0) * k, 1e-5);
  EXPECT_NEAR(f32(p, osf_offset::kTranslation + 8), -(600.0 - nose.z * 100.0) * k, 1e-4);
  // Features: eye_l = -LEC = -0.25, eye_r = -REC = -0.5.
  EXPECT_EQ(at(p, osf_offset::kFeatures, 8), hex("00 00 80 be 00 00 00 bf"));
}

TEST(OsfPacket, FrontalEulerIsOpenSeeFacesOwn) {
  // OpenSeeFace sends cv::RQDecomp3x3 of its rotation; for the frontal
  // matrix above OpenCV reports (180, 0, 90) degrees (the tracker: about
  // (170, 9, 90) on the same emulated face).
  // Receivers calibrate their neutral pose from these raw values
  // (OpenSeeIKTarget.Calibrate), so matching the tracker's convention is what
  // counts.
  const auto p = encode(frontal());
  EXPECT_NEAR(std::abs(f32(p, osf_offset::kEuler)), 180.f, 1e-3);
  EXPECT_NEAR(f32(p, osf_offset::kEuler + 4), 0.f, 1e-3);
  EXPECT_NEAR(f32(p, osf_offset::kEuler + 8), 90.f, 1e-3);
}

TEST(OsfPacket, YawToThePersonsLeftTurnsTheEulerYaw) {
  AuFrame f = frontal();
  f.pose.ry = fixed::Q2_13(-0.3);  // the face turns towards camera +x: the person's left
  const auto p = encode(f);
  const float ey = f32(p, osf_offset::kEuler + 4);
  EXPECT_NEAR(std::abs(ey), 0.3 * 180 / M_PI, 0.05);
}

TEST(OsfPacket, FitErrorIsTheRmsTheDevicesConfidenceStandsFor) {
  AuFrame f = frontal();
  f.confidence = 153;  // 0.6: rms = 0.4 x 0.06 x the landmarks' box diagonal
  const auto p = encode(f);
  float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
  for (std::size_t k = 0; k < 68; ++k) {
    const float u = f32(p, osf_offset::kPoints + k * 8),
                v = f32(p, osf_offset::kPoints + k * 8 + 4);
    x0 = std::min(x0, u), x1 = std::max(x1, u), y0 = std::min(y0, v), y1 = std::max(y1, v);
  }
  const float diag = std::hypot(x1 - x0, y1 - y0);
  EXPECT_GT(diag, 100.f);
  EXPECT_NEAR(f32(p, osf_offset::kFitError), 0.4f * 0.06f * diag, 1e-3f);
  // A perfect fit (confidence 1) is 0.
  EXPECT_EQ(at(encode(frontal()), osf_offset::kFitError, 4), hex("00 00 00 00"));
}

TEST(OsfPacket, NoFaceMeansNoPoseAndFailureError) {
  AuFrame f = frontal();
  f.flags = 0;
  const auto p = encode(f);
  EXPECT_EQ(p[osf_offset::kGot3d], 0);
  EXPECT_EQ(at(p, osf_offset::kFitError, 4), hex("80 4f c3 47"));  // 99999.0f
  for (std::size_t i = osf_offset::kQuaternion; i < osf_offset::kFeatures; ++i) {
    ASSERT_EQ(p[i], 0) << i;
  }
}

TEST(OsfPacket, PointsProjectWithThePersonsRightOnTheImageLeft) {
  const auto p = encode(frontal());
  auto u = [&](int k) { return f32(p, osf_offset::kPoints + std::size_t(k) * 8); };
  auto v = [&](int k) { return f32(p, osf_offset::kPoints + std::size_t(k) * 8 + 4); };
  auto conf = [&](int k) { return f32(p, osf_offset::kConfidence + std::size_t(k) * 4); };
  // Nose tip (30) near the image centre, the right eye's outer corner (36) on
  // the image left, the left eye's (45) on the right, the chin (8) below.
  EXPECT_NEAR(u(30), 320.f, 10.f);
  EXPECT_LT(u(36), 300.f);
  EXPECT_GT(u(45), 340.f);
  EXPECT_GT(v(8), v(30));
  // Every point is the model's: the frame's confidence on all 68, those
  // without a Candide vertex blended from their neighbours (jaw point 1
  // between 0 and 3; OpenSeeFace's 48, dlib's outer lip point 49, between
  // the corner and dlib's 50).
  for (int k = 0; k < 68; ++k) EXPECT_FLOAT_EQ(conf(k), 1.f) << k;
  EXPECT_GT(v(1), v(0));
  EXPECT_LT(v(1), v(3));
  EXPECT_LT(u(0), u(1));
  EXPECT_LT(u(58), u(48));
  EXPECT_LT(u(48), u(49));
  // OpenSeeFace's mouth corners are its 58 (right) and 62 (left).
  EXPECT_LT(u(58), u(62));
}

TEST(OsfPacket, PupilsSitAtTheEyeCentresWithEyeballsBehind) {
  const auto p = encode(frontal());
  auto pt = [&](int k) {
    const std::size_t o = osf_offset::kPoints3d + std::size_t(k) * 12;
    return std::array<float, 3>{f32(p, o), f32(p, o + 4), f32(p, o + 8)};
  };
  const auto a = pt(36), b = pt(39), pupil = pt(66), ball = pt(68);
  // The person's right eye is on OpenSeeFace's +x side.
  EXPECT_GT(a[0], 0.f);
  EXPECT_LT(pt(45)[0], 0.f);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(pupil[i], 0.5f * (a[i] + b[i]), 1e-6);
  const float d = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  EXPECT_NEAR(ball[0], pupil[0], 1e-6);
  EXPECT_NEAR(ball[1], pupil[1], 1e-6);
  // Sent as -z: behind the pupil is +0.385 d.
  EXPECT_NEAR(ball[2] - pupil[2], 0.385f * d, 1e-5);
}

TEST(OsfPacket, ClosedEyesKeepAGazeReceiversCanDivideBy) {
  AuFrame f = frontal();
  f[Au::LEC] = fixed::Q1_14(1.0);
  f[Au::REC] = fixed::Q1_14(1.0);
  const auto p = encode(f);
  auto pt3 = [&](int k) {
    const std::size_t o = osf_offset::kPoints3d + std::size_t(k) * 12;
    return std::array<float, 3>{f32(p, o), f32(p, o + 4), f32(p, o + 8)};
  };
  auto pt2 = [&](int k) {
    const std::size_t o = osf_offset::kPoints + std::size_t(k) * 8;
    return std::array<float, 2>{f32(p, o), f32(p, o + 4)};
  };
  for (const auto& [pupil, ball, outer, inner] :
       {std::array<int, 4>{66, 68, 36, 39}, std::array<int, 4>{67, 69, 45, 42}}) {
    // OpenSee.cs looks along pupil - eyeball: never a zero vector.
    const auto a = pt3(pupil), b = pt3(ball);
    EXPECT_GT(std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]), 0.05f);
    // The tracker weighs the corners by the pupil's distance to each: the
    // pupil is never on a corner, so the sum is never zero.
    const auto c = pt2(pupil), o = pt2(outer), i = pt2(inner);
    EXPECT_GT(std::hypot(c[0] - o[0], c[1] - o[1]) + std::hypot(c[0] - i[0], c[1] - i[1]), 10.f);
    for (float v : a) EXPECT_TRUE(std::isfinite(v));
  }
}

TEST(OsfPacket, JawDropMovesTheChinDownAndOpensTheMouthFeature) {
  AuFrame open = frontal();
  open[Au::CJV] = fixed::Q1_14(1.0);
  const auto closed = encode(frontal()), opened = encode(open);
  const std::size_t chinV = osf_offset::kPoints + 8 * 8 + 4;
  EXPECT_GT(f32(opened, chinV), f32(closed, chinV) + 1.f);
  const std::size_t mouthOpen = osf_offset::kFeatures + 12 * 4;
  EXPECT_EQ(f32(closed, mouthOpen), 0.f);
  EXPECT_EQ(f32(opened, mouthOpen), 1.f);
}

TEST(OsfPacket, FeaturesAreSignedPerSideAsTheTrackerSignsThem) {
  AuFrame f;
  f[Au::LCV] = fixed::Q1_14(0.5);    // the left corner raised
  f[Au::RCV] = fixed::Q1_14(-0.25);  // the right one lowered
  f[Au::LBV] = fixed::Q1_14(-0.75);
  f[Au::LBI] = fixed::Q1_14(0.5);  // a frown on the left
  const auto x = osfFeatures(f);
  // facetracker.py: a rising corner and a frowning brow read negative.
  EXPECT_FLOAT_EQ(x[std::size_t(OsfFeature::MouthCornerUpDownLeft)], -0.5f);
  EXPECT_FLOAT_EQ(x[std::size_t(OsfFeature::MouthCornerUpDownRight)], 0.25f);
  EXPECT_FLOAT_EQ(x[std::size_t(OsfFeature::EyebrowSteepnessLeft)], -0.5f);
  EXPECT_FLOAT_EQ(x[std::size_t(OsfFeature::EyebrowSteepnessRight)], 0.f);
  EXPECT_FLOAT_EQ(x[std::size_t(OsfFeature::EyebrowUpDownLeft)], -0.75f);
  EXPECT_FLOAT_EQ(x[std::size_t(OsfFeature::EyebrowUpDownRight)], 0.f);
}

}  // namespace
