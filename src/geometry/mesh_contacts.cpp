#include "geometry/mesh_contacts.hpp"

#include <algorithm>
#include <numeric>

namespace millsim {
namespace {

bool facet_has_vertex(const TriangleMesh& mesh, int f, int v) {
  const std::array<int, 3>& corners = mesh.facet(f);
  return corners[0] == v || corners[1] == v || corners[2] == v;
}

bool facet_has_edge(const TriangleMesh& mesh, int f, int e) {
  const std::array<int, 3>& edges = mesh.facet_edges(f);
  return edges[0] == e || edges[1] == e || edges[2] == e;
}

bool facets_share_a_vertex(const TriangleMesh& mesh, int f, int g) {
  for (int v : mesh.facet(f))
    if (facet_has_vertex(mesh, g, v)) return true;
  return false;
}

bool same_feature(const MeshPoint& a, const MeshPoint& b) {
  return a.feature == b.feature && a.feature_id == b.feature_id;
}

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

void select_mesh_contacts(const TriangleMesh& mesh, const std::vector<MeshPoint>& touching,
                          const Vec3& centre, double radius, double crease_cos,
                          std::vector<MeshContact>& out, MeshContactScratch& scratch) {
  if (touching.empty()) return;
  // Facet order, so that the result does not depend on the order of the query.
  std::vector<MeshPoint>& candidates = scratch.candidates;
  candidates.assign(touching.begin(), touching.end());
  std::sort(candidates.begin(), candidates.end(),
            [](const MeshPoint& a, const MeshPoint& b) { return a.facet < b.facet; });
  const auto side = [&](const MeshPoint& m) {
    return dot(centre - m.point, mesh.pseudo_normal(m.feature, m.feature_id));
  };

  // 1. Sides. The closest candidate decides the sign of the distance, as in
  // TriangleMesh::signed_distance. A centre behind it (inside the steel) gets that single
  // contact, pushed out through the nearest surface with overlap r + d. Otherwise only the
  // candidates with the centre in front of them count: the far side of a plate thinner than
  // the ball is not touched.
  const MeshPoint* nearest = &candidates.front();
  for (const MeshPoint& c : candidates)
    if (c.distance < nearest->distance) nearest = &c;
  if (side(*nearest) < 0.0) {
    MeshContact contact;
    contact.overlap = radius + nearest->distance;
    contact.normal = nearest->distance > 0.0 ? (nearest->point - centre) / nearest->distance
                                             : mesh.facet_normal(nearest->facet);
    contact.point = nearest->point;
    contact.facet = nearest->facet;
    contact.feature = nearest->feature;
    contact.feature_id = nearest->feature_id;
    out.push_back(contact);
    return;
  }
  candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                  [&](const MeshPoint& m) { return side(m) < 0.0; }),
                   candidates.end());

  // 2. True local minima, each feature once. A face is
  // always one. An edge or vertex is one when every touching facet that contains it reports it as
  // its closest feature (all facets containing a touched edge or vertex are themselves touching).
  std::vector<MeshPoint>& kept = scratch.kept;
  kept.clear();
  for (const MeshPoint& c : candidates) {
    if (c.feature != Feature::face) {
      bool local_minimum = true, first = true;
      for (const MeshPoint& other : candidates) {
        const bool contains = c.feature == Feature::edge
                                  ? facet_has_edge(mesh, other.facet, c.feature_id)
                                  : facet_has_vertex(mesh, other.facet, c.feature_id);
        if (!contains) continue;
        if (!same_feature(other, c)) local_minimum = false;
        if (same_feature(other, c) && other.facet < c.facet) first = false;
      }
      if (!local_minimum || !first) continue;
    }
    kept.push_back(c);
  }

  // 3. Patches: kept candidates whose facets share a vertex and whose facet normals differ
  // by less than the crease angle. One contact per patch, the closest (ties: lower facet).
  const int n = static_cast<int>(kept.size());
  std::vector<int>& parent = scratch.parent;
  parent.resize(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const int f = kept[i].facet, g = kept[j].facet;
      if (dot(mesh.facet_normal(f), mesh.facet_normal(g)) > crease_cos &&
          facets_share_a_vertex(mesh, f, g))
        parent[find_root(parent, j)] = find_root(parent, i);
    }
  std::vector<int>& closest = scratch.closest;
  closest.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    const int root = find_root(parent, i);
    if (closest[root] < 0 || kept[i].distance < kept[closest[root]].distance) closest[root] = i;
  }
  for (int i = 0; i < n; ++i) {
    if (find_root(parent, i) != i) continue;
    const MeshPoint& m = kept[closest[i]];
    MeshContact contact;
    contact.overlap = radius - m.distance;
    // A centre on the surface itself has no direction to the point: the facet's normal.
    contact.normal =
        m.distance > 0.0 ? (centre - m.point) / m.distance : mesh.facet_normal(m.facet);
    contact.point = m.point;
    contact.facet = m.facet;
    contact.feature = m.feature;
    contact.feature_id = m.feature_id;
    out.push_back(contact);
  }
}

void match_contact_history(const std::vector<Vec3>& previous_points,
                           const std::vector<Vec3>& current_points, double reach,
                           std::vector<int>& match) {
  struct Pair {
    double distance2;
    int previous, current;
  };
  std::vector<Pair> pairs;
  for (int i = 0; i < static_cast<int>(previous_points.size()); ++i)
    for (int j = 0; j < static_cast<int>(current_points.size()); ++j) {
      const double d2 = norm2(current_points[j] - previous_points[i]);
      if (d2 < reach * reach) pairs.push_back({d2, i, j});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.distance2 != b.distance2) return a.distance2 < b.distance2;
    return a.previous != b.previous ? a.previous < b.previous : a.current < b.current;
  });
  match.assign(current_points.size(), -1);
  std::vector<bool> used(previous_points.size(), false);
  for (const Pair& p : pairs)
    if (match[p.current] < 0 && !used[p.previous]) {
      match[p.current] = p.previous;
      used[p.previous] = true;
    }
}

void select_mesh_contacts(const TriangleMesh& mesh, const std::vector<MeshPoint>& touching,
                          const Vec3& centre, double radius, double crease_cos,
                          std::vector<MeshContact>& out) {
  MeshContactScratch scratch;
  select_mesh_contacts(mesh, touching, centre, radius, crease_cos, out, scratch);
}

void mesh_contacts(const TriangleMesh& mesh, const Vec3& centre, double radius, double crease_cos,
                   std::vector<MeshContact>& out, MeshContactScratch& scratch) {
  scratch.touching.clear();
  mesh.facets_within(centre, radius, scratch.touching);
  select_mesh_contacts(mesh, scratch.touching, centre, radius, crease_cos, out, scratch);
}

void mesh_contacts(const TriangleMesh& mesh, const Vec3& centre, double radius, double crease_cos,
                   std::vector<MeshContact>& out) {
  MeshContactScratch scratch;
  mesh_contacts(mesh, centre, radius, crease_cos, out, scratch);
}

}  // namespace millsim
