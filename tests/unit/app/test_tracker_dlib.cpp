// The fixed-point tracker against dlib's float predictor, on the same frames
// and boxes: the converted model round-trips, and the landmarks agree within
// 1 % (mean) and 3 % (max) of the inter-ocular distance per landmark group.
#include <dlib/image_processing.h>
#include <dlib/image_processing/shape_predictor.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "device_pipeline.h"
#include "face_detector.h"
#include "track/landmark_tracker.h"

namespace mien {
namespace {

using mien::PixelBox;

const std::string kDlibModel = ModelPaths{}.landmarkModel;
const std::string kFixedModel = MIEN_BINARY_DIR "/models/landmarks68.mien";

// dlib's model read with dlib's own serialisation, independently of the
// converter, plus its float predictor without the final rounding to integer
// pixels (dlib's operator() rounds; the comparison wants the real values).
struct DlibReference {
  dlib::shape_predictor predictor;
  dlib::matrix<float, 0, 1> initialShape;
  std::vector<std::vector<dlib::impl::regression_tree>> forests;
  std::vector<std::vector<unsigned long>> anchorIdx;
  std::vector<std::vector<dlib::vector<float, 2>>> deltas;

  DlibReference() {
    std::ifstream in(kDlibModel, std::ios::binary);
    dlib::deserialize(predictor, in);
    in.clear();
    in.seekg(0);
    int version = 0;
    dlib::deserialize(version, in);
    dlib::deserialize(initialShape, in);
    dlib::deserialize(forests, in);
    dlib::deserialize(anchorIdx, in);
    dlib::deserialize(deltas, in);
  }

  static dlib::rectangle rect(const PixelBox& b) {
    return dlib::rectangle(b.left, b.top, b.right, b.bottom);
  }

  // The same steps as dlib::shape_predictor::operator(), unrounded.
  std::array<dlib::dpoint, 68> predict(const dlib::array2d<unsigned char>& img,
                                       const PixelBox& box) const {
    const dlib::rectangle r = rect(box);
    dlib::matrix<float, 0, 1> shape = initialShape;
    std::vector<float> pixels;
    for (size_t level = 0; level < forests.size(); ++level) {
      dlib::impl::extract_feature_pixel_values(img, r, shape, initialShape, anchorIdx[level],
                                               deltas[level], pixels);
      unsigned long leaf = 0;
      for (const auto& tree : forests[level]) shape += tree(pixels, leaf);
    }
    const dlib::point_transform_affine toImage = dlib::impl::unnormalizing_tform(r);
    std::array<dlib::dpoint, 68> out;
    for (int i = 0; i < 68; ++i) out[i] = toImage(dlib::impl::location(shape, i));
    return out;
  }

  // The same algorithm in double precision throughout: how far dlib's own
  // float rounding moves its landmarks.
  std::array<dlib::dpoint, 68> predictDouble(const dlib::array2d<unsigned char>& img,
                                             const PixelBox& box) const {
    const dlib::matrix<double, 0, 1> mean = dlib::matrix_cast<double>(initialShape);
    dlib::matrix<double, 0, 1> shape = mean;
    std::vector<float> pixels(anchorIdx[0].size());
    const double w = box.right - box.left, h = box.bottom - box.top;
    for (size_t level = 0; level < forests.size(); ++level) {
      const dlib::matrix<double, 2, 2> t = similarity(mean, shape);
      for (size_t i = 0; i < pixels.size(); ++i) {
        const unsigned long k = anchorIdx[level][i];
        const double dx = deltas[level][i].x(), dy = deltas[level][i].y();
        const double ux = shape(2 * k) + t(0, 0) * dx + t(0, 1) * dy;
        const double uy = shape(2 * k + 1) + t(1, 0) * dx + t(1, 1) * dy;
        const long x = long(std::floor(box.left + ux * w + 0.5));
        const long y = long(std::floor(box.top + uy * h + 0.5));
        pixels[i] = (x >= 0 && y >= 0 && x < img.nc() && y < img.nr()) ? img[y][x] : 0;
      }
      unsigned long leaf = 0;
      for (const auto& tree : forests[level])
        shape += dlib::matrix_cast<double>(tree(pixels, leaf));
    }
    std::array<dlib::dpoint, 68> out;
    for (int i = 0; i < 68; ++i)
      out[i] = {box.left + shape(2 * i) * w, box.top + shape(2 * i + 1) * h};
    return out;
  }

  // Least squares [a -b; b a] from the centred mean shape to the centred shape.
  static dlib::matrix<double, 2, 2> similarity(const dlib::matrix<double, 0, 1>& from,
                                               const dlib::matrix<double, 0, 1>& to) {
    const long n = from.size() / 2;
    double fx = 0, fy = 0, tx = 0, ty = 0;
    for (long i = 0; i < n; ++i) {
      fx += from(2 * i) / n;
      fy += from(2 * i + 1) / n;
      tx += to(2 * i) / n;
      ty += to(2 * i + 1) / n;
    }
    double dot = 0, cross = 0, norm = 0;
    for (long i = 0; i < n; ++i) {
      const double mx = from(2 * i) - fx, my = from(2 * i + 1) - fy;
      const double cx = to(2 * i) - tx, cy = to(2 * i + 1) - ty;
      dot += mx * cx + my * cy;
      cross += mx * cy - my * cx;
      norm += mx * mx + my * my;
    }
    dlib::matrix<double, 2, 2> m;
    m = dot / norm, -cross / norm, cross / norm, dot / norm;
    return m;
  }
};

const DlibReference& dlibReference() {
  static const DlibReference r;
  return r;
}

dlib::array2d<unsigned char> toDlib(const cv::Mat& m) {
  dlib::array2d<unsigned char> img(m.rows, m.cols);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) img[y][x] = m.at<uint8_t>(y, x);
  return img;
}

GreyView viewOf(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, int(m.step[0])};
}

PixelBox pixelBox(const reference::FaceBox& b) {
  // As reference::DlibLandmarks::predict turns a FaceBox into a rectangle.
  return {int32_t(std::lround(b.x)), int32_t(std::lround(b.y)),
          int32_t(std::lround(b.x + b.width)) - 1, int32_t(std::lround(b.y + b.height)) - 1};
}

struct Group {
  const char* name;
  int first, last;
};
constexpr std::array<Group, 5> kGroups = {
    {{"jaw", 0, 16}, {"brows", 17, 26}, {"nose", 27, 35}, {"eyes", 36, 47}, {"mouth", 48, 67}}};

// Errors in fractions of the inter-ocular distance (between the eye centres
// of dlib's landmarks), per group.
struct Agreement {
  std::array<double, 5> sum{}, max{};
  std::array<int, 5> count{};
  std::array<int, 5> over3{};  // landmarks further than 3 % of the IOD
  std::array<std::string, 5> worstAt;
  std::string at;  // where the next frame comes from, for the report
  int frames = 0;

  void add(const std::array<dlib::dpoint, 68>& ref, const Landmarks68& fixed) {
    std::array<dlib::dpoint, 68> p;
    for (int i = 0; i < 68; ++i) p[i] = {fixed[i].x.toDouble(), fixed[i].y.toDouble()};
    add(ref, p);
  }
  void add(const std::array<dlib::dpoint, 68>& ref, const std::array<dlib::dpoint, 68>& fixed) {
    dlib::dpoint r, l;
    for (int i = 36; i < 42; ++i) r += ref[i] / 6.0;
    for (int i = 42; i < 48; ++i) l += ref[i] / 6.0;
    const double iod = (r - l).length();
    ASSERT_GT(iod, 5.0);
    for (size_t g = 0; g < kGroups.size(); ++g) {
      for (int i = kGroups[g].first; i <= kGroups[g].last; ++i) {
        const double e = (fixed[i] - ref[i]).length() / iod;
        sum[g] += e;
        if (e > max[g]) worstAt[g] = at + " landmark " + std::to_string(i);
        max[g] = std::max(max[g], e);
        over3[g] += e > 0.03;
        ++count[g];
      }
    }
    ++frames;
  }
  void print(const char* what) const {
    for (size_t g = 0; g < kGroups.size(); ++g) {
      std::printf(
          "%s %-5s: mean %.3f %%, max %.3f %% of IOD over %d frames (%s); %d of %d over 3 %%\n",
          what, kGroups[g].name, 100 * sum[g] / std::max(1, count[g]), 100 * max[g], frames,
          worstAt[g].c_str(), over3[g], count[g]);
    }
  }
  // Mean <= 1 % and max <= 3 % of the IOD per group. `ownNoise`: dlib's
  // algorithm in double precision against dlib's float build on the same
  // frames; on a few frames the trees are so close to a split threshold that
  // float rounding alone moves a landmark past 3 %, and no implementation can
  // be held closer to dlib than dlib's own double-precision twin.
  void check(const char* what, const Agreement* ownNoise = nullptr) const {
    print(what);
    for (size_t g = 0; g < kGroups.size(); ++g) {
      EXPECT_LE(sum[g] / std::max(1, count[g]), 0.01) << kGroups[g].name;
      const double limit = std::max(0.03, ownNoise ? ownNoise->max[g] : 0.0);
      EXPECT_LE(max[g], limit) << kGroups[g].name;
    }
  }
};

class TrackerDlib : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kFixedModel)) {
      GTEST_SKIP() << "no converted model at " << kFixedModel << " (build mien_landmark_model)";
    }
  }
};

TEST_F(TrackerDlib, ConvertedModelRoundTrips) {
  const DlibReference& d = dlibReference();
  const track::LandmarkModel m = track::loadLandmarkModel(kFixedModel);
  ASSERT_EQ(m.parts * 2, int(d.initialShape.size()));
  ASSERT_EQ(size_t(m.levels), d.forests.size());
  const double lsb = std::ldexp(1.0, -24);
  for (int i = 0; i < 2 * m.parts; ++i) {
    EXPECT_LE(std::fabs(m.meanShape[i].toDouble() - d.initialShape(i)), 0.5 * lsb);
  }
  size_t tree = 0;
  double worstLeaf = 0;
  for (int l = 0; l < m.levels; ++l) {
    ASSERT_EQ(size_t(m.treesPerLevel), d.forests[l].size());
    ASSERT_EQ(size_t(m.featuresPerLevel), d.anchorIdx[l].size());
    for (int i = 0; i < m.featuresPerLevel; ++i) {
      const size_t f = size_t(l) * m.featuresPerLevel + i;
      ASSERT_EQ(m.anchors[f], d.anchorIdx[l][i]);
      ASSERT_LE(std::fabs(m.deltas[2 * f].toDouble() - d.deltas[l][i].x()), 0.5 * lsb);
      ASSERT_LE(std::fabs(m.deltas[2 * f + 1].toDouble() - d.deltas[l][i].y()), 0.5 * lsb);
    }
    for (const auto& t : d.forests[l]) {
      ASSERT_EQ(size_t(m.leavesPerTree()), t.leaf_values.size());
      const track::SplitFeature* s = m.treeSplits(tree);
      for (size_t k = 0; k < t.splits.size(); ++k) {
        ASSERT_EQ(s[k].idx1, t.splits[k].idx1);
        ASSERT_EQ(s[k].idx2, t.splits[k].idx2);
        // Same decision for every possible pixel difference.
        for (int diff = -255; diff <= 255; ++diff) {
          ASSERT_EQ(diff > s[k].thresh, float(diff) > t.splits[k].thresh);
        }
      }
      for (int leaf = 0; leaf < m.leavesPerTree(); ++leaf) {
        const double scale = std::ldexp(1.0, -m.leafShift(tree, leaf));
        for (int k = 0; k < 2 * m.parts; ++k) {
          const double e = std::fabs(m.treeLeaf(tree, leaf)[k] * scale - t.leaf_values[leaf](k));
          ASSERT_LE(e, 0.5 * scale);
          worstLeaf = std::max(worstLeaf, e);
        }
      }
      ++tree;
    }
  }
  // Half an LSB of the coarsest leaf scale: a few 1e-7 box widths.
  EXPECT_LT(worstLeaf, 2e-6);
  std::printf("converted model: %zu bytes (dlib's: %zu), largest leaf error %.3g box widths\n",
              size_t(std::filesystem::file_size(kFixedModel)),
              size_t(std::filesystem::file_size(kDlibModel)), worstLeaf);
}

TEST_F(TrackerDlib, UnroundedReferenceIsDlib) {
  // The float reference used below is dlib's predictor, before its rounding.
  const cv::Mat img = cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                                 cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  const auto dimg = toDlib(img);
  const PixelBox box{170, 60, 320, 210};
  const auto ref = dlibReference().predict(dimg, box);
  const auto det = dlibReference().predictor(dimg, DlibReference::rect(box));
  for (int i = 0; i < 68; ++i) {
    EXPECT_EQ(det.part(i).x(), long(std::floor(ref[i].x() + 0.5))) << i;
    EXPECT_EQ(det.part(i).y(), long(std::floor(ref[i].y() + 0.5))) << i;
  }
}

TEST_F(TrackerDlib, AgreesOnTheAstronaut) {
  const cv::Mat img = cv::imread(std::string(MIEN_SOURCE_DIR) + "/config/samples/astronaut.png",
                                 cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  const auto dimg = toDlib(img);
  CascadeDetector detector(ModelPaths{}.cascade);
  const auto found = detector.detect(viewOf(img));
  ASSERT_TRUE(found.has_value());
  track::LandmarkTracker tracker(track::loadLandmarkModel(kFixedModel));
  const PixelBox base =
      tracker.boxFromLandmarks(tracker.start(viewOf(img), pixelBox(*found)).landmarks);
  // The detector's box and boxes around it: shifted and scaled, as tracking
  // from a moving face would give.
  Agreement a;
  for (int dy = -6; dy <= 6; dy += 3) {
    for (int dx = -6; dx <= 6; dx += 3) {
      for (int grow = -8; grow <= 8; grow += 8) {
        const PixelBox b{base.left + dx - grow, base.top + dy - grow, base.right + dx + grow,
                         base.bottom + dy + grow};
        Landmarks68 fixed;
        track::ErtPredictor& p = const_cast<track::ErtPredictor&>(tracker.predictor());
        p.predict(viewOf(img), b, fixed);
        a.add(dlibReference().predict(dimg, b), fixed);
      }
    }
  }
  a.check("astronaut");
}

TEST_F(TrackerDlib, AgreesOnVideoFrames) {
  const std::string path = std::string(MIEN_SHARED_DATA) + "/videos";
  if (!std::filesystem::is_directory(path)) GTEST_SKIP() << "no videos in " << path;
  std::vector<std::string> clips;
  for (const auto& e : std::filesystem::directory_iterator(path))
    if (e.path().extension() == ".mp4") clips.push_back(e.path().string());
  std::sort(clips.begin(), clips.end());
  if (clips.empty()) GTEST_SKIP() << "no .mp4 clips in " << path;
  CascadeDetector detector(ModelPaths{}.cascade);
  track::LandmarkTracker tracker(track::loadLandmarkModel(kFixedModel));
  Agreement a, floatVsDouble, doubleVsFixed;
  int detectorRuns = 0, frames = 0;
  for (const auto& clip : clips) {
    cv::VideoCapture cap(clip);
    ASSERT_TRUE(cap.isOpened()) << clip;
    tracker.reset();
    cv::Mat bgr, grey;
    for (int k = 0; k < 150 && cap.read(bgr); ++k) {
      cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
      ++frames;
      track::TrackResult r = tracker.track(viewOf(grey));
      if (!r.found) {
        ++detectorRuns;
        const auto box = detector.detect(viewOf(grey));
        if (!box) continue;
        r = tracker.start(viewOf(grey), pixelBox(*box));
        if (!r.found) continue;
      }
      // Same frame, same box: dlib's float predictor.
      a.at = floatVsDouble.at = doubleVsFixed.at =
          std::filesystem::path(clip).filename().string() + " frame " + std::to_string(k);
      const auto dimg = toDlib(grey);
      const auto ref = dlibReference().predict(dimg, r.box);
      const auto dbl = dlibReference().predictDouble(dimg, r.box);
      a.add(ref, r.landmarks);
      floatVsDouble.add(ref, dbl);
      doubleVsFixed.add(dbl, r.landmarks);
    }
  }
  std::printf("videos: %d frames of %zu clips, detector ran %d times\n", frames, clips.size(),
              detectorRuns);
  EXPECT_GT(a.frames, frames / 2);
  floatVsDouble.print("dlib double vs float");
  doubleVsFixed.print("fixed vs dlib double");
  a.check("fixed vs dlib float", &floatVsDouble);
}

}  // namespace
}  // namespace mien
