#include "dem/neighbour_list.hpp"

#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/bucket_places.hpp"
#include "hwy/highway.h"

namespace millsim {

namespace {

// Particles binned by a uniform grid over their bounding box (counting sort). The grid
// depends only on the positions and the cell size, so a permutation of the particles gives
// the same grid. Its slowest-varying axis is the longest side of the box (z when it ties): the
// spatial order then splits the particles into the threads' blocks across their narrowest
// section, where the pairs that join two blocks cost most (their balls' data passes between
// the cores' caches). In the quick slice (0.05 m long, 0.3 m across) z would cut the charge
// through its whole cross-section.
struct CellGrid {
  int order[3] = {0, 1, 2};                             // grid axis d is coordinate order[d]
  const double* axis[3] = {nullptr, nullptr, nullptr};  // the particles' coordinate of grid axis d
  double origin[3] = {0.0, 0.0, 0.0};                   // along grid axes 0 (fastest) to 2
  double inverse_size = 0.0;
  int nx = 1, ny = 1, nz = 1;        // cells along grid axes 0, 1, 2
  std::vector<std::uint32_t> cell;   // cell of each slot
  std::vector<std::uint32_t> start;  // per cell, into `slots`
  std::vector<std::uint32_t> slots;  // slots by cell, ascending within a cell

  static int coordinate(double x, double o, double inverse, int n) {
    return std::clamp(static_cast<int>((x - o) * inverse), 0, n - 1);
  }

  CellGrid(const Particles& p, double cell_size) {
    const std::size_t n = p.size();
    const double* xyz[3] = {p.position.x.data(), p.position.y.data(), p.position.z.data()};
    double low[3], high[3];
    for (int d = 0; d < 3; ++d) {
      low[d] = n ? *std::min_element(xyz[d], xyz[d] + n) : 0.0;
      high[d] = n ? *std::max_element(xyz[d], xyz[d] + n) : 0.0;
    }
    int slowest = 2;
    for (int d = 0; d < 2; ++d)
      if (high[d] - low[d] > high[slowest] - low[slowest]) slowest = d;
    int k = 0;
    for (int d = 0; d < 3; ++d)
      if (d != slowest) order[k++] = d;
    order[2] = slowest;
    bind(p);
    double lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = low[order[d]];
      hi[d] = high[order[d]];
    }
    // Grow the cells if the box would need an unreasonable number of them.
    double size = cell_size;
    auto count = [&](double s) {
      double c = 1.0;
      for (int d = 0; d < 3; ++d) c *= std::floor((hi[d] - lo[d]) / s) + 1.0;
      return c;
    };
    while (count(size) > 4.0 * static_cast<double>(n) + 1e6) size *= 1.25;
    for (int d = 0; d < 3; ++d) origin[d] = lo[d];
    inverse_size = 1.0 / size;
    nx = static_cast<int>((hi[0] - lo[0]) * inverse_size) + 1;
    ny = static_cast<int>((hi[1] - lo[1]) * inverse_size) + 1;
    nz = static_cast<int>((hi[2] - lo[2]) * inverse_size) + 1;
    const std::size_t cells = static_cast<std::size_t>(nx) * ny * nz;
    start.assign(cells + 1, 0);
    cell.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const int a = coordinate(axis[0][i], origin[0], inverse_size, nx);
      const int b = coordinate(axis[1][i], origin[1], inverse_size, ny);
      const int c = coordinate(axis[2][i], origin[2], inverse_size, nz);
      cell[i] = static_cast<std::uint32_t>((static_cast<std::size_t>(c) * ny + b) * nx + a);
      ++start[cell[i] + 1];
    }
    std::partial_sum(start.begin(), start.end(), start.begin());
    slots.resize(n);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) slots[fill[cell[i]]++] = static_cast<std::uint32_t>(i);
  }

  // Points the grid's axes at these particles' coordinates (after a permutation).
  void bind(const Particles& p) {
    const double* xyz[3] = {p.position.x.data(), p.position.y.data(), p.position.z.data()};
    for (int d = 0; d < 3; ++d) axis[d] = xyz[order[d]];
  }

  bool slots_in_cell_order() const {
    for (std::size_t i = 0; i + 1 < cell.size(); ++i)
      if (cell[i] > cell[i + 1]) return false;
    return true;
  }
};

// The slot of each particle id, or `none`: a table by id when the ids are dense (as the
// insertion makes them), a sorted search otherwise.
class SlotOfId {
 public:
  static constexpr std::uint32_t none = std::uint32_t(-1);

  explicit SlotOfId(const Particles& p) {
    const std::size_t n = p.size();
    std::int64_t low = 0, high = -1;
    for (std::int64_t id : p.id) {
      low = std::min(low, id);
      high = std::max(high, id);
    }
    if (low >= 0 && high < 4 * static_cast<std::int64_t>(n) + 1024) {
      dense_.assign(static_cast<std::size_t>(high + 1), none);
      for (std::size_t i = 0; i < n; ++i) dense_[p.id[i]] = static_cast<std::uint32_t>(i);
    } else {
      sparse_.resize(n);
      for (std::size_t i = 0; i < n; ++i) sparse_[i] = {p.id[i], static_cast<std::uint32_t>(i)};
      std::sort(sparse_.begin(), sparse_.end());
    }
  }

  std::uint32_t operator()(std::int64_t id) const {
    if (sparse_.empty())
      return id >= 0 && id < static_cast<std::int64_t>(dense_.size()) ? dense_[id] : none;
    const auto it = std::lower_bound(sparse_.begin(), sparse_.end(), std::make_pair(id, 0u));
    return it != sparse_.end() && it->first == id ? it->second : none;
  }

 private:
  std::vector<std::uint32_t> dense_;
  std::vector<std::pair<std::int64_t, std::uint32_t>> sparse_;
};

namespace hn = hwy::HWY_NAMESPACE;

// Appends to `out` the slots s of [a, b), s > i, whose spheres come within the skin of
// sphere i: positions read contiguously, a vector of candidates at a time (the particles are
// in cell order, so a run of cells is a run of slots).
void scan_slots(const Particles& p, double skin, std::uint32_t i, std::uint32_t a, std::uint32_t b,
                std::vector<std::int32_t>& out) {
  using D = hn::ScalableTag<double>;
  const D d;
  const hn::RebindToSigned<D> di;
  const std::size_t lanes = hn::Lanes(d);
  const double *x = p.position.x.data(), *y = p.position.y.data(), *z = p.position.z.data();
  const double* radius = p.radius.data();
  const auto xi = hn::Set(d, x[i]), yi = hn::Set(d, y[i]), zi = hn::Set(d, z[i]);
  const auto reach_i = hn::Set(d, radius[i] + skin);
  const auto self = hn::Set(di, static_cast<std::int64_t>(i));
  alignas(64) std::int64_t found[hn::MaxLanes(D())];
  for (std::uint32_t s = a; s < b; s += static_cast<std::uint32_t>(lanes)) {
    const auto valid = hn::FirstN(d, b - s);
    const auto dx = hn::MaskedLoad(valid, d, x + s) - xi;
    const auto dy = hn::MaskedLoad(valid, d, y + s) - yi;
    const auto dz = hn::MaskedLoad(valid, d, z + s) - zi;
    const auto reach = reach_i + hn::MaskedLoad(valid, d, radius + s);
    const auto slot = hn::Iota(di, s);
    const auto near = hn::And(hn::And(valid, dx * dx + dy * dy + dz * dz < reach * reach),
                              hn::RebindMask(d, slot > self));
    if (hn::AllFalse(d, near)) continue;
    const std::size_t count = hn::CompressStore(slot, hn::RebindMask(di, near), di, found);
    for (std::size_t c = 0; c < count; ++c) out.push_back(static_cast<std::int32_t>(found[c]));
  }
}

}  // namespace

double NeighbourList::cell_size(const Particles& p) const {
  const double max_radius = p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
  return 2.0 * max_radius + skin;
}

bool NeighbourList::needs_rebuild(const Particles& p) const {
  if (reference_position.size() != p.size()) return true;
  const double limit = 0.25 * skin * skin;  // (skin / 2)^2
  const std::size_t n = p.size();
  const double *x = p.position.x.data(), *y = p.position.y.data(), *z = p.position.z.data();
  const double *x0 = reference_position.x.data(), *y0 = reference_position.y.data(),
               *z0 = reference_position.z.data();
  int rebuild = 0;
#pragma omp parallel for simd schedule(static) reduction(| : rebuild)
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    rebuild |= dx * dx + dy * dy + dz * dz > limit ? 1 : 0;
  }
  return rebuild != 0;
}

std::vector<std::uint32_t> NeighbourList::spatial_order(const Particles& p) const {
  if (p.size() == 0) return {};
  CellGrid grid(p, cell_size(p));
  return grid.slots;
}

std::size_t NeighbourList::touching_count() const {
  std::size_t c = 0;
  for (std::uint8_t t : touching) c += t;
  return c;
}

namespace {

// The list of the particles in `grid` (built for their positions now), as NeighbourList::build.
void build_list(NeighbourList& nl, const Particles& p, CellGrid& grid, bool forward);

}  // namespace

void NeighbourList::build(const Particles& p) {
  CellGrid grid(p, cell_size(p));
  const bool forward = grid.slots_in_cell_order();
  build_list(*this, p, grid, forward);
}

void NeighbourList::sort_and_build(Particles& p) {
  // One grid for both: a permutation of the particles gives the same grid (CellGrid), whose
  // slots are then in cell order.
  CellGrid grid(p, cell_size(p));
  p.permute(grid.slots);
  grid.bind(p);
  std::iota(grid.slots.begin(), grid.slots.end(), 0u);
  build_list(*this, p, grid, true);
}

namespace {

void build_list(NeighbourList& nl, const Particles& p, CellGrid& grid, bool forward) {
  const std::size_t n = p.size();
  std::vector<std::uint32_t>& offset = nl.offset;
  std::vector<std::uint32_t>& row = nl.row;
  std::vector<std::int32_t>& partner = nl.partner;
  SpringArray& history = nl.history;
  std::vector<std::uint8_t>& touching = nl.touching;
  const std::vector<std::int64_t>& built_id = nl.built_id;
  std::vector<std::uint32_t>().swap(grid.cell);  // not needed below: memory for the lists

  // 1. The history of the pairs touching now, keyed by their ids, bucketed by the lower of
  //    the two slots they have now (a counting sort) and seen from that side. Each thread
  //    counts and then places the entries of its share of the old list; within a bucket the
  //    threads' pairs follow in thread order, so the buckets hold them in entry order, as one
  //    thread would.
  const int threads = omp_get_max_threads();
  std::vector<std::uint32_t> kept_start(n + 1, 0);
  std::vector<std::uint32_t> kept_other;  // the pair's other slot now
  SpringArray kept;                       // its spring (separate arrays: 16 bytes a pair)
  if (built_id.size() + 1 == offset.size()) {
    const SlotOfId slot_of(p);
    const std::size_t old_entries = partner.size();
    // Per thread (n buckets each): the count, and then the next place, of its pairs.
    std::vector<std::uint32_t> place(static_cast<std::size_t>(threads) * n);
    // Both passes find the two slots again (an array of owners would be 4 bytes per entry
    // more at the build's peak of memory).
    const auto slots_of = [&](std::size_t k, std::uint32_t& a, std::uint32_t& b) {
      a = slot_of(built_id[row[k]]);
      b = slot_of(built_id[partner[k]]);
      return a != SlotOfId::none && b != SlotOfId::none;
    };
#pragma omp parallel num_threads(threads)
    {
      const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
      const std::size_t team = static_cast<std::size_t>(omp_get_num_threads());
      const std::size_t k_begin = old_entries * t / team, k_end = old_entries * (t + 1) / team;
      std::uint32_t* const mine = place.data() + t * n;
      std::fill(mine, mine + n, 0u);
      std::uint32_t a, b;
      for (std::size_t k = k_begin; k < k_end; ++k)
        if (touching[k] && slots_of(k, a, b)) ++mine[std::min(a, b)];
#pragma omp barrier
#pragma omp single
      {
        places_from_thread_counts(place.data(), n, team, kept_start.data());
        const std::uint32_t at = kept_start[n];
        kept_other.resize(at);
        kept.x.resize(at);
        kept.y.resize(at);
        kept.z.resize(at);
      }
      for (std::size_t k = k_begin; k < k_end; ++k) {
        if (!touching[k] || !slots_of(k, a, b)) continue;
        const double sign = a < b ? 1.0 : -1.0;  // the spring is seen from the lower slot now
        const std::uint32_t q = mine[std::min(a, b)]++;
        kept_other[q] = std::max(a, b);
        kept.x[q] = static_cast<float>(sign * history.x[k]);
        kept.y[q] = static_cast<float>(sign * history.y[k]);
        kept.z[q] = static_cast<float>(sign * history.z[k]);
      }
    }
  }

  // 2. Candidate pairs from the cell grid, each thread's rows in its own list.
  const double *x = p.position.x.data(), *y = p.position.y.data(), *z = p.position.z.data();
  const double* radius = p.radius.data();
  const double skin_ = nl.skin;
  // Each thread's partners in its own cache line: the vectors' end pointers, written at every
  // push_back, shared one line before, and the two threads' builds ran slower than one's.
  struct alignas(64) Local {
    std::vector<std::int32_t> partners;
  };
  std::vector<Local> local(threads);
  // Thread t scans rows [first[t], first[t + 1]): the split that gave the threads equal entries
  // at the last build (the particles move little from one build to the next; the list itself
  // does not depend on the split). An even split of the rows left the thread with the denser
  // half of the charge 10-20 % more to scan, and outgrowing its reserved share.
  std::vector<std::size_t> first(threads + 1, n);
  const bool balanced =
      nl.scan_split.size() == static_cast<std::size_t>(threads) + 1 && nl.scan_split.back() == n;
  for (int t = 0; t < threads; ++t)
    first[t] = balanced ? nl.scan_split[t] : n * static_cast<std::size_t>(t) / threads;
  // The new rows' lengths go where the old offsets were (dead since step 1): no array more.
  offset.assign(n + 1, 0);
  // Room for a thread's share of the last list and a little more: grown by doubling from
  // empty, the lists overshot by up to twice and held old and new blocks while they grew.
  const std::size_t expected = partner.size() / static_cast<std::size_t>(threads);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    std::vector<std::int32_t>& mine = local[t].partners;
    mine.reserve(expected + expected / 16);
    for (std::size_t i = first[t]; i < first[t + 1]; ++i) {
      const std::size_t before = mine.size();
      const int ci =
          CellGrid::coordinate(grid.axis[0][i], grid.origin[0], grid.inverse_size, grid.nx);
      const int cj =
          CellGrid::coordinate(grid.axis[1][i], grid.origin[1], grid.inverse_size, grid.ny);
      const int ck =
          CellGrid::coordinate(grid.axis[2][i], grid.origin[2], grid.inverse_size, grid.nz);
      if (forward) {
        // The cell itself and the 13 after it in linear order: the rest of i's run of three
        // cells along x, then the 4 runs above it (dj = +1 at dk = 0, all dj at dk = +1).
        const auto run = [&](int k, int j, int from) {
          if (k >= grid.nz || j < 0 || j >= grid.ny) return;
          const std::size_t base = (static_cast<std::size_t>(k) * grid.ny + j) * grid.nx;
          const std::size_t first = base + std::max(from, 0),
                            last = base + std::min(ci + 1, grid.nx - 1);
          scan_slots(p, skin_, static_cast<std::uint32_t>(i), grid.start[first],
                     grid.start[last + 1], mine);
        };
        run(ck, cj, ci);  // own cell (partners above i) and the next along x
        run(ck, cj + 1, ci - 1);
        for (int dj = -1; dj <= 1; ++dj) run(ck + 1, cj + dj, ci - 1);
      } else {
        for (int k = std::max(ck - 1, 0); k <= std::min(ck + 1, grid.nz - 1); ++k)
          for (int j = std::max(cj - 1, 0); j <= std::min(cj + 1, grid.ny - 1); ++j)
            for (int c = std::max(ci - 1, 0); c <= std::min(ci + 1, grid.nx - 1); ++c) {
              const std::size_t cell = (static_cast<std::size_t>(k) * grid.ny + j) * grid.nx + c;
              for (std::uint32_t s = grid.start[cell]; s < grid.start[cell + 1]; ++s) {
                const std::uint32_t other = grid.slots[s];
                if (other <= i) continue;
                const double reach = radius[i] + radius[other] + skin_;
                const double dx = x[other] - x[i], dy = y[other] - y[i], dz = z[other] - z[i];
                if (dx * dx + dy * dy + dz * dz < reach * reach)
                  mine.push_back(static_cast<std::int32_t>(other));
              }
            }
        std::sort(mine.begin() + before, mine.end());
      }
      offset[i + 1] = static_cast<std::uint32_t>(mine.size() - before);
    }
  }
  std::partial_sum(offset.begin(), offset.end(), offset.begin());
  const std::size_t entries = offset[n];
  nl.scan_split.assign(threads + 1, n);
  for (int t = 1, i = 0; t < threads; ++t) {
    while (static_cast<std::size_t>(i) < n &&
           offset[i] * static_cast<std::size_t>(threads) < entries * static_cast<std::size_t>(t))
      ++i;
    nl.scan_split[t] = static_cast<std::size_t>(i);
  }
  nl.scan_split[0] = 0;
  // The old entries are dead now (their springs are in `kept`). When the list outgrows its
  // arrays, free them before allocating the new ones, with room for the list to grow a little:
  // reallocated while the old arrays lived, the first build after a restart peaked at both
  // lists (6 MB more on the seed case).
  if (entries > partner.capacity()) {
    const std::size_t room = entries + entries / 16;
    std::vector<std::int32_t>().swap(partner);
    std::vector<std::uint32_t>().swap(row);
    std::vector<std::uint8_t>().swap(touching);
    history = SpringArray();
    partner.reserve(room);
    row.reserve(room);
    touching.reserve(room);
    history.reserve(room);
  }
  partner.resize(entries);
  row.resize(entries);
  history.assign(entries, Vec3{});
  touching.assign(entries, 0);

  // 3. Fill the arrays and restore the kept history of each row.
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const std::vector<std::int32_t>& mine = local[t].partners;
    std::size_t at = 0;
    for (std::size_t i = first[t]; i < first[t + 1]; ++i) {
      for (std::uint32_t k = offset[i]; k < offset[i + 1]; ++k) {
        partner[k] = mine[at++];
        row[k] = static_cast<std::uint32_t>(i);
      }
      for (std::uint32_t q = kept_start[i]; q < kept_start[i + 1]; ++q)
        for (std::uint32_t k = offset[i]; k < offset[i + 1]; ++k)
          if (static_cast<std::uint32_t>(partner[k]) == kept_other[q]) {
            history.x[k] = kept.x[q];
            history.y[k] = kept.y[q];
            history.z[k] = kept.z[q];
            touching[k] = 1;
            break;
          }
    }
  }
  nl.reference_position = p.position;
  nl.built_id = p.id;
  ++nl.builds;
#if defined(__GLIBC__)
  // The build's scratch (about 4 MB on the seed case) back to the system now that it is freed:
  // the arrays live in the heap (app/main.cpp), where freed pages would otherwise stay
  // resident. Measured: the same speed, 2 MB less peak memory. Not at every build: the pages
  // given back are faulted in again by the next build (1.6 % of the master thread's time in
  // the quick slice on two threads, where the list is rebuilt every 30 steps).
  if (nl.builds < 4 || nl.builds % 16 == 0) malloc_trim(0);
#endif
}

}  // namespace

}  // namespace millsim
