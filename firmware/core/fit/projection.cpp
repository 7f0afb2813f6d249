#include "fit/projection.h"

namespace mien::fit {

namespace {

using fixed::Mat3;
using fixed::Q1_14;
using Q7_24 = fixed::Q<7, 24>;
using Q1_30 = fixed::Q<1, 30>;

// Product of two Q1_14 matrices, int64 accumulation (Q.28), one rounding.
Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      int64_t s = 0;
      for (int k = 0; k < 3; ++k) s += int64_t(a(i, k).raw()) * b(k, j).raw();
      out(i, j) = Q1_14::fromRaw(fixed::detail::roundShift(s, 14));
    }
  }
  return out;
}

// The rotation by angle a about `axis` (0 x, 1 y, 2 z), or with derivative its
// d/da. (i, j) are the other two axes in cyclic order, so that for x it is
// [1 0 0; 0 c -s; 0 s c] and the same pattern turns y and z.
Mat3 rotAbout(int axis, fixed::SinCos sc, bool derivative) {
  Mat3 m;
  const Q1_14 c = sc.cos, s = sc.sin;
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  if (!derivative) {
    m(axis, axis) = Q1_14(1.0);
    m(i, i) = c, m(i, j) = -s;
    m(j, i) = s, m(j, j) = c;
  } else {
    m(i, i) = -s, m(i, j) = -c;
    m(j, i) = c, m(j, j) = -s;
  }
  return m;
}

}  // namespace

PoseRotation poseRotation(const FitPose& pose) {
  const fixed::SinCos x = fixed::sinCos(pose.rx), y = fixed::sinCos(pose.ry),
                      z = fixed::sinCos(pose.rz);
  const Mat3 rx = rotAbout(0, x, false), ry = rotAbout(1, y, false), rz = rotAbout(2, z, false);
  PoseRotation r;
  r.r = fixed::rotationFromEuler(pose.rx, pose.ry, pose.rz);
  r.drx = multiply(multiply(rz, ry), rotAbout(0, x, true));
  r.dry = multiply(multiply(rz, rotAbout(1, y, true)), rx);
  r.drz = multiply(multiply(rotAbout(2, z, true), ry), rx);
  return r;
}

Vec3q rotate(const fixed::Mat3& m, Vec3q p) {
  const int64_t v[3] = {p.x.raw(), p.y.raw(), p.z.raw()};
  Q15_16 out[3];
  for (int i = 0; i < 3; ++i) {
    const int64_t s = int64_t(m(i, 0).raw()) * v[0] + int64_t(m(i, 1).raw()) * v[1] +
                      int64_t(m(i, 2).raw()) * v[2];
    out[i] = Q15_16::fromRaw(fixed::detail::roundShift(s, 14));
  }
  return {out[0], out[1], out[2]};
}

bool project(Vec3q cam, const PinholeCamera& camera, PointProjection& out) {
  constexpr Q15_16 kMinDepth{kMinDepthMm}, kOne{1.0};
  if (cam.z < kMinDepth) return false;
  const Q1_30 invZ = fixed::div<Q1_30>(kOne, cam.z);
  const Q7_24 fOverZ = fixed::mul<Q7_24>(camera.focal, invZ);
  const Q15_16 x = fixed::mul<Q15_16>(fOverZ, cam.x);
  const Q15_16 y = fixed::mul<Q15_16>(fOverZ, cam.y);
  out.u = x + camera.cx;
  out.v = y + camera.cy;
  out.dudx = fOverZ.as<Q15_16>();
  out.dvdy = out.dudx;
  out.dudz = -fixed::mul<Q15_16>(x, invZ);
  out.dvdz = -fixed::mul<Q15_16>(y, invZ);
  return true;
}

}  // namespace mien::fit
