// Wire packet v1 against the byte-exact vectors of docs/wire-protocol.md,
// which tools/wire_vectors.py generates independently (struct + zlib).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "wire/packet.h"

namespace mien::wire {
namespace {

using fixed::Q12_3;
using fixed::Q1_14;
using fixed::Q2_13;

std::vector<uint8_t> fromHex(const std::string& hex) {
  std::vector<uint8_t> out;
  for (std::size_t i = 0; i < hex.size();) {
    if (hex[i] == ' ' || hex[i] == '\n') {
      ++i;
      continue;
    }
    out.push_back(uint8_t(std::stoul(hex.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

// The same hex as docs/wire-protocol.md.
const std::string kNeutralHex =
    "6d 69 01 00 01 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00"
    "00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00"
    "00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 7d 1b e6 af";
const std::string kExpressiveHex =
    "6d 69 01 07 02 01 40 e2 01 00 40 4a e7 cf 8b 01 00 00 b7 02"
    "00 e0 00 10 00 40 00 30 00 40 00 20 00 c0 00 08 33 13 00 f0"
    "00 d0 cd fc 00 10 00 f8 9c ff 1a 00 c0 12 c8 00 95 d6 3f cc";
const std::string kEdgeHex =
    "6d 69 01 01 ff ff ff ff ff ff ff ff ff ff ff ff ff ff 4a 01"
    "00 80 ff 7f 00 80 ff 7f ff ff 01 00 00 80 ff 7f 00 00 00 80"
    "ff 7f ff 7f 00 80 01 00 00 80 ff 7f ff ff ff 00 5d 67 95 ff";

AuFrame setAus(AuFrame f, const std::array<int, kAuCount>& raw) {
  for (std::size_t i = 0; i < kAuCount; ++i) f.au[i] = Q1_14::fromRaw(raw[i]);
  return f;
}

AuFrame neutralFrame() {
  AuFrame f;
  f.deviceId = 1;
  return f;
}

AuFrame expressiveFrame() {
  AuFrame f;
  f.flags = frame_flags::kFacePresent | frame_flags::kStatesValid | frame_flags::kShapeFrozen;
  f.deviceId = 0x0102;
  f.sequence = 123456;
  f.captureTimeUs = 1'700'000'123'456ull;
  f.states = {.browFrown = true,
              .eyeClosedLeft = true,
              .eyeClosedRight = true,
              .mouthEmotion = Tristate::Negative,
              .mouthShape = Tristate::Positive,
              .mouthClosed = true,
              .asymmetry = Tristate::Negative};
  f = setAus(f, {-8192, 4096, 16384, 12288, 16384, 8192, -16384, 2048, 4915, -4096, -12288});
  f.pose.rx = Q2_13::fromRaw(-819);
  f.pose.ry = Q2_13::fromRaw(4096);
  f.pose.rz = Q2_13::fromRaw(-2048);
  f.pose.tx = Q12_3::fromRaw(-100);
  f.pose.ty = Q12_3::fromRaw(26);
  f.pose.tz = Q12_3::fromRaw(4800);
  f.confidence = 200;
  return f;
}

AuFrame edgeFrame() {
  AuFrame f;
  f.flags = frame_flags::kFacePresent;
  f.deviceId = 0xFFFF;
  f.sequence = 0xFFFFFFFFu;
  f.captureTimeUs = ~uint64_t{0};
  f.states = {.browFrown = false,
              .eyeClosedLeft = true,
              .eyeClosedRight = false,
              .mouthEmotion = Tristate::Positive,
              .mouthShape = Tristate::Negative,
              .mouthClosed = false,
              .asymmetry = Tristate::Positive};
  f = setAus(f, {-32768, 32767, -32768, 32767, -1, 1, -32768, 32767, 0, -32768, 32767});
  f.pose.rx = Q2_13::max();
  f.pose.ry = Q2_13::min();
  f.pose.rz = Q2_13::lsb();
  f.pose.tx = Q12_3::min();
  f.pose.ty = Q12_3::max();
  f.pose.tz = Q12_3::fromRaw(-1);
  f.confidence = 255;
  return f;
}

struct Vector {
  const char* name;
  const std::string* hex;
  AuFrame (*frame)();
};
const Vector kVectors[] = {{"neutral", &kNeutralHex, neutralFrame},
                           {"expressive", &kExpressiveHex, expressiveFrame},
                           {"edge", &kEdgeHex, edgeFrame}};

std::array<uint8_t, kPacketSize> encode(const AuFrame& f) {
  std::array<uint8_t, kPacketSize> out{};
  encodePacket(f, out);
  return out;
}

// Recomputes the CRC after an edit, so that a field check is what fails.
void reseal(std::vector<uint8_t>& p) {
  const uint32_t c = crc32(std::span<const uint8_t>(p.data(), offset::kCrc));
  for (int i = 0; i < 4; ++i) p[offset::kCrc + i] = uint8_t(c >> (8 * i));
}

TEST(WirePacket, Crc32KnownValues) {
  // The standard check value of CRC-32/ISO-HDLC, and zlib.crc32(b"") == 0.
  const std::string check = "123456789";
  EXPECT_EQ(crc32(std::span(reinterpret_cast<const uint8_t*>(check.data()), check.size())),
            0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  const std::string fox = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(crc32(std::span(reinterpret_cast<const uint8_t*>(fox.data()), fox.size())),
            0x414FA339u);
  // Continuing a CRC gives the same as one pass.
  const auto* b = reinterpret_cast<const uint8_t*>(check.data());
  EXPECT_EQ(crc32(std::span(b + 4, 5), crc32(std::span(b, 4))), 0xCBF43926u);
}

// The CRC bit by bit, straight from the polynomial: the reference for the
// table-driven, eight-bytes-at-a-time crc32.
uint32_t crc32Bitwise(std::span<const uint8_t> bytes) {
  uint32_t c = 0xFFFFFFFFu;
  for (uint8_t b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

TEST(WirePacket, Crc32MatchesTheBitwiseCrcAtEveryLengthAndSplit) {
  std::vector<uint8_t> bytes(300);
  uint32_t x = 12345;
  for (auto& b : bytes) b = uint8_t((x = x * 1103515245u + 12345u) >> 16);
  for (std::size_t n = 0; n <= bytes.size(); ++n) {
    const std::span<const uint8_t> s(bytes.data(), n);
    ASSERT_EQ(crc32(s), crc32Bitwise(s)) << n;
    // Continued from any split point, and from an unaligned start.
    const std::size_t at = n / 3;
    ASSERT_EQ(crc32(s.subspan(at), crc32(s.first(at))), crc32Bitwise(s)) << n;
    if (n > 0) ASSERT_EQ(crc32(s.subspan(1)), crc32Bitwise(s.subspan(1))) << n;
  }
}

TEST(WirePacket, EncodeMatchesVectors) {
  for (const Vector& v : kVectors) {
    SCOPED_TRACE(v.name);
    const std::vector<uint8_t> expected = fromHex(*v.hex);
    ASSERT_EQ(expected.size(), kPacketSize);
    const auto got = encode(v.frame());
    EXPECT_EQ(std::vector<uint8_t>(got.begin(), got.end()), expected);
  }
}

TEST(WirePacket, DecodeMatchesVectors) {
  for (const Vector& v : kVectors) {
    SCOPED_TRACE(v.name);
    const std::vector<uint8_t> bytes = fromHex(*v.hex);
    AuFrame f;
    ASSERT_EQ(decodePacket(bytes, f), DecodeStatus::Ok);
    EXPECT_EQ(f, v.frame());
  }
}

TEST(WirePacket, DecodedFieldValuesInUnits) {
  AuFrame f;
  ASSERT_EQ(decodePacket(fromHex(kExpressiveHex), f), DecodeStatus::Ok);
  EXPECT_EQ(f.deviceId, 258);
  EXPECT_EQ(f.sequence, 123456u);
  EXPECT_EQ(f.captureTimeUs, 1700000123456ull);
  EXPECT_TRUE(f.facePresent());
  EXPECT_DOUBLE_EQ(f[Au::LBV].toDouble(), -0.5);
  EXPECT_DOUBLE_EQ(f[Au::DCH].toDouble(), -1.0);
  EXPECT_DOUBLE_EQ(f[Au::RCV].toDouble(), -0.75);
  EXPECT_NEAR(f[Au::CJV].toDouble(), 0.3, 1.0 / 16384);
  EXPECT_NEAR(f.pose.rx.toDouble(), -0.1, 1.0 / 8192);
  EXPECT_DOUBLE_EQ(f.pose.tx.toDouble(), -12.5);
  EXPECT_DOUBLE_EQ(f.pose.ty.toDouble(), 3.25);
  EXPECT_DOUBLE_EQ(f.pose.tz.toDouble(), 600.0);
  EXPECT_EQ(f.states.mouthEmotion, Tristate::Negative);
  EXPECT_EQ(f.states.asymmetry, Tristate::Negative);
  EXPECT_EQ(f.states.mouthShape, Tristate::Positive);
}

TEST(WirePacket, EncoderDropsUnknownFlagBits) {
  AuFrame f = expressiveFrame();
  f.flags = 0xFF;
  const auto p = encode(f);
  EXPECT_EQ(p[offset::kFlags], frame_flags::kKnownMask);
  AuFrame back;
  EXPECT_EQ(decodePacket(p, back), DecodeStatus::Ok);
}

TEST(WirePacket, RejectsEveryTruncationAndExtension) {
  const std::vector<uint8_t> good = fromHex(kExpressiveHex);
  for (std::size_t n = 0; n < kPacketSize; ++n) {
    SCOPED_TRACE(n);
    AuFrame f = neutralFrame();
    EXPECT_EQ(decodePacket(std::span(good.data(), n), f), DecodeStatus::BadLength);
    EXPECT_EQ(f, neutralFrame());  // untouched
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  AuFrame f;
  EXPECT_EQ(decodePacket(longer, f), DecodeStatus::BadLength);
}

TEST(WirePacket, RejectsEveryFlippedCrcByte) {
  for (const Vector& v : kVectors) {
    for (std::size_t i = offset::kCrc; i < kPacketSize; ++i) {
      for (uint8_t mask : {uint8_t(0x01), uint8_t(0x80), uint8_t(0xFF)}) {
        std::vector<uint8_t> p = fromHex(*v.hex);
        p[i] ^= mask;
        AuFrame f = neutralFrame();
        EXPECT_EQ(decodePacket(p, f), DecodeStatus::BadCrc) << v.name << " byte " << i;
        EXPECT_EQ(f, neutralFrame());
      }
    }
  }
}

TEST(WirePacket, RejectsEveryFlippedBodyBitWithoutReseal) {
  const std::vector<uint8_t> good = fromHex(kExpressiveHex);
  for (std::size_t bit = 8 * 3; bit < 8 * offset::kCrc; ++bit) {
    std::vector<uint8_t> p = good;
    p[bit / 8] ^= uint8_t(1u << (bit % 8));
    AuFrame f;
    EXPECT_EQ(decodePacket(p, f), DecodeStatus::BadCrc) << "bit " << bit;
  }
}

TEST(WirePacket, RejectsBadMagic) {
  for (std::size_t i : {0u, 1u}) {
    std::vector<uint8_t> p = fromHex(kNeutralHex);
    p[i] ^= 0x20;  // "Mi", "mI"
    reseal(p);
    AuFrame f;
    EXPECT_EQ(decodePacket(p, f), DecodeStatus::BadMagic);
  }
  // Garbage that happens to be 60 bytes long.
  std::vector<uint8_t> zeros(kPacketSize, 0);
  AuFrame f;
  EXPECT_EQ(decodePacket(zeros, f), DecodeStatus::BadMagic);
}

TEST(WirePacket, RejectsOtherVersions) {
  for (uint8_t version : {0, 2, 255}) {
    std::vector<uint8_t> p = fromHex(kExpressiveHex);
    p[offset::kVersion] = version;
    reseal(p);
    AuFrame f;
    EXPECT_EQ(decodePacket(p, f), DecodeStatus::UnknownVersion) << int(version);
    // A later version may be longer: the version is still what is reported.
    p.resize(64);
    EXPECT_EQ(decodePacket(p, f), DecodeStatus::UnknownVersion) << int(version);
  }
}

TEST(WirePacket, RejectsUnknownFlagBits) {
  for (int bit = 3; bit < 8; ++bit) {
    std::vector<uint8_t> p = fromHex(kExpressiveHex);
    p[offset::kFlags] |= uint8_t(1u << bit);
    reseal(p);
    AuFrame f = neutralFrame();
    EXPECT_EQ(decodePacket(p, f), DecodeStatus::Malformed) << bit;
    EXPECT_EQ(f, neutralFrame());
  }
}

TEST(WirePacket, RejectsReservedStateBits) {
  for (int bit = 10; bit < 16; ++bit) {
    std::vector<uint8_t> p = fromHex(kNeutralHex);
    const uint16_t states = uint16_t(1u << bit);
    p[offset::kStates] = uint8_t(states);
    p[offset::kStates + 1] = uint8_t(states >> 8);
    reseal(p);
    AuFrame f;
    EXPECT_EQ(decodePacket(p, f), DecodeStatus::Malformed) << bit;
  }
}

TEST(WirePacket, RejectsTristateCodeThree) {
  for (int shift : {3, 5, 8}) {  // mouth emotion, mouth shape, asymmetry
    std::vector<uint8_t> p = fromHex(kNeutralHex);
    const uint16_t states = uint16_t(3u << shift);
    p[offset::kStates] = uint8_t(states);
    p[offset::kStates + 1] = uint8_t(states >> 8);
    reseal(p);
    AuFrame f;
    EXPECT_EQ(decodePacket(p, f), DecodeStatus::Malformed) << shift;
  }
}

TEST(WirePacket, RejectsReservedByte) {
  std::vector<uint8_t> p = fromHex(kEdgeHex);
  p[offset::kReserved] = 0x01;
  reseal(p);
  AuFrame f;
  EXPECT_EQ(decodePacket(p, f), DecodeStatus::Malformed);
}

TEST(WirePacket, EveryStateCodeRoundTrips) {
  const Tristate tri[] = {Tristate::Neutral, Tristate::Positive, Tristate::Negative};
  for (int bits = 0; bits < 16; ++bits) {
    for (Tristate a : tri) {
      for (Tristate b : tri) {
        for (Tristate c : tri) {
          AuFrame f;
          f.states = {bool(bits & 1), bool(bits & 2), bool(bits & 4), a, b, bool(bits & 8), c};
          AuFrame back;
          ASSERT_EQ(decodePacket(encode(f), back), DecodeStatus::Ok);
          EXPECT_EQ(back, f);
        }
      }
    }
  }
}

TEST(WirePacket, StatusNames) {
  EXPECT_EQ(toString(DecodeStatus::Ok), "ok");
  EXPECT_EQ(toString(DecodeStatus::BadLength), "bad length");
  EXPECT_EQ(toString(DecodeStatus::BadMagic), "bad magic");
  EXPECT_EQ(toString(DecodeStatus::UnknownVersion), "unknown version");
  EXPECT_EQ(toString(DecodeStatus::BadCrc), "bad crc");
  EXPECT_EQ(toString(DecodeStatus::Malformed), "malformed field");
}

}  // namespace
}  // namespace mien::wire
