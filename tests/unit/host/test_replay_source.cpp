// Recordings read back: the parser against the writer, its rejections, and
// the replay timing per device.
#include <gtest/gtest.h>

#include <string>

#include "forward/csv_writer.h"
#include "replay/recording_reader.h"
#include "replay/replay_source.h"
#include "wire/recording.h"

namespace {

using namespace mien;
using replay::RecordingStatus;

AuFrame expressive() {
  AuFrame f;
  f.deviceId = 258;
  f.sequence = 123456;
  f.captureTimeUs = 1700000123456;
  f.flags = frame_flags::kFacePresent;
  f.states = {true, true, false, Tristate::Negative, Tristate::Positive, true, Tristate::Negative};
  const double aus[] = {-0.5, 0.25, 1.0, 0.75, 1.0, 0.5, -1.0, 0.125, 0.3, -0.25, -0.75};
  for (std::size_t i = 0; i < kAuCount; ++i) f.au[i] = fixed::Q1_14(aus[i]);
  f.pose = {fixed::Q2_13(-0.1),  fixed::Q2_13(0.5),  fixed::Q2_13(-0.25),
            fixed::Q12_3(-12.5), fixed::Q12_3(3.25), fixed::Q12_3(600.0)};
  f.confidence = 200;
  return f;
}

std::string line(const AuFrame& f) {
  std::string s;
  wire::appendJsonLine(f, s);
  return s;
}

TEST(RecordingParse, ReadsBackWhatTheWriterWrote) {
  const AuFrame f = expressive();
  AuFrame g;
  ASSERT_EQ(replay::parseRecordingLine(line(f), g).status, RecordingStatus::Ok);
  EXPECT_EQ(g.deviceId, 258);
  EXPECT_EQ(g.sequence, 123456u);
  EXPECT_EQ(g.captureTimeUs, 1700000123456u);
  EXPECT_EQ(g.flags, frame_flags::kFacePresent);
  EXPECT_EQ(g.states, f.states);
  for (std::size_t i = 0; i < kAuCount; ++i) {
    EXPECT_NEAR(g.au[i].toDouble(), f.au[i].toDouble(), 0.5e-4 + 1e-9) << i;
  }
  EXPECT_EQ(g.pose.tz.toDouble(), 600.0);
  EXPECT_NEAR(g.pose.rx.toDouble(), -0.1, 1.3e-4);
  EXPECT_EQ(g.confidence, 200);
}

TEST(RecordingParse, KeysInAnyOrderWithSpacesAndUnknownKeys) {
  const std::string text =
      R"( { "pose": {"tz": 500, "rx": 0, "ry": 0, "rz": 0, "tx": 1.5, "ty": -2},
      "au": {"RCV": 0.5, "LBV": 0, "RBV": 0, "LBI": 0, "RBI": 0, "LEC": 0, "REC": 0,
      "DCH": 0, "CLV": 0, "CJV": 1, "LCV": 0}, "face": false, "note": ["x", {"y": null}],
      "t_us": 42, "seq": 9 } )";
  AuFrame f;
  ASSERT_EQ(replay::parseRecordingLine(text, f).status, RecordingStatus::Ok);
  EXPECT_EQ(f.sequence, 9u);
  EXPECT_EQ(f.captureTimeUs, 42u);
  EXPECT_FALSE(f.facePresent());
  EXPECT_EQ(f[Au::CJV].toDouble(), 1.0);
  EXPECT_EQ(f[Au::RCV].toDouble(), 0.5);
  EXPECT_EQ(f.pose.ty.toDouble(), -2.0);
  EXPECT_EQ(f.deviceId, 0);  // absent: 0
}

TEST(RecordingParse, RejectsAndLeavesTheFrameAlone) {
  const std::string good = line(expressive());
  struct Case {
    std::string text;
    RecordingStatus want;
    std::string detail = {};  // what describe() names, where it names a key
  };
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const Case cases[] = {
      {"", RecordingStatus::Blank},
      {"  \r\n", RecordingStatus::Blank},
      {good.substr(0, 40), RecordingStatus::Syntax},
      {good + "x", RecordingStatus::Syntax},
      {"[1]", RecordingStatus::Syntax},
      {replace("\"seq\":123456,", ""), RecordingStatus::MissingKey, "seq"},
      {replace("\"CJV\":0.3000,", ""), RecordingStatus::MissingKey, "au.CJV"},
      {replace("\"seq\":123456", "\"seq\":-1"), RecordingStatus::BadValue, "seq"},
      {replace("\"seq\":123456", "\"seq\":4294967296"), RecordingStatus::BadValue},
      {replace("\"seq\":123456", "\"seq\":\"7\""), RecordingStatus::BadValue},
      {replace("\"LBV\":-0.5000", "\"LBV\":2.5"), RecordingStatus::BadValue, "au.LBV"},
      {replace("\"tz\":600.000", "\"tz\":1e999"), RecordingStatus::BadValue},
      {replace("\"face\":true", "\"face\":1"), RecordingStatus::BadValue},
      {replace("\"mouth_shape\":1", "\"mouth_shape\":2"), RecordingStatus::BadValue,
       "states.mouth_shape"},
      {replace("\"conf\":0.784", "\"conf\":1.5"), RecordingStatus::BadValue},
      {replace("\"device\":258", "\"device\":65536"), RecordingStatus::BadValue, "device"},
      {replace("\"rx\":-0.1000,", ""), RecordingStatus::MissingKey, "pose.rx"},
      {replace("\"au\":{", "\"au\":7,\"x\":{"), RecordingStatus::BadValue, "au"},
      {"{\"x\":" + std::string(20, '[') + std::string(20, ']') + "}", RecordingStatus::Syntax},
  };
  for (const Case& c : cases) {
    AuFrame f;
    f.sequence = 77;
    const replay::RecordingError e = replay::parseRecordingLine(c.text, f);
    EXPECT_EQ(e.status, c.want) << c.text;
    if (!c.detail.empty()) EXPECT_EQ(e.detail, c.detail) << c.text;
    EXPECT_LE(e.column, c.text.size()) << c.text;
    EXPECT_EQ(f.sequence, 77u) << c.text;
  }
}

TEST(ReplaySource, DueTimesPerDeviceAndAcrossRestarts) {
  auto rec = [](uint16_t dev, uint32_t seq, uint64_t t) {
    AuFrame f;
    f.deviceId = dev;
    f.sequence = seq;
    f.captureTimeUs = t;
    return line(f);
  };
  // Device 1's clock is far from device 2's; device 1 restarts at line 5.
  const std::string text = rec(1, 0, 5'000'000) + rec(2, 0, 100) + rec(1, 1, 5'100'000) + "\n" +
                           rec(2, 1, 200'100) + rec(1, 0, 10) + rec(1, 1, 50'010);
  std::string error;
  auto src = replay::ReplaySource::fromText(text, "t.jsonl", error);
  ASSERT_TRUE(src) << error;
  ASSERT_EQ(src->size(), 6u);
  const double want[] = {0.0, 0.0, 0.1, 0.2, 0.2, 0.25};
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(src->dueSeconds(i), want[i], 1e-9) << i;
  EXPECT_EQ(src->next().captureTimeUs, 5'000'000u);
}

TEST(ReplaySource, NamesTheBadLine) {
  std::string error;
  AuFrame f;
  const std::string text = line(f) + line(f) + "{\"seq\":1}\n";
  EXPECT_FALSE(replay::ReplaySource::fromText(text, "r.jsonl", error));
  EXPECT_EQ(error, "r.jsonl:3: missing key: t_us");
  EXPECT_FALSE(replay::ReplaySource::fromText("\n\n", "e.jsonl", error));
  EXPECT_EQ(error, "e.jsonl: no frames in the recording");
}

TEST(ReplaySource, ATornLastLineIsSkippedWithAWarning) {
  // What kill -9 leaves: whole lines, then part of one without its newline.
  AuFrame f;
  const std::string whole = line(f) + line(f);
  const std::string torn = line(f).substr(0, 57);
  std::string error;
  auto src = replay::ReplaySource::fromText(whole + torn, "k.jsonl", error);
  ASSERT_TRUE(src) << error;
  EXPECT_EQ(src->size(), 2u);
  EXPECT_EQ(src->warning().rfind("k.jsonl:3: the last line is torn (57 bytes, no newline", 0), 0u)
      << src->warning();
  // A bad line with its newline is not torn: the file is refused.
  EXPECT_FALSE(replay::ReplaySource::fromText(whole + torn + "\n", "k.jsonl", error));
  EXPECT_EQ(error.rfind("k.jsonl:3: not a JSON object", 0), 0u) << error;
  // A whole last line without its newline is a frame like any other.
  const std::string last = line(f);
  src = replay::ReplaySource::fromText(whole + last.substr(0, last.size() - 1), "k.jsonl", error);
  ASSERT_TRUE(src) << error;
  EXPECT_EQ(src->size(), 3u);
  EXPECT_TRUE(src->warning().empty());
}

TEST(CsvWriter, RowHasTheHeadersColumns) {
  std::string row;
  forward::CsvWriter::appendRow(expressive(), row);
  EXPECT_EQ(row,
            "258,123456,1700000123456,1,0.784,1,1,0,-1,1,1,-1,-0.5000,0.2500,1.0000,0.7500,"
            "1.0000,0.5000,-1.0000,0.1250,0.3000,-0.2500,-0.7500,-0.1000,0.5000,-0.2500,"
            "-12.500,3.250,600.000\n");
  std::string header = forward::kCsvHeader;
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), std::count(row.begin(), row.end(), ','));
}

}  // namespace
