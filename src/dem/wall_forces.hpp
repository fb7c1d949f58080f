// The ball-wall stage: Hertz-Mindlin forces of the wall candidates' contacts, taken a block
// of wall_block candidates at a time in three passes that each do one thing:
//  1. geometry: the hits of each candidate with every wall part (shell, end plates, lifter
//     bars, planes) as WallHits, matched by part to the candidate's history slots (a part no
//     longer touched frees its slot, a new contact takes a free slot with a zero spring), and
//     appended to the block's hit list, a structure of arrays;
//  2. the contact law over the hit list, one hit per vector lane (hertz_mindlin_lanes, the
//     same law and the same lane operations as the pair stage);
//  3. book-keeping, in hit order: forces and torques added to the balls, springs written back
//     to their slots, the reaction torque about z summed per class of wall part, new contacts
//     recorded in the collision spectrum, the worst overlap kept for the guard.
// Each block's sums are kept apart and added in block order, so the result is the same bits
// for any thread count.
//
// Only pass 1 knows the walls. An entry of the hit list is a WallHit (geometry/mill.hpp: part,
// overlap, normal, point, the wall's velocity and spin there) plus the ball, its history slot
// and the torque class of the part. Everything that answers WallHits appends to the same list:
// the analytic mill, the STL liners (geometry/liner.hpp, asked in the mill frame at the mill's
// angle: they turn with it) and the planes. Parts are numbered shell, ends, bars, then one
// part per liner, then the planes; each liner's reaction torque has a class of its own.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/vec3.hpp"
#include "dem/collision_spectrum.hpp"
#include "dem/contact_kernels.hpp"
#include "dem/particles.hpp"
#include "dem/wall_contacts.hpp"
#include "dem/wear.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"

namespace millsim {

// Classes of wall parts whose reaction torque is summed apart (WallTorque): liner k has class
// torque_liner_first + k. Planes are not part of the mill, their torque is not kept (their
// force is).
enum WallTorqueClass : int {
  torque_shell = 0,
  torque_ends = 1,
  torque_lifters = 2,
  torque_untracked = 3,
  torque_liner_first = 4
};
inline constexpr int wall_torque_classes = torque_liner_first + max_dem_liners;

// Candidates per block of the torque and force sums: partial sums of fixed blocks, added in
// block order, give the same total for any thread count.
inline constexpr std::size_t wall_block = 64;

// The hits of one block of candidates, one array per field (pass 1 writes, passes 2 and 3
// read), room for a full block whose every candidate touches max_wall_hits parts, and for a
// last vector's padding (wall_forces.cpp checks that the build's vectors fit).
struct WallHitList {
  static constexpr std::size_t padding = 32;
  static constexpr std::size_t capacity = wall_block * max_wall_hits + padding;
  std::size_t count = 0;
  // Input of the law.
  std::int64_t ball[capacity];                      // particle slot
  std::int64_t slot[capacity];                      // index into WallContacts::part and ::history
  std::int32_t part[capacity];                      // wall part (lifters, liners, planes on)
  std::int32_t torque[capacity];                    // WallTorqueClass of the part
  std::int32_t facet[capacity];                     // a liner's facet (for the wear cells)
  std::uint8_t fresh[capacity];                     // a contact that begins now
  double overlap[capacity];                         // m
  double nx[capacity], ny[capacity], nz[capacity];  // unit normal from the wall into the ball
  double px[capacity], py[capacity], pz[capacity];  // touched point on the wall (lab frame)
  double ux[capacity], uy[capacity], uz[capacity];  // wall velocity at the point
  double sx[capacity], sy[capacity], sz[capacity];  // wall spin
  double hx[capacity], hy[capacity], hz[capacity];  // spring (in: last step's; out: updated)
  // Output of the law.
  double fx[capacity], fy[capacity], fz[capacity];  // force on the ball
  double tx[capacity], ty[capacity], tz[capacity];  // torque on the ball
  double wall_torque_z[capacity];                   // reaction torque about +z on the wall part
  double energy[capacity];            // 0.5 m* v_n^2, for the spectrum of new contacts
  double shear_power[capacity];       // |F_t . v_t|, W: the friction work's rate (wear)
  double relative_overlap[capacity];  // overlap / radius, for the guard

  // Appends a hit's geometry; pass 1 then fills its slot, `fresh` and spring (`slot` holds
  // the candidate's slot number, or -1 for a new contact, until then).
  void append(std::int64_t ball_slot, int candidate_slot, int torque_class, const WallHit& hit) {
    const std::size_t q = count++;
    ball[q] = ball_slot;
    slot[q] = candidate_slot;
    part[q] = hit.part;
    torque[q] = torque_class;
    facet[q] = -1;  // set by the liners' loop
    overlap[q] = hit.overlap;
    nx[q] = hit.normal.x, ny[q] = hit.normal.y, nz[q] = hit.normal.z;
    px[q] = hit.point.x, py[q] = hit.point.y, pz[q] = hit.point.z;
    ux[q] = hit.wall_velocity.x, uy[q] = hit.wall_velocity.y, uz[q] = hit.wall_velocity.z;
    sx[q] = hit.wall_spin.x, sy[q] = hit.wall_spin.y, sz[q] = hit.wall_spin.z;
  }
  // Copies of the last hit up to a multiple of `lanes` (their results are not used).
  void pad(std::size_t lanes);
};

// What the stage hands back: the reaction of the walls, and the guard's figure.
struct WallOutcome {
  std::array<double, wall_torque_classes> torque{};  // N m about +z, by WallTorqueClass
  Vec3 force;                                        // of the charge on all walls, N
  double worst_overlap = 0.0;                        // largest overlap over the radius
};

class WallStage {
 public:
  // Scratch for `threads` threads (when the thread count changes; not per step).
  void prepare(int threads);
  int threads() const { return static_cast<int>(hits_.size()); }
  // Thread t takes the blocks of candidates from the first whose first ball is at or after
  // first_ball[t] (the balls the pair stage gives it), so that each thread's wall forces land
  // mostly on its own balls. Call after each candidate rebuild; without it, or when the list or
  // the team differs, the blocks are split evenly.
  void assign_blocks(const WallContacts& walls, const std::vector<std::size_t>& first_ball);

  // Adds the wall contacts' forces and torques to p.force and p.torque, updates the
  // candidates' slots and springs, and records new contacts in `spectra` (one per thread)
  // when `record`, and then too every contact's friction work and impact energy in `wear`
  // when one is given (dem/wear.hpp). `uniform`: all balls have radius p.radius[0] and mass
  // p.mass[0]. Liners and wear need the mill (its angle and speed).
  WallOutcome run(const ContactLaw& law, double dt, bool uniform, Particles& p, WallContacts& walls,
                  const Mill* mill, const MillLiners& liners, const std::vector<PlaneWall>& planes,
                  bool record, std::vector<CollisionSpectrum>& spectra, WearMap* wear = nullptr);

 private:
  struct BlockSums {  // one block's reaction torques and force
    std::array<double, wall_torque_classes> torque;
    Vec3 force;
  };
  std::vector<WallHitList> hits_;                 // one per thread (about 90 kB each, on the heap)
  std::vector<MeshContactScratch> mesh_scratch_;  // one per thread: the liners' queries
  std::vector<BlockSums> sums_;                   // one per block of candidates
  std::vector<std::size_t> first_block_;          // thread t's blocks [first_block_[t], [t + 1])
  std::vector<std::vector<WearRecord>> wear_records_;  // one per thread, added in thread order
};

}  // namespace millsim
