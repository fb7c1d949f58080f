// Verlet half list built from a cell grid, with the tangential contact history of every
// pair. A pair (i, j), i < j, is listed once, in the row of i, when the gap between the
// spheres is below the skin; the list is rebuilt when some particle has moved more than half
// the skin since the last build.
//
// When the particles are in the order of the grid's cells (spatial_order, applied at every
// build by the solver), a pair is found once, from the lower cell, by visiting the cell itself
// and its 13 "forward" neighbours, whose slots are contiguous runs scanned a vector at a time;
// rows then come out sorted. Otherwise all 27 cells are visited and partners above i kept.
//
// Contact history is keyed by the pair of particle ids, not by slots: it survives rebuilds,
// spatial re-sorts and (later) migration between processes.
#pragma once

#include <cstdint>
#include <vector>

#include "core/vec3.hpp"
#include "dem/particles.hpp"

namespace millsim {

// The pairs' tangential springs in single precision: 12 bytes a list entry instead of 24 (the
// list has 3.5 entries a ball on the seed case; issue 12's memory target). The contact law
// works in double and rounds the spring to float once a step, a relative 6e-8 of the spring
// (whose force the Coulomb limit caps at mu F_n); the DEM regression references
// (tests/regression) judge the physics. Checkpoints store the springs as doubles.
class SpringArray {
 public:
  std::vector<float> x, y, z;

  struct Ref {
    float &x, &y, &z;
    Ref& operator=(const Vec3& v) {
      x = static_cast<float>(v.x);
      y = static_cast<float>(v.y);
      z = static_cast<float>(v.z);
      return *this;
    }
    operator Vec3() const { return {x, y, z}; }
  };

  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n) {
    x.reserve(n);
    y.reserve(n);
    z.reserve(n);
  }
  void assign(std::size_t n, const Vec3& v) {
    x.assign(n, static_cast<float>(v.x));
    y.assign(n, static_cast<float>(v.y));
    z.assign(n, static_cast<float>(v.z));
  }
  Ref operator[](std::size_t i) { return {x[i], y[i], z[i]}; }
  Vec3 operator[](std::size_t i) const { return {x[i], y[i], z[i]}; }
};

class NeighbourList {
 public:
  // Pairs of slot i: entries [offset[i], offset[i + 1]), partner slots > i, ascending.
  std::vector<std::uint32_t> offset;
  std::vector<std::uint32_t> row;      // i of each entry (the pair stage runs over entries)
  std::vector<std::int32_t> partner;   // j of each entry
  SpringArray history;                 // tangential spring xi_t of the pair, on i's side
  std::vector<std::uint8_t> touching;  // 1 while the spheres overlap

  double skin = 0.0;                   // m
  Vec3Array reference_position;        // positions at the last build
  std::vector<std::int64_t> built_id;  // particle id of each slot at the last build
  std::uint64_t builds = 0;
  std::vector<std::size_t> scan_split;  // rows by thread for the next build (equal entries now)

  bool needs_rebuild(const Particles& p) const;

  // Builds the list for the current positions, keeping the history of the pairs that were
  // touching at the last build (matched by particle id, so any reordering of the particles
  // in between is allowed).
  void build(const Particles& p);
  // Puts the particles in the order of the grid's cells (spatial_order) and builds the list
  // for them, with one grid for both.
  void sort_and_build(Particles& p);

  // The order of the particles by cell of the list's grid (new slot k = old slot order[k]).
  std::vector<std::uint32_t> spatial_order(const Particles& p) const;

  std::size_t pair_count() const { return partner.size(); }
  std::size_t touching_count() const;

  // The grid cell size for these particles: the largest contact reach plus the skin.
  double cell_size(const Particles& p) const;
};

}  // namespace millsim
