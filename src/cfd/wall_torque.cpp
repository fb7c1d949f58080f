#include "cfd/wall_torque.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cfd/flow_solver.hpp"
#include "cfd/k_epsilon.hpp"
#include "cfd/momentum_kernels.hpp"
#include "cfd/wall_torque_kernels.hpp"

namespace millsim {

namespace {

// Step of the signed distance's finite-difference normal, in cells.
constexpr double normal_step_cells = 0.01;

// Index step between neighbouring faces of direction d along axis e.
std::size_t face_step(const FluidGrid& g, int d, int e) {
  const auto n = g.face_dims(d);
  return e == 0 ? 1
                : (e == 1 ? static_cast<std::size_t>(n[0])
                          : static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]));
}

// (i, j, k) of the face of direction d with flat index f.
std::array<int, 3> face_indices(const FluidGrid& g, int d, std::size_t f) {
  const auto n = g.face_dims(d);
  const auto x = static_cast<std::size_t>(n[0]), xy = x * static_cast<std::size_t>(n[1]);
  return {static_cast<int>(f % x), static_cast<int>((f / x) % static_cast<std::size_t>(n[1])),
          static_cast<int>(f / xy)};
}

bool in_margin(const FluidGrid& g, const std::array<int, 3>& c) {
  const int m = fluid_grid_margin;
  return c[0] < m || c[1] < m || c[2] < m || c[0] >= g.nx - m || c[1] >= g.ny - m ||
         c[2] >= g.nz - m;
}

}  // namespace

MillParts::MillParts(const Mill& mill, const std::vector<Liner>& liners, bool mill_frame)
    : mill_(mill),
      liners_(liners),
      mill_frame_(mill_frame),
      names_{"shell", "end_plates", "lifters"} {
  for (const Liner& l : liners) names_.push_back(l.part());
}

double MillParts::distance(int part, const Vec3& point) const {
  const Vec3 m = mill_frame_ ? point : mill_.to_mill_frame(point);
  switch (part) {
    case shell:  // a liner that replaces the shell takes its faces
      return mill_.shell_touches() ? mill_.radius() - std::hypot(m.x, m.y)
                                   : std::numeric_limits<double>::infinity();
    case end_plates:
      return 0.5 * mill_.length() - std::abs(m.z);
    case lifters: {
      double d = std::numeric_limits<double>::infinity();
      for (const Mill::Polygon& poly : mill_.lifter_polygons()) {
        double qx, qy;
        d = std::min(d, polygon_distance(poly, m.x, m.y, qx, qy));
      }
      return d;
    }
    default:
      return liners_[static_cast<std::size_t>(part - first_liner)].mill_frame_signed_distance(m);
  }
}

int WallParts::nearest(const Vec3& point) const {
  int best = 0;
  double best_distance = distance(0, point);
  for (int p = 1; p < count(); ++p) {
    const double d = distance(p, point);
    if (d < best_distance) {
      best = p;
      best_distance = d;
    }
  }
  return best;
}

std::vector<double> WallTorques::by_part() const {
  std::vector<double> sum(pressure.size());
  for (std::size_t p = 0; p < pressure.size(); ++p) sum[p] = part(static_cast<int>(p));
  return sum;
}

FluidWallTorque::FluidWallTorque(const FlowSolver& flow, const WallShape& wall,
                                 const WallParts& parts)
    : parts_(parts) {
  const FluidGrid& g = flow.grid();
  const OpenGeometry& geo = flow.geometry();
  const double h = g.h, face_area = g.face_area(), step = normal_step_cells * h;
  const double reach = 0.5 * std::sqrt(3.0) * h;  // a surface this near the centre may cut the cell
  for (std::size_t c = 0; c < g.cell_count(); ++c) {
    if (!(geo.open[c] > 0.0)) continue;
    const std::array<int, 3> ijk = g.cell_indices(c);
    if (in_margin(g, ijk)) continue;
    // S_c = -sum_f a_f h^2 n_f,out: the wall patch's area vector, out of the fluid.
    Vec3 area;
    for (int d = 0; d < 3; ++d) {
      const std::size_t low = g.face(d, ijk[0], ijk[1], ijk[2]);
      area[d] = (geo.aperture[d][low] - geo.aperture[d][low + face_stride(g, d)]) * face_area;
    }
    const double area_norm = norm(area);
    if (!(area_norm > 1e-9 * face_area)) continue;
    const Vec3 centre = g.cell_centre(c);
    auto piece = [&](const Vec3& piece_area, const Vec3& wall_point, int part) {
      Patch patch;
      patch.cell = c;
      patch.area = piece_area;
      patch.area_norm = norm(piece_area);
      patch.wall_point = wall_point;
      patch.part = part;
      return patch;
    };
    Vec3 normal = wall.normal(centre, step);
    if (!(norm(normal) > 0.0)) normal = -area / area_norm;
    const double distance = wall.signed_distance(centre);
    const int nearest = parts.nearest(centre - distance * normal);

    // The parts whose wetted surface passes through the cell: within reach of its centre, their
    // nearest point not buried in another part's steel. At most three (a bar's end on the shell
    // at an end plate).
    struct Candidate {
      int part;
      double distance;
      Vec3 normal;  // into the fluid
    };
    std::vector<Candidate> crossing;
    for (int p = 0; p < parts.count() && crossing.size() < 3; ++p) {
      const double d = parts.distance(p, centre);
      if (!(std::abs(d) <= reach)) continue;
      Vec3 n;
      for (int a = 0; a < 3; ++a) {
        Vec3 hi = centre, lo = centre;
        hi[a] += step;
        lo[a] -= step;
        n[a] = parts.distance(p, hi) - parts.distance(p, lo);
      }
      if (!(norm(n) > 0.0)) continue;
      n = n / norm(n);
      if (wall.signed_distance(centre - d * n) < -0.25 * h) continue;
      crossing.push_back({p, d, n});
    }

    // Least squares S_c = sum_p c_p N_p with N_p = -n_p, out of the fluid: the normal equations
    // G c = b, G_pq = n_p . n_q, b_p = -n_p . S_c, by Gaussian elimination.
    const std::size_t k = crossing.size();
    bool split = k >= 2;
    std::array<double, 3> coefficient{};
    if (split) {
      std::array<std::array<double, 4>, 3> m{};
      for (std::size_t p = 0; p < k; ++p) {
        for (std::size_t q = 0; q < k; ++q) m[p][q] = dot(crossing[p].normal, crossing[q].normal);
        m[p][3] = -dot(crossing[p].normal, area);
      }
      for (std::size_t col = 0; col < k && split; ++col) {
        // Pivots below 1e-2 mean nearly parallel normals: one surface, not a corner.
        if (!(std::abs(m[col][col]) > 1e-2)) {
          split = false;
          break;
        }
        for (std::size_t row = 0; row < k; ++row) {
          if (row == col) continue;
          const double f = m[row][col] / m[col][col];
          for (std::size_t e = col; e < 4; ++e) m[row][e] -= f * m[col][e];
        }
      }
      for (std::size_t p = 0; p < k && split; ++p) {
        coefficient[p] = m[p][3] / m[p][p];
        split = coefficient[p] >= 0.0;  // a piece facing into the fluid is no patch of that part
      }
    }
    if (!split) {
      patches_.push_back(piece(area, centre - distance * normal, nearest));
      continue;
    }
    // The pieces; what the parts' normals leave of S_c goes to the nearest part's piece (to the
    // first piece if the nearest is not among them), so that the pieces add up to S_c.
    std::size_t keep = patches_.size();
    Vec3 rest = area;
    for (std::size_t p = 0; p < k; ++p) {
      const Vec3 share = -coefficient[p] * crossing[p].normal;
      rest -= share;
      if (crossing[p].part == nearest) keep = patches_.size();
      patches_.push_back(
          piece(share, centre - crossing[p].distance * crossing[p].normal, crossing[p].part));
    }
    patches_[keep].area += rest;
    patches_[keep].area_norm = norm(patches_[keep].area);
  }

  // The shear: every side of an active face towards a face that is not predicted.
  const auto& active = flow.active_faces();
  for (int d = 0; d < 3; ++d) {
    const auto n = g.face_dims(d);
    for (int k = 1; k + 1 < n[2]; ++k)
      for (int j = 1; j + 1 < n[1]; ++j)
        for (int i = 1; i + 1 < n[0]; ++i) {
          const std::size_t f = g.face(d, i, j, k);
          if (!active[d][f]) continue;
          for (int e = 0; e < 3; ++e)
            for (int sign = -1; sign <= 1; sign += 2) {
              std::array<int, 3> nb{i, j, k};
              nb[e] += sign;
              if (active[d][g.face(d, nb[0], nb[1], nb[2])]) continue;
              WallSide side;
              side.face = f;
              side.direction = d;
              side.side_axis = e;
              side.sign = sign;
              side.centre = g.face_centre(d, i, j, k);
              const Vec3 x = g.face_centre(d, nb[0], nb[1], nb[2]);
              Vec3 normal = wall.normal(x, step);
              side.part = parts.nearest(x - wall.signed_distance(x) * normal);
              sides_.push_back(side);
            }
        }
  }
  // The predictor's viscosity in closed cells next to the fluid, as FlowSolver::build_extensions
  // lays it out (two layers, each the mean of the known face neighbours).
  std::vector<unsigned char> known(g.cell_count());
  for (std::size_t c = 0; c < known.size(); ++c) known[c] = geo.open[c] > 0.0;
  for (int layer = 0; layer < 2; ++layer) {
    const std::size_t begin = extensions_.size();
    for (int k = 1; k < g.nz - 1; ++k)
      for (int j = 1; j < g.ny - 1; ++j)
        for (int i = 1; i < g.nx - 1; ++i) {
          const std::size_t c = g.cell(i, j, k);
          if (known[c]) continue;
          std::vector<std::size_t> list{c};
          for (int a = 0; a < 3; ++a)
            for (int sign = -1; sign <= 1; sign += 2) {
              const std::size_t nb = sign > 0 ? c + cell_stride(g, a) : c - cell_stride(g, a);
              if (known[nb]) list.push_back(nb);
            }
          if (list.size() > 1) extensions_.push_back(std::move(list));
        }
    for (std::size_t x = begin; x < extensions_.size(); ++x) known[extensions_[x][0]] = 1;
  }
}

std::vector<double> FluidWallTorque::part_areas() const {
  std::vector<double> areas(static_cast<std::size_t>(parts_.count()), 0.0);
  for (const Patch& patch : patches_)
    areas[static_cast<std::size_t>(patch.part)] += patch.area_norm;
  return areas;
}

WallTorques FluidWallTorque::torque(const FlowSolver& flow) const {
  const FluidGrid& g = flow.grid();
  const FluidProperties& fluid = flow.fluid();
  const std::size_t parts = static_cast<std::size_t>(parts_.count());
  WallTorques t{std::vector<double>(parts, 0.0), std::vector<double>(parts, 0.0),
                std::vector<double>(parts, 0.0)};
  std::vector<double>& pressure = pressure_;
  flow.pressure(pressure);
  const std::vector<double>& alpha = flow.slurry_fraction();
  const std::vector<double>& density = flow.density();
  const RealizableKEpsilon* turbulence = flow.turbulence();
  // The pressure at the patch's wall point: the cell's, carried there along the body potential
  // (hydrostatic within the cell: p = p_rgh + rho Phi with p_rgh the cell's).
  const Vec3 gravity = flow.frame_gravity();
  const double omega = flow.frame_rate();
  auto potential = [&](const Vec3& q) {
    return dot(gravity, q) + 0.5 * omega * omega * (q.x * q.x + q.y * q.y);
  };
  for (const Patch& patch : patches_) {
    const std::size_t c = patch.cell, part = static_cast<std::size_t>(patch.part);
    const double at_wall =
        pressure[c] + density[c] * (potential(patch.wall_point) - potential(g.cell_centre(c)));
    t.pressure[part] += torque_z(patch.wall_point, at_wall * patch.area);
  }

  // Cell viscosity as the predictor has it: molecular (of the mixture) plus eddy (the wall-function
  // viscosity in wall cells) in open cells, extended into the closed cells next to them.
  std::vector<double>& viscosity = viscosity_;
  viscosity.resize(g.cell_count());  // every cell written below
  const std::vector<double>* eddy = turbulence ? &turbulence->eddy_viscosity() : nullptr;
  for (std::size_t c = 0; c < viscosity.size(); ++c)
    viscosity[c] = mixture_value(alpha[c], fluid.slurry_viscosity, fluid.air_viscosity) +
                   (eddy && flow.geometry().open[c] > 0.0 ? (*eddy)[c] : 0.0);
  for (const std::vector<std::size_t>& list : extensions_) {
    double sum = 0.0;
    for (std::size_t m = 1; m < list.size(); ++m) sum += viscosity[list[m]];
    viscosity[list[0]] = sum / static_cast<double>(list.size() - 1);
  }

  // The wall's shear on the fluid: the predictor's viscous stress on each wall side of an active
  // face's control volume (docs/fluid.md step 5), times h (the force on the face's cell of
  // volume h^3); the fluid's on the wall is its opposite.
  const FaceField& u = flow.velocity();
  const double h = g.h;
  for (const WallSide& side : sides_) {
    const int d = side.direction, e = side.side_axis;
    const std::size_t f = side.face;
    const std::array<int, 3> ijk = face_indices(g, d, f);
    const std::size_t cell_hi = g.cell(ijk[0], ijk[1], ijk[2]);
    const std::size_t se = face_step(g, d, e);
    const std::size_t nb = side.sign > 0 ? f + se : f - se;
    double stress;     // mu (du_d/dx_e + du_e/dx_d) h on that side, Pa m
    double transport;  // the predictor's transport velocity on that side
    if (e == d) {
      transport = 0.5 * (u[d][f] + u[d][nb]);
      const std::size_t cell = side.sign > 0 ? cell_hi : cell_hi - cell_stride(g, d);
      stress = 2.0 * viscosity[cell] * (side.sign > 0 ? u[d][nb] - u[d][f] : u[d][f] - u[d][nb]);
    } else {
      // The e faces of the cells hi and lo (below hi along d) on the chosen side.
      std::size_t fe_hi = g.face(e, ijk[0], ijk[1], ijk[2]) + face_step(g, e, e);
      if (side.sign < 0) fe_hi -= face_step(g, e, e);
      const std::size_t fe_lo = fe_hi - face_step(g, e, d);
      // The edge along the third axis between the four cells around that side.
      const int t = 3 - d - e;
      std::size_t corner = cell_hi + (side.sign > 0 ? cell_stride(g, e) : 0);
      const std::size_t a = cell_stride(g, (t + 1) % 3), b = cell_stride(g, (t + 2) % 3);
      const double mu_edge = edge_viscosity(viscosity[corner], viscosity[corner - a],
                                            viscosity[corner - b], viscosity[corner - a - b]);
      const double along = side.sign > 0 ? u[d][nb] - u[d][f] : u[d][f] - u[d][nb];
      stress = mu_edge * (along + (u[e][fe_hi] - u[e][fe_lo]));
      transport = 0.5 * (u[e][fe_hi] + u[e][fe_lo]);
    }
    Vec3 force;  // of the wall on the fluid, N
    force[d] = side.sign * stress * h;
    {
      // The advective flux the predictor takes through that side, u_s (u_d)_upwind - u_f u_s
      // (its form div(u u_d) - u_d div(u)), times rho_f h^2: the momentum the ghost values
      // carry across the wall in the discrete equation.
      const double upwind = side.sign > 0
                                ? upwind_limited_value(transport, u[d][f - se], u[d][f],
                                                       u[d][f + se], u[d][f + 2 * se])
                                : upwind_limited_value(transport, u[d][f - 2 * se], u[d][f - se],
                                                       u[d][f], u[d][f + se]);
      const double rho_face = 0.5 * (density[cell_hi] + density[cell_hi - cell_stride(g, d)]);
      Vec3 carried;
      carried[d] = -side.sign * rho_face * h * h * (transport * upwind - u[d][f] * transport);
      t.advection[static_cast<std::size_t>(side.part)] -= torque_z(side.centre, carried);
    }
    t.shear[static_cast<std::size_t>(side.part)] -= torque_z(side.centre, force);
  }
  return t;
}

}  // namespace millsim
