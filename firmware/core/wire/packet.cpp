#include "wire/packet.h"

namespace mien::wire {

namespace {

constexpr std::array<uint32_t, 256> makeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    table[i] = c;
  }
  return table;
}
constexpr std::array<uint32_t, 256> kCrcTable = makeCrcTable();

// Slicing-by-8 (Kounavis and Berry): table k advances the CRC of a byte
// followed by k zero bytes, so eight bytes are folded in with eight
// independent lookups instead of a chain of eight. The same CRC as the
// byte-at-a-time loop; the landmark model's 33 MB check at start-up is what
// it is for (about 2.5 instead of 8 instructions a byte).
constexpr std::array<std::array<uint32_t, 256>, 8> makeSlicedTables() {
  std::array<std::array<uint32_t, 256>, 8> t{};
  t[0] = kCrcTable;
  for (int k = 1; k < 8; ++k) {
    for (uint32_t i = 0; i < 256; ++i)
      t[k][i] = (t[k - 1][i] >> 8) ^ kCrcTable[t[k - 1][i] & 0xFFu];
  }
  return t;
}
constexpr auto kCrcSliced = makeSlicedTables();

// Little-endian stores and loads, one byte at a time: independent of the
// host's byte order and alignment.
void put16(std::span<uint8_t> out, std::size_t at, uint16_t v) {
  out[at] = uint8_t(v);
  out[at + 1] = uint8_t(v >> 8);
}
void put32(std::span<uint8_t> out, std::size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) out[at + i] = uint8_t(v >> (8 * i));
}
void put64(std::span<uint8_t> out, std::size_t at, uint64_t v) {
  for (int i = 0; i < 8; ++i) out[at + i] = uint8_t(v >> (8 * i));
}
uint16_t get16(std::span<const uint8_t> in, std::size_t at) {
  return uint16_t(in[at] | (in[at + 1] << 8));
}
uint32_t get32(std::span<const uint8_t> in, std::size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(in[at + i]) << (8 * i);
  return v;
}
uint64_t get64(std::span<const uint8_t> in, std::size_t at) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= uint64_t(in[at + i]) << (8 * i);
  return v;
}
int16_t getS16(std::span<const uint8_t> in, std::size_t at) {
  // Two's complement reinterpretation, well defined since C++20.
  return static_cast<int16_t>(get16(in, at));
}

// Tristates on the wire: 0 neutral, 1 positive, 2 negative, 3 invalid.
uint16_t tristateCode(Tristate t) {
  switch (t) {
    case Tristate::Positive:
      return 1;
    case Tristate::Negative:
      return 2;
    default:
      return 0;
  }
}
constexpr uint16_t kTristateInvalid = 3;
Tristate tristateFromCode(uint16_t code) {
  return code == 1 ? Tristate::Positive : (code == 2 ? Tristate::Negative : Tristate::Neutral);
}

// Bit positions inside the 16-bit states field.
constexpr int kBitBrowFrown = 0;
constexpr int kBitEyeClosedLeft = 1;
constexpr int kBitEyeClosedRight = 2;
constexpr int kShiftMouthEmotion = 3;
constexpr int kShiftMouthShape = 5;
constexpr int kBitMouthClosed = 7;
constexpr int kShiftAsymmetry = 8;
constexpr uint16_t kStatesReservedMask = 0xFC00;  // bits 10..15

uint16_t packStates(const FaceStates& s) {
  uint16_t v = 0;
  v |= uint16_t(s.browFrown) << kBitBrowFrown;
  v |= uint16_t(s.eyeClosedLeft) << kBitEyeClosedLeft;
  v |= uint16_t(s.eyeClosedRight) << kBitEyeClosedRight;
  v |= tristateCode(s.mouthEmotion) << kShiftMouthEmotion;
  v |= tristateCode(s.mouthShape) << kShiftMouthShape;
  v |= uint16_t(s.mouthClosed) << kBitMouthClosed;
  v |= tristateCode(s.asymmetry) << kShiftAsymmetry;
  return v;
}

bool unpackStates(uint16_t v, FaceStates& s) {
  if (v & kStatesReservedMask) return false;
  const uint16_t emo = (v >> kShiftMouthEmotion) & 3u;
  const uint16_t shp = (v >> kShiftMouthShape) & 3u;
  const uint16_t asy = (v >> kShiftAsymmetry) & 3u;
  if (emo == kTristateInvalid || shp == kTristateInvalid || asy == kTristateInvalid) return false;
  s.browFrown = (v >> kBitBrowFrown) & 1u;
  s.eyeClosedLeft = (v >> kBitEyeClosedLeft) & 1u;
  s.eyeClosedRight = (v >> kBitEyeClosedRight) & 1u;
  s.mouthEmotion = tristateFromCode(emo);
  s.mouthShape = tristateFromCode(shp);
  s.mouthClosed = (v >> kBitMouthClosed) & 1u;
  s.asymmetry = tristateFromCode(asy);
  return true;
}

}  // namespace

std::string_view toString(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::Ok:
      return "ok";
    case DecodeStatus::BadLength:
      return "bad length";
    case DecodeStatus::BadMagic:
      return "bad magic";
    case DecodeStatus::UnknownVersion:
      return "unknown version";
    case DecodeStatus::BadCrc:
      return "bad crc";
    case DecodeStatus::Malformed:
      return "malformed field";
  }
  return "invalid status";
}

uint32_t crc32(std::span<const uint8_t> bytes, uint32_t previous) {
  uint32_t c = previous ^ 0xFFFFFFFFu;
  const uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  for (; n >= 8; n -= 8, p += 8) {
    // The bytes as little-endian words, whatever the host's order.
    const uint32_t lo =
        c ^ (uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24);
    c = kCrcSliced[7][lo & 0xFFu] ^ kCrcSliced[6][(lo >> 8) & 0xFFu] ^
        kCrcSliced[5][(lo >> 16) & 0xFFu] ^ kCrcSliced[4][lo >> 24] ^ kCrcSliced[3][p[4]] ^
        kCrcSliced[2][p[5]] ^ kCrcSliced[1][p[6]] ^ kCrcSliced[0][p[7]];
  }
  for (; n > 0; --n, ++p) c = kCrcTable[(c ^ *p) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void encodePacket(const AuFrame& frame, std::span<uint8_t, kPacketSize> out) {
  out[offset::kMagic] = kMagic0;
  out[offset::kMagic + 1] = kMagic1;
  out[offset::kVersion] = kVersion;
  out[offset::kFlags] = frame.flags & frame_flags::kKnownMask;
  put16(out, offset::kDeviceId, frame.deviceId);
  put32(out, offset::kSequence, frame.sequence);
  put64(out, offset::kCaptureTime, frame.captureTimeUs);
  put16(out, offset::kStates, packStates(frame.states));
  for (std::size_t i = 0; i < kAuCount; ++i) {
    put16(out, offset::kAus + 2 * i, uint16_t(frame.au[i].raw()));
  }
  const HeadPose& p = frame.pose;
  put16(out, offset::kRotation + 0, uint16_t(p.rx.raw()));
  put16(out, offset::kRotation + 2, uint16_t(p.ry.raw()));
  put16(out, offset::kRotation + 4, uint16_t(p.rz.raw()));
  put16(out, offset::kTranslation + 0, uint16_t(p.tx.raw()));
  put16(out, offset::kTranslation + 2, uint16_t(p.ty.raw()));
  put16(out, offset::kTranslation + 4, uint16_t(p.tz.raw()));
  out[offset::kConfidence] = frame.confidence;
  out[offset::kReserved] = 0;
  put32(out, offset::kCrc, crc32(std::span<const uint8_t>(out.data(), offset::kCrc)));
}

DecodeStatus decodePacket(std::span<const uint8_t> in, AuFrame& out) {
  if (in.size() >= 2 && (in[0] != kMagic0 || in[1] != kMagic1)) return DecodeStatus::BadMagic;
  if (in.size() >= 3 && in[offset::kVersion] != kVersion) return DecodeStatus::UnknownVersion;
  if (in.size() != kPacketSize) return DecodeStatus::BadLength;
  if (crc32(in.first(offset::kCrc)) != get32(in, offset::kCrc)) return DecodeStatus::BadCrc;

  const uint8_t flags = in[offset::kFlags];
  if (flags & ~frame_flags::kKnownMask) return DecodeStatus::Malformed;
  if (in[offset::kReserved] != 0) return DecodeStatus::Malformed;
  FaceStates states;
  if (!unpackStates(get16(in, offset::kStates), states)) return DecodeStatus::Malformed;

  // Everything checked: only now is `out` written.
  AuFrame f;
  f.flags = flags;
  f.deviceId = get16(in, offset::kDeviceId);
  f.sequence = get32(in, offset::kSequence);
  f.captureTimeUs = get64(in, offset::kCaptureTime);
  f.states = states;
  for (std::size_t i = 0; i < kAuCount; ++i) {
    f.au[i] = fixed::Q1_14::fromRaw(getS16(in, offset::kAus + 2 * i));
  }
  f.pose.rx = fixed::Q2_13::fromRaw(getS16(in, offset::kRotation + 0));
  f.pose.ry = fixed::Q2_13::fromRaw(getS16(in, offset::kRotation + 2));
  f.pose.rz = fixed::Q2_13::fromRaw(getS16(in, offset::kRotation + 4));
  f.pose.tx = fixed::Q12_3::fromRaw(getS16(in, offset::kTranslation + 0));
  f.pose.ty = fixed::Q12_3::fromRaw(getS16(in, offset::kTranslation + 2));
  f.pose.tz = fixed::Q12_3::fromRaw(getS16(in, offset::kTranslation + 4));
  f.confidence = in[offset::kConfidence];
  out = f;
  return DecodeStatus::Ok;
}

}  // namespace mien::wire
