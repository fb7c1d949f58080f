// A liner: a triangle mesh from an STL file placed in the mill frame (scaled, turned about
// the axis, offset), checked against the mill it goes into, and answering sphere contacts
// in the same form as the analytic walls (WallHit, lab frame). docs/geometry.md, sections
// 3-5. The case file's [[mill.liner]] tables are LinerSpecs (src/core/liner_spec.hpp).
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/liner_spec.hpp"
#include "core/vec3.hpp"
#include "geometry/mesh_contacts.hpp"
#include "geometry/mill.hpp"
#include "geometry/triangle_mesh.hpp"

namespace millsim {

// Where the liner must leave room: the mill and the charge's fill cylinder (m).
struct LinerBounds {
  double mill_radius = 0.0, mill_length = 0.0;
  double fill_radius = 0.0, fill_length = 0.0;
};

// A vertex may lie this far (relative to the mill radius) beyond the shell or an end plate:
// the base corners of a bar seated on the shell do (mill.cpp); a liner beyond it is misplaced.
inline constexpr double liner_outside_tolerance = 0.05;

// A liner that replaces the shell lies within the shell to this (relative to its radius), and
// its rims lie this close to the end plates.
inline constexpr double replacing_shell_tolerance = 1e-6;

// The facets near one ball, kept from step to step by the wall stage (one per wall candidate
// and liner, WallContacts::facet_cache): every facet closer than `reach` to `centre` (mill
// frame), in the tree's order. While the ball's centre stays within reach - radius of `centre`,
// they include every facet it can touch (the triangle inequality), so the tree is asked again
// only when the ball has moved (in the mill frame) by facet_cache_slack of its radius. The
// facets it gives are those of TriangleMesh::facets_within, in the same order: the contacts are
// the same bits. `count` < 0: more than `capacity` facets were near, the tree is asked.
struct FacetCache {
  static constexpr int capacity = 24;
  Vec3 centre;
  double reach = -1.0;  // < 0: empty
  int count = 0;
  int facet[capacity];
};
inline constexpr double facet_cache_slack = 0.2;  // of the ball's radius

class Liner {
 public:
  Liner(TriangleMesh mesh, std::string part, double crease_angle_deg)
      : mesh_(std::move(mesh)),
        part_(std::move(part)),
        crease_cos_(std::cos(crease_angle_deg * M_PI / 180.0)) {}

  const TriangleMesh& mesh() const { return mesh_; }
  const std::string& part() const { return part_; }

  // Signed distance in the mill frame, positive on the charge side.
  double mill_frame_signed_distance(const Vec3& mill_point) const {
    return mesh_.signed_distance(mill_point);
  }

  // Contacts of a sphere (lab frame) with the liner of a mill at `angle` turning at `omega`,
  // written as WallHits of part number `part`; returns how many (at most max_hits, the
  // deepest first when there are more). `scratch` is the query's working storage, reused from
  // call to call (one per thread); the overload without it allocates its own.
  // The wall stage passes the angle's cosine and sine (Mill::cos_angle, sin_angle: computed once
  // a step, not per ball), and the ball's FacetCache (null: ask the tree); the overload with the
  // angle computes them.
  int contacts(const Vec3& centre, double radius, double cos_angle, double sin_angle, double omega,
               int part, WallHit* hits, int max_hits, MeshContactScratch& scratch,
               FacetCache* cache = nullptr) const;
  int contacts(const Vec3& centre, double radius, double angle, double omega, int part,
               WallHit* hits, int max_hits) const {
    MeshContactScratch scratch;
    return contacts(centre, radius, std::cos(angle), std::sin(angle), omega, part, hits, max_hits,
                    scratch);
  }

 private:
  // Every facet closer than `radius` to p (mill frame) into `out`, as TriangleMesh::facets_within
  // gives them, through `cache`.
  void touching_facets(const Vec3& p, double radius, FacetCache& cache,
                       std::vector<MeshPoint>& out) const;

  TriangleMesh mesh_;
  std::string part_;
  double crease_cos_;
};

// Reads, places and checks a liner. Refuses (MeshError, one line naming the file): the
// reader's errors; a mesh that spans more than twice the mill's diagonal (units); a facet
// with a vertex outside the mill by more than liner_outside_tolerance; a liner that reaches
// into the fill cylinder.
Liner load_liner(const LinerSpec& spec, const std::string& base_dir, const LinerBounds& bounds);

// Every [[mill.liner]] of a case, placed and checked against the case's mill and, for the
// models with particles, its fill cylinder. Throws MeshError, one line naming the file and,
// when `case_source` is given, first the case file and the table's key:
// "case.toml: mill.liner[0].file: /abs/lifters.stl: empty: no facets".
std::vector<Liner> load_liners(const Case& c, const std::string& case_source = "");

// The mill's surface at its current angle with the liners' facets, turned with it (VTK output).
SurfaceMesh mill_surface_mesh(const Mill& mill, const std::vector<Liner>& liners);

// Volume enclosed by a closed, outward-oriented mesh (the divergence theorem over its facets):
// the steel of a liner made of closed bodies (bars). Meaningless for an open mesh.
double enclosed_volume(const TriangleMesh& mesh);

// The checks of a liner that replaces the shell (`replaces = "shell"`, docs/geometry.md,
// section 4): every vertex within the shell's radius, no boundary edge between the end plates,
// and points just beyond the shell behind the mesh all round the axis. Throws MeshError.
void check_shell_replacement(const TriangleMesh& mesh, const std::string& source,
                             const LinerBounds& bounds);

// The same checks on placed facets (for tests and meshes made in memory).
void check_liner_placement(const std::vector<Triangle>& facets,
                           const std::vector<int>& facet_numbers, const std::string& source,
                           const LinerBounds& bounds);

// Distance from the mill axis to the part of a triangle within |z| <= half_length
// (infinity if none of it is): the triangle clipped to the slab, projected on the x-y plane.
double axis_distance_in_slab(const Triangle& t, double half_length);

}  // namespace millsim
