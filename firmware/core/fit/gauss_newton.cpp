#include "fit/gauss_newton.h"

#include <algorithm>

namespace mien::fit {

namespace {

using fixed::Q15_16;
using Q1_30 = fixed::Q<1, 30>;
using fixed::detail::roundShift;

Vec3q add(Vec3q a, Vec3q b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}

// sum_k c_k * v_k: Q1_14 * Q15_16 in int64 (Q.30), one rounding to Q15_16.
template <size_t N>
Vec3q combine(Vec3q base, const std::array<Q1_14, N>& c, const std::array<Vec3q, N>& v) {
  int64_t s[3] = {int64_t(base.x.raw()) << 14, int64_t(base.y.raw()) << 14,
                  int64_t(base.z.raw()) << 14};
  for (size_t k = 0; k < N; ++k) {
    const int64_t ck = c[k].raw();
    if (ck == 0) continue;
    s[0] += ck * v[k].x.raw();
    s[1] += ck * v[k].y.raw();
    s[2] += ck * v[k].z.raw();
  }
  return {Q15_16::fromRaw(roundShift(s[0], 14)), Q15_16::fromRaw(roundShift(s[1], 14)),
          Q15_16::fromRaw(roundShift(s[2], 14))};
}

// (du/dX, du/dZ) . (dX, dZ) in Q15_16: products in int64 (Q.32), one rounding.
Q15_16 dot2(Q15_16 a, Q15_16 da, Q15_16 b, Q15_16 db) {
  return Q15_16::fromRaw(roundShift(int64_t(a.raw()) * da.raw() + int64_t(b.raw()) * db.raw(), 16));
}

// Table I's ranges in Q15_16, at compile time.
constexpr std::array<std::array<Q15_16, 2>, kAuCount> auBounds() {
  std::array<std::array<Q15_16, 2>, kAuCount> b{};
  for (size_t a = 0; a < kAuCount; ++a) {
    b[a] = {Q15_16(double(kAuRanges[a].min)), Q15_16(double(kAuRanges[a].max))};
  }
  return b;
}
constexpr auto kAuBounds = auBounds();

}  // namespace

ParamSet poseParams() {
  ParamSet s;
  for (int8_t a = 0; a < 3; ++a) s.add({ParamKind::Rotation, a});
  for (int8_t a = 0; a < 3; ++a) s.add({ParamKind::Translation, a});
  return s;
}

Vec3q vertexPosition(const ModelVertex& v, const FitParams& x) {
  return combine(combine(v.mean, x.sigma, v.shape), x.au, v.au);
}

Vec3q modelPoint(const FitPoint& p, const FitParams& x) {
  return combine(combine(p.mean, x.sigma, p.shape), x.au, p.au);
}

bool pointJacobian(const FitPoint& fp, const PoseRotation& rot, const FitParams& x,
                   const PinholeCamera& camera, const ParamSet& set, PointJacobian& out) {
  const Vec3q m = toCameraAxes(modelPoint(fp, x));
  const Vec3q c = add(rotate(rot.r, m), Vec3q{x.pose.tx, x.pose.ty, x.pose.tz});
  PointProjection pr;
  if (!project(c, camera, pr)) return false;
  out.u = pr.u;
  out.v = pr.v;
  // A model-space displacement d moves the image point by (wu . d, wv . d),
  // wu = du/dX R_row0 + du/dZ R_row2, wv = dv/dY R_row1 + dv/dZ R_row2:
  // Q15_16 * Q1_14 summed in int64 with 30 fraction bits, kept unrounded.
  int64_t wu[3], wv[3];
  for (int k = 0; k < 3; ++k) {
    const int64_t r0 = rot.r(0, k).raw(), r1 = rot.r(1, k).raw(), r2 = rot.r(2, k).raw();
    wu[k] = int64_t(pr.dudx.raw()) * r0 + int64_t(pr.dudz.raw()) * r2;
    wv[k] = int64_t(pr.dvdy.raw()) * r1 + int64_t(pr.dvdz.raw()) * r2;
  }
  // Candide deltas d in camera axes are (d.x, -d.y, -d.z).
  auto project3 = [](const int64_t* w, Vec3q d) {
    const int64_t s = w[0] * d.x.raw() - w[1] * d.y.raw() - w[2] * d.z.raw();  // Q.46
    return Q15_16::fromRaw(roundShift(s, 30));
  };
  for (int k = 0; k < set.count; ++k) {
    const Param& p = set.list[k];
    switch (p.kind) {
      case ParamKind::Rotation: {
        const Vec3q dc = rotate(p.index == 0 ? rot.drx : p.index == 1 ? rot.dry : rot.drz, m);
        out.du[k] = dot2(pr.dudx, dc.x, pr.dudz, dc.z);
        out.dv[k] = dot2(pr.dvdy, dc.y, pr.dvdz, dc.z);
        break;
      }
      case ParamKind::Translation:
        out.du[k] = p.index == 0 ? pr.dudx : p.index == 2 ? pr.dudz : Q15_16{};
        out.dv[k] = p.index == 1 ? pr.dvdy : p.index == 2 ? pr.dvdz : Q15_16{};
        break;
      case ParamKind::Shape:
        out.du[k] = project3(wu, fp.shape[p.index]);
        out.dv[k] = project3(wv, fp.shape[p.index]);
        break;
      case ParamKind::Au: {
        Vec3q a = fp.au[p.index];
        if (p.tied >= 0) a = add(a, fp.au[p.tied]);
        // Most AUs do not move a given vertex: 0, as project3 would give.
        if ((a.x.raw() | a.y.raw() | a.z.raw()) == 0) {
          out.du[k] = out.dv[k] = Q15_16{};
          break;
        }
        out.du[k] = project3(wu, a);
        out.dv[k] = project3(wv, a);
        break;
      }
    }
  }
  return true;
}

bool addLandmarkEnergy(const FitModel& model, const Landmarks68& landmarks,
                       const FrameGeometry& geometry, const ParamSet& set, const FitParams& x,
                       NormalEquations& ne, int64_t* squaredErrorPxQ16) {
  const PoseRotation rot = poseRotation(x.pose);
  std::array<Q15_16, NormalEquations::kMaxParams> ju{}, jv{};
  PointJacobian pj;
  int64_t squared = 0;
  for (const FitPoint& fp : model.points) {
    if (!pointJacobian(fp, rot, x, geometry.camera, set, pj)) return false;
    // s = sqrt(w) / sqrt(d): residuals so that sum r^2 = sum w |e|^2 / d (eq. 12).
    const Q1_30 s = fixed::mul<Q1_30>(fp.sqrtWeight, geometry.invSqrtD);
    const Landmark& obs = landmarks[fp.landmark];
    const Q15_16 eu = pj.u - obs.x, ev = pj.v - obs.y;
    const int64_t cu = std::clamp<int64_t>(eu.raw(), -(1 << 28), 1 << 28);
    const int64_t cv = std::clamp<int64_t>(ev.raw(), -(1 << 28), 1 << 28);
    squared += (cu * cu + cv * cv) >> 16;
    for (int k = 0; k < set.count; ++k) {
      // A parameter that does not move the point (most AUs): 0, as the
      // products would give.
      if ((pj.du[k].raw() | pj.dv[k].raw()) == 0) {
        ju[k] = jv[k] = Q15_16{};
        continue;
      }
      ju[k] = fixed::mul<Q15_16>(pj.du[k], s);
      jv[k] = fixed::mul<Q15_16>(pj.dv[k], s);
    }
    ne.addResidualPair(ju.data(), fixed::mul<Q15_16>(eu, s), jv.data(), fixed::mul<Q15_16>(ev, s));
  }
  if (squaredErrorPxQ16) *squaredErrorPxQ16 = squared;
  return true;
}

Q15_16 applyStep(const ParamSet& set, const Q15_16* delta, FitParams& x) {
  // One factor for the whole step keeps its direction.
  int64_t num = 1, den = 1;  // scale = num / den <= 1
  for (int k = 0; k < set.count; ++k) {
    const Q15_16 limit = set.list[k].kind == ParamKind::Rotation      ? kMaxStepAngle
                         : set.list[k].kind == ParamKind::Translation ? kMaxStepShift
                                                                      : kMaxStepCoefficient;
    const int64_t mag = delta[k].raw() < 0 ? -int64_t(delta[k].raw()) : delta[k].raw();
    const int64_t lim = limit.raw();
    if (mag * den > lim * num) {
      num = lim;
      den = mag;
    }
  }
  Q15_16 largest{};
  for (int k = 0; k < set.count; ++k) {
    const Q15_16 d = Q15_16::fromRaw(int64_t(delta[k].raw()) * num / den);
    const Param& p = set.list[k];
    // Millimetres count 1/64 as much as radians and coefficients: a step of
    // 0.06 mm is as small as one of 0.001 rad.
    const Q15_16 size = p.kind == ParamKind::Translation ? Q15_16::fromRaw(d.raw() / 64) : d;
    largest = std::max(largest, size < Q15_16{} ? -size : size);
    switch (p.kind) {
      case ParamKind::Rotation: {
        Q2_13& a = p.index == 0 ? x.pose.rx : p.index == 1 ? x.pose.ry : x.pose.rz;
        Q15_16 v = a.as<Q15_16>() + d;
        const Q15_16 bound = p.index == 2 ? kMaxRoll : kMaxHeadAngle;
        v = std::clamp(v, -bound, bound);
        a = v.as<Q2_13>();
        break;
      }
      case ParamKind::Translation: {
        Q15_16& v = p.index == 0 ? x.pose.tx : p.index == 1 ? x.pose.ty : x.pose.tz;
        v = v + d;
        if (p.index == 2) v = std::max(v, kMinHeadDistance);
        break;
      }
      case ParamKind::Shape: {
        Q1_14& v = x.sigma[p.index];
        v = std::clamp(v.as<Q15_16>() + d, -kShapeBound, kShapeBound).as<Q1_14>();
        break;
      }
      case ParamKind::Au: {
        const auto& b = kAuBounds[p.index];
        const Q1_14 v = std::clamp(x.au[p.index].as<Q15_16>() + d, b[0], b[1]).as<Q1_14>();
        x.au[p.index] = v;
        if (p.tied >= 0) x.au[p.tied] = v;
        break;
      }
    }
  }
  return largest;
}

namespace {

// -1: x sits on the parameter's lower bound, +1 on its upper bound, 0: free.
int boundSide(const Param& p, const FitParams& x) {
  Q15_16 v, lo, hi;
  switch (p.kind) {
    case ParamKind::Rotation:
      if (p.index == 2) return 0;
      v = (p.index == 0 ? x.pose.rx : x.pose.ry).as<Q15_16>();
      lo = -kMaxHeadAngle, hi = kMaxHeadAngle;
      break;
    case ParamKind::Translation:
      if (p.index != 2) return 0;
      return x.pose.tz <= kMinHeadDistance ? -1 : 0;
    case ParamKind::Shape:
      v = x.sigma[p.index].as<Q15_16>();
      lo = -kShapeBound, hi = kShapeBound;
      break;
    case ParamKind::Au:
      v = x.au[p.index].as<Q15_16>();
      lo = kAuBounds[p.index][0], hi = kAuBounds[p.index][1];
      break;
  }
  // Within a Q1_14 LSB of the bound counts as on it.
  constexpr Q15_16 kEps = Q15_16::fromRaw(8);
  return v <= lo + kEps ? -1 : v >= hi - kEps ? 1 : 0;
}

}  // namespace

bool solveBounded(NormalEquations& ne, const ParamSet& set, const FitParams& x, Q15_16* delta) {
  for (int pass = 0; pass <= set.count; ++pass) {
    if (!ne.solve(delta)) return false;
    bool held = false;
    for (int k = 0; k < set.count; ++k) {
      const int side = boundSide(set.list[k], x);
      if ((side < 0 && delta[k] < Q15_16{}) || (side > 0 && delta[k] > Q15_16{})) {
        ne.hold(k);
        held = true;
      }
    }
    if (!held) return true;
  }
  return true;
}

Q15_16 rmsErrorPx(const FitModel& model, const Landmarks68& landmarks,
                  const FrameGeometry& geometry, const FitParams& x) {
  const PoseRotation rot = poseRotation(x.pose);
  const Vec3q t{x.pose.tx, x.pose.ty, x.pose.tz};
  int64_t squared = 0;
  for (const FitPoint& fp : model.points) {
    PointProjection pr;
    if (!project(add(rotate(rot.r, toCameraAxes(modelPoint(fp, x))), t), geometry.camera, pr)) {
      return Q15_16::max();
    }
    const Landmark& obs = landmarks[fp.landmark];
    // Errors clamped to 4096 px (2^28 raw) keep the Q.32 sum of squares in int64.
    const int64_t eu = std::clamp<int64_t>((pr.u - obs.x).raw(), -(1 << 28), 1 << 28);
    const int64_t ev = std::clamp<int64_t>((pr.v - obs.y).raw(), -(1 << 28), 1 << 28);
    squared += eu * eu + ev * ev;
  }
  const uint64_t mean =
      uint64_t(squared) / uint64_t(model.points.empty() ? 1 : model.points.size());
  return Q15_16::fromRaw(int64_t(fixed::isqrt(mean)));  // sqrt of Q.32 is Q.16 (floor)
}

}  // namespace mien::fit
