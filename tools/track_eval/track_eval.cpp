// mien-track-eval: what a cheaper cascade on tracked frames costs in
// accuracy against the full one, on real clips. The full-cascade tracker
// (the device's: cascade detector, then track::LandmarkTracker) runs each
// clip; on every tracked frame each variant predicts in the same box, so the
// error is the variant's own, not a different box history's. A variant is
//
//   T     the first T trees of each cascade level (track::TrackerOptions::
//         trackedTrees; 0: all 500, the full cascade itself)
//   -N    the full cascade in a box moved N px right and down: how much the
//         full cascade itself depends on its box, the scale to read the
//         others against
//
// Each landmark's distance from the full cascade's is taken in % of the full
// cascade's inter-ocular distance (eye centre to eye centre). Closed loop
// (--closed-loop): the variant tracks on its own instead, as a device would,
// and the divergence of the two tracks is measured.
//
//   mien-track-eval [--variants -1,450,400,300,250] [--frames N] [--closed-loop] CLIP...
//
// Prints, per variant and landmark group, the mean, 95th percentile and
// maximum error (docs/landmark-model.md has the table).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "camera/frame_source.h"
#include "device_pipeline.h"
#include "face_detector.h"
#include "huge_page_memory.h"
#include "track/landmark_tracker.h"

namespace {

using namespace mien;

struct Group {
  const char* name;
  int first, last;
};
constexpr Group kGroups[] = {{"jaw", 0, 16},   {"brows", 17, 26}, {"nose", 27, 35},
                             {"eyes", 36, 47}, {"mouth", 48, 67}, {"all", 0, 67}};
constexpr int kGroupCount = int(sizeof(kGroups) / sizeof(kGroups[0]));

double px(fixed::Q15_16 v) {
  return v.toDouble();
}

double interOcular(const Landmarks68& lm) {
  double rx = 0, ry = 0, lx = 0, ly = 0;
  for (int i = 36; i <= 41; ++i) rx += px(lm[size_t(i)].x), ry += px(lm[size_t(i)].y);
  for (int i = 42; i <= 47; ++i) lx += px(lm[size_t(i)].x), ly += px(lm[size_t(i)].y);
  return std::hypot((rx - lx) / 6, (ry - ly) / 6);
}

struct Variant {
  int trees = 0;                              // < 0: the full cascade in a moved box
  std::vector<double> perGroup[kGroupCount];  // % of the IOD, one per landmark and frame
  long frames = 0, lost = 0;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

void addErrors(Variant& v, const Landmarks68& lm, const Landmarks68& ref) {
  const double iod = interOcular(ref);
  if (iod <= 0) return;
  ++v.frames;
  for (int g = 0; g < kGroupCount; ++g) {
    for (int i = kGroups[g].first; i <= kGroups[g].last; ++i) {
      const double d = std::hypot(px(lm[size_t(i)].x) - px(ref[size_t(i)].x),
                                  px(lm[size_t(i)].y) - px(ref[size_t(i)].y));
      v.perGroup[g].push_back(100.0 * d / iod);
    }
  }
}

int usage() {
  std::fprintf(stderr,
               "usage: mien-track-eval [--variants T,...] [--frames N] [--closed-loop] CLIP...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Variant> variants;
  long maxFrames = 1L << 40;
  bool closedLoop = false;
  std::vector<std::string> clips;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--variants" && i + 1 < argc) {
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ',')) {
        Variant v;
        v.trees = std::atoi(item.c_str());
        variants.push_back(std::move(v));
      }
    } else if (a == "--frames" && i + 1 < argc) {
      maxFrames = std::atol(argv[++i]);
    } else if (a == "--closed-loop") {
      closedLoop = true;
    } else if (a.rfind("--", 0) == 0) {
      return usage();
    } else {
      clips.push_back(a);
    }
  }
  if (variants.empty()) {
    for (int t : {-1, 450, 400, 300, 250}) {
      Variant v;
      v.trees = t;
      variants.push_back(std::move(v));
    }
  }
  if (clips.empty()) return usage();

  try {
    const ModelPaths paths;
    CascadeDetector detector(paths.cascade);
    const track::LandmarkModel model =
        track::loadLandmarkModel(paths.fixedLandmarkModel, hugePageMemory());
    long frames = 0;
    for (const std::string& clip : clips) {
      std::string error;
      auto source = openFrameSource("file:" + clip, error);
      if (!source) {
        std::fprintf(stderr, "mien-track-eval: %s\n", error.c_str());
        return 1;
      }
      track::LandmarkTracker reference(model);
      std::vector<std::unique_ptr<track::LandmarkTracker>> tracked;
      for (const Variant& v : variants) {
        track::TrackerOptions o;
        o.trackedTrees = std::max(v.trees, 0);
        tracked.push_back(std::make_unique<track::LandmarkTracker>(model, o));
      }
      Frame frame;
      long n = 0;
      while (n < maxFrames && source->next(frame) == FrameStatus::Ok) {
        ++n;
        const GreyView& g = frame.grey;
        const bool wasTracking = reference.tracking();
        const Landmarks68 lastRef = reference.lastLandmarks();
        track::TrackResult r;
        if (wasTracking) r = reference.track(g);
        if (!r.found) {
          const auto b = detector.detect(g);
          if (!b) continue;
          const PixelBox d{int32_t(std::lround(b->x)), int32_t(std::lround(b->y)),
                           int32_t(std::lround(b->x + b->width)) - 1,
                           int32_t(std::lround(b->y + b->height)) - 1};
          r = reference.start(g, d);
          // Every variant acquires the face from the same detection.
          for (auto& t : tracked) t->start(g, d);
          continue;
        }
        for (size_t k = 0; k < variants.size(); ++k) {
          track::LandmarkTracker& t = *tracked[k];
          // Open loop: from the full cascade's last landmarks, so both
          // predict in the same box.
          if (!closedLoop) {
            Landmarks68 from = lastRef;
            if (variants[k].trees < 0) {
              const int32_t shift = -variants[k].trees * 65536;
              for (Landmark& p : from) {
                p.x = fixed::Q15_16::fromRaw(p.x.raw() + shift);
                p.y = fixed::Q15_16::fromRaw(p.y.raw() + shift);
              }
            }
            t.continueFrom(from);
          }
          const track::TrackResult tr = t.tracking() ? t.track(g) : track::TrackResult{};
          if (!tr.found) {
            ++variants[k].lost;
            continue;
          }
          addErrors(variants[k], tr.landmarks, r.landmarks);
        }
      }
      frames += n;
      std::fprintf(stderr, "mien-track-eval: %s: %ld frames\n", clip.c_str(), n);
    }
    std::printf(
        "%ld frames of %zu clips (%s); error in %% of the inter-ocular distance, "
        "mean / p95 / max\n",
        frames, clips.size(), closedLoop ? "closed loop" : "each frame in the same box");
    std::printf("| trees per level |");
    for (const Group& g : kGroups) std::printf(" %s |", g.name);
    std::printf(" frames | lost |\n|---|");
    for (int g = 0; g < kGroupCount; ++g) std::printf("---|");
    std::printf("---|---|\n");
    for (const Variant& v : variants) {
      if (v.trees < 0) {
        std::printf("| all, box moved %d px |", -v.trees);
      } else {
        std::printf("| %d |", v.trees == 0 ? 500 : v.trees);
      }
      for (int g = 0; g < kGroupCount; ++g) {
        const auto& e = v.perGroup[g];
        double mean = 0;
        for (double x : e) mean += x;
        mean = e.empty() ? 0 : mean / double(e.size());
        const double mx = e.empty() ? 0 : *std::max_element(e.begin(), e.end());
        std::printf(" %.2f / %.2f / %.1f |", mean, percentile(e, 0.95), mx);
      }
      std::printf(" %ld | %ld |\n", v.frames, v.lost);
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "mien-track-eval: %s\n", ex.what());
    return 1;
  }
  return 0;
}
