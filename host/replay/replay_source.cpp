#include "replay/replay_source.h"

#include <fstream>
#include <map>
#include <sstream>

#include "replay/recording_reader.h"

namespace mien::replay {

std::unique_ptr<ReplaySource> ReplaySource::open(const std::string& path, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot read recording " + path;
    return nullptr;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return fromText(ss.str(), path, error);
}

std::unique_ptr<ReplaySource> ReplaySource::fromText(const std::string& text,
                                                     const std::string& name, std::string& error) {
  auto src = std::unique_ptr<ReplaySource>(new ReplaySource);
  struct Base {
    uint64_t captureUs;  // capture time of the segment's first frame
    double dueSeconds;   // when that frame is due
    uint64_t lastUs;
  };
  std::map<uint16_t, Base> bases;
  double lastDue = 0;
  std::size_t pos = 0, lineNo = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::string_view line(text.data() + pos,
                                (nl == std::string::npos ? text.size() : nl) - pos);
    pos = nl == std::string::npos ? text.size() : nl + 1;
    ++lineNo;
    AuFrame f;
    const RecordingError r = parseRecordingLine(line, f);
    if (r.status == RecordingStatus::Blank) continue;
    if (r.status != RecordingStatus::Ok && nl == std::string::npos && lineNo > 1) {
      // A last line without its newline that does not parse is what a
      // killed recorder leaves: replay the whole lines before it.
      src->warning_ = name + ":" + std::to_string(lineNo) + ": the last line is torn (" +
                      std::to_string(line.size()) + " bytes, no newline, " + r.describe() +
                      "): skipped, the frames before it are replayed";
      break;
    }
    if (r.status != RecordingStatus::Ok) {
      error = name + ":" + std::to_string(lineNo) + ": " + r.describe();
      return nullptr;
    }
    auto it = bases.find(f.deviceId);
    if (it == bases.end()) {
      it = bases.emplace(f.deviceId, Base{f.captureTimeUs, lastDue, f.captureTimeUs}).first;
    } else if (f.captureTimeUs < it->second.lastUs) {
      it->second = Base{f.captureTimeUs, lastDue, f.captureTimeUs};
    }
    it->second.lastUs = f.captureTimeUs;
    const double due =
        it->second.dueSeconds + double(f.captureTimeUs - it->second.captureUs) * 1e-6;
    // File order is kept, so a frame is never due before the one above it.
    lastDue = due > lastDue ? due : lastDue;
    src->frames_.push_back(f);
    src->due_.push_back(lastDue);
  }
  if (src->frames_.empty()) {
    error = name + ": no frames in the recording";
    return nullptr;
  }
  return src;
}

}  // namespace mien::replay
