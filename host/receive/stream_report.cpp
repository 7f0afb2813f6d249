#include "receive/stream_report.h"

#include "wire/packet.h"

#include <algorithm>
#include <cstdio>

namespace mien::host {

std::string summarize(const link::PacketReceiver& receiver) {
  std::string s = std::to_string(receiver.streams().size()) + " stream(s)";
  for (const auto& [id, stats] : receiver.streams()) {
    const wire::StreamCounters& c = stats.counters();
    s += "; device " + std::to_string(id) + ": " + std::to_string(c.accepted) + " accepted, " +
         std::to_string(stats.missing()) + " lost, " + std::to_string(c.late) + " late, " +
         std::to_string(c.duplicates) + " duplicates, " + std::to_string(c.restarts) + " restarts";
  }
  const wire::StreamCounters& link = receiver.linkCounters();
  s += "; link: " + std::to_string(link.received) + " packets, " +
       std::to_string(link.decodeFailureCount()) + " bad";
  std::string detail;
  for (size_t i = 1; i < wire::kDecodeStatusCount; ++i) {
    if (!link.decodeFailures[i]) continue;
    detail += (detail.empty() ? "" : ", ") + std::to_string(link.decodeFailures[i]) + " " +
              std::string(wire::toString(wire::DecodeStatus(i)));
  }
  if (!detail.empty()) s += " (" + detail + ")";
  if (const link::AuthCounters* a = receiver.authCounters()) {
    s += "; authentication: " + std::to_string(a->dropped()) + " dropped";
    std::string causes;
    for (size_t i = 1; i < link::kAuthStatusCount; ++i) {
      if (!a->byStatus[i]) continue;
      causes += (causes.empty() ? "" : ", ") + std::to_string(a->byStatus[i]) + " " +
                std::string(link::toString(link::AuthStatus(i)));
    }
    if (!causes.empty()) s += " (" + causes + ")";
    s += ", " + std::to_string(a->sessions) + " session(s)";
  } else if (const uint64_t keyed = receiver.keyedPacketsWithoutKey()) {
    s += "; " + std::to_string(keyed) +
         " of the bad-length packets were authenticated ones: give this host the key (--key)";
  }
  if (const auto* f = receiver.framingCounters()) {
    s += "; serial framing: " + std::to_string(f->frames) + " frames, " +
         std::to_string(f->malformedFrames + f->oversizeFrames) + " broken, " +
         std::to_string(f->garbageBytes) + " noise bytes";
  }
  return s;
}

std::string rateReport(const std::map<uint16_t, StreamTiming>& timing,
                       const link::PacketReceiver* receiver) {
  std::string s;
  for (const auto& [id, t] : timing) {
    const double span = std::chrono::duration<double>(t.last - t.first).count();
    char buf[160];
    const double rate = span > 0 && t.frames > 1 ? double(t.frames - 1) / span : 0.0;
    std::snprintf(buf, sizeof buf, "%sdevice %u: %llu frames, %.1f fps", s.empty() ? "" : "; ",
                  unsigned(id), (unsigned long long)t.frames, rate);
    s += buf;
    if (receiver) {
      if (const auto* st = receiver->stream(id)) {
        std::snprintf(buf, sizeof buf, ", %llu lost, %llu late, %llu duplicates",
                      (unsigned long long)st->missing(), (unsigned long long)st->counters().late,
                      (unsigned long long)st->counters().duplicates);
        s += buf;
      }
    }
  }
  return s.empty() ? "no frames" : s;
}

// Median and 99th percentile of the latencies, in microseconds.
std::string latencyReport(std::vector<double>& us) {
  if (us.empty()) return "no frames forwarded";
  std::sort(us.begin(), us.end());
  auto at = [&](double q) {
    return us[std::min(us.size() - 1, std::size_t(q * double(us.size())))];
  };
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "forwarding latency over %zu frames: median %.1f us, p99 %.1f us, max %.1f us",
                us.size(), at(0.5), at(0.99), us.back());
  return buf;
}

}  // namespace mien::host
