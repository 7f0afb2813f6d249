#include "render/expression_driver.h"

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>

#include "rig/vrm_presets.h"

namespace mien::render {

namespace {

bool sameName(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

}  // namespace

ExpressionDriver::ExpressionDriver(const std::vector<avatar::Expression>& expressions)
    : weights_(expressions.size(), 0.f) {
  // Perfect sync: any expression named after an ARKit blendshape.
  for (const auto& e : expressions) {
    for (std::string_view n : rig::kArkitNames) perfectSync_ = perfectSync_ || sameName(e.name, n);
  }
  bool blink = false, left = false, right = false;
  for (const auto& e : expressions) {
    Expr x{&e};
    const std::string& n = e.name;
    if (n == "blink" || n == "blinkLeft" || n == "blinkRight") x.group = Group::Blink;
    if (n == "lookUp" || n == "lookDown" || n == "lookLeft" || n == "lookRight") {
      x.group = Group::LookAt;
    }
    if (n == "aa" || n == "ih" || n == "ou" || n == "ee" || n == "oh") x.group = Group::Mouth;
    if (perfectSync_) {
      for (std::size_t k = 0; k < rig::kArkitCount; ++k) {
        if (sameName(n, rig::kArkitNames[k])) x.source = Source::Arkit, x.index = k;
      }
    } else if (n == "blink") {
      x.source = Source::Blink;
      blink = true;
    } else if (n == "surprised") {
      x.source = Source::Surprised;
    } else {
      for (std::size_t k = 0; k < rig::kVrmPresetCount; ++k) {
        if (n == rig::kVrmPresets[k].name10) x.source = Source::Preset, x.index = k;
      }
      left = left || n == "blinkLeft";
      right = right || n == "blinkRight";
    }
    if (x.source != Source::None && (!e.binds.empty() || !e.textureBinds.empty())) ++driven_;
    exprs_.push_back(x);
  }
  splitBlink_ = blink && left && right;
}

void ExpressionDriver::apply(const rig::TargetWeights& rig, const rig::ArkitWeights& arkit,
                             std::span<float> targets) {
  const rig::VrmWeights preset = rig::vrmWeights(rig);
  const float closeLeft = preset[0], closeRight = preset[1];  // Blink_L, Blink_R
  const float both = std::min(closeLeft, closeRight);
  auto target = [&](rig::Target t) { return rig[rig::index(t)]; };
  const float surprised =
      std::min(0.5f * (target(rig::Target::BrowRaiseLeft) + target(rig::Target::BrowRaiseRight)),
               target(rig::Target::JawOpen));
  for (std::size_t i = 0; i < exprs_.size(); ++i) {
    const Expr& x = exprs_[i];
    float w = 0;
    switch (x.source) {
      case Source::None:
        break;
      case Source::Preset: {
        w = preset[x.index];
        const bool isLeft = x.index == 0, isRight = x.index == 1;
        if (isLeft || isRight) {
          w = isLeft ? closeLeft : closeRight;
          // With a "blink" of its own, both eyes closed together are that
          // expression (the artist's), and each side adds only the rest.
          if (splitBlink_) w -= both;
        }
        break;
      }
      case Source::Blink:
        w = both;
        break;
      case Source::Surprised:
        w = surprised;
        break;
      case Source::Arkit:
        w = arkit[x.index];
        break;
    }
    w = std::clamp(w, 0.f, 1.f);
    if (x.e->isBinary) w = w > 0.5f ? 1.f : 0.f;
    weights_[i] = w;
  }
  // Overrides: an expression that is on blocks (0) or blends down (1 - its
  // weight) the blink, look and mouth groups, the strongest rule winning.
  float scale[4] = {1.f, 1.f, 1.f, 1.f};  // by Group
  auto rule = [&](avatar::ExpressionOverride o, Group g, float w) {
    if (o == avatar::ExpressionOverride::Block) scale[int(g)] = 0.f;
    if (o == avatar::ExpressionOverride::Blend) scale[int(g)] = std::min(scale[int(g)], 1.f - w);
  };
  for (std::size_t i = 0; i < exprs_.size(); ++i) {
    const float w = weights_[i];
    if (w <= 0.f) continue;
    const avatar::Expression& e = *exprs_[i].e;
    if (exprs_[i].group != Group::Blink) rule(e.overrideBlink, Group::Blink, w);
    if (exprs_[i].group != Group::LookAt) rule(e.overrideLookAt, Group::LookAt, w);
    if (exprs_[i].group != Group::Mouth) rule(e.overrideMouth, Group::Mouth, w);
  }
  for (std::size_t i = 0; i < exprs_.size(); ++i) {
    weights_[i] *= scale[int(exprs_[i].group)];
    for (const avatar::ExpressionBind& b : exprs_[i].e->binds) {
      if (b.target < targets.size()) targets[b.target] += weights_[i] * b.weight;
    }
  }
  for (const Expr& x : exprs_) {
    for (const avatar::ExpressionBind& b : x.e->binds) {
      if (b.target < targets.size()) targets[b.target] = std::clamp(targets[b.target], 0.f, 1.f);
    }
  }
}

}  // namespace mien::render
