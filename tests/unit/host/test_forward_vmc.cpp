// The VMC forwarder on real UDP on loopback, its bundles read back by a
// small OSC parser written here from the OSC 1.0 spec (big-endian, 4-byte
// padded strings, "#bundle" with a time tag and size-prefixed elements).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "forward/head_rotation.h"
#include "forward/vmc_forwarder.h"
#include "link/udp.h"
#include "rig/arkit_map.h"
#include "rig/vrm_presets.h"

namespace {

using namespace mien;
using namespace mien::forward;

struct OscMessage {
  std::string address, types;
  std::vector<float> floats;
  std::vector<int32_t> ints;
  std::vector<std::string> strings;
};

uint32_t be32(const uint8_t* p) {
  return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3];
}
std::string oscString(const uint8_t* p, std::size_t& at, std::size_t end) {
  std::string s;
  while (at < end && p[at]) s += char(p[at++]);
  at = (at + 4) & ~std::size_t(3);
  return s;
}

std::vector<OscMessage> parseBundle(const std::vector<uint8_t>& b) {
  std::vector<OscMessage> out;
  EXPECT_GE(b.size(), 16u);
  EXPECT_EQ(std::memcmp(b.data(), "#bundle\0", 8), 0);
  EXPECT_EQ(be32(&b[8]), 0u);  // time tag 1: "immediately"
  EXPECT_EQ(be32(&b[12]), 1u);
  std::size_t at = 16;
  while (at + 4 <= b.size()) {
    const std::size_t size = be32(&b[at]);
    at += 4;
    const std::size_t end = at + size;
    EXPECT_LE(end, b.size());
    OscMessage m;
    std::size_t p = at;
    m.address = oscString(b.data(), p, end);
    m.types = oscString(b.data(), p, end);
    for (char t : m.types.substr(1)) {
      if (t == 'f') {
        const uint32_t v = be32(&b[p]);
        float f;
        std::memcpy(&f, &v, 4);
        m.floats.push_back(f);
        p += 4;
      } else if (t == 'i') {
        m.ints.push_back(int32_t(be32(&b[p])));
        p += 4;
      } else if (t == 's') {
        m.strings.push_back(oscString(b.data(), p, end));
      }
    }
    EXPECT_EQ(p, end) << m.address;
    out.push_back(m);
    at = end;
  }
  return out;
}

struct Loop {
  std::unique_ptr<link::UdpReceiver> rx;
  std::unique_ptr<VmcForwarder> tx;
  Loop(BlendNames names, bool mirror = false) {
    std::string error;
    rx = link::UdpReceiver::open("127.0.0.1", 0, error);
    VmcOptions o;
    o.names = names;
    o.mirror = mirror;
    tx = VmcForwarder::open("127.0.0.1", rx->port(), o, error);
  }
  std::vector<OscMessage> roundTrip(const AuFrame& f, const rig::ArkitMap& map) {
    const rig::TargetWeights t = rig::targetWeights(rig::auValues(f));
    const rig::ArkitWeights a = map.apply(t);
    EXPECT_TRUE(tx->send({f, t, a}));
    std::vector<uint8_t> buf(8192);
    std::size_t n = 0;
    EXPECT_EQ(rx->receive(buf, 1000, n), link::ReceiveStatus::Data);
    buf.resize(n);
    EXPECT_EQ(buf, tx->lastBundle());
    return parseBundle(buf);
  }
};

const rig::ArkitMap& arkitMap() {
  static const rig::ArkitMap m = rig::ArkitMap::load(MIEN_SOURCE_DIR "/config/rig/arkit.txt");
  return m;
}

AuFrame smiling() {
  AuFrame f;
  f.flags = frame_flags::kFacePresent;
  f.captureTimeUs = 5'000'000;
  f[Au::LCV] = fixed::Q1_14(0.5);
  f[Au::RCV] = fixed::Q1_14(0.75);
  f[Au::LEC] = fixed::Q1_14(1.0);
  f[Au::CJV] = fixed::Q1_14(0.25);
  f.pose.ry = fixed::Q2_13(0.25);
  return f;
}

TEST(VmcForwarder, ArkitBundleHasEveryNameThenApply) {
  Loop loop(BlendNames::Arkit);
  ASSERT_TRUE(loop.tx);
  const auto msgs = loop.roundTrip(smiling(), arkitMap());
  ASSERT_EQ(msgs.size(), 3u + rig::kArkitCount + 1u);
  EXPECT_EQ(msgs[0].address, "/VMC/Ext/OK");
  EXPECT_EQ(msgs[0].types, ",i");
  EXPECT_EQ(msgs[0].ints, std::vector<int32_t>{1});
  EXPECT_EQ(msgs[1].address, "/VMC/Ext/T");
  EXPECT_EQ(msgs[1].floats, std::vector<float>{0.f});  // first frame
  EXPECT_EQ(msgs[2].address, "/VMC/Ext/Bone/Pos");
  EXPECT_EQ(msgs[2].types, ",sfffffff");
  EXPECT_EQ(msgs[2].strings, std::vector<std::string>{"Head"});
  // The head's rest position under its parent: the default's 6 cm up.
  EXPECT_EQ(msgs[2].floats[0], 0.f);
  EXPECT_FLOAT_EQ(msgs[2].floats[1], 0.06f);
  EXPECT_EQ(msgs[2].floats[2], 0.f);
  // Yaw 0.25 rad about y: (0, sin 0.125, 0, cos 0.125).
  const float ry = fixed::Q2_13(0.25).toFloat();
  EXPECT_NEAR(msgs[2].floats[4], std::sin(ry / 2), 1e-6);
  EXPECT_NEAR(msgs[2].floats[6], std::cos(ry / 2), 1e-6);
  EXPECT_EQ(msgs[2].floats[3], 0.f);
  EXPECT_EQ(msgs[2].floats[5], 0.f);
  for (std::size_t i = 0; i < rig::kArkitCount; ++i) {
    const OscMessage& m = msgs[3 + i];
    EXPECT_EQ(m.address, "/VMC/Ext/Blend/Val");
    EXPECT_EQ(m.types, ",sf");
    EXPECT_EQ(m.strings[0], rig::kArkitNames[i]);
  }
  auto value = [&](std::string_view name) { return msgs[3 + *rig::arkitIndex(name)].floats[0]; };
  EXPECT_FLOAT_EQ(value("mouthSmileLeft"), 0.5f);
  EXPECT_FLOAT_EQ(value("mouthSmileRight"), 0.75f);
  EXPECT_FLOAT_EQ(value("eyeBlinkLeft"), 1.f);
  EXPECT_FLOAT_EQ(value("eyeBlinkRight"), 0.f);
  EXPECT_FLOAT_EQ(value("jawOpen"), 0.25f);
  EXPECT_FLOAT_EQ(value("cheekSquintLeft"), 0.25f);
  EXPECT_EQ(msgs.back().address, "/VMC/Ext/Blend/Apply");
  EXPECT_EQ(msgs.back().types, ",");
}

TEST(VmcForwarder, ValuesChangeFromFrameToFrame) {
  Loop loop(BlendNames::Arkit);
  AuFrame f = smiling();
  loop.roundTrip(f, arkitMap());
  f[Au::CJV] = fixed::Q1_14(0.75);
  f.captureTimeUs += 500'000;
  const auto msgs = loop.roundTrip(f, arkitMap());
  EXPECT_FLOAT_EQ(msgs[1].floats[0], 0.5f);
  EXPECT_FLOAT_EQ(msgs[3 + *rig::arkitIndex("jawOpen")].floats[0], 0.75f);
  EXPECT_EQ(loop.tx->sent(), 2u);
}

TEST(VmcForwarder, VrmPresetsInOrder) {
  Loop loop(BlendNames::Vrm);
  const auto msgs = loop.roundTrip(smiling(), arkitMap());
  ASSERT_EQ(msgs.size(), 3u + rig::kVrmPresetCount + 1u);
  const char* names[] = {"Blink_L", "Blink_R", "Joy", "Angry", "Sorrow", "Fun",
                         "A",       "I",       "U",   "E",     "O"};
  std::vector<float> v;
  for (std::size_t i = 0; i < rig::kVrmPresetCount; ++i) {
    EXPECT_EQ(msgs[3 + i].strings[0], names[i]);
    v.push_back(msgs[3 + i].floats[0]);
  }
  EXPECT_FLOAT_EQ(v[0], 1.f);                    // Blink_L: the left eye is closed
  EXPECT_FLOAT_EQ(v[1], 0.f);                    // Blink_R
  EXPECT_FLOAT_EQ(v[2], 0.5f * (0.5f + 0.75f));  // Joy: mean smile
  EXPECT_FLOAT_EQ(v[6], 0.25f);                  // A: jaw drop
  EXPECT_FLOAT_EQ(v[10], 0.125f);                // O: half the jaw drop, no pucker
}

TEST(VmcForwarder, MirrorReversesTheTurnAndTiltAndSwapsTheSides) {
  Loop plain(BlendNames::Arkit), mirror(BlendNames::Arkit, true);
  AuFrame f = smiling();
  f.pose.rx = fixed::Q2_13(0.2);
  f.pose.rz = fixed::Q2_13(-0.1);
  const auto a = plain.roundTrip(f, arkitMap()), b = mirror.roundTrip(f, arkitMap());
  // (x, y, z, w) -> (x, -y, -z, w): the nod kept, the turn and tilt reversed.
  EXPECT_FLOAT_EQ(b[2].floats[3], a[2].floats[3]);
  EXPECT_FLOAT_EQ(b[2].floats[4], -a[2].floats[4]);
  EXPECT_FLOAT_EQ(b[2].floats[5], -a[2].floats[5]);
  EXPECT_FLOAT_EQ(b[2].floats[6], a[2].floats[6]);
  auto value = [&](const std::vector<OscMessage>& m, std::string_view name) {
    return m[3 + *rig::arkitIndex(name)].floats[0];
  };
  // The left eye is closed: the mirror closes the avatar's right one.
  EXPECT_FLOAT_EQ(value(b, "eyeBlinkRight"), 1.f);
  EXPECT_FLOAT_EQ(value(b, "eyeBlinkLeft"), 0.f);
  EXPECT_FLOAT_EQ(value(b, "mouthSmileLeft"), value(a, "mouthSmileRight"));
  EXPECT_FLOAT_EQ(value(b, "jawOpen"), value(a, "jawOpen"));
  EXPECT_EQ(mirror.tx->describe().find("mirrored") != std::string::npos, true);

  Loop vrm(BlendNames::Vrm, true);
  const auto v = vrm.roundTrip(f, arkitMap());
  EXPECT_EQ(v[3].strings[0], "Blink_L");
  EXPECT_FLOAT_EQ(v[3].floats[0], 0.f);
  EXPECT_FLOAT_EQ(v[4].floats[0], 1.f);  // Blink_R carries the left eye
}

TEST(HeadRotation, QuaternionMatchesTheMatrix) {
  const double angles[][3] = {{0.1, -0.2, 0.3}, {-0.5, 0.7, -1.2}, {1.0, 0.0, 0.0}};
  for (const auto& a : angles) {
    const Quaternion q = poseQuaternion(a[0], a[1], a[2]);
    const auto m = poseMatrix(a[0], a[1], a[2]);
    const double x = q.x, y = q.y, z = q.z, w = q.w;
    const double fromQ[9] = {
        1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
        2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
        2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(fromQ[i], m[i], 1e-6) << i;
  }
}

}  // namespace
