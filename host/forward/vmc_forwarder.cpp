#include "forward/vmc_forwarder.h"

#include <lo/lo.h>

#include <array>

#include "forward/head_rotation.h"
#include "link/udp.h"
#include "rig/vrm_presets.h"

namespace mien::forward {

// The bundle and pointers to the float arguments that change per frame.
// lo_message_get_argv() points into each message's own data, which liblo
// keeps in host byte order and swaps only when serialising.
struct VmcForwarder::Lo {
  lo_bundle bundle = nullptr;
  float* time = nullptr;
  std::array<float*, 4> headRotation{};
  std::vector<float*> blendValues;  // reserved at start-up
  std::vector<std::size_t> source;  // the value each name carries (swapped by mirror)

  ~Lo() {
    if (bundle) lo_bundle_free_recursive(bundle);
  }
};

namespace {

std::vector<std::string_view> blendNames(BlendNames names) {
  std::vector<std::string_view> out;
  if (names == BlendNames::Arkit) {
    out.assign(rig::kArkitNames.begin(), rig::kArkitNames.end());
  } else {
    for (const rig::VrmPreset& p : rig::kVrmPresets) out.push_back(p.name);
  }
  return out;
}

// For the mirror option: the name's other side ("eyeBlinkLeft" <->
// "eyeBlinkRight", "Blink_L" <-> "Blink_R"), or the name itself.
std::string otherSide(std::string_view name) {
  auto ends = [&](std::string_view tail) {
    return name.size() >= tail.size() && name.substr(name.size() - tail.size()) == tail;
  };
  const std::string stem(name.substr(0, name.size() - (ends("Right") ? 5 : ends("Left") ? 4 : 2)));
  if (ends("Left")) return stem + "Right";
  if (ends("Right")) return stem + "Left";
  if (ends("_L")) return stem + "_R";
  if (ends("_R")) return stem + "_L";
  return std::string(name);
}

// Adds `m` to the bundle; false (and frees it) when liblo refused it.
bool add(lo_bundle b, const char* path, lo_message m) {
  if (!m) return false;
  if (lo_bundle_add_message(b, path, m) != 0) {
    lo_message_free(m);
    return false;
  }
  return true;
}

}  // namespace

VmcForwarder::VmcForwarder(std::unique_ptr<link::UdpSender> udp, std::unique_ptr<Lo> lo,
                           std::string where, const VmcOptions& options)
    : udp_(std::move(udp)), lo_(std::move(lo)), where_(std::move(where)), options_(options) {
  buffer_.resize(lo_bundle_length(lo_->bundle));
}

VmcForwarder::~VmcForwarder() = default;

std::unique_ptr<VmcForwarder> VmcForwarder::open(const std::string& host, uint16_t port,
                                                 const VmcOptions& options, std::string& error) {
  auto udp = link::UdpSender::open(host, port, error);
  if (!udp) return nullptr;
  std::unique_ptr<Lo> lo(new Lo);
  lo->bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  const auto list = blendNames(options.names);
  for (std::string_view name : list) {
    const std::string other = options.mirror ? otherSide(name) : std::string(name);
    std::size_t k = 0;
    while (k < list.size() && list[k] != other) ++k;
    lo->source.push_back(k < list.size() ? k : lo->source.size());
  }
  lo->blendValues.reserve(list.size());
  bool ok = lo->bundle != nullptr;
  auto floats = [&](lo_message m, std::size_t first, std::size_t count, float** out) {
    lo_arg** argv = lo_message_get_argv(m);
    for (std::size_t i = 0; i < count; ++i) out[i] = &argv[first + i]->f;
  };
  if (ok) {
    lo_message m = lo_message_new();
    ok = m && lo_message_add_int32(m, 1) == 0 && add(lo->bundle, "/VMC/Ext/OK", m);
  }
  if (ok) {
    lo_message m = lo_message_new();
    ok = m && lo_message_add_float(m, 0.f) == 0 && add(lo->bundle, "/VMC/Ext/T", m);
    if (ok) floats(m, 0, 1, &lo->time);
  }
  if (ok) {
    lo_message m = lo_message_new();
    ok = m && lo_message_add_string(m, "Head") == 0;
    for (int i = 0; ok && i < 7; ++i) {
      ok = lo_message_add_float(m, i < 3    ? options.headPosition[std::size_t(i)]
                                   : i == 6 ? 1.f
                                            : 0.f) == 0;
    }
    ok = ok && add(lo->bundle, "/VMC/Ext/Bone/Pos", m);
    if (ok) floats(m, 4, 4, lo->headRotation.data());
  }
  for (std::string_view name : list) {
    if (!ok) break;
    lo_message m = lo_message_new();
    const std::string n(name);
    ok = m && lo_message_add_string(m, n.c_str()) == 0 && lo_message_add_float(m, 0.f) == 0 &&
         add(lo->bundle, "/VMC/Ext/Blend/Val", m);
    if (ok) {
      lo->blendValues.push_back(nullptr);
      floats(m, 1, 1, &lo->blendValues.back());
    }
  }
  if (ok) {
    lo_message m = lo_message_new();
    ok = m && add(lo->bundle, "/VMC/Ext/Blend/Apply", m);
  }
  if (!ok) {
    error = "cannot build the VMC bundle (liblo)";
    return nullptr;
  }
  const std::string where = host + ":" + std::to_string(port);
  return std::unique_ptr<VmcForwarder>(
      new VmcForwarder(std::move(udp), std::move(lo), where, options));
}

std::string VmcForwarder::describe() const {
  return std::string("vmc:") + where_ +
         (options_.names == BlendNames::Arkit ? " (ARKit 52" : " (VRM") +
         (options_.mirror ? ", mirrored)" : ")");
}

bool VmcForwarder::send(const RiggedFrame& in) {
  if (!started_) {
    firstCaptureUs_ = in.frame.captureTimeUs;
    started_ = true;
  }
  *lo_->time = float(double(in.frame.captureTimeUs - firstCaptureUs_) * 1e-6);
  const Quaternion q = poseQuaternion(in.frame.pose);
  // Mirrored: M*R*M with M = diag(-1, 1, 1), which keeps the nod and
  // reverses the turn and the tilt: (x, -y, -z, w).
  const float s = options_.mirror ? -1.f : 1.f;
  *lo_->headRotation[0] = q.x;
  *lo_->headRotation[1] = s * q.y;
  *lo_->headRotation[2] = s * q.z;
  *lo_->headRotation[3] = q.w;
  if (options_.names == BlendNames::Arkit) {
    for (std::size_t i = 0; i < rig::kArkitCount; ++i) {
      *lo_->blendValues[i] = in.arkit[lo_->source[i]];
    }
  } else {
    const rig::VrmWeights w = rig::vrmWeights(in.targets);
    for (std::size_t i = 0; i < rig::kVrmPresetCount; ++i) *lo_->blendValues[i] = w[lo_->source[i]];
  }
  std::size_t size = buffer_.size();
  if (!lo_bundle_serialise(lo_->bundle, buffer_.data(), &size) || size != buffer_.size()) {
    error_ = "cannot serialise the VMC bundle";
    return false;
  }
  if (!udp_->send(buffer_)) {
    error_ = udp_->lastError();
    return false;
  }
  ++sent_;
  return true;
}

}  // namespace mien::forward
