// The whole pipeline (firmware/core/pipeline) on a recorded landmark
// sequence: dlib's landmarks on the astronaut photo (tests/data/landmarks),
// played forwards and back with expressions written into them (eyes shut,
// mouth open, a smile), a face lost and found again, and a tracked face the
// detector's re-check refuses. The committed state model, the fixed-point fit
// and the smoother run on them; every AuFrame is hashed. The aarch64 build
// runs this test under qemu and must give the value recorded on x86-64: a
// change to any stage's arithmetic changes it on purpose, and the new value
// must then be the same on both.
//
// Only the pixels are made up (an integer texture with the eyes and mouth
// drawn where the landmarks put them), and the two stages the core does not
// hold: the face detector (the app's OpenCV cascade) and, in place of the
// tracker, the recorded landmarks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <set>
#include <vector>

#include "fit/candide_model.h"
#include "fit/face_fitter.h"
#include "fit/fit_model.h"
#include "pipeline/pipeline.h"
#include "reference/recorded_landmarks.h"
#include "states/state_model.h"
#include "states/state_recogniser.h"
#include "unit/core/fnv1a.h"

namespace mien::pipeline {
namespace {

constexpr int kWidth = 640, kHeight = 480;

using mien::testing::Fnv1a;

int px(fixed::Q15_16 v) {
  return v.raw() >> 16;
}

PixelBox boxOf(const Landmarks68& lm) {
  PixelBox b{kWidth, kHeight, 0, 0};
  for (const Landmark& p : lm) {
    b.left = std::min(b.left, px(p.x));
    b.top = std::min(b.top, px(p.y));
    b.right = std::max(b.right, px(p.x));
    b.bottom = std::max(b.bottom, px(p.y));
  }
  return b;
}

// What happens in frame t of the script.
struct Script {
  bool eyesShut(int t) const { return t % 9 == 4 || t % 9 == 5; }
  bool rightEyeShut(int t) const { return t % 13 == 7; }  // a wink
  bool mouthOpen(int t) const { return t % 11 >= 5 && t % 11 <= 7; }
  bool smile(int t) const { return t >= 20 && t < 30; }
  bool noFace(int t) const { return t >= 40 && t < 45; }         // the detector finds nothing
  bool trackerLoses(int t) const { return t == 40 || t == 70; }  // the tracker gives up
  bool refuses(int t) const { return t >= 55 && t < 65; }        // the re-checks fail
};

// The recorded sequence played 0..29, 29..0, 0..29, with expressions moved
// into the landmarks in whole pixels (integers only).
Landmarks68 landmarksAt(const std::vector<Landmarks68>& seq, const Script& s, int t) {
  const int n = int(seq.size()), k = t % (2 * n);
  Landmarks68 lm = seq[size_t(k < n ? k : 2 * n - 1 - k)];
  auto moveY = [&lm](int i, int32_t rawDy) {
    lm[size_t(i)].y = fixed::Q15_16::fromRaw(lm[size_t(i)].y.raw() + rawDy);
  };
  auto onto = [&lm](int i, int j) { lm[size_t(i)].y = lm[size_t(j)].y; };
  if (s.eyesShut(t) || s.rightEyeShut(t)) {  // upper lids onto the lower ones
    onto(37, 41);
    onto(38, 40);
  }
  if (s.eyesShut(t)) {
    onto(43, 47);
    onto(44, 46);
  }
  const int32_t mouthW = lm[54].x.raw() - lm[48].x.raw();
  if (s.mouthOpen(t)) {
    for (int i : {55, 56, 57, 58, 59, 65, 66, 67}) moveY(i, mouthW * 2 / 5);
  }
  if (s.smile(t)) {
    for (int i : {48, 54, 60, 64}) moveY(i, -mouthW / 8);
  }
  return lm;
}

// An integer texture, the eyes dark discs as tall as the landmarks open
// them, the mouth's opening dark.
void drawFrame(const Landmarks68& lm, int t, std::vector<uint8_t>& img) {
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      img[size_t(y) * kWidth + x] = uint8_t(100 + ((x * 7 + y * 13 + ((x * y) >> 6) + t * 3) & 63));
    }
  }
  auto disc = [&img](int cx, int cy, int rx, int ry, uint8_t v) {
    if (rx <= 0 || ry <= 0) return;
    for (int y = std::max(0, cy - ry); y <= std::min(kHeight - 1, cy + ry); ++y) {
      for (int x = std::max(0, cx - rx); x <= std::min(kWidth - 1, cx + rx); ++x) {
        const int64_t dx = x - cx, dy = y - cy;
        if (dx * dx * ry * ry + dy * dy * rx * rx <= int64_t(rx) * rx * ry * ry) {
          img[size_t(y) * kWidth + x] = v;
        }
      }
    }
  };
  for (int e : {36, 42}) {
    const int cx = (px(lm[size_t(e)].x) + px(lm[size_t(e + 3)].x)) / 2;
    const int top = (px(lm[size_t(e + 1)].y) + px(lm[size_t(e + 2)].y)) / 2;
    const int bottom = (px(lm[size_t(e + 4)].y) + px(lm[size_t(e + 5)].y)) / 2;
    disc(cx, (top + bottom) / 2, (px(lm[size_t(e + 3)].x) - px(lm[size_t(e)].x)) / 4,
         (bottom - top) / 2, 30);
  }
  const int top = px(lm[62].y), bottom = px(lm[66].y);
  disc((px(lm[60].x) + px(lm[64].x)) / 2, (top + bottom) / 2, (px(lm[64].x) - px(lm[60].x)) / 2,
       (bottom - top) / 2, 20);
}

class ScriptedDetector final : public FaceDetector {
 public:
  std::optional<PixelBox> detect(const GreyView&, int32_t expectedWidth) override {
    if (script.noFace(t)) return std::nullopt;
    if (expectedWidth > 0 && script.refuses(t)) {
      ++refused;
      return std::nullopt;
    }
    return boxOf(current);
  }
  Script script;
  int t = 0;
  Landmarks68 current{};
  int refused = 0;  // re-checks refused
};

class RecordedLandmarks final : public LandmarkStage {
 public:
  LandmarkResult start(const GreyView&, const PixelBox&) override { return give(); }
  LandmarkResult track(const GreyView&) override {
    if (script.trackerLoses(t)) return {};
    return give();
  }
  PixelBox trackedBox() const override { return boxOf(last); }
  void reset() override { last = {}; }

  Script script;
  int t = 0;
  Landmarks68 current{};
  Landmarks68 last{};

 private:
  LandmarkResult give() {
    last = current;
    return {true, current, boxOf(current)};
  }
};

uint32_t stateWord(const FaceStates& st) {
  return uint32_t(st.browFrown) | uint32_t(st.eyeClosedLeft) << 1 |
         uint32_t(st.eyeClosedRight) << 2 | uint32_t(int(st.mouthEmotion) + 1) << 3 |
         uint32_t(int(st.mouthShape) + 1) << 5 | uint32_t(st.mouthClosed) << 7 |
         uint32_t(int(st.asymmetry) + 1) << 8;
}

struct RunStats {
  int faces = 0, withoutFace = 0, statesValid = 0, refused = 0;
  std::set<uint32_t> stateWords;
  uint64_t detectorRuns = 0;
};

void run(fit::FitMode fitMode, states::StateMode stateMode, Fnv1a& h, RunStats& stats) {
  const std::string config = std::string(MIEN_SOURCE_DIR) + "/config/";
  const fit::CandideModel model =
      fit::parseCandide(fit::readTextFile(config + "candide3.wfm"), "candide3.wfm");
  const fit::FitModel fm = fit::buildFitModel(
      model, fit::buildAuBasis(model, fit::readTextFile(config + "candide3_aus.txt"), "aus"),
      fit::parseLandmarkMap(model, fit::readTextFile(config + "candide3_landmarks.txt"), "map"));
  const auto seq = testing::readRecordedLandmarks(std::string(MIEN_SOURCE_DIR) +
                                                  "/tests/data/landmarks/astronaut_640x480_30.txt");
  ASSERT_EQ(seq.size(), 30u);

  fit::FitterConfig fc;
  fc.mode = fitMode;
  fit::FaceFitter fitter(fm, fc);
  FitterStage fit(fitter, CameraOptions{});
  states::StateOptions so;
  so.mode = stateMode;
  states::StateRecogniser states(states::loadStateModel(config + "states/state_model.bin"), so);
  ScriptedDetector detector;
  RecordedLandmarks landmarks;
  Pipeline pipeline(detector, landmarks, fit, &states, PipelineOptions{});

  std::vector<uint8_t> img(size_t(kWidth) * kHeight);
  for (int t = 0; t < 90; ++t) {
    const Landmarks68 lm = landmarksAt(seq, detector.script, t);
    detector.t = landmarks.t = t;
    detector.current = landmarks.current = lm;
    drawFrame(lm, t, img);
    const AuFrame f =
        pipeline.process(GreyView{img.data(), kWidth, kHeight, kWidth}, uint64_t(t) * 33333);
    h.add(f.flags);
    h.add(f.confidence);
    h.add(stateWord(f.states));
    for (const auto& a : f.au) h.add(a.raw());
    for (int64_t v : {f.pose.rx.raw(), f.pose.ry.raw(), f.pose.rz.raw(), f.pose.tx.raw(),
                      f.pose.ty.raw(), f.pose.tz.raw()}) {
      h.add(v);
    }
    if (f.facePresent()) {
      ++stats.faces;
      stats.stateWords.insert(stateWord(f.states));
      if (f.flags & frame_flags::kStatesValid) ++stats.statesValid;
    } else {
      ++stats.withoutFace;
    }
  }
  stats.detectorRuns = pipeline.detectorRuns();
  stats.refused = detector.refused;
  h.add(int64_t(stats.detectorRuns));
}

TEST(PipelineRecorded, AstronautScriptHashesTheSameEverywhere) {
  Fnv1a h;
  // The device's default (person-relative states, direct fit), then the
  // paper's chain (C3 states steering Algorithm 1).
  const std::pair<fit::FitMode, states::StateMode> chains[] = {
      {fit::FitMode::Direct, states::StateMode::Personal},
      {fit::FitMode::StateAware, states::StateMode::Templates}};
  for (const auto& [fitMode, stateMode] : chains) {
    RunStats s;
    run(fitMode, stateMode, h, s);
    std::printf(
        "chain: %d faces, %d without, %d with all states, %zu state words, %llu detector runs, "
        "%d re-checks refused\n",
        s.faces, s.withoutFace, s.statesValid, s.stateWords.size(),
        (unsigned long long)s.detectorRuns, s.refused);
    // The script exercises what it hashes: faces and the lost ones, states
    // that change, the detector's re-checks.
    EXPECT_GE(s.faces, 70);
    EXPECT_EQ(s.withoutFace, 5);  // the detector's gap; the tracker's losses are found again
    EXPECT_GE(s.stateWords.size(), 3u);
    EXPECT_GT(s.statesValid, 0);
    EXPECT_GT(s.detectorRuns, 6u);
    EXPECT_GT(s.refused, 0);
  }
  EXPECT_EQ(h.value, 0x434081e36663636dull) << std::hex << "got 0x" << h.value;
}

}  // namespace
}  // namespace mien::pipeline
