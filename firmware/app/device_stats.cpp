#include "device_stats.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>

namespace mien {

void Samples::add(int64_t us) {
  if (v_.size() < kCapacity) {
    v_.push_back(us);
  } else {
    v_[next_++ % kCapacity] = us;
  }
}

double Samples::quantileMs(double q) const {
  if (v_.empty()) return 0;
  std::vector<int64_t> s = v_;
  const size_t k = std::min(s.size() - 1, size_t(q * double(s.size() - 1) + 0.5));
  std::nth_element(s.begin(), s.begin() + ptrdiff_t(k), s.end());
  return double(s[k]) / 1000.0;
}

namespace {

// Resident memory from /proc, in MiB: current and peak.
void residentMiB(double& rss, double& peak) {
  rss = peak = 0;
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    double kb = 0;
    if (key == "VmRSS:" && in >> kb) rss = kb / 1024;
    if (key == "VmHWM:" && in >> kb) peak = kb / 1024;
    in.ignore(1 << 12, '\n');
  }
}

}  // namespace

void printStats(const DeviceStats& s, double seconds, bool final) {
  double rss = 0, peak = 0;
  residentMiB(rss, peak);
  char latency[96] = "n/a (no frame yet)";
  if (s.latencyUs.count()) {
    std::snprintf(latency, sizeof latency, "median %.2f ms, p99 %.2f ms",
                  s.latencyUs.quantileMs(0.5), s.latencyUs.quantileMs(0.99));
  }
  std::fprintf(stderr,
               "mien-device: stats %s %.1f s: frames captured %llu, processed %llu, dropped %llu; "
               "camera lost %llu times, reopened %llu, %llu no-face packets while lost\n",
               final ? "at exit after" : "after", seconds, (unsigned long long)s.captured,
               (unsigned long long)s.processed, (unsigned long long)s.dropped,
               (unsigned long long)s.cameraLost, (unsigned long long)s.reopened,
               (unsigned long long)s.noFacePackets);
  std::fprintf(stderr,
               "mien-device: stats median ms: capture %.2f, detect %.2f (detector ran %llu times), "
               "landmarks %.2f, states %.2f, fit %.2f, send %.3f; pipeline median %.2f ms, "
               "p99 %.2f ms; capture-to-send %s\n",
               s.captureUs.quantileMs(0.5), s.detectUs.quantileMs(0.5),
               (unsigned long long)s.detectorRuns, s.landmarksUs.quantileMs(0.5),
               s.statesUs.quantileMs(0.5), s.fitUs.quantileMs(0.5), s.sendUs.quantileMs(0.5),
               s.pipelineUs.quantileMs(0.5), s.pipelineUs.quantileMs(0.99), latency);
  const states::TemplateStats& t = s.templates;
  std::fprintf(stderr,
               "mien-device: stats template hit rate %.1f %% (%llu hits, %llu misses; "
               "%llu re-checked, %llu refuted), link errors %llu, resident memory %.1f MiB "
               "(peak %.1f MiB)\n",
               100.0 * t.hitRate(), (unsigned long long)t.hits, (unsigned long long)t.misses,
               (unsigned long long)t.checked, (unsigned long long)t.refuted,
               (unsigned long long)s.linkErrors, rss, peak);
}

void printSummary(const DeviceStats& s, uint32_t frames, bool stoppedBySignal) {
  std::fprintf(stderr,
               "mien-device: %u frames, %llu with a face, detector ran %llu times, "
               "%llu send failures; median ms: detect %.2f, landmarks %.2f, states %.2f, "
               "fit %.2f%s\n",
               frames, (unsigned long long)s.faces, (unsigned long long)s.detectorRuns,
               (unsigned long long)s.linkErrors, s.detectUs.quantileMs(0.5),
               s.landmarksUs.quantileMs(0.5), s.statesUs.quantileMs(0.5), s.fitUs.quantileMs(0.5),
               stoppedBySignal ? " (stopped by signal)" : "");
}

}  // namespace mien
