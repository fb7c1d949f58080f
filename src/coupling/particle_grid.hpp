// Particles on the fluid grid and the fluid at the particles (docs/coupling.md sections 1-2):
// deposition by sample points, the smoothing kernel S, and its transpose, the interpolation.
// Both directions use the same points and the same S, so what a particle gives the grid and
// what it takes from it are transposes of each other (Zhao & Shan 2013, Powder Technol.
// 239:248), and momentum exchange is exact.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "cfd/fluid_grid.hpp"
#include "core/vec3.hpp"

namespace millsim {

struct KernelOptions {
  int sample_points = 29;     // 29 (docs/coupling.md section 1) or 1 (the centre)
  double kernel_width = 2.0;  // in particle diameters: the kernel's sigma per axis is w d / 2
};

class ParticleGrid {
 public:
  // active: the momentum faces of the fluid solver (cell-to-face weights).
  ParticleGrid(const FluidGrid& grid, const OpenGeometry& geometry,
               const std::array<std::vector<unsigned char>, 3>& active, double particle_diameter,
               const KernelOptions& options);

  // Adds value / n to the cell of each of the particle's n sample points (closed cells pass
  // it to the nearest open cell), so a particle deposits exactly `value`.
  void deposit(const Vec3& centre, double radius, double value, std::vector<double>& field) const;
  // The receiving cells of the particle's sample_count() points, written to out (cell indices
  // fit 32 bits: the constructor refuses a larger grid).
  void point_cells(const Vec3& centre, double radius, std::uint32_t* out) const;
  // The same cells as one number, where every point lies within one cell of the centre's cell
  // away from the grid's edge (the common case): equal keys give equal cells. no_key elsewhere.
  static constexpr std::uint64_t no_key = ~std::uint64_t{0};
  std::uint64_t point_key(const Vec3& centre, double radius) const;
  // The cells of a key that is not no_key.
  void key_cells(std::uint64_t key, std::uint32_t* out) const;
  // Whether point_key(centre, radius) == key, for a key that is not no_key: the centre's cell
  // and, per axis, the two coordinates on each side of the key's counts.
  bool key_holds(std::uint64_t key, const Vec3& centre, double radius) const {
    const FluidGrid& g = grid_;
    if (!(radius < g.h)) return false;
    std::array<int, 3> base{};
    std::array<double, 3> fraction{};
    for (int a = 0; a < 3; ++a) {
      const double t = (centre[a] - g.origin[a]) * inverse_h_;
      const double b = std::floor(t);
      base[a] = static_cast<int>(b);
      fraction[a] = t - b;
    }
    // The same cell as the key's, so away from the edge as when the key was made.
    if (static_cast<std::uint64_t>(g.cell(base[0], base[1], base[2])) != key >> 32) return false;
    const double scale = radius * inverse_h_;
    for (int a = 0; a < 3; ++a) {
      const double* sorted = axis_sorted_[a].data();
      const unsigned count = axis_count_[a];
      const unsigned counts = static_cast<unsigned>(key >> (8 * a)) & 0xffu;
      const unsigned low = counts & 0xfu, above = count - (counts >> 4);
      // point_key's truncation, by rank; it does not fall as the rank rises.
      auto shifted = [&](unsigned r) {
        return static_cast<int>(fraction[a] + scale * sorted[r] + 1.0);
      };
      if (low > 0 && shifted(low - 1) != 0) return false;
      if (low < count && shifted(low) == 0) return false;
      if (above < count && shifted(above) != 2) return false;
      if (above > 0 && shifted(above - 1) == 2) return false;
    }
    return true;
  }
  // The mean over the particle's sample points of a (smoothed) cell field.
  double sample(const Vec3& centre, double radius, const std::vector<double>& field) const;

  // S: sweeps of conservative diffusion through the open faces; keeps the sum exactly up to
  // round-off and is symmetric, so it smooths extensive (volumes) and intensive fields alike.
  // Closed cells keep their values.
  void smooth(std::vector<double>& field) const {
    std::vector<double>* one = &field;
    smooth(&one, 1);
  }
  // S on `count` fields at once: the same sweeps, in one parallel region.
  void smooth(std::vector<double>* const* fields, std::size_t count) const;

  // Staggered to cell: component d of a face field at the cell centres, with the weights of
  // docs/coupling.md section 2; and the transpose, cell values back to the faces (added).
  std::vector<double> to_cells(const std::vector<double>& face_values, int d) const;
  void to_cells(const std::vector<double>& face_values, int d, std::vector<double>& cells) const;
  void add_to_faces(const std::vector<double>& cell_values, int d, std::vector<double>& out) const;

  int sweeps() const { return sweeps_; }
  double sweep_weight() const { return weight_; }
  int sample_count() const { return static_cast<int>(unit_points_.size()); }
  // Open cell that receives what falls in cell c (c itself when open).
  std::size_t receiver(std::size_t c) const { return receiver_[c]; }
  std::size_t cell_of(const Vec3& x) const;

 private:
  const FluidGrid& grid_;
  const OpenGeometry& geometry_;
  const std::array<std::vector<unsigned char>, 3>& active_;
  double inverse_h_;  // 1 / h
  std::vector<Vec3> unit_points_;
  // The points' distinct coordinates per axis, and each point's index into them: the fast
  // path of point_cells() truncates each distinct coordinate once. axis_rank_: each distinct
  // coordinate's place in ascending order (point_key).
  std::array<std::vector<double>, 3> axis_values_;
  std::array<std::vector<std::uint8_t>, 3> axis_rank_;
  std::array<std::array<double, 15>, 3> axis_sorted_{};  // the distinct coordinates by rank
  std::array<unsigned, 3> axis_count_{};
  std::vector<std::array<std::uint8_t, 3>> axis_index_;
  std::vector<std::uint32_t> receiver_;
  int sweeps_ = 0;
  double weight_ = 0.0;

  // The smoothing sweep's stencils (build_sweep_stencils).
  struct BoundaryStencil {
    std::uint32_t cell;
    std::array<std::uint32_t, 6> neighbour;  // -x, +x, -y, +y, -z, +z
    std::array<double, 6> aperture;
  };
  void build_sweep_stencils();
  // One sweep of the field `from` into the open cells of `to` (the caller's threads share it).
  void sweep(const double* from, double* to) const;
  std::vector<std::uint32_t> interior_;
  // interior_ as runs of consecutive cells [begin, end): the sweep's inner loop is contiguous.
  struct CellRun {
    std::uint32_t begin, end;
  };
  std::vector<CellRun> interior_runs_;
  std::vector<BoundaryStencil> boundary_;
  // The two buffers of smooth(): the sweeps go field -> A -> B -> A ... -> field, so the field
  // is neither copied nor swapped and its closed cells are never written (the sweeps read open
  // cells only).
  mutable std::array<std::vector<double>, 2> scratch_;
};

}  // namespace millsim
