// The emulated camera: the script's timeline drawn by mien::render, then
// optics (blur) and sensor noise, then grey.

#include "camera/synth_source.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "config/data_dir.h"
#include "render/gl_context.h"
#include "render/puppet.h"
#include "render/renderer.h"
#include "rig/rig.h"

namespace mien {

// Called by openFrameSource for "synth:BODY".
namespace synth {

namespace {

// The renderer clears to this where an image background is wanted: llvmpipe
// does no multisampling, so every pixel is either exactly this or the face.
constexpr float kKeyColour[3] = {1.f, 0.f, 1.f};

// BT.601 luma in Q14, as OpenCV's RGB2GRAY computes it.
inline uint8_t luma(const uint8_t* p) {
  return uint8_t((4899 * p[0] + 9617 * p[1] + 1868 * p[2] + 8192) >> 14);
}

// " asym_smile brow_frown ...": the bundled scripts, for messages.
std::string bundledNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(defaultScriptDir(), ec)) {
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  std::string out;
  for (const auto& n : names) out += " " + n;
  return out;
}

}  // namespace

struct SynthSource::Gpu {
  std::unique_ptr<render::GlContext> context;
  std::unique_ptr<render::Puppet> puppet;
  std::unique_ptr<render::Renderer> renderer;
  render::DrawParams params;
};

std::string defaultScriptDir() {
  return config::dataDir() + "/scripts";
}

SynthSource::SynthSource(Script script) : script_(std::move(script)) {}
SynthSource::~SynthSource() = default;

std::unique_ptr<SynthSource> SynthSource::open(const std::string& script, std::string& error,
                                               const std::string& avatarPath) {
  if (script.find('?') != std::string::npos) {
    error = "synth camera takes no options ('" + script + "'): put them in the script";
    return nullptr;
  }
  const std::string path = resolveScriptPath(script, defaultScriptDir());
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    error = "synth camera: no script '" + script + "' (a file, or one of:" + bundledNames() + ")";
    return nullptr;
  }
  try {
    return open(loadScript(path), error, avatarPath);
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
}

std::unique_ptr<SynthSource> SynthSource::open(Script script, std::string& error,
                                               const std::string& avatarPath) {
  auto s = std::unique_ptr<SynthSource>(new SynthSource(std::move(script)));
  const Script& sc = s->script_;
  const int w = sc.width, h = sc.height;
  const std::size_t pixels = std::size_t(w) * std::size_t(h);
  s->gpu_ = std::make_unique<Gpu>();
  Gpu& g = *s->gpu_;
  const std::string avatar =
      avatarPath.empty() ? (config::dataDir() + "/avatars/human.glb") : avatarPath;
  try {
    g.puppet = std::make_unique<render::Puppet>(render::Puppet::load(avatar));
    g.context = render::createOffscreenContext(w, h, error);
    if (!g.context) {
      error = "synth camera: " + error;
      return nullptr;
    }
    g.renderer = std::make_unique<render::Renderer>(*g.context, g.puppet->avatar());
  } catch (const std::exception& e) {
    error = std::string("synth camera: ") + e.what();
    return nullptr;
  }
  if (!sc.backgroundImage.empty()) {
    std::error_code ec;
    const cv::Mat img = std::filesystem::is_regular_file(sc.backgroundImage, ec)
                            ? cv::imread(sc.backgroundImage, cv::IMREAD_COLOR)
                            : cv::Mat();
    if (img.empty()) {
      error = sc.origin + ": background: cannot read the image " + sc.backgroundImage;
      return nullptr;
    }
    cv::Mat scaled(h, w, CV_8UC3);
    cv::resize(img, scaled, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    s->backgroundRgb_.resize(pixels * 3);
    cv::Mat rgb(h, w, CV_8UC3, s->backgroundRgb_.data());
    cv::cvtColor(scaled, rgb, cv::COLOR_BGR2RGB);
    g.params.background = {kKeyColour[0], kKeyColour[1], kKeyColour[2]};
  } else {
    g.params.background = glm::vec3(sc.background[0], sc.background[1], sc.background[2]) / 255.f;
  }
  s->rgb_.resize(pixels * 3);
  s->grey_.resize(pixels);
  if (sc.blur > 0) {
    const int r = std::max(1, int(std::ceil(3 * sc.blur)));
    s->kernel_.resize(std::size_t(2 * r + 1));
    float sum = 0;
    for (int k = -r; k <= r; ++k) {
      sum += s->kernel_[std::size_t(k + r)] = std::exp(-0.5f * float(k * k) / (sc.blur * sc.blur));
    }
    for (float& k : s->kernel_) k /= sum;
    s->blurTmp_.resize(pixels * 3);
  }
  return s;
}

std::string SynthSource::describe() const {
  std::ostringstream d;
  d << "synth:" << script_.origin << " (" << script_.width << "x" << script_.height << ", "
    << script_.fps << " fps, " << script_.frameCount << " frames";
  if (script_.noise > 0) d << ", noise " << script_.noise;
  if (script_.blur > 0) d << ", blur " << script_.blur;
  d << ")";
  return d.str();
}

FrameStatus SynthSource::next(Frame& out) {
  if (next_ >= uint32_t(script_.frameCount)) return FrameStatus::End;
  const uint32_t i = next_++;
  truth_ = synth::groundTruth(script_, i);
  const Expression e = sampleAt(script_, double(truth_.captureTimeUs) / 1e6);

  Gpu& g = *gpu_;
  render::DrawParams& p = g.params;
  p.weights = g.puppet->weights(e.au);
  p.uvTransforms = g.puppet->uvTransforms();
  // The avatar's origin is Candide's (human.glb keeps its model frame), so
  // the script's pose is the pose the device's fit reports.
  p.pose.pivot = glm::vec3(0.f);
  p.pose.rotation = glm::radians(glm::vec3(e.rotationDeg[0], e.rotationDeg[1], e.rotationDeg[2]));
  p.pose.translationMm = {e.translationMm[0], e.translationMm[1], e.translationMm[2]};
  p.lighting.towardsLight = {e.light.towardsLight[0], e.light.towardsLight[1],
                             e.light.towardsLight[2]};
  p.lighting.ambient = e.light.ambient;
  p.lighting.diffuse = e.light.diffuse;
  p.lighting.specular = e.light.specular;
  g.context->makeCurrent();  // another source or a host renderer may share the thread
  g.renderer->draw(p);
  g.renderer->readRgb(rgb_);

  if (!backgroundRgb_.empty()) {
    for (std::size_t k = 0; k < rgb_.size(); k += 3) {
      if (rgb_[k] == 255 && rgb_[k + 1] == 0 && rgb_[k + 2] == 255) {
        std::copy_n(&backgroundRgb_[k], 3, &rgb_[k]);
      }
    }
  }
  if (!kernel_.empty()) blur();
  if (script_.noise > 0) addNoise(i);
  for (std::size_t k = 0; k < grey_.size(); ++k) grey_[k] = luma(&rgb_[3 * k]);

  out.grey = GreyView{grey_.data(), script_.width, script_.height, script_.width};
  out.captureTimeUs = truth_.captureTimeUs;
  out.index = i;
  delivered_ = true;
  return FrameStatus::Ok;
}

// Separable Gaussian, edges clamped: rgb_ -> blurTmp_ (rows) -> rgb_ (columns).
void SynthSource::blur() {
  const int w = script_.width, h = script_.height;
  const int r = int(kernel_.size() / 2);
  for (int y = 0; y < h; ++y) {
    const uint8_t* row = &rgb_[std::size_t(y) * std::size_t(w) * 3];
    float* dst = &blurTmp_[std::size_t(y) * std::size_t(w) * 3];
    for (int x = 0; x < w; ++x) {
      float acc[3] = {0, 0, 0};
      for (int k = -r; k <= r; ++k) {
        const uint8_t* px = row + 3 * std::clamp(x + k, 0, w - 1);
        const float wk = kernel_[std::size_t(k + r)];
        for (int c = 0; c < 3; ++c) acc[c] += wk * float(px[c]);
      }
      for (int c = 0; c < 3; ++c) dst[3 * x + c] = acc[c];
    }
  }
  const std::size_t stride = std::size_t(w) * 3;
  for (int y = 0; y < h; ++y) {
    uint8_t* dst = &rgb_[std::size_t(y) * stride];
    for (std::size_t x = 0; x < stride; ++x) {
      float acc = 0;
      for (int k = -r; k <= r; ++k) {
        acc += kernel_[std::size_t(k + r)] *
               blurTmp_[std::size_t(std::clamp(y + k, 0, h - 1)) * stride + x];
      }
      dst[x] = uint8_t(std::clamp(acc + 0.5f, 0.f, 255.f));
    }
  }
}

// Luminance noise, the same on the three channels so that the grey frame
// gets the script's sigma; seeded per frame so frame i is always the same.
void SynthSource::addNoise(uint32_t index) {
  std::mt19937 rng(script_.seed * 2654435761u + index);
  std::normal_distribution<float> n(0.f, script_.noise);
  for (std::size_t k = 0; k < rgb_.size(); k += 3) {
    const int d = int(std::lround(n(rng)));
    for (int c = 0; c < 3; ++c) rgb_[k + c] = uint8_t(std::clamp(int(rgb_[k + c]) + d, 0, 255));
  }
}

}  // namespace synth
}  // namespace mien
