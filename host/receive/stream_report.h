#pragma once
// One-line summaries of what a receiver saw, for logs and the exit report.

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "link/packet_link.h"

namespace mien::host {

// "2 streams; device 0: 300 accepted, 0 lost, 1 late, 2 duplicates, 0 restarts;
//  link: 305 packets, 2 bad (1 bad CRC, 1 bad length)".
std::string summarize(const link::PacketReceiver& receiver);

// Arrival times of one device's frames, for the rate report.
struct StreamTiming {
  std::chrono::steady_clock::time_point first, last;
  uint64_t frames = 0;
};

// "device 0: 300 frames, 29.9 fps, 0 lost, 1 late, 0 duplicates; device 1: ..."
// (the losses only when `receiver` is given: a replay has none).
std::string rateReport(const std::map<uint16_t, StreamTiming>& timing,
                       const link::PacketReceiver* receiver);

// "forwarding latency over N frames: median .. us, p99 .. us, max .. us";
// sorts `us`.
std::string latencyReport(std::vector<double>& us);

}  // namespace mien::host
