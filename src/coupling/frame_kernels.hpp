// The fluid's frame as the particles see it (docs/coupling.md section 9): a lifter or liner mill
// has its fluid solved in the mill's own frame, which turns about +z by the angle theta at the
// rate omega; the particles live in the lab. At one instant
//   q = R(-theta) x,   v_rel = R(-theta) v - omega z x q,   f_lab = R(theta) f_frame,
// with z x q = (-q_y, q_x, 0). The lab frame is the identity (theta = omega = 0), and then every
// function returns its argument unchanged, bit for bit.
#pragma once

#include <cmath>

#include "core/vec3.hpp"

namespace millsim {

struct FrameMotion {
  double cos = 1.0, sin = 0.0;  // of the frame's angle theta
  double rate = 0.0;            // omega, rad/s about +z

  static FrameMotion turned(double angle, double rate) {
    if (angle == 0.0) return {1.0, 0.0, rate};
    return {std::cos(angle), std::sin(angle), rate};
  }
  bool is_lab() const { return cos == 1.0 && sin == 0.0 && rate == 0.0; }
};

// R(-theta) x: a lab position in the frame's coordinates.
inline Vec3 frame_position(const FrameMotion& f, const Vec3& x) {
  if (f.is_lab()) return x;
  return {f.cos * x.x + f.sin * x.y, -f.sin * x.x + f.cos * x.y, x.z};
}

// R(-theta) v - omega z x q: a lab velocity at the frame position q, relative to the frame.
inline Vec3 frame_velocity(const FrameMotion& f, const Vec3& q, const Vec3& v) {
  if (f.is_lab()) return v;
  const Vec3 turned{f.cos * v.x + f.sin * v.y, -f.sin * v.x + f.cos * v.y, v.z};
  return {turned.x + f.rate * q.y, turned.y - f.rate * q.x, turned.z};
}

// R(theta) a: a vector of the frame (a force) in the lab.
inline Vec3 frame_vector_to_lab(const FrameMotion& f, const Vec3& a) {
  if (f.is_lab()) return a;
  return {f.cos * a.x - f.sin * a.y, f.sin * a.x + f.cos * a.y, a.z};
}

}  // namespace millsim
