#include "dem/wall_contacts.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

namespace millsim {

MillLiners::MillLiners(std::vector<Liner> liners) : meshes(std::move(liners)) {
  const double everywhere = std::numeric_limits<double>::infinity();  // no slab: the whole mesh
  for (const Liner& l : meshes) {
    const TriangleMesh& m = l.mesh();
    for (int f = 0; f < m.facet_count(); ++f) {
      const auto& v = m.facet(f);
      const Triangle t{m.vertex(v[0]), m.vertex(v[1]), m.vertex(v[2])};
      inner_radius = std::min(inner_radius, axis_distance_in_slab(t, everywhere));
    }
  }
}

void WallContacts::rebuild(const Particles& p, const Mill* mill, const MillLiners& liners,
                           const std::vector<PlaneWall>& planes, double margin) {
  const std::size_t n = p.size();
  const double *x = p.position.x.data(), *y = p.position.y.data(), *z = p.position.z.data();
  std::vector<std::uint8_t> near(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double r = p.radius[i], reach = r + margin;
    bool close = false;
    if (mill) {
      const double rho2 = x[i] * x[i] + y[i] * y[i];
      const double inner = mill->radius() - mill->lifter_height() - reach;
      close = inner <= 0.0 || rho2 > inner * inner || std::abs(z[i]) > 0.5 * mill->length() - reach;
      close = close || liners.may_touch(rho2, reach);
    }
    for (const PlaneWall& w : planes)
      close = close || (x[i] - w.point.x) * w.normal.x + (y[i] - w.point.y) * w.normal.y +
                               (z[i] - w.point.z) * w.normal.z <
                           reach;
    near[i] = close ? 1 : 0;
  }
  std::vector<std::uint32_t> next;
  next.reserve(ball.size() + ball.size() / 8);
  for (std::size_t i = 0; i < n; ++i)
    if (near[i]) next.push_back(static_cast<std::uint32_t>(i));

  // Carry the history of the balls that stay candidates, matched by id: through a table by id
  // when the ids are dense (as the insertion makes them), a sorted search otherwise.
  std::int64_t low = 0, high = -1;
  for (std::int64_t id : ball_id) {
    low = std::min(low, id);
    high = std::max(high, id);
  }
  const bool dense = low >= 0 && high < 4 * static_cast<std::int64_t>(n) + 1024;
  std::vector<std::int32_t> old_of_id;
  std::vector<std::uint32_t> by_id;
  if (dense) {
    old_of_id.assign(static_cast<std::size_t>(high + 1), -1);
    for (std::size_t c = 0; c < ball_id.size(); ++c)
      old_of_id[static_cast<std::size_t>(ball_id[c])] = static_cast<std::int32_t>(c);
  } else {
    by_id.resize(ball.size());
    std::iota(by_id.begin(), by_id.end(), 0u);
    std::sort(by_id.begin(), by_id.end(),
              [&](std::uint32_t a, std::uint32_t b) { return ball_id[a] < ball_id[b]; });
  }
  const auto old_slot = [&](std::int64_t id) -> std::int64_t {
    if (dense) return id >= 0 && id <= high ? old_of_id[static_cast<std::size_t>(id)] : -1;
    const auto it =
        std::lower_bound(by_id.begin(), by_id.end(), id,
                         [&](std::uint32_t a, std::int64_t v) { return ball_id[a] < v; });
    return it != by_id.end() && ball_id[*it] == id ? static_cast<std::int64_t>(*it) : -1;
  };
  // The new arrays in the spares the last rebuild left (allocated only when the list grows:
  // a fresh pair of value-initialised arrays per rebuild was a quarter of this function's time),
  // each candidate's slots written once, in parallel.
  const std::size_t m = next.size();
  spare_part_.resize(m * slots);
  spare_history_.resize(m * slots);
  std::vector<std::int64_t> next_id(m);
  int* const new_part = spare_part_.data();
  Vec3* const new_history = spare_history_.data();
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < m; ++c) {
    next_id[c] = p.id[next[c]];
    const std::int64_t old = old_slot(next_id[c]);
    if (old < 0) {
      std::fill_n(new_part + c * slots, slots, -1);
      std::fill_n(new_history + c * slots, slots, Vec3{});
    } else {
      std::copy_n(part.begin() + old * slots, slots, new_part + c * slots);
      std::copy_n(history.begin() + old * slots, slots, new_history + c * slots);
    }
  }
  ball.swap(next);
  ball_id.swap(next_id);
  part.swap(spare_part_);
  history.swap(spare_history_);
  // The candidates are new: their facet caches start empty (the memory is kept).
  facet_cache.resize(m * liners.meshes.size());
  for (FacetCache& cache : facet_cache) cache.reach = -1.0;
}

}  // namespace millsim
