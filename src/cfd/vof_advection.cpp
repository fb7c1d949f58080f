// Driver of the slurry-fraction advection of vof_advection.hpp: loops, storage and threads.
// The formulas are in vof_kernels.hpp. One step, in the order of the algorithm
// (docs/fluid.md, "The VOF update with divergence compensation" and "The interface band"):
//   1. One pass over the box: the fluxes checked (finite, none through closed faces), the
//      cell Courant numbers (bounded only up to 1), the slurry volume before the step, and the
//      band's seeds (cells with 0 < alpha < 1 or an open neighbour of another alpha); the band
//      is the seeds and their open neighbours, each marked with the faces that join it to an
//      open neighbour (read by the passes below instead of the apertures). Only band cells can
//      change.
//   2. Two limited Euler stages (SSP Runge-Kutta 2) over the band, each:
//      a. face fluxes: donor-cell F_L and antidiffusive A = F_H - F_L on the band's faces;
//      b. donor-cell solution alpha_L, divergence-compensated, and each cell's room to its
//         local bounds (Zalesak: the extrema of alpha and alpha_L over the cell and its open
//         face neighbours, within [0, 1]);
//      c. limiter passes giving each face a factor lambda in [0, 1]; F = F_L + lambda A.
//   3. Update of alpha^n with the mean of the two stages' fluxes; round-off outside [0, 1] is
//      clipped and reported.
//   4. The slurry volume the residual divergence of the fluxes made or lost is given back to
//      the interface cells in proportion to alpha (1 - alpha) V.
// Threads: each loop writes only its own cell or face (a band cell owns its low faces, and its
// high faces whose other cell is outside the band), and sums are made per grid row or per
// fixed chunk of the band and combined in order, so results are the same bit for bit for any
// thread count.
#include "cfd/vof_advection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cfd/vof_kernels.hpp"
#include "core/vec3.hpp"

namespace millsim {
namespace {

constexpr int margin = fluid_grid_margin;

// interFoam regularises the normal with 1e-8 / (mean cell size); the same here, per cell edge.
constexpr double normal_regularisation_cells = 1e-8;

// Band cells per partial sum: sums over the band do not depend on the thread count.
constexpr std::size_t band_chunk = 256;

// A face takes part in transport only if it is open and joins two open cells.
bool connects(const OpenGeometry& geometry, int d, std::size_t face, std::size_t low,
              std::size_t high) {
  return geometry.aperture[d][face] > 0.0 && geometry.open[low] > 0.0 && geometry.open[high] > 0.0;
}

// Rows (j, k) of cells outside the closed margins; sums are formed per row, then in row order.
int inner_row_count(const FluidGrid& grid) {
  return std::max(0, grid.ny - 2 * margin) * std::max(0, grid.nz - 2 * margin);
}

template <class Body>  // body(row, j, k)
void for_each_inner_row(const FluidGrid& grid, Body&& body) {
  const int rows = inner_row_count(grid);
  const int rows_per_layer = grid.ny - 2 * margin;
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    body(row, margin + row % rows_per_layer, margin + row / rows_per_layer);
  }
}

// Index steps between neighbouring cells and between a cell's low and high faces, per axis.
struct Steps {
  std::array<std::size_t, 3> cell, face;
  explicit Steps(const FluidGrid& grid)
      : cell{cell_stride(grid, 0), cell_stride(grid, 1), cell_stride(grid, 2)},
        face{face_stride(grid, 0), face_stride(grid, 1), face_stride(grid, 2)} {}
};

VofBandCell band_cell(const FluidGrid& grid, int i, int j, int k) {
  return {grid.cell(i, j, k),
          {grid.face(0, i, j, k), grid.face(1, i, j, k), grid.face(2, i, j, k)}};
}

// body(cell) for every band cell, threads over the band in static chunks.
template <class Body>
void for_each_band_cell(const VofWorkspace& ws, Body&& body) {
  const auto n = static_cast<std::ptrdiff_t>(ws.band.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t b = 0; b < n; ++b) body(ws.band[static_cast<std::size_t>(b)]);
}

// A band cell's entry of ws.in_band: bit 0 set (in the band), and bit 1 + 2 d (2 + 2 d) where
// its low (high) face along d joins it to an open neighbour (`connects`), marked once per step by
// build_band. Outside the band the entry is 0.
constexpr unsigned char in_band_bit = 1;
inline unsigned char low_face_bit(int d) {
  return static_cast<unsigned char>(2u << (2 * d));
}
inline unsigned char high_face_bit(int d) {
  return static_cast<unsigned char>(4u << (2 * d));
}

// The faces of the band, each once: body(d, face, low cell, high cell, connected), connected as
// `connects` for the face. A band cell owns its three low faces and those high faces whose high
// cell is not in the band.
template <class Body>
void for_each_band_face(const Steps& st, const VofWorkspace& ws, Body&& body) {
  for_each_band_cell(ws, [&](const VofBandCell& b) {
    const std::size_t c = b.cell;
    const unsigned char marks = ws.in_band[c];
    for (int d = 0; d < 3; ++d) {
      const std::size_t step = st.cell[d];
      body(d, b.low_face[d], c - step, c, (marks & low_face_bit(d)) != 0);
      if (!ws.in_band[c + step])
        body(d, b.low_face[d] + st.face[d], c, c + step, (marks & high_face_bit(d)) != 0);
    }
  });
}

// The faces of a band cell that join it to an open neighbour (`connects`, from its marks in
// ws.in_band): body(d, face, neighbour, into), into = +1 where a positive face flux enters the
// cell (its low face), -1 where it leaves.
template <class Body>
void for_each_connected_band_face(const Steps& st, const VofWorkspace& ws, const VofBandCell& b,
                                  Body&& body) {
  const std::size_t c = b.cell;
  const unsigned char marks = ws.in_band[c];
  for (int d = 0; d < 3; ++d) {
    const std::size_t step = st.cell[d];
    const std::size_t low_face = b.low_face[d];
    if (marks & low_face_bit(d)) body(d, low_face, c - step, 1.0);
    if (marks & high_face_bit(d)) body(d, low_face + st.face[d], c + step, -1.0);
  }
}

// sum over the six faces of a cell of the outward (F - own phi): the slurry the cell loses
// beyond what its own alpha carries out with the volume flux (zero in a cell whose faces all
// carry its own pure value).
double excess_outflow(const Steps& st, const FaceField& flux, const FaceField& volume_flux,
                      const VofBandCell& b, double own) {
  double net = 0.0;
  for (int d = 0; d < 3; ++d) {
    const std::size_t low_face = b.low_face[d];
    const std::size_t high_face = low_face + st.face[d];
    net += (flux[d][high_face] - own * volume_flux[d][high_face]) -
           (flux[d][low_face] - own * volume_flux[d][low_face]);
  }
  return net;
}

struct OutflowPeak {
  double rate = 0.0;  // 1/s
  int i = -1, j = -1, k = -1;
};

// Compensated (Neumaier) sum: the error does not grow with the number of terms.
struct CompensatedSum {
  double sum = 0.0, correction = 0.0;
  // Adding 0 (either sign) leaves sum and correction as they are (neither is ever -0), so the
  // sums below skip the zero terms of the cells without slurry.
  void add(double x) {
    const double t = sum + x;
    correction += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + correction; }
};

// The open cell with the largest outflow rate (the first in index order on ties), after
// checking that no flux crosses a closed face or touches a closed cell: the transport ignores
// such faces, so their flux would break the balance that bounds alpha. With `alpha`, also the
// slurry volume sum alpha open over the box (m^3 / h^3) and the band's seeds in ws.seed.
OutflowPeak scan_cells(const FluidGrid& grid, const OpenGeometry& geometry,
                       const FaceField& volume_flux, const std::vector<double>* open_after,
                       const std::vector<double>* alpha, VofWorkspace* ws, double* volume) {
  const int rows = grid.ny * grid.nz;
  std::vector<OutflowPeak> row_peak(static_cast<std::size_t>(rows));
  std::vector<int> row_bad_cell(static_cast<std::size_t>(rows), -1);
  std::vector<CompensatedSum> row_volume(alpha ? static_cast<std::size_t>(rows) : 0);
  const double h3 = grid.cell_volume();
  const Steps steps(grid);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % grid.ny, k = row / grid.ny;
    OutflowPeak& peak = row_peak[static_cast<std::size_t>(row)];
    const bool inner = j >= margin && j < grid.ny - margin && k >= margin && k < grid.nz - margin;
    // Along the row the cell and its three low faces advance by one per i; the row's indices
    // and arrays are held in locals (the byte stores to ws->seed may alias anything).
    const int nx = grid.nx;
    const std::size_t row_cell = grid.cell(0, j, k);
    const std::array<std::size_t, 3> row_face{grid.face(0, 0, j, k), grid.face(1, 0, j, k),
                                              grid.face(2, 0, j, k)};
    const std::array<const double*, 3> flux_of{volume_flux[0].data(), volume_flux[1].data(),
                                               volume_flux[2].data()};
    const std::array<const double*, 3> aperture_of{
        geometry.aperture[0].data(), geometry.aperture[1].data(), geometry.aperture[2].data()};
    const double* open_of = geometry.open.data();
    unsigned char* seed_of = ws ? ws->seed.data() : nullptr;
    for (int i = 0; i < nx; ++i) {
      const std::size_t c = row_cell + static_cast<std::size_t>(i);
      if (seed_of) seed_of[c] = 0;
      double outflow = 0.0, touching = 0.0, through_closed_face = 0.0;
      for (int d = 0; d < 3; ++d) {
        const std::size_t low_face = row_face[d] + static_cast<std::size_t>(i);
        const double in_low = flux_of[d][low_face];
        const double out_high = flux_of[d][low_face + steps.face[d]];
        outflow += std::max(out_high, 0.0) + std::max(-in_low, 0.0);
        touching += std::abs(in_low) + std::abs(out_high);
        if (!(aperture_of[d][low_face] > 0.0)) through_closed_face += std::abs(in_low);
      }
      const double open = open_of[c];
      if (!std::isfinite(touching) || (open <= 0.0 && touching != 0.0) ||
          through_closed_face != 0.0) {
        row_bad_cell[static_cast<std::size_t>(row)] = i;
        break;
      }
      if (open <= 0.0) continue;
      // A stage starts from either volume when the fluid volume changes (two SSP stages).
      const double smallest = open_after ? std::min(open, (*open_after)[c]) : open;
      const double rate = cell_outflow_rate(outflow, smallest * h3);
      if (rate > peak.rate) peak = {rate, i, j, k};
      if (!alpha || !inner || i < margin || i >= nx - margin) continue;
      const double* alpha_of = alpha->data();
      const double a = alpha_of[c];
      const double slurry = a * open;
      if (slurry != 0.0) row_volume[static_cast<std::size_t>(row)].add(slurry);
      bool seed = a > 0.0 && a < 1.0;
      // A neighbour of another alpha makes a seed if its face joins the two cells; the faces'
      // apertures are read only for such neighbours (rare away from the interface).
      for (int d = 0; d < 3 && !seed; ++d) {
        const std::size_t step = steps.cell[d];
        const std::size_t low_face = row_face[d] + static_cast<std::size_t>(i);
        seed = (alpha_of[c - step] != a && connects(geometry, d, low_face, c - step, c)) ||
               (alpha_of[c + step] != a &&
                connects(geometry, d, low_face + steps.face[d], c, c + step));
      }
      seed_of[c] = seed ? 1 : 0;
    }
  }
  OutflowPeak peak;
  CompensatedSum total;
  for (int row = 0; row < rows; ++row) {
    const int bad = row_bad_cell[static_cast<std::size_t>(row)];
    if (bad >= 0) {
      std::ostringstream message;
      message << "slurry-fraction advection: the volume flux on the faces of cell (" << bad << ", "
              << row % grid.ny << ", " << row / grid.ny
              << ") is not finite, crosses a closed face or touches a closed cell (open "
                 "fraction "
              << geometry.open[grid.cell(bad, row % grid.ny, row / grid.ny)]
              << "); closed faces and cells must carry zero flux";
      throw std::invalid_argument(message.str());
    }
    if (row_peak[static_cast<std::size_t>(row)].rate > peak.rate) {
      peak = row_peak[static_cast<std::size_t>(row)];
    }
    if (alpha) {
      total.add(row_volume[static_cast<std::size_t>(row)].sum);
      total.add(row_volume[static_cast<std::size_t>(row)].correction);
    }
  }
  if (volume) *volume = total.value() * h3;
  return peak;
}

// The band: the seeds and their open neighbours, listed in cell order (ws.band) and marked
// (ws.in_band).
void build_band(const FluidGrid& grid, const OpenGeometry& geometry, VofWorkspace& ws) {
  const int rows = inner_row_count(grid);
  const int rows_per_layer = grid.ny - 2 * margin;
  const Steps steps(grid);
  std::vector<std::size_t>& count = ws.row_count;
  count.assign(static_cast<std::size_t>(rows) + 1, 0);
  for_each_inner_row(grid, [&](int row, int j, int k) {
    std::size_t n = 0;
    for (int i = margin; i < grid.nx - margin; ++i) {
      const std::size_t c = grid.cell(i, j, k);
      bool in = ws.seed[c] != 0;
      // A seed neighbour adds the cell if their face joins them (apertures read only then).
      if (!in && geometry.open[c] > 0.0)
        for (int d = 0; d < 3 && !in; ++d) {
          const std::size_t step = steps.cell[d];
          const std::size_t low_face = grid.face(d, i, j, k);
          in = (ws.seed[c - step] != 0 && connects(geometry, d, low_face, c - step, c)) ||
               (ws.seed[c + step] != 0 &&
                connects(geometry, d, low_face + steps.face[d], c, c + step));
        }
      unsigned char marks = 0;
      if (in) {
        marks = in_band_bit;
        for (int d = 0; d < 3; ++d) {
          const std::size_t step = steps.cell[d];
          const std::size_t low_face = grid.face(d, i, j, k);
          if (connects(geometry, d, low_face, c - step, c)) marks |= low_face_bit(d);
          if (connects(geometry, d, low_face + steps.face[d], c, c + step))
            marks |= high_face_bit(d);
        }
      }
      ws.in_band[c] = marks;
      n += in ? 1 : 0;
    }
    count[static_cast<std::size_t>(row) + 1] = n;
  });
  for (int row = 0; row < rows; ++row)
    count[static_cast<std::size_t>(row) + 1] += count[static_cast<std::size_t>(row)];
  ws.band.resize(count[static_cast<std::size_t>(rows)]);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = margin + row % rows_per_layer, k = margin + row / rows_per_layer;
    std::size_t at = count[static_cast<std::size_t>(row)];
    for (int i = margin; i < grid.nx - margin; ++i) {
      const std::size_t c = grid.cell(i, j, k);
      if (ws.in_band[c]) ws.band[at++] = band_cell(grid, i, j, k);
    }
  }
}

void check_sizes(const FluidGrid& grid, const OpenGeometry& geometry, const FaceField& volume_flux,
                 const std::vector<double>& alpha) {
  bool ok = geometry.open.size() == grid.cell_count() && alpha.size() == grid.cell_count();
  for (int d = 0; d < 3; ++d) {
    ok = ok && geometry.aperture[d].size() == grid.face_count(d) &&
         volume_flux[d].size() == grid.face_count(d);
  }
  if (!ok) {
    throw std::invalid_argument(
        "slurry-fraction advection: alpha, open fractions, apertures and fluxes must have one "
        "value per cell or face of the grid");
  }
  if (grid.nx < 2 * margin || grid.ny < 2 * margin || grid.nz < 2 * margin || !(grid.h > 0.0)) {
    throw std::invalid_argument(
        "slurry-fraction advection: the grid needs a positive cell size and its closed margins");
  }
}

// Cell-centred grad(alpha) of the band cells by central differences; a wall neighbour takes
// the cell's own value (zero normal gradient at walls), so closed cells are never read.
// Outside the band alpha is uniform around each cell: the gradient there is zero.
void slurry_fraction_gradient(const FluidGrid& grid, const std::vector<double>& alpha,
                              VofWorkspace& ws, const std::vector<unsigned char>* only) {
  const double inverse_span = 0.5 / grid.h;
  const Steps steps(grid);
  for_each_band_cell(ws, [&](const VofBandCell& b) {
    const std::size_t c = b.cell;
    if (only && !(*only)[c]) {
      ws.gradient[c] = Vec3();
      return;
    }
    std::array<double, 3> below{alpha[c], alpha[c], alpha[c]};
    std::array<double, 3> above = below;
    for_each_connected_band_face(steps, ws, b,
                                 [&](int d, std::size_t, std::size_t neighbour, double into) {
                                   (into > 0.0 ? below : above)[d] = alpha[neighbour];
                                 });
    for (int d = 0; d < 3; ++d) ws.gradient[c][d] = (above[d] - below[d]) * inverse_span;
  });
}

// The cell volumes of an Euler stage: open fractions at its start and end (the same array
// when the fluid volume does not change).
struct StageVolumes {
  const std::vector<double>& before;
  const std::vector<double>& after;
};

// One forward-Euler flux-corrected stage from alpha: the limited slurry flux F = F_L + lambda A
// on the band's faces (zero where no slurry can pass).
// With `only`, the band cells outside it are known to see their own pure value on every face
// (the first stage's non-seed cells): their fluxes are phi alpha and they are not changed, so
// their gradient is 0, alpha_L = alpha, and no limiter reads their factors.
void limited_slurry_flux(const FluidGrid& grid, const OpenGeometry& geometry,
                         const FaceField& volume_flux, double dt, const VofOptions& options,
                         const std::vector<double>& alpha, const StageVolumes& volumes,
                         VofWorkspace& ws, FaceField& flux,
                         const std::vector<unsigned char>* only = nullptr) {
  const double h3 = grid.cell_volume();
  const Steps steps(grid);

  // Face fluxes: F_L into flux, A = F_H - F_L. The high-order flux is van Leer's upwind-biased
  // face value plus the compression flux, whose normal uses the compact difference across the
  // face and the mean of the two cells' gradients along it.
  if (options.compression > 0.0) slurry_fraction_gradient(grid, alpha, ws, only);
  const auto skipped = [&](std::size_t c) { return only && !(*only)[c]; };
  const double regularisation = normal_regularisation_cells / grid.h;
  for_each_band_face(
      steps, ws, [&](int d, std::size_t f, std::size_t low, std::size_t high, bool connected) {
        const double phi = volume_flux[d][f];
        flux[d][f] = 0.0;
        ws.antidiffusive[d][f] = 0.0;
        if (phi == 0.0 || !connected) return;
        // Between two cells of one pure value every flux is phi times it (van Leer's slope and the
        // compression vanish exactly): A = 0.
        if (alpha[low] == alpha[high] && (alpha[low] == 0.0 || alpha[low] == 1.0)) {
          flux[d][f] = phi * alpha[low];
          return;
        }
        const std::size_t step = steps.cell[d], fstep = steps.face[d];
        flux[d][f] = donor_cell_slurry_flux(phi, alpha[low], alpha[high]);
        const bool forward = phi >= 0.0;
        const std::size_t donor = forward ? low : high, receiver = forward ? high : low;
        const std::size_t behind = forward ? low - step : high + step;
        // The donor's face to the cell behind it: from the donor's marks if it is in the band.
        const unsigned char donor_marks = ws.in_band[donor];
        const bool behind_open =
            donor_marks != 0 ? (donor_marks & (forward ? low_face_bit(d) : high_face_bit(d))) != 0
            : forward        ? connects(geometry, d, f - fstep, behind, low)
                             : connects(geometry, d, f + fstep, high, behind);
        const double alpha_behind = behind_open ? alpha[behind] : alpha[donor];
        double high_order = phi * van_leer_face_value(alpha_behind, alpha[donor], alpha[receiver]);
        if (options.compression > 0.0) {
          const Vec3 g_low = ws.in_band[low] ? ws.gradient[low] : Vec3();
          const Vec3 g_high = ws.in_band[high] ? ws.gradient[high] : Vec3();
          Vec3 face_gradient = 0.5 * (g_low + g_high);
          face_gradient[d] = (alpha[high] - alpha[low]) / grid.h;
          const double normal =
              interface_normal_component(face_gradient[d], norm(face_gradient), regularisation);
          high_order += compression_slurry_flux(options.compression, phi, normal,
                                                0.5 * (alpha[low] + alpha[high]));
        }
        ws.antidiffusive[d][f] = high_order - flux[d][f];
      });

  // Donor-cell solution with the divergence compensation (bounded for any residual
  // divergence), and room to the local bounds, as slurry volume (m^3). Outside the band
  // alpha_L = alpha.
  for_each_band_cell(ws, [&](const VofBandCell& b) {
    const std::size_t c = b.cell;
    if (skipped(c)) {
      ws.alpha_low[c] = alpha[c];
      return;
    }
    ws.alpha_low[c] = compensated_fraction(alpha[c], alpha[c],
                                           excess_outflow(steps, flux, volume_flux, b, alpha[c]),
                                           dt, volumes.before[c] * h3, volumes.after[c] * h3);
  });
  for_each_band_cell(ws, [&](const VofBandCell& b) {
    const std::size_t c = b.cell;
    if (skipped(c)) return;
    const auto low = [&](std::size_t cell) {
      return ws.in_band[cell] ? ws.alpha_low[cell] : alpha[cell];
    };
    const double low_c = ws.alpha_low[c];
    double upper = std::max(alpha[c], low_c), lower = std::min(alpha[c], low_c);
    for_each_connected_band_face(steps, ws, b,
                                 [&](int, std::size_t, std::size_t neighbour, double) {
                                   const double l = low(neighbour);
                                   upper = std::max({upper, alpha[neighbour], l});
                                   lower = std::min({lower, alpha[neighbour], l});
                                 });
    const double volume = volumes.after[c] * h3;
    ws.room_up[c] = std::max(0.0, (std::min(upper, 1.0) - low_c) * volume);
    ws.room_down[c] = std::max(0.0, (low_c - std::max(lower, 0.0)) * volume);
  });

  // Limiter passes. The first is Zalesak's: a cell's inflow is limited as if none of its
  // outflow were granted. Later passes credit each cell with the opposite-signed flux granted
  // in the pass before. Factors only grow from pass to pass, so the credit never exceeds what
  // is granted in the current pass and every pass keeps the bounds.
  for_each_band_face(steps, ws, [&](int d, std::size_t f, std::size_t, std::size_t, bool) {
    ws.limiter_factor[d][f] = 0.0;
  });
  for (int pass = 0; pass < options.limiter_iterations; ++pass) {
    for_each_band_cell(ws, [&](const VofBandCell& b) {
      const std::size_t c = b.cell;
      if (skipped(c)) return;
      // Faces that carry no slurry have A = 0, so all six faces can be read unconditionally.
      double gain = 0.0, loss = 0.0, granted_gain = 0.0, granted_loss = 0.0;
      auto add = [&](double entering, double factor) {
        const double in = std::max(entering, 0.0), out = std::max(-entering, 0.0);
        gain += in;
        loss += out;
        granted_gain += factor * in;
        granted_loss += factor * out;
      };
      for (int d = 0; d < 3; ++d) {
        const std::size_t low_face = b.low_face[d];
        const std::size_t high_face = low_face + steps.face[d];
        add(ws.antidiffusive[d][low_face], ws.limiter_factor[d][low_face]);
        add(-ws.antidiffusive[d][high_face], ws.limiter_factor[d][high_face]);
      }
      ws.increase[c] = fct_cell_factor(ws.room_up[c], dt * granted_loss, dt * gain);
      ws.decrease[c] = fct_cell_factor(ws.room_down[c], dt * granted_gain, dt * loss);
    });
    // A face with A != 0 joins two band cells (outside the band alpha is uniform).
    for_each_band_face(
        steps, ws, [&](int d, std::size_t f, std::size_t low, std::size_t high, bool) {
          const double a = ws.antidiffusive[d][f];
          if (a == 0.0) return;
          ws.limiter_factor[d][f] = fct_face_factor(a, ws.increase[low], ws.decrease[low],
                                                    ws.increase[high], ws.decrease[high]);
        });
  }
  for_each_band_face(steps, ws, [&](int d, std::size_t f, std::size_t, std::size_t, bool) {
    const double a = ws.antidiffusive[d][f];
    if (a != 0.0) flux[d][f] += ws.limiter_factor[d][f] * a;
  });
}

struct Clipping {
  double volume = 0.0;     // m^3 of slurry removed or added
  double overshoot = 0.0;  // largest distance outside [0, 1]
};

// One update of the band cells: alpha_out = own + ((start - own) V_before - dt sum (F - own phi))
// / V_after with own = (start + other) / 2 (other = start for an Euler stage), then round-off
// outside [0, 1] clipped.
Clipping update_band(const FluidGrid& grid, const FaceField& flux, const FaceField& volume_flux,
                     double dt, const StageVolumes& volumes, const std::vector<double>& start,
                     const std::vector<double>& other, VofWorkspace& ws,
                     std::vector<double>& alpha_out, double snap = 0.0,
                     const std::vector<unsigned char>* only = nullptr) {
  const std::size_t chunks = (ws.band.size() + band_chunk - 1) / band_chunk;
  ws.chunk_volume.assign(chunks, 0.0);
  ws.chunk_overshoot.assign(chunks, 0.0);
  const double h3 = grid.cell_volume();
  const Steps steps(grid);
#pragma omp parallel for schedule(static)
  for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
    const std::size_t end = std::min(ws.band.size(), (chunk + 1) * band_chunk);
    double clipped = 0.0, overshoot = 0.0;
    for (std::size_t b = chunk * band_chunk; b < end; ++b) {
      const std::size_t c = ws.band[b].cell;
      if (only && !(*only)[c]) continue;  // unchanged: alpha_out already holds start there
      const double own = 0.5 * (start[c] + other[c]);
      const double volume = volumes.after[c] * h3;
      const double advanced = compensated_fraction(
          start[c], own, excess_outflow(steps, flux, volume_flux, ws.band[b], own), dt,
          volumes.before[c] * h3, volume);
      const double bounded = std::clamp(advanced, 0.0, 1.0);
      overshoot = std::max(overshoot, std::abs(advanced - bounded));
      clipped += std::abs(advanced - bounded) * volume;
      alpha_out[c] = bounded < snap ? 0.0 : (bounded > 1.0 - snap ? 1.0 : bounded);
    }
    ws.chunk_volume[chunk] = clipped;
    ws.chunk_overshoot[chunk] = overshoot;
  }
  Clipping total;
  for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
    total.volume += ws.chunk_volume[chunk];
    total.overshoot = std::max(total.overshoot, ws.chunk_overshoot[chunk]);
  }
  return total;
}

}  // namespace

double vof_outflow_rate(const FluidGrid& grid, const OpenGeometry& geometry,
                        const FaceField& volume_flux) {
  check_sizes(grid, geometry, volume_flux, geometry.open);
  return scan_cells(grid, geometry, volume_flux, nullptr, nullptr, nullptr, nullptr).rate;
}

VofStepStats advect_slurry_fraction(const FluidGrid& grid, const OpenGeometry& geometry,
                                    const FaceField& volume_flux, double dt,
                                    const VofOptions& options, std::vector<double>& alpha,
                                    FaceField* slurry_flux, VofWorkspace* workspace,
                                    const std::vector<double>* open_after) {
  check_sizes(grid, geometry, volume_flux, alpha);
  if (open_after != nullptr && open_after->size() != grid.cell_count())
    throw std::invalid_argument("slurry-fraction advection: open_after needs one value per cell");
  if (!(dt >= 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("slurry-fraction advection: dt must be finite and >= 0");
  }
  if (!(options.compression >= 0.0) || !std::isfinite(options.compression) ||
      options.limiter_iterations < 0 || !(options.snap_fraction >= 0.0) ||
      !(options.snap_fraction < 0.5)) {
    throw std::invalid_argument(
        "slurry-fraction advection: compression must be finite and >= 0, limiter_iterations "
        ">= 0, snap_fraction in [0, 0.5)");
  }
  VofWorkspace local;
  VofWorkspace& ws = workspace != nullptr ? *workspace : local;
  const std::size_t cells = grid.cell_count();
  if (ws.in_band.size() != cells) {
    // Sized once per grid; afterwards only band entries are written.
    ws.in_band.assign(cells, 0);
    ws.seed.assign(cells, 0);
    ws.alpha_low.assign(cells, 0.0);
    ws.stage_alpha.assign(cells, 0.0);
    ws.room_up.assign(cells, 0.0);
    ws.room_down.assign(cells, 0.0);
    ws.increase.assign(cells, 0.0);
    ws.decrease.assign(cells, 0.0);
    ws.gradient.assign(cells, Vec3());
    for (FaceField* field : {&ws.stage_flux, &ws.antidiffusive, &ws.limiter_factor, &ws.step_flux})
      for (int d = 0; d < 3; ++d) (*field)[d].assign(grid.face_count(d), 0.0);
  }

  // 1. Courant check, slurry volume and the band, in one pass.
  VofStepStats stats;
  double volume_before = 0.0;
  const OutflowPeak peak =
      scan_cells(grid, geometry, volume_flux, open_after, &alpha, &ws, &volume_before);
  stats.max_courant = peak.rate * dt;
  if (stats.max_courant > 1.0 + vof_courant_round_off) {
    std::ostringstream message;
    message << "slurry-fraction advection: cell (" << peak.i << ", " << peak.j << ", " << peak.k
            << ") has Courant number " << stats.max_courant << " > 1 at dt = " << dt
            << " s (open fraction " << geometry.open[grid.cell(peak.i, peak.j, peak.k)]
            << "); the largest stable dt is " << 1.0 / peak.rate << " s";
    throw std::runtime_error(message.str());
  }
  build_band(grid, geometry, ws);
  stats.band_cells = ws.band.size();

  // Cell volumes of the stages: V^n -> V^(n+1) for stage 1 and the step; stage 2 continues at
  // the same rate, V^(n+1) -> 2 V^(n+1) - V^n (docs/coupling.md section 5).
  const std::vector<double>& open_before = geometry.open;
  const std::vector<double>& open_new = open_after ? *open_after : open_before;
  if (open_after) {
    ws.stage_open.resize(open_new.size());
    for (std::size_t c = 0; c < open_new.size(); ++c)
      ws.stage_open[c] = 2.0 * open_new[c] - open_before[c];
  }
  const StageVolumes step_volumes{open_before, open_new};
  const StageVolumes second_volumes{open_new, open_after ? ws.stage_open : open_new};

  // 2. Stage 1: a limited Euler step from alpha^n gives F1 and alpha^(1) (outside the band
  // alpha^(1) = alpha^n).
  ws.stage_alpha = alpha;
  limited_slurry_flux(grid, geometry, volume_flux, dt, options, alpha, step_volumes, ws,
                      ws.stage_flux, &ws.seed);
  const Clipping first = update_band(grid, ws.stage_flux, volume_flux, dt, step_volumes, alpha,
                                     alpha, ws, ws.stage_alpha, 0.0, &ws.seed);
  // Stage 2 from alpha^(1) gives F2; 3. alpha^(n+1) is the update of alpha^n with the mean flux
  // (F1 + F2) / 2 and the mean compensation (alpha^n + alpha^(1)) / 2.
  limited_slurry_flux(grid, geometry, volume_flux, dt, options, ws.stage_alpha, second_volumes, ws,
                      ws.step_flux);
  for_each_band_face(Steps(grid), ws, [&](int d, std::size_t f, std::size_t, std::size_t, bool) {
    ws.step_flux[d][f] = 0.5 * (ws.stage_flux[d][f] + ws.step_flux[d][f]);
  });
  const Clipping last = update_band(grid, ws.step_flux, volume_flux, dt, step_volumes, alpha,
                                    ws.stage_alpha, ws, alpha, options.snap_fraction);
  stats.clipped_volume = last.volume;
  stats.max_overshoot = std::max(first.overshoot, last.overshoot);

  // 4. The volume the residual divergence made or lost (and any clipping), given back to the
  // interface cells in proportion to alpha (1 - alpha) V, which keeps them within [0, 1].
  const OpenGeometry after_geometry{open_new, geometry.aperture};
  const double volume_after = slurry_volume(grid, open_after ? after_geometry : geometry, alpha);
  const double excess = volume_after - volume_before;  // m^3
  const std::size_t chunks = (ws.band.size() + band_chunk - 1) / band_chunk;
  ws.chunk_weight.assign(chunks, 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
    const std::size_t end = std::min(ws.band.size(), (chunk + 1) * band_chunk);
    double w = 0.0;
    for (std::size_t b = chunk * band_chunk; b < end; ++b) {
      const std::size_t c = ws.band[b].cell;
      w += alpha[c] * (1.0 - alpha[c]) * open_new[c];
    }
    ws.chunk_weight[chunk] = w;
  }
  double weight = 0.0;  // m^3
  for (double w : ws.chunk_weight) weight += w;
  weight *= grid.cell_volume();
  stats.volume_correction = excess;
  if (excess != 0.0 && weight > 0.0) {
    // Within [0, 1] while |excess| <= weight; a larger excess is given back in part.
    const double share = std::clamp(excess / weight, -1.0, 1.0);
    for_each_band_cell(ws, [&](const VofBandCell& b) {
      const std::size_t c = b.cell;
      alpha[c] = std::clamp(alpha[c] - share * alpha[c] * (1.0 - alpha[c]), 0.0, 1.0);
    });
  }
  if (slurry_flux != nullptr) {
    // The slurry flux of every face: alpha phi from the donor outside the band.
    for (int d = 0; d < 3; ++d) {
      (*slurry_flux)[d].assign(grid.face_count(d), 0.0);
      const std::size_t step = cell_stride(grid, d);
      for (int k = margin; k < grid.nz - margin; ++k)
        for (int j = margin; j < grid.ny - margin; ++j)
          for (int i = margin + (d == 0); i < grid.nx - margin; ++i) {
            std::array<int, 3> at{i, j, k};
            if (at[d] < margin + 1) continue;
            const std::size_t high = grid.cell(i, j, k), low = high - step;
            const std::size_t f = grid.face(d, i, j, k);
            const double phi = volume_flux[d][f];
            (*slurry_flux)[d][f] =
                ws.in_band[low] || ws.in_band[high]
                    ? ws.step_flux[d][f]
                    : donor_cell_slurry_flux(phi, ws.stage_alpha[low], ws.stage_alpha[high]);
          }
    }
  }
  // Clear the band's marks for the next call.
  for_each_band_cell(ws, [&](const VofBandCell& b) { ws.in_band[b.cell] = 0; });
  return stats;
}

double slurry_volume(const FluidGrid& grid, const OpenGeometry& geometry,
                     const std::vector<double>& alpha) {
  if (alpha.size() != grid.cell_count() || geometry.open.size() != grid.cell_count()) {
    throw std::invalid_argument("slurry_volume: alpha and open fractions need one value per cell");
  }
  const auto rows = static_cast<std::size_t>(inner_row_count(grid));
  std::vector<CompensatedSum> row_sum(rows);
  for_each_inner_row(grid, [&](int row, int j, int k) {
    CompensatedSum& sum = row_sum[static_cast<std::size_t>(row)];
    for (int i = margin; i < grid.nx - margin; ++i) {
      const std::size_t c = grid.cell(i, j, k);
      const double open = geometry.open[c];
      if (!(open > 0.0)) continue;
      const double slurry = alpha[c] * open;
      if (slurry != 0.0) sum.add(slurry);
    }
  });
  CompensatedSum total;
  for (const CompensatedSum& sum : row_sum) {
    total.add(sum.sum);
    total.add(sum.correction);
  }
  return total.value() * grid.cell_volume();
}

}  // namespace millsim
