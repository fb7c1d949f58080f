// Sphere-mesh contacts, one per touching surface patch (docs/geometry.md, section 3): from
// the facets a ball touches, keep the candidates that are true local minima of the distance
// (an edge or vertex only when every facet containing it reports it), each feature once,
// and then the closest candidate of each patch of facets that meet at less than the crease
// angle. This avoids the double count at shared edges and vertices (the book-keeping of the
// mesh-wall literature, docs/geometry.md section 3, whose citations are still to be checked
// against the papers) and on smooth concave tessellations, and keeps one contact per wall in
// a real corner.
#pragma once

#include <vector>

#include "core/liner_spec.hpp"  // default_crease_angle_deg
#include "core/vec3.hpp"
#include "geometry/triangle_mesh.hpp"

namespace millsim {

struct MeshContact {
  double overlap;  // r - distance
  Vec3 normal;     // unit, from the surface into the ball
  Vec3 point;      // on the surface
  int facet;       // the facet that reported it
  Feature feature;
  int feature_id;  // facet, mesh edge or mesh vertex
};

// The working arrays of a contact query, kept by the caller from one query to the next so
// that a query allocates only while they grow (the DEM's wall stage keeps one per thread).
struct MeshContactScratch {
  std::vector<MeshPoint> touching, candidates, kept;
  std::vector<int> parent, closest;
  std::vector<MeshContact> found;  // for the callers' use (Liner::contacts)
};

// Appends to `out` the contacts of a ball (centre, radius) with the mesh. `touching` must be
// every facet closer than `radius` to the centre, as TriangleMesh::facets_within gives them
// (any order). `crease_cos` is the cosine of the crease angle. Deterministic: the result does
// not depend on the order of `touching`. `touching` and `out` must not be arrays of `scratch`
// other than its `touching` and `found`.
void select_mesh_contacts(const TriangleMesh& mesh, const std::vector<MeshPoint>& touching,
                          const Vec3& centre, double radius, double crease_cos,
                          std::vector<MeshContact>& out, MeshContactScratch& scratch);
void select_mesh_contacts(const TriangleMesh& mesh, const std::vector<MeshPoint>& touching,
                          const Vec3& centre, double radius, double crease_cos,
                          std::vector<MeshContact>& out);

// The same from the mesh's tree: facets_within (into scratch.touching), then
// select_mesh_contacts.
void mesh_contacts(const TriangleMesh& mesh, const Vec3& centre, double radius, double crease_cos,
                   std::vector<MeshContact>& out, MeshContactScratch& scratch);
void mesh_contacts(const TriangleMesh& mesh, const Vec3& centre, double radius, double crease_cos,
                   std::vector<MeshContact>& out);

// Tangential history across facets (docs/geometry.md, section 3): which contact of the
// previous step each current contact of one ball with one part continues. Pairs closer than
// `reach` (the ball's radius) are matched nearest first, each contact at most once; ties go
// to the lower indices. match[j] is the previous index for current contact j, or -1 (a new
// contact, whose spring starts at zero). The contact law's projection into the current
// tangent plane then turns the carried spring onto the new facet.
void match_contact_history(const std::vector<Vec3>& previous_points,
                           const std::vector<Vec3>& current_points, double reach,
                           std::vector<int>& match);

}  // namespace millsim
