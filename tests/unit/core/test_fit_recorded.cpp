// Algorithm 1 and §6 smoothing on a recorded landmark sequence (dlib on the
// astronaut photo, tests/data/landmarks): every frame fits, and the output
// hashes to the same value on every architecture (the aarch64 build runs
// this test under qemu). The expected hash was recorded on x86-64; a change
// to the fitter's arithmetic changes it on purpose, and the new value must
// then be the same on both.
#include <gtest/gtest.h>

#include "anim/au_smoother.h"
#include "fit/face_fitter.h"
#include "reference/recorded_landmarks.h"

namespace mien::fit {
namespace {

using fixed::Q15_16;

struct Hasher {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  void add(int64_t v) {
    for (int b = 0; b < 8; ++b) {
      h ^= uint64_t(v >> (8 * b)) & 0xff;
      h *= 1099511628211ull;
    }
  }
};

TEST(FitRecorded, AstronautSequenceFitsAndHashesTheSameEverywhere) {
  const std::string config = std::string(MIEN_SOURCE_DIR) + "/config/";
  const CandideModel model = parseCandide(readTextFile(config + "candide3.wfm"), "c");
  const FitModel fm =
      buildFitModel(model, buildAuBasis(model, readTextFile(config + "candide3_aus.txt"), "a"),
                    parseLandmarkMap(model, readTextFile(config + "candide3_landmarks.txt"), "l"));
  const auto seq = testing::readRecordedLandmarks(std::string(MIEN_SOURCE_DIR) +
                                                  "/tests/data/landmarks/astronaut_640x480_30.txt");
  ASSERT_EQ(seq.size(), 30u);
  const PinholeCamera camera{Q15_16(640.0), Q15_16(320.0), Q15_16(240.0)};
  Hasher hash;
  for (FitMode mode : {FitMode::Direct, FitMode::StateAware}) {
    FitterConfig cfg;
    cfg.mode = mode;
    FaceFitter fitter(fm, cfg);
    anim::AuSmoother smoother;
    for (size_t t = 0; t < seq.size(); ++t) {
      std::optional<FaceStates> st;
      if (t >= 10) {  // states arrive after a while, and change
        FaceStates s;
        s.mouthEmotion = t < 20 ? Tristate::Positive : Tristate::Neutral;
        s.mouthClosed = t % 7 == 0;
        s.eyeClosedLeft = t == 25;
        s.asymmetry = t == 28 ? Tristate::Negative : Tristate::Neutral;
        st = s;
      }
      FitResult r = fitter.process(seq[t], 640, 480, camera, st);
      ASSERT_EQ(r.status, FitStatus::Ok) << "frame " << t;
      smoother.process(r.au);
      for (size_t a = 0; a < kAuCount; ++a) {
        EXPECT_GE(r.au[a].toDouble(), kAuRanges[a].min - 1e-4);
        EXPECT_LE(r.au[a].toDouble(), kAuRanges[a].max + 1e-4);
        hash.add(r.au[a].raw());
      }
      for (int64_t v :
           {int64_t(r.pose.rx.raw()), int64_t(r.pose.ry.raw()), int64_t(r.pose.rz.raw()),
            int64_t(r.pose.tx.raw()), int64_t(r.pose.ty.raw()), int64_t(r.pose.tz.raw()),
            int64_t(r.rmsErrorPx.raw())}) {
        hash.add(v);
      }
    }
  }
  EXPECT_EQ(hash.h, 0x7713762eea53e58dull) << std::hex << "hash 0x" << hash.h;
}

}  // namespace
}  // namespace mien::fit
