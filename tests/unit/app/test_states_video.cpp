// The face-state stage with the committed model on a real talking-head clip
// (shared data, d10: talking with raised brows), landmarks from dlib: states
// are read on every tracked frame, the transition prior removes flips,
// templates answer part of the patches, and the mouth-closed classifier
// (C1 and the person-relative stage) agrees with the hand labels. The
// committed model trains on the clips' labelled frames, d10's among them
// (tools/states/train.py), so this checks that the chain reads the states;
// the figures on people no model saw are evaluate.py's
// (config/states/evaluation.md).

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>

#include "reference/dlib_landmarks.h"
#include "face_detector.h"
#include "device_pipeline.h"
#include "states/state_recogniser.h"

namespace mien::states {
namespace {

const std::string kData = MIEN_SHARED_DATA;
const std::string kModel = std::string(MIEN_SOURCE_DIR) + "/config/states/state_model.bin";

// frame -> mouth open (1) / closed (0) hand label of clip d10.
std::map<int, int> mouthLabels() {
  // frames.json lists {"clip": ..., "frame": ...} in id order.
  std::ifstream fj(kData + "/labels/frames.json");
  std::stringstream ss;
  ss << fj.rdbuf();
  const std::string json = ss.str();
  std::vector<std::pair<std::string, int>> frames;
  for (size_t p = json.find("\"clip\""); p != std::string::npos; p = json.find("\"clip\"", p + 1)) {
    const size_t q1 = json.find('"', p + 6) + 1, q2 = json.find('"', q1);
    const size_t f = json.find("\"frame\"", q2);
    frames.emplace_back(json.substr(q1, q2 - q1), std::stoi(json.substr(json.find(':', f) + 1)));
  }
  std::map<int, int> out;
  std::ifstream csv(kData + "/labels/videos.csv");
  for (std::string line; std::getline(csv, line);) {
    if (line.empty() || line[0] == '#' || line.rfind("id,", 0) == 0) continue;
    std::vector<std::string> c;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) c.push_back(cell);
    const int id = std::stoi(c[0]);
    if (c.size() > 3 && id < int(frames.size()) && frames[id].first == "d10.mp4" && c[3] != "?") {
      out[frames[id].second] = std::stoi(c[3]);
    }
  }
  return out;
}

TEST(StatesVideo, TalkingHeadD10) {
  const std::string clip = kData + "/videos/d10.mp4";
  if (kData.empty() || !std::filesystem::exists(clip))
    GTEST_SKIP() << "shared data absent: " << clip;
  if (!std::filesystem::exists(kModel)) GTEST_SKIP() << "no committed model at " << kModel;
  const ModelPaths paths;
  CascadeDetector detector(paths.cascade);
  reference::DlibLandmarks dlib(paths.landmarkModel);
  const StateModel model = loadStateModel(kModel);
  StateRecogniser c1(model, StateOptions{StateMode::Classifiers});
  StateRecogniser c2(model, StateOptions{StateMode::Prior});
  StateRecogniser c3(model, StateOptions{StateMode::Templates});
  StateRecogniser personal(model, StateOptions{StateMode::Personal});
  const std::map<int, int> labels = mouthLabels();
  ASSERT_GT(labels.size(), 30u);

  cv::VideoCapture cap(clip);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat bgr, grey;
  std::optional<reference::Landmarks> tracked;
  int frames = 0, tracked_frames = 0, allValid = 0, agree = 0, agreePersonal = 0, labelled = 0;
  int flips1 = 0, flips2 = 0;
  std::optional<FaceStates> last1, last2;
  auto countFlips = [](const FaceStates& a, const FaceStates& b) {
    return int(a.browFrown != b.browFrown) + int(a.eyeClosedLeft != b.eyeClosedLeft) +
           int(a.eyeClosedRight != b.eyeClosedRight) + int(a.mouthEmotion != b.mouthEmotion) +
           int(a.mouthShape != b.mouthShape) + int(a.mouthClosed != b.mouthClosed) +
           int(a.asymmetry != b.asymmetry);
  };
  for (; cap.read(bgr); ++frames) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    const GreyView v{grey.data, grey.cols, grey.rows, int(grey.step)};
    std::optional<reference::FaceBox> box;
    if (tracked) box = dlib.boxFromLandmarks(*tracked);
    if (!box) box = detector.detect(v);
    if (!box) continue;
    reference::Landmarks lm = dlib.predict(v, *box);
    lm = dlib.predict(v, dlib.boxFromLandmarks(lm));
    tracked = lm;
    ++tracked_frames;
    Landmarks68 q{};
    for (int i = 0; i < kLandmarks; ++i)
      q[i] = {fixed::Q15_16(double(lm[i].x)), fixed::Q15_16(double(lm[i].y))};
    const StateOutput o1 = c1.process(v, q), o2 = c2.process(v, q);
    c3.process(v, q);
    const StateOutput op = personal.process(v, q);
    allValid += op.allValid() ? 0 : 1000;  // the person stage reads every state too
    allValid += o1.allValid();
    if (last1) flips1 += countFlips(*last1, o1.states);
    if (last2) flips2 += countFlips(*last2, o2.states);
    last1 = o1.states;
    last2 = o2.states;
    if (auto it = labels.find(frames); it != labels.end()) {
      ++labelled;
      agree += int(o1.states.mouthClosed == (it->second == 0));
      agreePersonal += int(op.states.mouthClosed == (it->second == 0));
    }
  }
  std::printf(
      "[ measured ] d10: %d frames, %d tracked, %d all states valid; flips C1 %d, C2 %d; "
      "C3 template hit rate %.2f; mouth closed %d (personal %d) / %d labelled frames\n",
      frames, tracked_frames, allValid, flips1, flips2, c3.templateStats().hitRate(), agree,
      agreePersonal, labelled);
  EXPECT_GT(frames, 400);
  EXPECT_EQ(tracked_frames, frames);  // one face in every frame of this clip
  EXPECT_EQ(allValid, tracked_frames);
  EXPECT_LT(flips2, flips1);                     // the prior removes flips
  EXPECT_GT(c3.templateStats().hitRate(), 0.3);  // templates answer a good part
  EXPECT_GE(agree, int(0.85 * labelled));        // mouth open/closed vs the hand labels
  EXPECT_GE(agreePersonal, int(0.85 * labelled));
}

}  // namespace
}  // namespace mien::states
