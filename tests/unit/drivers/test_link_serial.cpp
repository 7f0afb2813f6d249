// Serial link over a pseudo-terminal pair (openpty): raw mode, COBS frames in
// both directions, and resynchronisation after a megabyte of line noise.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include "link/link_spec.h"
#include "link/packet_link.h"
#include "link/serial.h"
#include "wire/cobs.h"
#include "wire/packet.h"

namespace mien::link {
namespace {

class Pty {
 public:
  Pty() {
    std::array<char, 128> name{};
    ok_ = ::openpty(&master_, &slave_, name.data(), nullptr, nullptr) == 0;
    if (ok_) path_ = name.data();
  }
  ~Pty() {
    if (ok_) {
      ::close(master_);
      ::close(slave_);
    }
  }
  bool ok() const { return ok_; }
  int master() const { return master_; }
  const std::string& slavePath() const { return path_; }

  // Writes everything to the master side (blocking).
  bool writeAll(const std::vector<uint8_t>& bytes) const {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(master_, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      done += std::size_t(n);
    }
    return true;
  }

 private:
  bool ok_ = false;
  int master_ = -1;
  int slave_ = -1;  // kept open so the slave side never hangs up
  std::string path_;
};

AuFrame frame(uint32_t seq) {
  AuFrame f;
  f.deviceId = 3;
  f.sequence = seq;
  f.captureTimeUs = 5'000'000ull + seq * 33'333ull;
  f.flags = frame_flags::kFacePresent | frame_flags::kStatesValid;
  f.states.mouthEmotion = Tristate::Positive;
  f.au[index(Au::LCV)] = fixed::Q1_14(0.5);
  f.au[index(Au::RCV)] = fixed::Q1_14(-0.25 + 0.001 * (seq % 100));
  f.pose.tz = fixed::Q12_3(600.0);
  f.confidence = 250;
  return f;
}

// 0x00, COBS bytes, 0x00: what the serial sender writes.
std::vector<uint8_t> serialFrame(const AuFrame& f) {
  std::array<uint8_t, wire::kPacketSize> p{};
  wire::encodePacket(f, p);
  std::vector<uint8_t> out(1 + wire::cobsEncodedSize(p.size()));
  out[0] = 0;
  out.resize(1 + wire::cobsEncode(p, std::span(out).subspan(1)));
  return out;
}

#define REQUIRE_PTY(pty)                                        \
  if (!(pty).ok()) {                                            \
    GTEST_SKIP() << "openpty failed: " << std::strerror(errno); \
  }

TEST(LinkSerial, MissingDeviceGivesClearError) {
  std::string error;
  EXPECT_FALSE(SerialPort::open("/dev/mien-no-such-tty", 115200, error));
  EXPECT_EQ(error, "serial device /dev/mien-no-such-tty does not exist");
  error.clear();
  LinkSpec spec;
  spec.kind = LinkKind::Serial;
  spec.device = "/dev/mien-no-such-tty";
  EXPECT_FALSE(makePacketReceiver(spec, error));
  EXPECT_EQ(error, "serial device /dev/mien-no-such-tty does not exist");
  error.clear();
  EXPECT_FALSE(makePacketSender(spec, error));
  EXPECT_EQ(error, "serial device /dev/mien-no-such-tty does not exist");
}

TEST(LinkSerial, NotATty) {
  std::string error;
  EXPECT_FALSE(SerialPort::open("/dev/null", 115200, error));
  EXPECT_EQ(error, "serial device /dev/null is not a tty");
}

TEST(LinkSerial, UnsupportedBaud) {
  EXPECT_TRUE(isSupportedBaud(115200));
  EXPECT_TRUE(isSupportedBaud(921600));
  EXPECT_FALSE(isSupportedBaud(12345));
  EXPECT_FALSE(isSupportedBaud(0));
  std::string error;
  EXPECT_FALSE(SerialPort::open("/dev/null", 12345, error));
  EXPECT_NE(error.find("baud rate 12345 is not supported"), std::string::npos) << error;
}

TEST(LinkSerial, OpensPtyInRawMode) {
  Pty pty;
  REQUIRE_PTY(pty);
  std::string error;
  auto port = SerialPort::open(pty.slavePath(), 921600, error);
  ASSERT_TRUE(port) << error;
  termios tio{};
  ASSERT_EQ(::tcgetattr(pty.master(), &tio), 0);  // the pair shares one termios
  EXPECT_EQ(tio.c_lflag & (ICANON | ECHO | ISIG | IEXTEN), 0u);
  EXPECT_EQ(tio.c_iflag & (IXON | ICRNL | INLCR | ISTRIP), 0u);
  EXPECT_EQ(tio.c_oflag & OPOST, 0u);
  EXPECT_EQ(tio.c_cflag & CSIZE, unsigned(CS8));
  // Every byte value passes unchanged, including XON/XOFF, CR, LF and ^C.
  std::vector<uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[i] = uint8_t(i);
  ASSERT_TRUE(pty.writeAll(all));
  std::vector<uint8_t> got;
  std::array<uint8_t, 512> buf{};
  while (got.size() < all.size()) {
    const long n = port->read(buf, 2000);
    ASSERT_GT(n, 0) << port->lastError();
    got.insert(got.end(), buf.begin(), buf.begin() + n);
  }
  EXPECT_EQ(got, all);
  EXPECT_EQ(port->read(buf, 0), 0);  // nothing more: a timeout, not an error
}

TEST(LinkSerial, SenderWritesDelimitedCobsFrames) {
  Pty pty;
  REQUIRE_PTY(pty);
  std::string error;
  auto tx = makePacketSender(
      *parseLinkSpec("serial:" + pty.slavePath() + "@115200", LinkRole::Sender, error), error);
  ASSERT_TRUE(tx) << error;
  for (uint32_t i = 0; i < 20; ++i) ASSERT_TRUE(tx->send(frame(i))) << tx->lastError();

  std::vector<uint8_t> expected;
  for (uint32_t i = 0; i < 20; ++i) {
    const auto f = serialFrame(frame(i));
    expected.insert(expected.end(), f.begin(), f.end());
  }
  std::vector<uint8_t> got;
  std::array<uint8_t, 512> buf{};
  while (got.size() < expected.size()) {
    pollfd p{pty.master(), POLLIN, 0};
    ASSERT_EQ(::poll(&p, 1, 2000), 1);
    const ssize_t n = ::read(pty.master(), buf.data(), buf.size());
    ASSERT_GT(n, 0);
    got.insert(got.end(), buf.begin(), buf.begin() + n);
  }
  EXPECT_EQ(got, expected);
}

TEST(LinkSerial, EveryGoodFrameSurvivesAMegabyteOfNoise) {
  Pty pty;
  REQUIRE_PTY(pty);
  std::string error;
  auto rx = makePacketReceiver(
      *parseLinkSpec("serial:" + pty.slavePath(), LinkRole::Receiver, error), error);
  ASSERT_TRUE(rx) << error;

  constexpr uint32_t kFrames = 200;
  std::mt19937 rng(2024);
  std::vector<uint8_t> stream(1 << 20);
  for (auto& b : stream) b = uint8_t(rng());
  // A stretch of noise with no zero at all, longer than any frame: oversize.
  std::fill(stream.begin() + 1000, stream.begin() + 3000, uint8_t{0x55});
  for (uint32_t i = 0; i < kFrames; ++i) {
    const auto f = serialFrame(frame(i));
    stream.insert(stream.end(), f.begin(), f.end());
    // A little noise between frames too, and a good frame twice (a duplicate).
    if (i % 10 == 9) {
      for (int k = 0; k < 37; ++k) stream.push_back(uint8_t(rng()));
    }
    if (i == 50) stream.insert(stream.end(), f.begin(), f.end());
  }

  bool wrote = false;
  std::thread writer([&] { wrote = pty.writeAll(stream); });
  std::set<uint32_t> seen;
  AuFrame f;
  ReceiveInfo info;
  while (seen.size() < kFrames) {
    const PollStatus st = rx->poll(5000, f, &info);
    if (st != PollStatus::Frame) {
      ADD_FAILURE() << "poll stopped after " << seen.size()
                    << " frames: " << (st == PollStatus::Timeout ? "timeout" : rx->lastError());
      break;
    }
    ASSERT_EQ(f, frame(f.sequence));
    EXPECT_TRUE(seen.insert(f.sequence).second) << "delivered twice: " << f.sequence;
  }
  writer.join();
  EXPECT_TRUE(wrote);
  EXPECT_EQ(seen.size(), kFrames);
  EXPECT_EQ(rx->poll(100, f), PollStatus::Timeout);  // the duplicate was not delivered

  const wire::StreamStats* s = rx->stream(3);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->counters().accepted, kFrames);
  EXPECT_EQ(s->counters().duplicates, 1u);
  EXPECT_EQ(s->counters().lost, 0u);
  EXPECT_EQ(s->missing(), 0u);
  const auto* framing = rx->framingCounters();
  ASSERT_NE(framing, nullptr);
  EXPECT_GT(framing->garbageBytes, 900'000u);
  EXPECT_GE(framing->oversizeFrames, 1u);
  // Noise that happens to form COBS frames fails to decode: counted, not delivered.
  EXPECT_GT(rx->linkCounters().decodeFailureCount(), 0u);
  EXPECT_EQ(rx->linkCounters().received, rx->linkCounters().decodeFailureCount() + kFrames + 1);
}

// A serial device that goes away and comes back at the same path: a symlink
// to one pty, whose master is then closed (the slave hangs up, as an
// unplugged USB adapter does), then pointed at a new pty.
class MovingTty {
 public:
  MovingTty() {
    dir_ = std::filesystem::temp_directory_path() /
           ("mien_serial_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "tty").string();
    plugIn();
  }
  ~MovingTty() { std::filesystem::remove_all(dir_); }
  bool ok() const { return pty_ && pty_->ok(); }
  void unplug() { pty_.reset(); }
  void plugIn() {
    pty_ = std::make_unique<Pty>();
    std::filesystem::remove(path_);
    if (pty_->ok()) std::filesystem::create_symlink(pty_->slavePath(), path_);
  }
  Pty& pty() { return *pty_; }
  const std::string& path() const { return path_; }

 private:
  std::filesystem::path dir_;
  std::string path_;
  std::unique_ptr<Pty> pty_;
};

// Retries `step` every 20 ms until it says done (a bound so that a bug fails
// instead of hanging; no timing is asserted).
template <typename F>
bool within3s(F&& step) {
  for (int i = 0; i < 150; ++i) {
    if (step()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

TEST(LinkSerial, ASenderReopensALostPortWithBackOff) {
  MovingTty tty;
  if (!tty.ok()) GTEST_SKIP() << "openpty failed";
  std::string error;
  auto tx = makePacketSender(
      *parseLinkSpec("serial:" + tty.path() + "@115200", LinkRole::Sender, error), error);
  ASSERT_TRUE(tx) << error;
  ASSERT_TRUE(tx->send(frame(0))) << tx->lastError();
  tty.unplug();
  EXPECT_FALSE(tx->send(frame(1)));
  EXPECT_NE(tx->takeNotice().find("lost"), std::string::npos);
  EXPECT_FALSE(tx->send(frame(2)));  // still gone: refused, not a crash
  tty.plugIn();
  uint32_t seq = 3;
  ASSERT_TRUE(within3s([&] { return tx->send(frame(seq++)); })) << tx->lastError();
  EXPECT_NE(tx->takeNotice().find("reopened"), std::string::npos);
  // The frame reached the new device.
  pollfd p{tty.pty().master(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 2000), 1);
  std::array<uint8_t, 256> buf{};
  EXPECT_GT(::read(tty.pty().master(), buf.data(), buf.size()), 0);
}

TEST(LinkSerial, AReceiverReopensALostPortAndGoesOnReceiving) {
  MovingTty tty;
  if (!tty.ok()) GTEST_SKIP() << "openpty failed";
  std::string error;
  auto rx = makePacketReceiver(
      *parseLinkSpec("serial:" + tty.path() + "@115200", LinkRole::Receiver, error), error);
  ASSERT_TRUE(rx) << error;
  AuFrame got;
  ASSERT_TRUE(tty.pty().writeAll(serialFrame(frame(0))));
  ASSERT_EQ(rx->poll(2000, got), PollStatus::Frame);
  tty.unplug();
  // Lost: polls time out (the host keeps running), and say so once.
  EXPECT_EQ(rx->poll(100, got), PollStatus::Timeout);
  EXPECT_NE(rx->takeNotice().find("lost"), std::string::npos);
  tty.plugIn();
  ASSERT_TRUE(within3s([&] {
    if (!tty.pty().writeAll(serialFrame(frame(7)))) return false;
    return rx->poll(50, got) == PollStatus::Frame;
  }));
  EXPECT_EQ(got.sequence, 7u);
  EXPECT_NE(rx->takeNotice().find("reopened"), std::string::npos);
}

}  // namespace
}  // namespace mien::link
