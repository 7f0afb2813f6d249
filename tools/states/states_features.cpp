// mien-states-features: the data side of face-state training and evaluation.
// Finds landmarks with the reference stages of mien-device (OpenCV cascade,
// dlib's 68-point predictor) and turns every face into exactly the features
// the core's StateRecogniser computes at run time (firmware/core/states), so
// that training and the device can never disagree on a feature.
//
//   mien-states-features images LIST OUT_DIR [--augment N] [--seed S]
//       LIST: one image path per line, "PATH<TAB>tight" for a tight face crop. Writes
//       OUT_DIR/features.bin (records below; record 0..N-1 of an image: 0 as is, 1 mirrored, then
//       jittered copies alternating plain/mirrored), landmarks.csv (as found) and patches.bin (the
//       five equalised patches of the unaugmented face).
//   mien-states-features video CLIP OUT_DIR [--model M] [--prior P] [--config-dir DIR]
//       Runs mien-device's own chain over the clip (its file source, the cascade, the core's
//       fixed-point tracker and fit, as `mien-device --camera file:CLIP` does by default) and
//       writes, for every frame in which it found a face, a record of features.bin (item = frame)
//       and a line of landmarks.csv (frame, then the 68 points' x, y as the core's raw Q15_16):
//       the landmarks the device's state stage sees. With a model, also the states of C1, C2, C3
//       and the person-relative stage P for every frame (states.csv, with C1's probability of
//       each rare class and P's), template statistics, and person.csv: what P saw in each frame
//       with a face (valid regions, gates, the 13 texture slots, the 20 measures, the neutral
//       estimate; PersonFrame), which tools/states/train.py fuses; clip.txt: the clip's
//       frame rate and counts. P: how C2, C3 and the person stage use the transition prior,
//       filtered (default) or observed (eq. 4).
//   mien-states-features score FEATURES MODEL OUT_CSV
//       Scores records with a model file through the core's integer code.
//
// Record (little-endian, 8112 bytes): u32 item, u8 aug, u8 mirrored, u8 valid
// regions mask, u8 0, i16 geo[20], i16 geo_mirrored[20], then the LBP
// counts (u8) of the face (2124), brows, right eye, left eye (mirrored like
// the run time's) and mouth (1475 each) patches.

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera/frame_source.h"
#include "device_pipeline.h"
#include "face_detector.h"
#include "reference/dlib_landmarks.h"
#include "states/state_recogniser.h"

namespace {

using namespace mien;
using namespace mien::states;

constexpr const char* kLandmarkModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
constexpr const char* kCascade =
    "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";

GreyView view(const cv::Mat& m) {
  return GreyView{m.data, m.cols, m.rows, int(m.step)};
}

Landmarks68 toFixed(const reference::Landmarks& lm) {
  Landmarks68 out{};
  for (int i = 0; i < kLandmarks; ++i) {
    out[i] = {fixed::Q15_16(double(lm[i].x)), fixed::Q15_16(double(lm[i].y))};
  }
  return out;
}

struct Record {
  uint32_t item = 0;
  uint8_t aug = 0, mirrored = 0, valid = 0, pad = 0;
  GeoFeatures geo{}, geoMirrored{};
  std::vector<uint8_t> lbp;  // all five regions' counts
};

constexpr int kRecordLbpBytes = 2124 + 4 * 1475;

// Features of one face exactly as StateRecogniser::processRegion builds them.
Record makeRecord(const cv::Mat& grey, const Landmarks68& lm, const StateModel& layout,
                  std::array<std::vector<uint8_t>, kRegionCount>* patchesOut) {
  Record rec;
  const FaceFrame face = faceFrame(lm);
  rec.geo = geoFeatures(facePoints(lm, face, false));
  rec.geoMirrored = geoFeatures(facePoints(lm, face, true));
  rec.lbp.reserve(kRecordLbpBytes);
  std::array<uint8_t, kMaxPatchPixels> patch{};
  std::array<int16_t, kMaxFeatureCount> hist{};
  for (int r = 0; r < kRegionCount; ++r) {
    const RegionSpec& spec = layout.regions[r];
    const int count = lbpFeatureCount(spec.grid);
    const bool ok = makePatch(view(grey), face, spec, patch);
    if (ok) {
      rec.valid |= uint8_t(1u << r);
      lbpGridHistogram(patch, spec.size, spec.grid, hist);
    }
    for (int i = 0; i < count; ++i) rec.lbp.push_back(ok ? uint8_t(hist[i]) : 0);
    if (patchesOut) {
      (*patchesOut)[r].assign(patch.begin(), patch.begin() + spec.size * spec.size);
      if (!ok) std::fill((*patchesOut)[r].begin(), (*patchesOut)[r].end(), 0);
    }
  }
  return rec;
}

void writeRecord(std::ofstream& out, const Record& r) {
  auto put16 = [&out](int16_t v) {
    const uint16_t u = uint16_t(v);
    out.put(char(u & 255));
    out.put(char(u >> 8));
  };
  for (int i = 0; i < 4; ++i) out.put(char((r.item >> (8 * i)) & 255));
  out.put(char(r.aug));
  out.put(char(r.mirrored));
  out.put(char(r.valid));
  out.put(0);
  for (int16_t g : r.geo) put16(g);
  for (int16_t g : r.geoMirrored) put16(g);
  out.write(reinterpret_cast<const char*>(r.lbp.data()), std::streamsize(r.lbp.size()));
}

class Landmarker {
 public:
  Landmarker() : detector_(kCascade), dlib_(kLandmarkModel) {}

  // Landmarks of the largest face, or, for a tight crop, of the crop itself
  // (the cascade is slow on them and misses many); nullopt when they do not
  // look like a face.
  std::optional<reference::Landmarks> find(const cv::Mat& grey, bool tightCrop) {
    std::optional<reference::FaceBox> box;
    if (!tightCrop) box = detector_.detect(view(grey));
    if (!box && tightCrop) {
      // The crop without its padding (a seventh of the padded size each side).
      const float w = grey.cols / 1.4f, h = grey.rows / 1.4f, px = 0.2f * w, py = 0.2f * h;
      box = reference::FaceBox{px + 0.1f * w, py + 0.15f * h, 0.8f * w, 0.8f * h};
    }
    if (!box) return std::nullopt;
    return refine(grey, *box);
  }

  // Predicts, re-boxes from the landmarks (the box dlib was trained on) and
  // predicts again.
  std::optional<reference::Landmarks> refine(const cv::Mat& grey, reference::FaceBox box) {
    reference::Landmarks lm = dlib_.predict(view(grey), box);
    for (int i = 0; i < 2; ++i) lm = dlib_.predict(view(grey), dlib_.boxFromLandmarks(lm));
    if (!plausible(grey, lm)) return std::nullopt;
    return lm;
  }

  reference::FaceBox boxOf(const reference::Landmarks& lm) const {
    return dlib_.boxFromLandmarks(lm);
  }

 private:
  static bool plausible(const cv::Mat& g, const reference::Landmarks& lm) {
    for (const auto& p : lm) {
      if (p.x < -0.05f * g.cols || p.y < -0.05f * g.rows || p.x > 1.05f * g.cols ||
          p.y > 1.05f * g.rows) {
        return false;
      }
    }
    const float iod = std::hypot(lm[45].x - lm[36].x, lm[45].y - lm[36].y);
    const float height = std::hypot(lm[8].x - lm[27].x, lm[8].y - lm[27].y);
    return iod > 10 && height > 0.6f * iod && height < 2.5f * iod;
  }

  CascadeDetector detector_;
  reference::DlibLandmarks dlib_;
};

reference::Landmarks mirror(const reference::Landmarks& lm, int width) {
  reference::Landmarks out{};
  const auto& perm = mirrorPermutation();
  for (int i = 0; i < kLandmarks; ++i) out[i] = {float(width - 1) - lm[perm[i]].x, lm[perm[i]].y};
  return out;
}

// A small similarity about the face's centre: what landmark error and
// framing differences look like to the patches.
reference::Landmarks jitter(const reference::Landmarks& lm, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  float cx = 0, cy = 0;
  for (const auto& p : lm) {
    cx += p.x / kLandmarks;
    cy += p.y / kLandmarks;
  }
  const float iod = std::hypot(lm[45].x - lm[36].x, lm[45].y - lm[36].y);
  const float angle = u(rng) * 6.f * float(M_PI) / 180.f, scale = 1.f + 0.05f * u(rng);
  const float sx = 0.04f * iod * u(rng), sy = 0.04f * iod * u(rng);
  const float c = std::cos(angle) * scale, s = std::sin(angle) * scale;
  reference::Landmarks out{};
  for (int i = 0; i < kLandmarks; ++i) {
    const float x = lm[i].x - cx, y = lm[i].y - cy;
    out[i] = {cx + c * x - s * y + sx, cy + s * x + c * y + sy};
  }
  return out;
}

cv::Mat brightness(const cv::Mat& g, std::mt19937& rng) {
  std::uniform_real_distribution<double> gain(0.7, 1.3), offset(-30, 30), gamma(0.75, 1.33);
  const double gm = gamma(rng), a = gain(rng), b = offset(rng);
  cv::Mat lut(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v) {
    lut.at<uint8_t>(v) = cv::saturate_cast<uint8_t>(255.0 * std::pow(v / 255.0, gm) * a + b);
  }
  cv::Mat out;
  cv::LUT(g, lut, out);
  return out;
}

cv::Mat loadGrey(const std::string& path, double& scale) {
  cv::Mat g = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (g.empty()) throw std::runtime_error("cannot read image " + path);
  // Small crops (64 px) are upscaled so dlib and the cascade see a usual face.
  scale = g.cols < 200 ? 256.0 / g.cols : 1.0;
  if (scale != 1.0) cv::resize(g, g, cv::Size(), scale, scale, cv::INTER_CUBIC);
  // Tight crops cut the chin or the brows off the whole-face patch: repeat the
  // border so that the patches exist (the run time refuses such a face).
  const int pad = g.cols / 5;
  cv::copyMakeBorder(g, g, pad, pad, pad, pad, cv::BORDER_REPLICATE);
  return g;
}

int images(const std::string& list, const std::string& outDir, int augment, uint32_t seed) {
  std::ifstream in(list);
  if (!in) throw std::runtime_error("cannot read list " + list);
  std::vector<std::string> paths;
  std::vector<bool> tight;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    const size_t tab = line.find('\t');
    paths.push_back(line.substr(0, tab));
    tight.push_back(tab != std::string::npos && line.substr(tab + 1) == "tight");
  }
  Landmarker landmarker;
  const StateModel layout;  // default region layout
  std::ofstream feat(outDir + "/features.bin", std::ios::binary);
  std::ofstream lmOut(outDir + "/landmarks.csv");
  std::ofstream patches(outDir + "/patches.bin", std::ios::binary);
  if (!feat || !lmOut || !patches) throw std::runtime_error("cannot write to " + outDir);
  const auto t0 = std::chrono::steady_clock::now();
  size_t found = 0, records = 0;
  for (size_t item = 0; item < paths.size(); ++item) {
    double scale = 1;
    const cv::Mat grey = loadGrey(paths[item], scale);
    const auto lm = landmarker.find(grey, tight[item]);
    std::array<std::vector<uint8_t>, kRegionCount> patch;
    lmOut << item << ',' << (lm ? 1 : 0) << ',' << scale;
    if (lm) {
      ++found;
      for (const auto& p : *lm) lmOut << ',' << p.x << ',' << p.y;
      cv::Mat flipped;
      cv::flip(grey, flipped, 1);
      const reference::Landmarks lmMirrored = mirror(*lm, grey.cols);
      std::mt19937 rng(seed ^ uint32_t(item * 2654435761u));
      for (int a = 0; a < augment; ++a) {
        const bool mirrored = a % 2 == 1;
        const cv::Mat& base = mirrored ? flipped : grey;
        const reference::Landmarks& baseLm = mirrored ? lmMirrored : *lm;
        const cv::Mat img = a < 2 ? base : brightness(base, rng);
        const reference::Landmarks l = a < 2 ? baseLm : jitter(baseLm, rng);
        Record rec = makeRecord(img, toFixed(l), layout, a == 0 ? &patch : nullptr);
        rec.item = uint32_t(item);
        rec.aug = uint8_t(a);
        rec.mirrored = mirrored;
        writeRecord(feat, rec);
        ++records;
      }
    }
    lmOut << '\n';
    for (int r = 0; r < kRegionCount; ++r) {
      const size_t n = size_t(layout.regions[r].size) * layout.regions[r].size;
      if (patch[r].size() != n) patch[r].assign(n, 0);
      patches.write(reinterpret_cast<const char*>(patch[r].data()), std::streamsize(n));
    }
    if ((item + 1) % 500 == 0 || item + 1 == paths.size()) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "\r  %zu / %zu images, %zu faces, %zu records, %.0f s (%.1f ms/image)",
                   item + 1, paths.size(), found, records, s, 1000 * s / double(item + 1));
    }
  }
  std::fprintf(stderr, "\n");
  return 0;
}

// The recognisers of `video`: C1, C2, C3 and, when the model has one, the
// person-relative stage.
struct Recognisers {
  std::vector<StateRecogniser> all;
  bool personal = false;

  Recognisers(const StateModel& model, StatePrior prior) {
    for (StateMode m :
         {StateMode::Classifiers, StateMode::Prior, StateMode::Templates, StateMode::Personal}) {
      if (m == StateMode::Personal && !model.hasPerson) continue;
      StateOptions o;
      o.mode = m;
      o.prior = prior;
      o.allTexture = true;  // person.csv keeps every texture slot for training
      all.emplace_back(model, o);
    }
    personal = model.hasPerson;
  }
};

// C1's (and P's) probability of each rare class (Q1_14 raw), for
// threshold-free comparisons; the mouth is "open" where the closed
// classifier says no.
struct RareClass {
  const char* column;
  StateId state;
  int index;  // class index: binary no/yes, tristate -1/0/1
};
constexpr RareClass kRare[] = {
    {"fr", StateId::BrowFrown, 1},      {"el", StateId::EyeClosedLeft, 1},
    {"er", StateId::EyeClosedRight, 1}, {"emo-1", StateId::MouthEmotion, 0},
    {"emo1", StateId::MouthEmotion, 2}, {"shp-1", StateId::MouthShape, 0},
    {"shp1", StateId::MouthShape, 2},   {"open", StateId::MouthClosed, 0},
    {"asym-1", StateId::Asymmetry, 0},  {"asym1", StateId::Asymmetry, 2}};
constexpr const char* kVariants[] = {"c1", "c2", "c3", "p"};
constexpr const char* kStateColumns[] = {"fr", "el", "er", "emo", "shp", "clo", "asym"};

void writeStates(std::ostream& out, const StateOutput& o) {
  const FaceStates& s = o.states;
  out << ',' << int(s.browFrown) << ',' << int(s.eyeClosedLeft) << ',' << int(s.eyeClosedRight)
      << ',' << int(s.mouthEmotion) << ',' << int(s.mouthShape) << ',' << int(s.mouthClosed) << ','
      << int(s.asymmetry) << ',' << int(o.validMask);
}

void writeRare(std::ostream& out, const StateOutput& o) {
  for (const RareClass& k : kRare) out << ',' << o.probs[size_t(k.state)][size_t(k.index)].raw();
}

int video(const std::string& clip, const std::string& outDir, const std::string& modelPath,
          StatePrior prior, const std::string& configDir) {
  std::string error;
  auto source = openFrameSource("file:" + clip, error);
  if (!source) throw std::runtime_error(error);
  ChainOptions options;
  options.states = StatesMode::Off;  // the landmarks do not depend on it
  DevicePipeline device(ModelPaths::fromConfigDir(configDir), options);
  const StateModel layout;
  std::optional<StateModel> model;
  if (!modelPath.empty()) model = loadStateModel(modelPath);
  std::optional<Recognisers> rec;
  if (model) rec.emplace(*model, prior);
  std::ofstream feat(outDir + "/features.bin", std::ios::binary);
  std::ofstream lmOut(outDir + "/landmarks.csv");
  std::ofstream states, person;
  if (model) {
    states.open(outDir + "/states.csv");
    states << "frame,face";
    for (size_t v = 0; v < rec->all.size(); ++v) {
      for (const char* s : kStateColumns) states << ',' << kVariants[v] << '_' << s;
      states << ',' << kVariants[v] << "_valid";
    }
    states << ",c3_templates";
    for (const RareClass& k : kRare) states << ",c1_p_" << k.column;
    if (rec->personal) {
      for (const RareClass& k : kRare) states << ",p_p_" << k.column;
      person.open(outDir + "/person.csv");
      person << "frame,regions,gates";
      for (int i = 0; i < kTextureSlots; ++i) person << ",z" << i;
      for (int i = 0; i < kGeoCount; ++i) person << ",g" << i;
      for (int i = 0; i < kGeoCount; ++i) person << ",n" << i;
      person << '\n';
    }
    states << '\n';
  }
  if (!feat || !lmOut || (model && !states)) throw std::runtime_error("cannot write to " + outDir);
  Frame frame;
  size_t frames = 0, faces = 0;
  double usSum = 0;
  int usCount = 0;
  while (source->next(frame) == FrameStatus::Ok) {
    ++frames;
    const AuFrame out = device.process(frame);
    const bool face = (out.flags & frame_flags::kFacePresent) != 0;
    if (face) {
      ++faces;
      const Landmarks68& lm = device.pipeline().lastFaceLandmarks();
      const cv::Mat grey(frame.grey.height, frame.grey.width, CV_8U,
                         const_cast<uint8_t*>(frame.grey.data), size_t(frame.grey.stride));
      Record r = makeRecord(grey, lm, layout, nullptr);
      r.item = frame.index;
      writeRecord(feat, r);
      lmOut << frame.index;
      for (const auto& p : lm) lmOut << ',' << p.x.raw() << ',' << p.y.raw();
      lmOut << '\n';
    }
    if (!rec) continue;
    states << frame.index << ',' << (face ? 1 : 0);
    std::vector<StateOutput> outs(rec->all.size());
    for (size_t v = 0; v < rec->all.size(); ++v) {
      StateRecogniser& r = rec->all[v];
      if (face) {
        const auto t0 = std::chrono::steady_clock::now();
        outs[v] = r.process(frame.grey, device.pipeline().lastFaceLandmarks());
        if (v + 1 == rec->all.size()) {
          usSum += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                       .count();
          ++usCount;
        }
      } else {
        r.noFace();
      }
      writeStates(states, outs[v]);
    }
    states << ',' << int(outs[2].templateMask);
    writeRare(states, outs[0]);
    if (rec->personal) {
      writeRare(states, outs[3]);
      if (face) {
        const PersonFrame& pf = rec->all[3].lastPersonFrame();
        person << frame.index << ',' << int(pf.regionMask) << ',' << int(pf.gateMask);
        for (int32_t z : pf.texture) person << ',' << z;
        for (int16_t g : pf.geo) person << ',' << g;
        for (int16_t g : pf.neutral) person << ',' << g;
        person << '\n';
      }
    }
    states << '\n';
  }
  if (!feat || !lmOut || (model && !states)) throw std::runtime_error("write error in " + outDir);
  std::ofstream info(outDir + "/clip.txt");
  info << "fps=" << source->fps() << " frames=" << frames << " faces=" << faces << '\n';
  if (!info) throw std::runtime_error("write error in " + outDir);
  std::printf("frames=%zu faces=%zu", frames, faces);
  if (rec) {
    const TemplateStats t = rec->all[2].templateStats();
    std::printf(
        " template_hits=%llu template_misses=%llu added=%llu evicted=%llu checked=%llu "
        "refuted=%llu last_us_per_frame=%.1f",
        (unsigned long long)t.hits, (unsigned long long)t.misses, (unsigned long long)t.added,
        (unsigned long long)t.evicted, (unsigned long long)t.checked, (unsigned long long)t.refuted,
        usCount ? usSum / usCount : 0.0);
  }
  std::printf("\n");
  return 0;
}

int score(const std::string& featPath, const std::string& modelPath, const std::string& outPath) {
  const StateModel model = loadStateModel(modelPath);
  std::ifstream in(featPath, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + featPath);
  std::ofstream out(outPath);
  out << "record";
  for (int c = 0; c < kClassifierCount; ++c) {
    for (int k = 0; k < classifierClassCount(Classifier(c)); ++k) {
      out << ',' << classifierName(Classifier(c)) << '_' << k;
    }
  }
  out << ",eye_left_0,eye_left_1\n";
  constexpr size_t kGeoBytes = 2 * kGeoCount;
  constexpr size_t kRecordBytes = 8 + 2 * kGeoBytes + kRecordLbpBytes;
  std::vector<uint8_t> buf(kRecordBytes);
  std::array<int16_t, kMaxFeatureCount> x{};
  for (size_t rec = 0; in.read(reinterpret_cast<char*>(buf.data()), kRecordBytes); ++rec) {
    auto geoAt = [&buf](int base, int i) {
      return int16_t(buf[base + 2 * i] | buf[base + 2 * i + 1] << 8);
    };
    std::array<int, kRegionCount> offset{};
    for (int r = 1; r < kRegionCount; ++r) {
      offset[r] = offset[r - 1] + lbpFeatureCount(model.regions[r - 1].grid);
    }
    auto features = [&](Region r, bool mirroredGeo) {
      const int n = lbpFeatureCount(model.region(r).grid);
      for (int i = 0; i < n; ++i) x[i] = buf[8 + 2 * kGeoBytes + offset[int(r)] + i];
      for (int i = 0; i < kGeoCount; ++i) x[n + i] = geoAt(mirroredGeo ? 8 + kGeoBytes : 8, i);
      return std::span<const int16_t>(x.data(), size_t(n + kGeoCount));
    };
    out << rec;
    std::array<ProbQ, 3> p{};
    for (int c = 0; c < kClassifierCount; ++c) {
      const ClassifierModel& cm = model.classifiers[c];
      cm.probabilities(features(classifierRegion(cm.id), false), p);
      for (int k = 0; k < cm.classCount; ++k) out << ',' << p[k].raw();
    }
    model.classifier(Classifier::Eye).probabilities(features(Region::EyeLeft, true), p);
    out << ',' << p[0].raw() << ',' << p[1].raw() << '\n';
  }
  return 0;
}

int usage() {
  std::fprintf(stderr,
               "usage: mien-states-features images LIST OUT_DIR [--augment N] [--seed S]\n"
               "       mien-states-features video CLIP OUT_DIR [--model M] "
               "[--prior filtered|observed] [--config-dir DIR]\n"
               "       mien-states-features score FEATURES MODEL OUT_CSV\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::vector<std::string> a(argv + 1, argv + argc);
    if (a.size() < 3) return usage();
    auto option = [&a](const std::string& name, const std::string& fallback) {
      for (size_t i = 3; i + 1 < a.size(); ++i) {
        if (a[i] == name) return a[i + 1];
      }
      return fallback;
    };
    if (a[0] == "images") {
      return images(a[1], a[2], std::stoi(option("--augment", "4")),
                    uint32_t(std::stoul(option("--seed", "1"))));
    }
    if (a[0] == "video") {
      const std::string prior = option("--prior", "filtered");
      if (prior != "filtered" && prior != "observed") {
        throw std::runtime_error("--prior must be filtered or observed, not '" + prior + "'");
      }
      return video(a[1], a[2], option("--model", ""),
                   prior == "observed" ? StatePrior::Observed : StatePrior::Filtered,
                   option("--config-dir", config::dataDir()));
    }
    if (a[0] == "score" && a.size() == 4) return score(a[1], a[2], a[3]);
    return usage();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mien-states-features: %s\n", e.what());
    return 1;
  }
}
