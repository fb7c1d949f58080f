// Driver of the geometric multigrid of multigrid_poisson.hpp: levels, sweeps, CG. Each loop
// runs over the row segments of active cells; threads split the segments (static schedule),
// every cell or coarse cell is written by one thread only, and sums go through per-segment
// partial sums added in segment order.
#include "cfd/multigrid_poisson.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace millsim {
namespace {

// Levels with fewer cells run their loops on one thread: the fork and join would cost more.
constexpr std::size_t min_cells_for_threads = std::size_t{1} << 14;
// Coarsening stops at this many cells or when no direction has more than two cells.
constexpr std::size_t coarsest_cells = 64;

}  // namespace

MultigridPoisson::MultigridPoisson(const FluidGrid& grid, const Options& options)
    : grid_(grid), options_(options) {
  if (grid.nx < 1 || grid.ny < 1 || grid.nz < 1)
    throw std::invalid_argument("MultigridPoisson: the grid has no cells");
  if (!(options.tolerance > 0.0) || options.max_iterations < 1 || options.pre_sweeps < 1 ||
      options.post_sweeps != options.pre_sweeps || options.coarsest_sweeps < 1)
    throw std::invalid_argument(
        "MultigridPoisson: tolerance > 0, max_iterations >= 1 and equal pre- and post-sweeps "
        ">= 1 (the V-cycle must be symmetric for CG)");
  build_levels();
}

void MultigridPoisson::build_levels() {
  std::array<int, 3> n{grid_.nx, grid_.ny, grid_.nz};
  std::array<int, 3> factor{1, 1, 1};
  for (;;) {
    Level level;
    level.nx = n[0];
    level.ny = n[1];
    level.nz = n[2];
    level.factor = factor;
    level.n = static_cast<std::size_t>(n[0]) * n[1] * n[2];
    level.sy = static_cast<std::size_t>(n[0]);
    level.sz = level.sy * n[1];
    level.pad = level.sz + level.sy + 1;
    const std::size_t size = level.n + 2 * level.pad;
    for (auto* v : {&level.gx, &level.gy, &level.gz, &level.inv_diag, &level.x, &level.b, &level.r})
      v->assign(size, 0.0);
    levels_.push_back(std::move(level));
    for (int d = 0; d < 3; ++d) factor[d] = n[d] > 2 ? 2 : 1;
    if (levels_.back().n <= coarsest_cells || factor == std::array<int, 3>{1, 1, 1} ||
        levels_.size() >= 16)
      break;
    for (int d = 0; d < 3; ++d) n[d] = (n[d] + factor[d] - 1) / factor[d];
  }
  const Level& top = levels_.front();
  for (auto* v : {&p_, &q_, &z_}) v->assign(top.n + 2 * top.pad, 0.0);
}

void MultigridPoisson::set_coefficients(const FaceField& coefficient) {
  Level& top = levels_.front();
  const FluidGrid& g = grid_;
  double* gx = top.gx.data() + top.pad;
  double* gy = top.gy.data() + top.pad;
  double* gz = top.gz.data() + top.pad;
  bool pattern_changed = pattern_.size() != top.n;
  if (pattern_changed) pattern_.assign(top.n, 0);
  int changed = 0;
#pragma omp parallel for schedule(static) reduction(| : changed)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j) {
      // Along a row the cell and the three faces below it all advance by one per i.
      const std::size_t row = g.cell(0, j, k);
      const double* fx = coefficient[0].data() + g.face(0, 0, j, k);
      const double* fy = coefficient[1].data() + g.face(1, 0, j, k);
      const double* fz = coefficient[2].data() + g.face(2, 0, j, k);
      std::uint8_t* bits_of = pattern_.data() + row;
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = row + static_cast<std::size_t>(i);
        // Faces on the outer boundary of the box are closed.
        gx[c] = i > 0 ? fx[i] : 0.0;
        gy[c] = j > 0 ? fy[i] : 0.0;
        gz[c] = k > 0 ? fz[i] : 0.0;
        const auto bits =
            static_cast<std::uint8_t>((gx[c] > 0.0) | (gy[c] > 0.0) << 1 | (gz[c] > 0.0) << 2);
        if (bits != bits_of[i]) {
          bits_of[i] = bits;
          changed = 1;
        }
      }
    }
  pattern_changed = pattern_changed || changed != 0;

  for (std::size_t l = 0; l < levels_.size(); ++l) {
    if (l > 0) coarsen_coefficients(l);
    Level& level = levels_[l];
    const double* lx = level.gx.data() + level.pad;
    const double* ly = level.gy.data() + level.pad;
    const double* lz = level.gz.data() + level.pad;
    double* inv = level.inv_diag.data() + level.pad;
    const auto n = static_cast<std::ptrdiff_t>(level.n);
    const std::ptrdiff_t sy = level.sy, sz = level.sz;
#pragma omp parallel for schedule(static) if (level.n >= min_cells_for_threads)
    for (std::ptrdiff_t c = 0; c < n; ++c) {
      const double diag = lx[c] + lx[c + 1] + ly[c] + ly[c + sy] + lz[c] + lz[c + sz];
      inv[c] = diag > 0.0 ? 1.0 / diag : 0.0;
    }
  }
  if (pattern_changed) {
    for (Level& level : levels_) find_segments(level);
    label_regions();
  }
  has_coefficients_ = true;
}

// Coarse face = sum of the fine faces it covers / the coarsening factor along its normal.
void MultigridPoisson::coarsen_coefficients(std::size_t l) {
  const Level& fine = levels_[l - 1];
  Level& coarse = levels_[l];
  const auto f = coarse.factor;
  const double* fg[3] = {fine.gx.data() + fine.pad, fine.gy.data() + fine.pad,
                         fine.gz.data() + fine.pad};
  double* cg[3] = {coarse.gx.data() + coarse.pad, coarse.gy.data() + coarse.pad,
                   coarse.gz.data() + coarse.pad};
  const std::array<int, 3> fn{fine.nx, fine.ny, fine.nz};
#pragma omp parallel for schedule(static) if (coarse.n * 8 >= min_cells_for_threads)
  for (int kc = 0; kc < coarse.nz; ++kc)
    for (int jc = 0; jc < coarse.ny; ++jc)
      for (int ic = 0; ic < coarse.nx; ++ic) {
        const std::size_t c = ic + coarse.sy * jc + coarse.sz * kc;
        const std::array<int, 3> lo{ic * f[0], jc * f[1], kc * f[2]};
        if (f == std::array<int, 3>{2, 2, 2} && lo[0] + 2 <= fn[0] && lo[1] + 2 <= fn[1] &&
            lo[2] + 2 <= fn[2]) {
          // A whole 2 x 2 x 2 block: the loops below unrolled, the additions in their order.
          const std::size_t b = lo[0] + fine.sy * lo[1] + fine.sz * lo[2];
          const std::size_t sy = fine.sy, sz = fine.sz;
          const std::array<std::array<std::size_t, 3>, 3> across{
              {{sy, sz, sy + sz}, {1, sz, sz + 1}, {1, sy, sy + 1}}};
          for (int d = 0; d < 3; ++d) {
            const double* v = fg[d] + b;
            double sum = 0.0;
            sum += v[0];
            sum += v[across[d][0]];
            sum += v[across[d][1]];
            sum += v[across[d][2]];
            cg[d][c] = sum / 2;
          }
          continue;
        }
        for (int d = 0; d < 3; ++d) {
          // The fine faces at the coarse cell's low face along d: fine index lo[d] along d,
          // the block's cells across.
          double sum = 0.0;
          if (lo[d] < fn[d]) {
            std::array<int, 3> hi{std::min(lo[0] + f[0], fn[0]), std::min(lo[1] + f[1], fn[1]),
                                  std::min(lo[2] + f[2], fn[2])};
            hi[d] = lo[d] + 1;
            for (int k = lo[2]; k < hi[2]; ++k)
              for (int j = lo[1]; j < hi[1]; ++j)
                for (int i = lo[0]; i < hi[0]; ++i) sum += fg[d][i + fine.sy * j + fine.sz * k];
          }
          cg[d][c] = sum / f[d];
        }
      }
}

void MultigridPoisson::find_segments(Level& level) const {
  level.segments.clear();
  level.active = 0;
  const double* inv = level.inv_diag.data() + level.pad;
  for (int k = 0; k < level.nz; ++k)
    for (int j = 0; j < level.ny; ++j) {
      const std::size_t row = level.sy * j + level.sz * k;
      for (int i = 0; i < level.nx;) {
        if (!(inv[row + i] > 0.0)) {
          ++i;
          continue;
        }
        Segment s;
        s.begin = row + i;
        s.j = j;
        s.k = k;
        s.parity = (i + j + k) & 1;
        while (i < level.nx && inv[row + i] > 0.0) ++i;
        s.end = row + i;
        level.active += s.end - s.begin;
        level.segments.push_back(s);
      }
    }
}

void MultigridPoisson::label_regions() {
  ++labellings_;
  const Level& top = levels_.front();
  const std::size_t n = top.n;
  const double* gx = top.gx.data() + top.pad;
  const double* gy = top.gy.data() + top.pad;
  const double* gz = top.gz.data() + top.pad;
  const double* inv = top.inv_diag.data() + top.pad;
  // Union-find in cell order through the open low faces; each root is its region's lowest cell.
  std::vector<std::size_t> parent(n);
  auto root = [&](std::size_t c) {
    while (parent[c] != c) c = parent[c] = parent[parent[c]];
    return c;
  };
  const std::size_t stride[3] = {1, top.sy, top.sz};
  const double* low[3] = {gx, gy, gz};
  for (std::size_t c = 0; c < n; ++c) {
    parent[c] = c;
    for (int d = 0; d < 3; ++d) {
      if (!(low[d][c] > 0.0)) continue;
      const std::size_t a = root(c), b = root(c - stride[d]);
      parent[std::max(a, b)] = std::min(a, b);
    }
  }
  component_.assign(n, -1);
  pinned_cell_.clear();
  component_size_.clear();
  active_cells_ = 0;
  for (std::size_t c = 0; c < n; ++c) {
    if (!(inv[c] > 0.0)) continue;
    const std::size_t r = root(c);
    if (r == c) {
      component_[c] = static_cast<int>(pinned_cell_.size());
      pinned_cell_.push_back(c);
      component_size_.push_back(0);
    } else {
      component_[c] = component_[r];
    }
    ++component_size_[static_cast<std::size_t>(component_[c])];
    ++active_cells_;
  }
  partial_.assign(top.segments.size(), 0.0);
  region_sum_.assign(pinned_cell_.size(), 0.0);
}

// One Gauss-Seidel sweep over the cells of one colour, (i + j + k) & 1 == colour. With
// zero_guess (the first sweep from x = 0) the other colour is set to 0 at the same time.
void MultigridPoisson::smooth(Level& level, int colour, bool zero_guess) const {
  const double* gx = level.gx.data() + level.pad;
  const double* gy = level.gy.data() + level.pad;
  const double* gz = level.gz.data() + level.pad;
  const double* inv = level.inv_diag.data() + level.pad;
  const double* b = level.b.data() + level.pad;
  double* x = level.x.data() + level.pad;
  const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(level.sy);
  const std::ptrdiff_t sz = static_cast<std::ptrdiff_t>(level.sz);
  const auto segments = static_cast<std::ptrdiff_t>(level.segments.size());
#pragma omp parallel for schedule(static) if (level.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = level.segments[static_cast<std::size_t>(s)];
    const auto begin = static_cast<std::ptrdiff_t>(seg.begin);
    const auto end = static_cast<std::ptrdiff_t>(seg.end);
    const std::ptrdiff_t first = begin + (seg.parity == colour ? 0 : 1);
    if (zero_guess) {
      for (std::ptrdiff_t c = begin + (seg.parity == colour ? 1 : 0); c < end; c += 2) x[c] = 0.0;
      for (std::ptrdiff_t c = first; c < end; c += 2) x[c] = b[c] * inv[c];
      continue;
    }
    // Each update reads only the other colour, and the y and z neighbours lie outside the
    // segment (one x row): the updates are independent, so they may run as vectors (each with
    // its own sum in the written order).
#pragma omp simd
    for (std::ptrdiff_t c = first; c < end; c += 2)
      x[c] = (b[c] + gx[c] * x[c - 1] + gx[c + 1] * x[c + 1] + gy[c] * x[c - sy] +
              gy[c + sy] * x[c + sy] + gz[c] * x[c - sz] + gz[c + sz] * x[c + sz]) *
             inv[c];
  }
}

// r = b - A x on the active cells.
void MultigridPoisson::residual(Level& level) const {
  const double* gx = level.gx.data() + level.pad;
  const double* gy = level.gy.data() + level.pad;
  const double* gz = level.gz.data() + level.pad;
  const double* b = level.b.data() + level.pad;
  const double* x = level.x.data() + level.pad;
  double* r = level.r.data() + level.pad;
  const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(level.sy);
  const std::ptrdiff_t sz = static_cast<std::ptrdiff_t>(level.sz);
  const auto segments = static_cast<std::ptrdiff_t>(level.segments.size());
#pragma omp parallel for schedule(static) if (level.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = level.segments[static_cast<std::size_t>(s)];
#pragma omp simd
    for (auto c = static_cast<std::ptrdiff_t>(seg.begin); c < static_cast<std::ptrdiff_t>(seg.end);
         ++c) {
      const double diag = gx[c] + gx[c + 1] + gy[c] + gy[c + sy] + gz[c] + gz[c + sz];
      r[c] = b[c] - diag * x[c] + gx[c] * x[c - 1] + gx[c + 1] * x[c + 1] + gy[c] * x[c - sy] +
             gy[c + sy] * x[c + sy] + gz[c] * x[c - sz] + gz[c + sz] * x[c + sz];
    }
  }
}

// b of each active coarse cell = the sum of its fine cells' residuals (0 on inactive cells).
void MultigridPoisson::restrict_residual(const Level& fine, Level& coarse) const {
  const double* r = fine.r.data() + fine.pad;
  double* b = coarse.b.data() + coarse.pad;
  const auto f = coarse.factor;
  const auto segments = static_cast<std::ptrdiff_t>(coarse.segments.size());
#pragma omp parallel for schedule(static) if (fine.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = coarse.segments[static_cast<std::size_t>(s)];
    const std::size_t row = coarse.sy * seg.j + coarse.sz * seg.k;
    const int j0 = seg.j * f[1], j1 = std::min(j0 + f[1], fine.ny);
    const int k0 = seg.k * f[2], k1 = std::min(k0 + f[2], fine.nz);
    for (std::size_t c = seg.begin; c < seg.end; ++c) {
      const int i0 = static_cast<int>(c - row) * f[0], i1 = std::min(i0 + f[0], fine.nx);
      double sum = 0.0;
      for (int k = k0; k < k1; ++k)
        for (int j = j0; j < j1; ++j)
          for (int i = i0; i < i1; ++i) sum += r[i + fine.sy * j + fine.sz * k];
      b[c] = sum;
    }
  }
}

// x_fine += x_coarse of the coarse cell holding it.
void MultigridPoisson::prolong(const Level& coarse, Level& fine) const {
  const double* xc = coarse.x.data() + coarse.pad;
  double* x = fine.x.data() + fine.pad;
  const auto f = coarse.factor;
  const auto segments = static_cast<std::ptrdiff_t>(fine.segments.size());
#pragma omp parallel for schedule(static) if (fine.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = fine.segments[static_cast<std::size_t>(s)];
    const std::size_t row = fine.sy * seg.j + fine.sz * seg.k;
    const std::size_t coarse_row = coarse.sy * static_cast<std::size_t>(seg.j / f[1]) +
                                   coarse.sz * static_cast<std::size_t>(seg.k / f[2]);
    // The coarse cell of fine cell i is i / f[0], stepped along the segment without dividing.
    const auto fx = static_cast<std::size_t>(f[0]);
    std::size_t coarse = coarse_row + (seg.begin - row) / fx, left = fx - (seg.begin - row) % fx;
    for (std::size_t c = seg.begin; c < seg.end; ++c) {
      x[c] += xc[coarse];
      if (--left == 0) {
        ++coarse;
        left = fx;
      }
    }
  }
}

// One V-cycle from a zero guess: x of level l approximates A^-1 b.
void MultigridPoisson::vcycle(std::size_t l) {
  Level& level = levels_[l];
  if (l + 1 == levels_.size()) {
    // Coarsest: the palindrome red, black, red, ..., black, red (a symmetric operator).
    smooth(level, 0, true);
    for (int s = 0; s < options_.coarsest_sweeps; ++s) {
      smooth(level, 1, false);
      smooth(level, 0, false);
    }
    return;
  }
  for (int s = 0; s < options_.pre_sweeps; ++s) {
    smooth(level, 0, s == 0);
    smooth(level, 1, false);
  }
  residual(level);
  restrict_residual(level, levels_[l + 1]);
  vcycle(l + 1);
  prolong(levels_[l + 1], level);
  for (int s = 0; s < options_.post_sweeps; ++s) {
    smooth(level, 1, false);
    smooth(level, 0, false);
  }
}

double MultigridPoisson::ordered_sum() const {
  double sum = 0.0;
  for (double v : partial_) sum += v;
  return sum;
}

double MultigridPoisson::apply(const double* v, double* y) {
  const Level& top = levels_.front();
  const double* gx = top.gx.data() + top.pad;
  const double* gy = top.gy.data() + top.pad;
  const double* gz = top.gz.data() + top.pad;
  const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(top.sy);
  const std::ptrdiff_t sz = static_cast<std::ptrdiff_t>(top.sz);
  const auto segments = static_cast<std::ptrdiff_t>(top.segments.size());
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = top.segments[static_cast<std::size_t>(s)];
    double dot = 0.0;
    for (auto c = static_cast<std::ptrdiff_t>(seg.begin); c < static_cast<std::ptrdiff_t>(seg.end);
         ++c) {
      const double diag = gx[c] + gx[c + 1] + gy[c] + gy[c + sy] + gz[c] + gz[c + sz];
      y[c] = diag * v[c] - (gx[c] * v[c - 1] + gx[c + 1] * v[c + 1] + gy[c] * v[c - sy] +
                            gy[c + sy] * v[c + sy] + gz[c] * v[c - sz] + gz[c + sz] * v[c + sz]);
      dot += v[c] * y[c];
    }
    partial_[static_cast<std::size_t>(s)] = dot;
  }
  return ordered_sum();
}

MultigridPoisson::Stats MultigridPoisson::solve(const std::vector<double>& rhs,
                                                std::vector<double>& x_out) {
  if (!has_coefficients_)
    throw std::logic_error("MultigridPoisson::solve called before set_coefficients");
  Level& top = levels_.front();
  const std::size_t cells = top.n;
  if (rhs.size() != cells)
    throw std::invalid_argument("MultigridPoisson: rhs has " + std::to_string(rhs.size()) +
                                " values, the grid " + std::to_string(cells) + " cells");
  if (x_out.empty()) x_out.assign(cells, 0.0);
  if (x_out.size() != cells)
    throw std::invalid_argument("MultigridPoisson: x has " + std::to_string(x_out.size()) +
                                " values, the grid " + std::to_string(cells) + " cells");
  Stats stats;
  const auto segments = static_cast<std::ptrdiff_t>(top.segments.size());
  const std::size_t pad = top.pad;

  // Compatibility, region by region (in cell order, one thread: a fixed order of additions).
  std::fill(region_sum_.begin(), region_sum_.end(), 0.0);
  double rhs_norm2 = 0.0;
  for (const Segment& seg : top.segments)
    for (std::size_t c = seg.begin; c < seg.end; ++c) {
      region_sum_[static_cast<std::size_t>(component_[c])] += rhs[c];
      rhs_norm2 += rhs[c] * rhs[c];
    }
  for (std::size_t r = 0; r < region_sum_.size(); ++r) {
    const double size = static_cast<double>(component_size_[r]);
    const double removed = std::abs(region_sum_[r]) / std::sqrt(size);
    if (rhs_norm2 > 0.0)
      stats.incompatibility = std::max(stats.incompatibility, removed / std::sqrt(rhs_norm2));
    region_sum_[r] /= size;  // now the mean
  }

  // b = rhs - mean into the residual r = b - A x, with x the guess (CG's r lives in level 0's b,
  // its preconditioned z in level 0's x).
  double* x = z_.data() + pad;  // the solution
  double* r = top.b.data() + pad;
  double* z = top.x.data() + pad;
  double* p = p_.data() + pad;
  double* q = q_.data() + pad;
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = top.segments[static_cast<std::size_t>(s)];
    double norm2 = 0.0;
    for (std::size_t c = seg.begin; c < seg.end; ++c) {
      // The negated (positive semi-definite) operator: A x = mean - rhs.
      const double b = region_sum_[static_cast<std::size_t>(component_[c])] - rhs[c];
      x[c] = x_out[c];
      r[c] = b;
      norm2 += b * b;
    }
    partial_[static_cast<std::size_t>(s)] = norm2;
  }
  const double b_norm = std::sqrt(ordered_sum());
  if (b_norm == 0.0) {
    std::fill(x_out.begin(), x_out.end(), 0.0);
    return stats;
  }
  apply(x, q);
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = top.segments[static_cast<std::size_t>(s)];
    double norm2 = 0.0;
    for (std::size_t c = seg.begin; c < seg.end; ++c) {
      r[c] -= q[c];
      norm2 += r[c] * r[c];
    }
    partial_[static_cast<std::size_t>(s)] = norm2;
  }
  double r_norm = std::sqrt(ordered_sum());
  const double target = options_.tolerance * b_norm;
  double rz = 0.0;
  int iteration = 0;
  while (r_norm > target && iteration < options_.max_iterations) {
    vcycle(0);  // z = M r
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
    for (std::ptrdiff_t s = 0; s < segments; ++s) {
      const Segment& seg = top.segments[static_cast<std::size_t>(s)];
      double dot = 0.0;
      for (std::size_t c = seg.begin; c < seg.end; ++c) dot += r[c] * z[c];
      partial_[static_cast<std::size_t>(s)] = dot;
    }
    const double rz_new = ordered_sum();
    const double beta = iteration == 0 ? 0.0 : rz_new / rz;
    rz = rz_new;
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
    for (std::ptrdiff_t s = 0; s < segments; ++s) {
      const Segment& seg = top.segments[static_cast<std::size_t>(s)];
      for (std::size_t c = seg.begin; c < seg.end; ++c) p[c] = z[c] + beta * p[c];
    }
    const double pq = apply(p, q);
    if (!(pq > 0.0) || !std::isfinite(pq) || !(rz > 0.0)) break;  // breakdown: judged below
    const double alpha = rz / pq;
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
    for (std::ptrdiff_t s = 0; s < segments; ++s) {
      const Segment& seg = top.segments[static_cast<std::size_t>(s)];
      double norm2 = 0.0;
      for (std::size_t c = seg.begin; c < seg.end; ++c) {
        x[c] += alpha * p[c];
        r[c] -= alpha * q[c];
        norm2 += r[c] * r[c];
      }
      partial_[static_cast<std::size_t>(s)] = norm2;
    }
    r_norm = std::sqrt(ordered_sum());
    ++iteration;
  }
  stats.iterations = iteration;
  stats.relative_residual = r_norm / b_norm;

  // Each region's gauge: its lowest cell at 0; inactive cells 0.
  const auto all = static_cast<std::ptrdiff_t>(cells);
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
  for (std::ptrdiff_t c = 0; c < all; ++c) x_out[static_cast<std::size_t>(c)] = 0.0;
#pragma omp parallel for schedule(static) if (top.active >= min_cells_for_threads)
  for (std::ptrdiff_t s = 0; s < segments; ++s) {
    const Segment& seg = top.segments[static_cast<std::size_t>(s)];
    for (std::size_t c = seg.begin; c < seg.end; ++c)
      x_out[c] = x[c] - x[pinned_cell_[static_cast<std::size_t>(component_[c])]];
  }
  if (!(stats.relative_residual <= options_.tolerance)) {
    std::ostringstream message;
    message << "MultigridPoisson: CG did not converge: relative residual "
            << stats.relative_residual << " after " << stats.iterations << " iterations (tolerance "
            << options_.tolerance << ", max_iterations " << options_.max_iterations << ")";
    throw std::runtime_error(message.str());
  }
  return stats;
}

}  // namespace millsim
