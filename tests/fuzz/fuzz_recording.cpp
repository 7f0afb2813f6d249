// Fuzzes the recording reader (parseRecordingLine, host/replay) with arbitrary text. A line that
// fails must leave the frame untouched; a line that parses must write back
// (appendJsonLine) to a line that parses to the same frame: the writer's
// rounding is a fixed point after one round trip.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "replay/recording_reader.h"
#include "wire/recording.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  mien::AuFrame frame;
  frame.sequence = 0xA5A5A5A5u;
  const mien::AuFrame before = frame;
  const auto r = mien::replay::parseRecordingLine(line, frame);
  if (r.status != mien::replay::RecordingStatus::Ok) {
    if (!(frame == before)) std::abort();
    if (r.column > size) std::abort();
    return 0;
  }
  std::string once, twice;
  mien::wire::appendJsonLine(frame, once);
  mien::AuFrame again, third;
  if (mien::replay::parseRecordingLine(once, again).status != mien::replay::RecordingStatus::Ok) {
    std::abort();
  }
  mien::wire::appendJsonLine(again, twice);
  if (once != twice) std::abort();
  if (mien::replay::parseRecordingLine(twice, third).status != mien::replay::RecordingStatus::Ok ||
      !(third == again)) {
    std::abort();
  }
  return 0;
}
