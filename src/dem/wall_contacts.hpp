// Ball-wall contacts: the candidate list of the balls within reach of a wall, rebuilt with
// the neighbour list, and their contact history (one slot per touching wall part, keyed by
// the particle id and the part). Only the candidates are tested against the walls each step.
//
// A ball moves less than half the skin between rebuilds, so a ball can touch a wall before
// the next rebuild only if it is within its radius plus half the skin (the `margin`) of that
// wall now. The bars and the liners
// turn with the mill, so the test for them is the annulus they sweep (radius above the bars'
// or the liners' inner radius, MillLiners), which does not depend on the angle.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "core/vec3.hpp"
#include "dem/particles.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"

namespace millsim {

// The mill's STL liners (geometry/liner.hpp) and the smallest distance of their facets from
// the axis, found once: a ball whose centre is nearer the axis than that less its reach
// touches none of them at any angle of the mill.
struct MillLiners {
  std::vector<Liner> meshes;
  double inner_radius = std::numeric_limits<double>::infinity();

  MillLiners() = default;
  explicit MillLiners(std::vector<Liner> liners);
  bool empty() const { return meshes.empty(); }
  // False when a sphere whose centre is at squared distance rho2 from the axis cannot reach
  // a liner within `reach`.
  bool may_touch(double rho2, double reach) const {
    const double inner = inner_radius - reach;
    return !meshes.empty() && (inner <= 0.0 || rho2 > inner * inner);
  }
};

class WallContacts {
 public:
  static constexpr int slots = max_wall_hits;

  std::vector<std::uint32_t> ball;    // slot of each candidate, ascending
  std::vector<std::int64_t> ball_id;  // its particle id (keys the history across rebuilds)
  std::vector<int> part;              // slots per candidate: touching part, or -1
  std::vector<Vec3> history;          // slots per candidate: tangential spring xi_t
  // Per candidate and liner (candidate c, liner l: c * liners + l): the facets near the ball,
  // emptied at each rebuild (a cache, not state: the contacts do not depend on it).
  std::vector<FacetCache> facet_cache;

  // Selects the candidates for the current positions and carries the history of those that
  // stay candidates (a ball that leaves the list had no wall contact within its reach).
  void rebuild(const Particles& p, const Mill* mill, const MillLiners& liners,
               const std::vector<PlaneWall>& planes, double margin);

  std::size_t size() const { return ball.size(); }

 private:
  std::vector<int> spare_part_;  // the arrays of the rebuild before last, reused
  std::vector<Vec3> spare_history_;
};

}  // namespace millsim
