// The turn between the lab and the mill frame of the coupled models (coupling/frame_kernels.hpp,
// docs/coupling.md section 9): q = R(-theta) x, v_rel = R(-theta) v - omega z x q, and forces
// back by R(theta). References are the definitions, written out here by hand; tolerances are
// round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coupling/drag.hpp"
#include "coupling/frame_kernels.hpp"

namespace millsim {
namespace {

constexpr double omega = 4.852;  // rad/s, the quick cases' mill speed

void expect_near(const Vec3& a, const Vec3& b, double tolerance, const char* what) {
  EXPECT_NEAR(a.x, b.x, tolerance) << what;
  EXPECT_NEAR(a.y, b.y, tolerance) << what;
  EXPECT_NEAR(a.z, b.z, tolerance) << what;
}

// A point fixed in the mill, x(t) = R(theta) q, moves in the lab at omega z x x. Reference: its
// velocity relative to the mill is zero; tolerance 1e-15 m/s (round-off of omega r ~ 0.7 m/s).
TEST(MillFrame, ParticleAtRestInTheRotatingFrameHasNoRelativeVelocity) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> coordinate(-0.15, 0.15), angle(-7.0, 7.0);
  for (int n = 0; n < 100; ++n) {
    const Vec3 q{coordinate(random), coordinate(random), coordinate(random)};
    const double theta = angle(random);
    const Vec3 x{std::cos(theta) * q.x - std::sin(theta) * q.y,
                 std::sin(theta) * q.x + std::cos(theta) * q.y, q.z};
    const Vec3 v_lab{-omega * x.y, omega * x.x, 0.0};  // omega z x x
    const FrameMotion frame = FrameMotion::turned(theta, omega);
    const Vec3 q_back = frame_position(frame, x);
    expect_near(q_back, q, 1e-16, "R(-theta) R(theta) q = q");
    expect_near(frame_velocity(frame, q_back, v_lab), Vec3{}, 1e-15,
                "a particle turning with the mill is at rest in its frame");
  }
  // Not at rest: a particle at rest in the lab moves at -omega z x q relative to the mill.
  const Vec3 q{0.1, 0.05, 0.0};
  expect_near(frame_velocity(FrameMotion::turned(0.0, omega), q, Vec3{}),
              Vec3{omega * q.y, -omega * q.x, 0.0}, 1e-15, "a particle at rest in the lab");
}

// The same state seen from the lab and from the mill frame: the fluid's lab velocity u_lab and
// the particle's v_lab, and in the frame u_rel = R(-theta) u_lab - omega z x q and v_rel alike.
// Reference: the lab drag K (u_lab - v_lab), with K from the lab slip |u_lab - v_lab|. The drag
// computed in the frame, K' (u_rel - v_rel) with K' from the frame's slip, turned back by
// R(theta), must equal it (the frame's velocity cancels in the slip); tolerance 1e-12 relative.
TEST(MillFrame, DragInTheMillFrameTurnedBackIsTheLabDrag) {
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> coordinate(-0.15, 0.15), angle(-7.0, 7.0),
      speed(-1.5, 1.5);
  for (int n = 0; n < 100; ++n) {
    const Vec3 x{coordinate(random), coordinate(random), coordinate(random)};
    const Vec3 u_lab{speed(random), speed(random), speed(random)};
    const Vec3 v_lab{speed(random), speed(random), speed(random)};
    const FrameMotion frame = FrameMotion::turned(angle(random), omega);
    const Vec3 q = frame_position(frame, x);
    const Vec3 u_rel = frame_velocity(frame, q, u_lab);
    const Vec3 v_rel = frame_velocity(frame, q, v_lab);
    DragInput in{0.45, 0.005, 1280.0, 1.2e-3, norm(u_lab - v_lab)};
    const Vec3 lab = drag_coefficient(DragLaw::beetstra, in) * (u_lab - v_lab);
    in.slip_speed = norm(u_rel - v_rel);
    const Vec3 turned_back =
        frame_vector_to_lab(frame, drag_coefficient(DragLaw::beetstra, in) * (u_rel - v_rel));
    expect_near(turned_back, lab, 1e-12 * norm(lab), "drag in the frame, turned back");
    // A torque about the axis is the same in both frames.
    EXPECT_NEAR(cross(q, u_rel - v_rel).z, cross(x, u_lab - v_lab).z,
                1e-12 * norm(x) * norm(u_lab - v_lab));
  }
}

// The lab frame is the identity, bit for bit: the smooth mills' digests do not change.
TEST(MillFrame, LabFrameLeavesEveryValueUnchanged) {
  const FrameMotion lab;
  const Vec3 x{-0.123456789, 0.0987654321, 1e-300}, v{-0.0, 3.0, -2.5};
  const Vec3 q = frame_position(lab, x), w = frame_velocity(lab, q, v),
             f = frame_vector_to_lab(lab, v);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(std::signbit(q[d]), std::signbit(x[d]));
    EXPECT_EQ(q[d], x[d]);
    EXPECT_EQ(w[d], v[d]);
    EXPECT_EQ(f[d], v[d]);
  }
  EXPECT_TRUE(FrameMotion::turned(0.0, 0.0).is_lab());
  EXPECT_FALSE(FrameMotion::turned(0.0, omega).is_lab());
}

}  // namespace
}  // namespace millsim
