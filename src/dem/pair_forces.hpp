// The ball-ball stage: Hertz-Mindlin forces of every listed pair, accumulated on both balls.
//
// The neighbour-list entries of a block of slots are taken a chunk at a time, in three
// loops that each do one thing:
//  1. the distance test of every entry, a vector of entries at a time; pairs that have
//     separated forget their spring, the touching ones are packed into the chunk's list;
//  2. the contact law of the packed contacts, one contact per vector lane (the same
//     hertz_mindlin_lanes as the wall contacts, on the build's SIMD instruction set);
//  3. the forces and torques added to both balls, in entry order.
// Threads own contiguous blocks of slots with about equal numbers of entries. A pair whose
// partner lies in a later block is not added there: its share is kept in the thread's
// deferred list and added by the partner's owner after the loop, threads in order, so the
// result is the same bits for the same thread count and no full-length per-thread arrays
// exist.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "dem/collision_spectrum.hpp"
#include "dem/contact_kernels.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particles.hpp"

namespace millsim {

struct PairOutcome {
  double worst_overlap = 0.0;  // largest overlap over the smaller radius
  std::size_t worst_entry = 0;
};

class PairStage {
 public:
  // One block of rows per thread, of about equal cost: the rows' entries and their balls' own
  // passes (after each list build).
  void partition(const NeighbourList& nl, int threads);
  int threads() const { return block_.empty() ? 0 : static_cast<int>(block_.size()) - 1; }
  // The balls thread t owns, [first, second): every per-ball pass of a step uses the same
  // ranges, so that a ball's data stays in one core's cache from stage to stage.
  std::pair<std::size_t, std::size_t> owned(int t) const { return {block_[t], block_[t + 1]}; }

  // Adds the contact forces and torques of all listed pairs to p.force and p.torque,
  // updates the springs and touching flags, and records new contacts in `spectra` (one per
  // thread) when `record`. `uniform`: all balls have radius p.radius[0] and mass p.mass[0].
  PairOutcome run(const ContactLaw& law, double dt, bool uniform, Particles& p, NeighbourList& nl,
                  bool record, std::vector<CollisionSpectrum>& spectra);

  struct Deferred {
    std::uint32_t j;
    double fx, fy, fz, tx, ty, tz;  // added to ball j
  };

 private:
  std::vector<std::uint32_t> block_;  // thread t owns rows [block_[t], block_[t + 1])
  std::vector<std::vector<Deferred>> deferred_;
  std::vector<PairOutcome> outcome_;  // each thread's worst overlap of the last run
};

}  // namespace millsim
