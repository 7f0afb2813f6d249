#pragma once
// Reads back the recording format of firmware/core/wire/recording.h (one JSON
// object per line) for replay and export, on nlohmann-json (Debian's
// nlohmann-json3-dev). A recording is outside input: every key, type and range
// is checked, unknown keys are skipped (values nested at most 8 deep), and a
// line that fails leaves `out` untouched and says where or which key. Nothing
// throws out of it.
//
// What the format does not keep comes back as: flags kStatesValid and
// kShapeFrozen cleared (only "face" is recorded); values rounded to the
// recorded decimals (AUs 1e-4, angles 1e-4 rad, translation 1e-3 mm).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "wire/au_frame.h"

namespace mien::replay {

enum class RecordingStatus : uint8_t {
  Ok = 0,
  Blank,       // an empty or all-whitespace line: skip it
  Syntax,      // not one well-formed JSON object
  MissingKey,  // seq, t_us, face, au (all 11) or pose (all 6) absent
  BadValue,    // a known key with the wrong type or out of its range
};

std::string_view toString(RecordingStatus status);

struct RecordingError {
  RecordingStatus status = RecordingStatus::Ok;
  std::size_t column = 0;  // Syntax: 0-based offset in the line where it went wrong
  std::string detail;      // MissingKey, BadValue: the key, dotted ("au.LBV"); or why

  // "bad value: au.LBV", "missing key: pose.tz", "not a JSON object at column 41"
  std::string describe() const;
};

// Parses one line (with or without its '\n').
RecordingError parseRecordingLine(std::string_view line, AuFrame& out);

}  // namespace mien::replay
