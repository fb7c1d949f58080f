#include "coupling/particle_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <stdexcept>

#include "dem/sample_points.hpp"

namespace millsim {

namespace {

constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
constexpr double largest_sweep_weight = 1.0 / 6.0;  // keeps every sweep a convex average

}  // namespace

ParticleGrid::ParticleGrid(const FluidGrid& grid, const OpenGeometry& geometry,
                           const std::array<std::vector<unsigned char>, 3>& active,
                           double particle_diameter, const KernelOptions& options)
    : grid_(grid), geometry_(geometry), active_(active), inverse_h_(1.0 / grid.h) {
  if (options.sample_points == 29) {
    const auto points = unit_sample_points();
    unit_points_.assign(points.begin(), points.end());
  } else if (options.sample_points == 1) {
    unit_points_ = {Vec3{}};
  } else {
    throw std::invalid_argument("sample points: 29 or 1 expected");
  }
  axis_index_.resize(unit_points_.size());
  for (std::size_t k = 0; k < unit_points_.size(); ++k)
    for (int a = 0; a < 3; ++a) {
      // Distinct by bits (0.0 and -0.0 apart), so each point keeps its own coordinate.
      std::vector<double>& values = axis_values_[a];
      const double v = unit_points_[k][a];
      std::size_t i = 0;
      while (i < values.size() && std::memcmp(&values[i], &v, sizeof v) != 0) ++i;
      if (i == values.size()) values.push_back(v);
      axis_index_[k][a] = static_cast<std::uint8_t>(i);
    }
  for (int a = 0; a < 3; ++a) {
    const std::vector<double>& values = axis_values_[a];
    // point_key packs two counts of at most this many coordinates in 4 bits each.
    if (values.size() > 15) throw std::logic_error("sample points: over 15 coordinates per axis");
    axis_rank_[a].resize(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      std::size_t below = 0;
      for (std::size_t j = 0; j < values.size(); ++j)
        below += values[j] < values[i] || (values[j] == values[i] && j < i);
      axis_rank_[a][i] = static_cast<std::uint8_t>(below);
    }
    axis_count_[a] = static_cast<unsigned>(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) axis_sorted_[a][axis_rank_[a][i]] = values[i];
  }
  if (!(options.kernel_width >= 0.0) || !std::isfinite(options.kernel_width))
    throw std::invalid_argument("kernel width: a finite number >= 0 expected");
  // m sweeps of weight lambda spread a point over variance 2 m lambda h^2 per axis.
  const double sigma = 0.5 * options.kernel_width * particle_diameter;
  const double variance_per_sweep = 2.0 * largest_sweep_weight * grid.h * grid.h;
  sweeps_ = static_cast<int>(std::ceil(sigma * sigma / variance_per_sweep - 1e-12));
  weight_ = sweeps_ > 0 ? sigma * sigma / (2.0 * sweeps_ * grid.h * grid.h) : 0.0;

  // Closed cells hand what falls in them to the nearest open cell (breadth first, by faces).
  const std::size_t n = grid.cell_count();
  if (n >= none) throw std::invalid_argument("particle grid: more cells than 32-bit indices hold");
  receiver_.assign(n, none);
  std::deque<std::size_t> queue;
  for (std::size_t c = 0; c < n; ++c)
    if (geometry.open[c] > 0.0) {
      receiver_[c] = static_cast<std::uint32_t>(c);
      queue.push_back(c);
    }
  while (!queue.empty()) {
    const std::size_t c = queue.front();
    queue.pop_front();
    const int i = static_cast<int>(c % grid.nx), j = static_cast<int>((c / grid.nx) % grid.ny),
              k = static_cast<int>(c / (static_cast<std::size_t>(grid.nx) * grid.ny));
    const std::array<int, 3> ijk{i, j, k}, dims = grid.cell_dims();
    for (int d = 0; d < 3; ++d)
      for (int s : {-1, 1}) {
        if (ijk[d] + s < 0 || ijk[d] + s >= dims[d]) continue;
        const std::size_t nb = s > 0 ? c + cell_stride(grid, d) : c - cell_stride(grid, d);
        if (receiver_[nb] != none) continue;
        receiver_[nb] = receiver_[c];
        queue.push_back(nb);
      }
  }
  build_sweep_stencils();
}

// The diffusion's stencil per open cell, fixed with the geometry: open cells whose six faces
// are whole and lead to open cells take the plain 7-point stencil; the others keep their six
// neighbours (the cell itself where a face is closed or the grid ends) with the faces'
// apertures (0 where closed), in the same order, so that each sweep sums the same terms.
void ParticleGrid::build_sweep_stencils() {
  const FluidGrid& g = grid_;
  const std::array<int, 3> dims = g.cell_dims();
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.cell(i, j, k);
        if (geometry_.open[c] <= 0.0) continue;
        const std::array<int, 3> ijk{i, j, k};
        const auto c32 = static_cast<std::uint32_t>(c);
        BoundaryStencil b{c32, {}, {}};
        bool whole = true;
        for (int d = 0; d < 3; ++d) {
          const std::size_t f = g.face(d, i, j, k);
          for (int side = 0; side < 2; ++side) {
            const int slot = 2 * d + side;
            b.neighbour[slot] = c32;
            b.aperture[slot] = 0.0;
            const bool inside = side == 0 ? ijk[d] > 0 : ijk[d] + 1 < dims[d];
            if (inside) {
              const std::size_t nb = side == 0 ? c - cell_stride(g, d) : c + cell_stride(g, d);
              const double a = geometry_.aperture[d][side == 0 ? f : f + face_stride(g, d)];
              if (a > 0.0 && geometry_.open[nb] > 0.0) {
                b.neighbour[slot] = static_cast<std::uint32_t>(nb);
                b.aperture[slot] = a;
              }
            }
            whole = whole && b.aperture[slot] == 1.0;
          }
        }
        if (whole)
          interior_.push_back(c32);
        else
          boundary_.push_back(b);
      }
  for (const std::uint32_t c : interior_)
    if (!interior_runs_.empty() && interior_runs_.back().end == c)
      ++interior_runs_.back().end;
    else
      interior_runs_.push_back({c, c + 1});
}

std::size_t ParticleGrid::cell_of(const Vec3& x) const {
  const FluidGrid& g = grid_;
  auto index = [&](int d, int count) {
    const double t = std::floor((x[d] - g.origin[d]) / g.h);
    return static_cast<int>(std::clamp(t, 0.0, static_cast<double>(count - 1)));
  };
  return g.cell(index(0, g.nx), index(1, g.ny), index(2, g.nz));
}

void ParticleGrid::deposit(const Vec3& centre, double radius, double value,
                           std::vector<double>& field) const {
  const double share = value / static_cast<double>(unit_points_.size());
  std::uint32_t cells[29];
  point_cells(centre, radius, cells);
  for (std::size_t k = 0; k < unit_points_.size(); ++k) field[cells[k]] += share;
}

void ParticleGrid::point_cells(const Vec3& centre, double radius, std::uint32_t* out) const {
  const std::uint64_t key = point_key(centre, radius);
  if (key != no_key) {
    key_cells(key, out);
    return;
  }
  for (const Vec3& u : unit_points_) *out++ = receiver_[cell_of(centre + radius * u)];
}

// The common case: every point lies within one cell of the centre's cell (the outer shell is
// at 0.90853 R and R < h), away from the grid's edge. Then each point's cell follows from the
// centre's by a truncation per axis of fraction + (R / h) u + 1, which gives 0, 1 or 2. That
// sum rises with the coordinate u (each rounding is monotone), so along an axis the points one
// cell below are those of the n0 lowest distinct coordinates, those one cell above the n2
// highest: the key is the centre's cell (32 bits) and n0, n2 per axis (4 bits each).
std::uint64_t ParticleGrid::point_key(const Vec3& centre, double radius) const {
  const FluidGrid& g = grid_;
  const double inverse_h = inverse_h_;
  const std::array<int, 3> dims = g.cell_dims();
  std::array<int, 3> base{};
  std::array<double, 3> fraction{};
  bool near = radius < g.h;
  for (int a = 0; a < 3; ++a) {
    const double t = (centre[a] - g.origin[a]) * inverse_h;
    const double b = std::floor(t);
    near = near && b >= 1.0 && b <= dims[a] - 2.0;
    base[a] = static_cast<int>(b);
    fraction[a] = t - b;
  }
  if (!near) return no_key;
  std::uint64_t key = static_cast<std::uint64_t>(g.cell(base[0], base[1], base[2])) << 32;
  const double scale = radius * inverse_h;
  for (int a = 0; a < 3; ++a) {
    const std::vector<double>& values = axis_values_[a];
    unsigned low = 0, high = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const int shifted = static_cast<int>(fraction[a] + scale * values[i] + 1.0);
      low += shifted == 0;
      high += shifted == 2;
    }
    key |= static_cast<std::uint64_t>(low | high << 4) << (8 * a);
  }
  return key;
}

void ParticleGrid::key_cells(std::uint64_t key, std::uint32_t* out) const {
  const FluidGrid& g = grid_;
  const auto first = static_cast<std::ptrdiff_t>(key >> 32);
  const std::array<std::ptrdiff_t, 3> stride{1, g.nx, static_cast<std::ptrdiff_t>(g.nx) * g.ny};
  std::array<std::array<std::ptrdiff_t, sample_point_count>, 3> offset;
  for (int a = 0; a < 3; ++a) {
    const unsigned counts = static_cast<unsigned>(key >> (8 * a)) & 0xffu;
    const unsigned low = counts & 0xfu, high = counts >> 4;
    const std::vector<std::uint8_t>& rank = axis_rank_[a];
    const unsigned above = static_cast<unsigned>(rank.size()) - high;
    for (std::size_t i = 0; i < rank.size(); ++i)
      offset[a][i] = rank[i] < low ? -stride[a] : rank[i] >= above ? stride[a] : 0;
  }
  const std::uint32_t* receiver = receiver_.data();
  for (const std::array<std::uint8_t, 3>& i : axis_index_)
    *out++ = receiver[first + offset[0][i[0]] + offset[1][i[1]] + offset[2][i[2]]];
}

double ParticleGrid::sample(const Vec3& centre, double radius,
                            const std::vector<double>& field) const {
  double sum = 0.0;
  std::uint32_t cells[29];
  point_cells(centre, radius, cells);
  for (std::size_t k = 0; k < unit_points_.size(); ++k) sum += field[cells[k]];
  return sum / static_cast<double>(unit_points_.size());
}

void ParticleGrid::sweep(const double* f, double* next) const {
  const FluidGrid& g = grid_;
  const std::ptrdiff_t sy = g.nx, sz = static_cast<std::ptrdiff_t>(g.nx) * g.ny;
  const std::ptrdiff_t runs = static_cast<std::ptrdiff_t>(interior_runs_.size()),
                       boundary = static_cast<std::ptrdiff_t>(boundary_.size());
  const CellRun* run = interior_runs_.data();
  const double weight = weight_;
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t r = 0; r < runs; ++r)
    for (std::ptrdiff_t c = run[r].begin; c < run[r].end; ++c) {
      const double centre = f[c];
      double change = 0.0;
      change += f[c - 1] - centre;
      change += f[c + 1] - centre;
      change += f[c - sy] - centre;
      change += f[c + sy] - centre;
      change += f[c - sz] - centre;
      change += f[c + sz] - centre;
      next[c] = centre + weight * change;
    }
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t n = 0; n < boundary; ++n) {
    const BoundaryStencil& b = boundary_[n];
    const double centre = f[b.cell];
    double change = 0.0;
    for (int slot = 0; slot < 6; ++slot)
      change += b.aperture[slot] * (f[b.neighbour[slot]] - centre);
    next[b.cell] = centre + weight * change;
  }
}

void ParticleGrid::smooth(std::vector<double>* const* fields, std::size_t count) const {
  if (sweeps_ == 0 || count == 0) return;
  const std::size_t cells = grid_.cell_count();
  for (std::vector<double>& buffer : scratch_)
    if (buffer.size() != cells) buffer.assign(cells, 0.0);
  // Sweep s reads the field (s = 0) or the buffer the sweep before wrote, and writes buffer A,
  // B, A, ... or, at the last sweep, the field. One sweep alone goes to A and back by a copy of
  // the open cells. The fields one after the other, through the same two buffers.
  const int sweeps = sweeps_;
  const auto interior = static_cast<std::ptrdiff_t>(interior_.size()),
             boundary = static_cast<std::ptrdiff_t>(boundary_.size());
#pragma omp parallel
  for (std::size_t q = 0; q < count; ++q) {
    double* field = fields[q]->data();
    for (int s = 0; s < sweeps; ++s) {
      const double* from = s == 0 ? field : scratch_[(s - 1) % 2].data();
      double* to = s == sweeps - 1 && s > 0 ? field : scratch_[s % 2].data();
      sweep(from, to);
#pragma omp barrier
    }
    if (sweeps == 1) {
      const double* from = scratch_[0].data();
#pragma omp for schedule(static) nowait
      for (std::ptrdiff_t n = 0; n < interior; ++n) field[interior_[n]] = from[interior_[n]];
#pragma omp for schedule(static)
      for (std::ptrdiff_t n = 0; n < boundary; ++n)
        field[boundary_[n].cell] = from[boundary_[n].cell];
    }
  }
}

std::vector<double> ParticleGrid::to_cells(const std::vector<double>& face_values, int d) const {
  std::vector<double> cells;
  to_cells(face_values, d, cells);
  return cells;
}

void ParticleGrid::to_cells(const std::vector<double>& face_values, int d,
                            std::vector<double>& cells) const {
  const FluidGrid& g = grid_;
  cells.resize(g.cell_count());
  const std::vector<unsigned char>& on = active_[d];
  const std::size_t fs = face_stride(g, d);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t f = g.face(d, i, j, k), f_hi = f + fs;
        const double w_lo = on[f] ? (on[f_hi] ? 0.5 : 1.0) : 0.0;
        const double w_hi = on[f_hi] ? (on[f] ? 0.5 : 1.0) : 0.0;
        cells[g.cell(i, j, k)] = w_lo * face_values[f] + w_hi * face_values[f_hi];
      }
}

// Each face gathers what its two cells give it (a cell gives its low face w_lo v_c and its high
// face w_hi v_c): one pass, each face written once. The two gifts are added in the order of a
// scatter over the cells by parity of their index along d (even cells first), cells of value 0
// giving nothing, so the sums are those of that scatter.
void ParticleGrid::add_to_faces(const std::vector<double>& cell_values, int d,
                                std::vector<double>& out) const {
  const FluidGrid& g = grid_;
  const std::vector<unsigned char>& on = active_[d];
  const std::ptrdiff_t fs = static_cast<std::ptrdiff_t>(face_stride(g, d)),
                       cs = static_cast<std::ptrdiff_t>(cell_stride(g, d));
  const std::array<int, 3> nd = g.face_dims(d), dims = g.cell_dims();
  const double* v = cell_values.data();
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nd[2]; ++k)
    for (int j = 0; j < nd[1]; ++j)
      for (int i = 0; i < nd[0]; ++i) {
        const std::array<int, 3> ijk{i, j, k};
        const int m = ijk[d];  // the face lies between cells m - 1 and m along d
        const auto f = static_cast<std::ptrdiff_t>(g.face(d, i, j, k));
        // The cell above the face, as index (past the grid's end when m = dims[d]).
        const auto hi = static_cast<std::ptrdiff_t>(
            i + static_cast<std::ptrdiff_t>(g.nx) * (j + static_cast<std::ptrdiff_t>(g.ny) * k));
        double from_hi = 0.0, from_lo = 0.0;
        const bool give_hi = m < dims[d] && v[hi] != 0.0, give_lo = m > 0 && v[hi - cs] != 0.0;
        if (give_hi) from_hi = (on[f] ? (on[f + fs] ? 0.5 : 1.0) : 0.0) * v[hi];
        if (give_lo) from_lo = (on[f] ? (on[f - fs] ? 0.5 : 1.0) : 0.0) * v[hi - cs];
        double sum = out[f];
        if (m % 2 == 0) {
          if (give_hi) sum += from_hi;
          if (give_lo) sum += from_lo;
        } else {
          if (give_lo) sum += from_lo;
          if (give_hi) sum += from_hi;
        }
        out[f] = sum;
      }
}

}  // namespace millsim
