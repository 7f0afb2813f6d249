// Authenticated packets (link/packet_auth.h): the test vectors of
// docs/wire-protocol.md (from tools/wire_vectors.py, Python's hmac, not
// libsodium), the receiver's causes for dropping a packet (bad tag, replay,
// sessions), key files, and keyed links over UDP and a pty.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "link/link_spec.h"
#include "link/packet_auth.h"
#include "link/packet_link.h"
#include "link/udp.h"
#include "wire/packet.h"

namespace mien::link {
namespace {

namespace fs = std::filesystem;

PacketKey vectorKey() {
  PacketKey key;
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = uint8_t(i);
  return key;
}

constexpr uint64_t kVectorSession = 0x0123456789ABCDEFull;

std::vector<uint8_t> hex(const std::string& text) {
  std::vector<uint8_t> out;
  for (std::size_t i = 0; i + 1 < text.size();) {
    if (text[i] == ' ' || text[i] == '\n') {
      ++i;
      continue;
    }
    out.push_back(uint8_t(std::stoi(text.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

// The `expressive` vector of docs/wire-protocol.md, plain and authenticated.
const std::vector<uint8_t> kExpressive =
    hex("6d 69 01 07 02 01 40 e2 01 00 40 4a e7 cf 8b 01 00 00 b7 02 "
        "00 e0 00 10 00 40 00 30 00 40 00 20 00 c0 00 08 33 13 00 f0 "
        "00 d0 cd fc 00 10 00 f8 9c ff 1a 00 c0 12 c8 00 95 d6 3f cc");
const std::vector<uint8_t> kExpressiveAuth =
    hex("6d 69 01 07 02 01 40 e2 01 00 40 4a e7 cf 8b 01 00 00 b7 02 "
        "00 e0 00 10 00 40 00 30 00 40 00 20 00 c0 00 08 33 13 00 f0 "
        "00 d0 cd fc 00 10 00 f8 9c ff 1a 00 c0 12 c8 00 95 d6 3f cc "
        "ef cd ab 89 67 45 23 01 63 53 90 bd 64 80 3b 36 5a 8c d2 b0 "
        "96 36 02 1b");
const std::vector<uint8_t> kNeutralAuth =
    hex("6d 69 01 00 01 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 "
        "00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 "
        "00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 7d 1b e6 af "
        "ef cd ab 89 67 45 23 01 0b 1b 9a 83 e6 a2 a5 3e 38 99 4b b0 "
        "fd c6 df a1");

AuFrame frame(uint16_t device, uint32_t seq) {
  AuFrame f;
  f.deviceId = device;
  f.sequence = seq;
  f.captureTimeUs = 1'000'000ull + seq * 33'333ull;
  f.flags = frame_flags::kFacePresent;
  f.confidence = uint8_t(seq);
  return f;
}

std::array<uint8_t, kAuthPacketSize> sealed(const AuFrame& f, uint64_t session,
                                            const PacketKey& key = vectorKey()) {
  std::array<uint8_t, wire::kPacketSize> plain{};
  wire::encodePacket(f, plain);
  std::array<uint8_t, kAuthPacketSize> out{};
  PacketSealer(key, session).seal(plain, out);
  return out;
}

TEST(LinkAuth, SealsTheDocumentedVectors) {
  ASSERT_EQ(kExpressive.size(), wire::kPacketSize);
  ASSERT_EQ(kExpressiveAuth.size(), kAuthPacketSize);
  std::array<uint8_t, wire::kPacketSize> plain{};
  std::copy(kExpressive.begin(), kExpressive.end(), plain.begin());
  std::array<uint8_t, kAuthPacketSize> out{};
  PacketSealer(vectorKey(), kVectorSession).seal(plain, out);
  EXPECT_EQ(std::vector<uint8_t>(out.begin(), out.end()), kExpressiveAuth);

  PacketOpener opener(vectorKey());
  std::span<const uint8_t> packet;
  ASSERT_EQ(opener.open(kNeutralAuth, 0, packet), AuthStatus::Ok);
  ASSERT_EQ(opener.open(kExpressiveAuth, 0, packet), AuthStatus::Ok);  // another device
  EXPECT_EQ(std::vector<uint8_t>(packet.begin(), packet.end()), kExpressive);
  AuFrame f;
  EXPECT_EQ(wire::decodePacket(packet, f), wire::DecodeStatus::Ok);
  EXPECT_EQ(f.deviceId, 258);
  EXPECT_EQ(opener.counters().sessions, 2u);
}

TEST(LinkAuth, EveryFlippedBitAndAnotherKeyFailTheTag) {
  PacketKey other = vectorKey();
  other.bytes[31] ^= 1;
  for (std::size_t byte = 0; byte < kAuthPacketSize; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      auto bad = kExpressiveAuth;
      bad[byte] ^= uint8_t(1 << bit);
      PacketOpener opener(vectorKey());
      std::span<const uint8_t> packet;
      ASSERT_EQ(opener.open(bad, 0, packet), AuthStatus::BadTag) << byte << ":" << bit;
    }
  }
  PacketOpener opener(other);
  std::span<const uint8_t> packet;
  EXPECT_EQ(opener.open(kExpressiveAuth, 0, packet), AuthStatus::BadTag);
  // A plain packet, a cut one and a longer one have no tag.
  EXPECT_EQ(opener.open(kExpressive, 0, packet), AuthStatus::NoTag);
  EXPECT_EQ(opener.open(std::span(kExpressiveAuth).first(83), 0, packet), AuthStatus::NoTag);
  std::vector<uint8_t> longer = kExpressiveAuth;
  longer.push_back(0);
  EXPECT_EQ(opener.open(longer, 0, packet), AuthStatus::NoTag);
  EXPECT_EQ(opener.counters().byStatus[std::size_t(AuthStatus::BadTag)], 1u);
  EXPECT_EQ(opener.counters().byStatus[std::size_t(AuthStatus::NoTag)], 3u);
  EXPECT_EQ(opener.counters().dropped(), 4u);
  EXPECT_EQ(opener.counters().sessions, 0u);
}

TEST(LinkAuth, ReplaysWithinASessionAreDropped) {
  PacketOpener opener(vectorKey());
  std::span<const uint8_t> p;
  auto open = [&](uint32_t seq, int64_t t = 0) {
    const auto bytes = sealed(frame(7, seq), 1);
    return opener.open(bytes, t, p);
  };
  EXPECT_EQ(open(100), AuthStatus::Ok);  // the first packet of a session: any sequence
  EXPECT_EQ(open(100), AuthStatus::Replayed);
  EXPECT_EQ(open(103), AuthStatus::Ok);
  EXPECT_EQ(open(101), AuthStatus::Ok);  // late, inside the window
  EXPECT_EQ(open(101), AuthStatus::Replayed);
  EXPECT_EQ(open(102), AuthStatus::Ok);
  EXPECT_EQ(open(103), AuthStatus::Replayed);
  EXPECT_EQ(open(103 + 64), AuthStatus::Ok);   // a jump of exactly the window
  EXPECT_EQ(open(103), AuthStatus::Replayed);  // 64 behind: its bit is still there
  EXPECT_EQ(open(104), AuthStatus::Ok);        // 63 behind, never seen
  EXPECT_EQ(open(102), AuthStatus::Replayed);  // 65 behind: too old to tell
  EXPECT_EQ(open(1000), AuthStatus::Ok);       // a long gap forgets the window
  EXPECT_EQ(open(999), AuthStatus::Ok);
  EXPECT_EQ(open(1000 - 65), AuthStatus::Replayed);
  // Sequence numbers wrap within a session.
  PacketOpener wrap(vectorKey());
  const auto a = sealed(frame(7, 0xFFFFFFFFu), 2), b = sealed(frame(7, 0), 2);
  EXPECT_EQ(wrap.open(a, 0, p), AuthStatus::Ok);
  EXPECT_EQ(wrap.open(b, 0, p), AuthStatus::Ok);
  EXPECT_EQ(wrap.open(a, 0, p), AuthStatus::Replayed);
  EXPECT_EQ(opener.counters().byStatus[std::size_t(AuthStatus::Replayed)], 6u);
}

TEST(LinkAuth, ARestartedDeviceIsAcceptedAndItsOldSessionIsNot) {
  PacketOpener::Options options;
  options.sessionQuietUs = 500'000;
  options.retiredSessions = 2;
  PacketOpener opener(vectorKey(), options);
  std::span<const uint8_t> p;
  auto open = [&](uint64_t session, uint32_t seq, int64_t t) {
    const auto bytes = sealed(frame(3, seq), session);
    return opener.open(bytes, t, p);
  };
  EXPECT_EQ(open(10, 500, 0), AuthStatus::Ok);
  EXPECT_EQ(open(10, 501, 33'000), AuthStatus::Ok);
  // Another session while session 10 is live: someone else has the key, or
  // the same device id twice. Refused.
  EXPECT_EQ(open(11, 0, 100'000), AuthStatus::SessionBusy);
  EXPECT_EQ(open(10, 502, 400'000), AuthStatus::Ok);
  EXPECT_EQ(open(11, 1, 899'999), AuthStatus::SessionBusy);
  // Session 10 silent for 0.5 s: a restarted device, sequence from 0.
  EXPECT_EQ(open(11, 0, 900'000), AuthStatus::Ok);
  EXPECT_EQ(open(11, 1, 933'000), AuthStatus::Ok);
  // Session 10's packets again, however long after: a replay of a retired session.
  EXPECT_EQ(open(10, 503, 5'000'000), AuthStatus::RetiredSession);
  EXPECT_EQ(open(12, 0, 5'000'000), AuthStatus::Ok);
  EXPECT_EQ(open(13, 0, 6'000'000), AuthStatus::Ok);
  // Two retired sessions remembered: 11 and 12; 10 has been forgotten.
  EXPECT_EQ(open(11, 2, 7'000'000), AuthStatus::RetiredSession);
  EXPECT_EQ(open(12, 1, 7'000'000), AuthStatus::RetiredSession);
  EXPECT_EQ(open(10, 504, 8'000'000), AuthStatus::Ok);
  // Devices are independent.
  const auto other = sealed(frame(4, 0), 10);
  EXPECT_EQ(opener.open(other, 8'000'000, p), AuthStatus::Ok);
  const AuthCounters& c = opener.counters();
  EXPECT_EQ(c.byStatus[std::size_t(AuthStatus::SessionBusy)], 2u);
  EXPECT_EQ(c.byStatus[std::size_t(AuthStatus::RetiredSession)], 3u);
  EXPECT_EQ(c.sessions, 6u);
}

// A key file in a fresh folder.
class KeyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mien_key_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text, mode_t mode) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    ::chmod(path.c_str(), mode);
    return path;
  }
  fs::path dir_;
};

TEST_F(KeyFile, LoadsSixtyFourHexDigits) {
  const std::string digits = "000102030405060708090a0b0c0d0e0f101112131415161718191A1B1C1D1E1F";
  PacketKey key;
  std::string error;
  ASSERT_TRUE(loadPacketKey(write("k", digits + "\n", 0600), key, error)) << error;
  EXPECT_EQ(key.bytes, vectorKey().bytes);
  ASSERT_TRUE(loadPacketKey(write("k2", digits, 0400), key, error)) << error;
  EXPECT_EQ(key.bytes, vectorKey().bytes);
}

TEST_F(KeyFile, RefusesFilesOthersCanReadAndMalformedKeys) {
  const std::string digits(64, 'a');
  PacketKey key;
  std::string error;
  const std::string open = write("open", digits, 0644);
  EXPECT_FALSE(loadPacketKey(open, key, error));
  EXPECT_EQ(error, "key file " + open + " is open to others (mode 0644): chmod 600 " + open);
  EXPECT_FALSE(loadPacketKey(write("group", digits, 0640), key, error));
  EXPECT_NE(error.find("mode 0640"), std::string::npos) << error;
  const std::string shortKey = write("short", digits.substr(0, 40), 0600);
  EXPECT_FALSE(loadPacketKey(shortKey, key, error));
  EXPECT_EQ(error,
            "key file " + shortKey + ": expected 64 hex digits (a 32-byte key), got 40 bytes");
  EXPECT_FALSE(loadPacketKey(write("long", digits + digits, 0600), key, error));
  EXPECT_NE(error.find("got more"), std::string::npos) << error;
  const std::string notHex = write("nothex", digits.substr(0, 9) + "g" + digits.substr(10), 0600);
  EXPECT_FALSE(loadPacketKey(notHex, key, error));
  EXPECT_EQ(error, "key file " + notHex + ": not a hex digit at byte 9");
  EXPECT_FALSE(loadPacketKey((dir_ / "absent").string(), key, error));
  EXPECT_NE(error.find("No such file"), std::string::npos) << error;
  fs::create_directory(dir_ / "adir");
  EXPECT_FALSE(loadPacketKey((dir_ / "adir").string(), key, error));
  EXPECT_NE(error.find("not a regular file"), std::string::npos) << error;
}

TEST_F(KeyFile, ANewKeyIsPrivateRandomAndNeverOverwrites) {
  const std::string a = (dir_ / "a.key").string(), b = (dir_ / "b.key").string();
  std::string error;
  ASSERT_TRUE(writeNewPacketKey(a, error)) << error;
  ASSERT_TRUE(writeNewPacketKey(b, error)) << error;
  struct stat st {};
  ASSERT_EQ(::stat(a.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  PacketKey ka, kb;
  ASSERT_TRUE(loadPacketKey(a, ka, error)) << error;
  ASSERT_TRUE(loadPacketKey(b, kb, error)) << error;
  EXPECT_NE(ka.bytes, kb.bytes);
  EXPECT_FALSE(writeNewPacketKey(a, error));
  EXPECT_NE(error.find("File exists"), std::string::npos) << error;
  PacketKey again;
  ASSERT_TRUE(loadPacketKey(a, again, error));
  EXPECT_EQ(again.bytes, ka.bytes);
}

LinkSpec spec(const std::string& text, LinkRole role) {
  std::string error;
  auto s = parseLinkSpec(text, role, error);
  EXPECT_TRUE(s) << error;
  return s.value_or(LinkSpec{});
}

TEST(LinkAuthUdp, KeyedLinksDeliverAndDropByCause) {
  const PacketKey key = vectorKey();
  PacketKey other = key;
  other.bytes[0] ^= 0x80;
  std::string error;
  auto rx = makePacketReceiver(spec("udp:127.0.0.1:0", LinkRole::Receiver), error, &key);
  ASSERT_TRUE(rx) << error;
  const std::string to = "udp:127.0.0.1:" + std::to_string(rx->port());
  auto keyed = makePacketSender(spec(to, LinkRole::Sender), error, &key);
  auto plain = makePacketSender(spec(to, LinkRole::Sender), error);
  auto wrong = makePacketSender(spec(to, LinkRole::Sender), error, &other);
  auto raw = UdpSender::open("127.0.0.1", rx->port(), error);
  ASSERT_TRUE(keyed && plain && wrong && raw) << error;

  ASSERT_TRUE(keyed->send(frame(5, 1)));
  ASSERT_TRUE(plain->send(frame(5, 2)));  // no tag
  ASSERT_TRUE(wrong->send(frame(5, 3)));  // bad tag
  const auto replay = sealed(frame(5, 9), 77, key);
  ASSERT_TRUE(keyed->send(frame(5, 4)));
  ASSERT_TRUE(raw->send(replay));  // a second live session of device 5
  ASSERT_TRUE(keyed->send(frame(5, 5)));

  std::vector<AuFrame> got;
  AuFrame f;
  while (rx->poll(300, f) == PollStatus::Frame) got.push_back(f);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], frame(5, 1));
  EXPECT_EQ(got[1], frame(5, 4));
  EXPECT_EQ(got[2], frame(5, 5));
  const AuthCounters* c = rx->authCounters();
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->byStatus[std::size_t(AuthStatus::NoTag)], 1u);
  EXPECT_EQ(c->byStatus[std::size_t(AuthStatus::BadTag)], 1u);
  EXPECT_EQ(c->byStatus[std::size_t(AuthStatus::SessionBusy)], 1u);
  EXPECT_EQ(c->sessions, 1u);
  EXPECT_EQ(rx->linkCounters().received, 6u);
  EXPECT_EQ(rx->linkCounters().decodeFailureCount(), 0u);
}

TEST(LinkAuthUdp, AHostWithoutAKeySaysWhyKeyedPacketsFail) {
  const PacketKey key = vectorKey();
  std::string error;
  auto rx = makePacketReceiver(spec("udp:127.0.0.1:0", LinkRole::Receiver), error);
  ASSERT_TRUE(rx) << error;
  auto keyed = makePacketSender(
      spec("udp:127.0.0.1:" + std::to_string(rx->port()), LinkRole::Sender), error, &key);
  ASSERT_TRUE(keyed) << error;
  for (uint32_t i = 0; i < 3; ++i) ASSERT_TRUE(keyed->send(frame(1, i)));
  AuFrame f;
  EXPECT_EQ(rx->poll(300, f), PollStatus::Timeout);
  EXPECT_EQ(rx->authCounters(), nullptr);
  EXPECT_EQ(rx->linkCounters().failures(wire::DecodeStatus::BadLength), 3u);
  EXPECT_EQ(rx->keyedPacketsWithoutKey(), 3u);
}

TEST(LinkAuthSerial, KeyedFramesCrossAPty) {
  int master = -1, slave = -1;
  std::array<char, 128> name{};
  if (::openpty(&master, &slave, name.data(), nullptr, nullptr) != 0) {
    GTEST_SKIP() << "no pseudo-terminal available";
  }
  const PacketKey key = vectorKey();
  const std::string path = std::string("serial:") + name.data();
  std::string error;
  auto tx = makePacketSender(spec(path, LinkRole::Sender), error, &key);
  ASSERT_TRUE(tx) << error;
  for (uint32_t i = 0; i < 10; ++i) ASSERT_TRUE(tx->send(frame(2, i))) << tx->lastError();
  // What the sender wrote comes out of the master: 0x00, COBS(84 bytes), 0x00.
  std::vector<uint8_t> bytes;
  std::array<uint8_t, 512> buf{};
  const std::size_t expected = 10 * (1 + wire::cobsEncodedSize(kAuthPacketSize));
  while (bytes.size() < expected) {
    pollfd p{master, POLLIN, 0};
    ASSERT_EQ(::poll(&p, 1, 2000), 1);
    const ssize_t n = ::read(master, buf.data(), buf.size());
    ASSERT_GT(n, 0);
    bytes.insert(bytes.end(), buf.begin(), buf.begin() + n);
  }
  EXPECT_EQ(bytes.size(), expected);
  tx.reset();
  // Written back into the master, they reach a keyed receiver on the slave.
  auto rx = makePacketReceiver(spec(path, LinkRole::Receiver), error, &key);
  ASSERT_TRUE(rx) << error;
  ASSERT_EQ(::write(master, bytes.data(), bytes.size()), ssize_t(bytes.size()));
  std::vector<AuFrame> got;
  AuFrame f;
  while (got.size() < 10 && rx->poll(2000, f) == PollStatus::Frame) got.push_back(f);
  ASSERT_EQ(got.size(), 10u);
  for (uint32_t i = 0; i < 10; ++i) EXPECT_EQ(got[i], frame(2, i));
  EXPECT_EQ(rx->authCounters()->dropped(), 0u);
  ::close(master);
  ::close(slave);
}

}  // namespace
}  // namespace mien::link
