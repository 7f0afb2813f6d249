#pragma once
// The emulated camera's frames as a byte stream: what `mien-synth-clip
// --stream` writes to its standard output and what mien-device's synth:
// source reads, so that the device gets the rendered frames and their ground
// truth without linking a GL library (docs/emulated-camera.md).
//
//   header  char[8] "MIENSYN1", u32 width, u32 height, u32 frame count,
//           u64 fps (the IEEE double's bits), u16 n, char[n] description
//   frame   char[4] "FRM1", u32 index, u64 capture time (us),
//           u8[wire::kPacketSize] ground truth (wire::encodePacket),
//           u8[width * height] grey pixels, rows top first
//
// All little-endian. A reader refuses a bad magic or a size it cannot hold
// with one line; a stream that ends mid-frame is an error, one that ends
// between frames is the end of the clip.

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

#include "wire/au_frame.h"

namespace mien::synth {

inline constexpr char kStreamMagic[8] = {'M', 'I', 'E', 'N', 'S', 'Y', 'N', '1'};
inline constexpr char kFrameMagic[4] = {'F', 'R', 'M', '1'};
inline constexpr uint32_t kMaxStreamSide = 8192;

struct StreamHeader {
  uint32_t width = 0, height = 0, frames = 0;
  double fps = 0;
  std::string description;
};

// Writers for mien-synth-clip; false when the stream cannot be written.
bool writeStreamHeader(std::FILE* out, const StreamHeader& h);
bool writeStreamFrame(std::FILE* out, uint32_t index, uint64_t captureTimeUs, const AuFrame& truth,
                      std::span<const uint8_t> grey);

// Readers for the device: read exactly n bytes (false at end of stream or on
// error; *got says how many came).
using ReadFn = bool (*)(void* ctx, uint8_t* dst, size_t n, size_t* got);
bool readStreamHeader(ReadFn read, void* ctx, StreamHeader& h, std::string& error);
enum class FrameRead { Ok, End, Error };
FrameRead readStreamFrame(ReadFn read, void* ctx, const StreamHeader& h, uint32_t& index,
                          uint64_t& captureTimeUs, AuFrame& truth, std::span<uint8_t> grey,
                          std::string& error);

}  // namespace mien::synth
