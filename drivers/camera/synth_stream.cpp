#include "camera/synth_stream.h"

#include <array>
#include <cstring>
#include <vector>

#include "wire/packet.h"

namespace mien::synth {

namespace {

void put(std::vector<uint8_t>& b, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(uint8_t(v >> (8 * i)));
}

uint64_t get(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t(p[i]) << (8 * i);
  return v;
}

}  // namespace

bool writeStreamHeader(std::FILE* out, const StreamHeader& h) {
  std::vector<uint8_t> b(kStreamMagic, kStreamMagic + 8);
  put(b, h.width, 4);
  put(b, h.height, 4);
  put(b, h.frames, 4);
  uint64_t fps = 0;
  std::memcpy(&fps, &h.fps, 8);
  put(b, fps, 8);
  const size_t n = std::min<size_t>(h.description.size(), 65535);
  put(b, n, 2);
  b.insert(b.end(), h.description.begin(), h.description.begin() + long(n));
  return std::fwrite(b.data(), 1, b.size(), out) == b.size() && std::fflush(out) == 0;
}

bool writeStreamFrame(std::FILE* out, uint32_t index, uint64_t captureTimeUs, const AuFrame& truth,
                      std::span<const uint8_t> grey) {
  std::vector<uint8_t> b(kFrameMagic, kFrameMagic + 4);
  put(b, index, 4);
  put(b, captureTimeUs, 8);
  std::array<uint8_t, wire::kPacketSize> packet{};
  wire::encodePacket(truth, packet);
  b.insert(b.end(), packet.begin(), packet.end());
  return std::fwrite(b.data(), 1, b.size(), out) == b.size() &&
         std::fwrite(grey.data(), 1, grey.size(), out) == grey.size() && std::fflush(out) == 0;
}

bool readStreamHeader(ReadFn read, void* ctx, StreamHeader& h, std::string& error) {
  uint8_t b[30];
  size_t got = 0;
  if (!read(ctx, b, sizeof b, &got)) {
    error = got ? "the emulated camera's stream ends inside its header" : "no stream";
    return false;
  }
  if (std::memcmp(b, kStreamMagic, 8) != 0) {
    error = "not an emulated camera stream (bad magic)";
    return false;
  }
  h.width = uint32_t(get(b + 8, 4));
  h.height = uint32_t(get(b + 12, 4));
  h.frames = uint32_t(get(b + 16, 4));
  const uint64_t fps = get(b + 20, 8);
  std::memcpy(&h.fps, &fps, 8);
  const size_t n = size_t(get(b + 28, 2));
  if (h.width < 1 || h.height < 1 || h.width > kMaxStreamSide || h.height > kMaxStreamSide ||
      !(h.fps > 0 && h.fps <= 1000)) {
    error = "the emulated camera's stream has a bad frame size or rate";
    return false;
  }
  h.description.assign(n, '\0');
  if (n && !read(ctx, reinterpret_cast<uint8_t*>(h.description.data()), n, &got)) {
    error = "the emulated camera's stream ends inside its header";
    return false;
  }
  return true;
}

FrameRead readStreamFrame(ReadFn read, void* ctx, const StreamHeader& h, uint32_t& index,
                          uint64_t& captureTimeUs, AuFrame& truth, std::span<uint8_t> grey,
                          std::string& error) {
  uint8_t b[16 + wire::kPacketSize];
  size_t got = 0;
  if (!read(ctx, b, sizeof b, &got)) {
    if (got == 0) return FrameRead::End;
    error = "the emulated camera's stream ends inside a frame";
    return FrameRead::Error;
  }
  if (std::memcmp(b, kFrameMagic, 4) != 0) {
    error = "the emulated camera's stream is out of step (bad frame magic)";
    return FrameRead::Error;
  }
  index = uint32_t(get(b + 4, 4));
  captureTimeUs = get(b + 8, 8);
  if (wire::decodePacket(std::span<const uint8_t>(b + 16, wire::kPacketSize), truth) !=
      wire::DecodeStatus::Ok) {
    error = "the emulated camera's ground truth does not decode";
    return FrameRead::Error;
  }
  const size_t pixels = size_t(h.width) * h.height;
  if (grey.size() < pixels || !read(ctx, grey.data(), pixels, &got)) {
    error = "the emulated camera's stream ends inside a frame";
    return FrameRead::Error;
  }
  return FrameRead::Ok;
}

}  // namespace mien::synth
