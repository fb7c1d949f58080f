#include "analysis/fluid_statistics.hpp"

#include <algorithm>
#include <cmath>

#include "core/binary_io.hpp"

namespace millsim {

FluidAverager::FluidAverager(double mill_radius, double cell_size) : radius_(mill_radius) {
  cells_ = std::max(1, static_cast<int>(std::ceil(2.0 * mill_radius / cell_size)));
  cell_size_ = 2.0 * mill_radius / cells_;
  const std::size_t n = static_cast<std::size_t>(cells_) * cells_;
  weight_.assign(n, 0.0);
  slurry_.assign(n, 0.0);
  momentum_x_.assign(n, 0.0);
  momentum_y_.assign(n, 0.0);
}

void FluidAverager::sample(const FlowSolver& flow, double dt) {
  // Each fluid cell is split into 4 x 4 columns, so that map cells finer than the fluid
  // cells are all reached. The map is axial, and a cell's sub-columns fall on the same map
  // cells at every k (the frame turns about z), so the cells are first summed along z per
  // (i, j) column and the map gets one set of 16 sub-columns per column.
  constexpr int split = 4;
  const FluidGrid& g = flow.grid();
  const auto& open = flow.geometry().open;
  const auto& alpha = flow.slurry_fraction();
  const double sub = g.h / split;
  const FrameTurn turn = flow.to_lab();
  const std::size_t nx = static_cast<std::size_t>(g.nx);
  column_.assign(nx * static_cast<std::size_t>(g.ny), Column{});
  const double volume_dt = g.cell_volume() * dt;
  // Pass 1: the z sums of each column, by rows j over the threads; one thread adds a column's
  // cells in k order, so the sums do not depend on the thread count.
#pragma omp parallel for schedule(static)
  for (int j = 0; j < g.ny; ++j)
    for (int k = 0; k < g.nz; ++k)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.cell(i, j, k);
        if (open[c] == 0.0) continue;
        const Vec3 u = flow.cell_velocity(i, j, k);  // the solver's frame
        const double a = std::clamp(alpha[c], 0.0, 1.0);
        const double w = open[c] * volume_dt;
        Column& s = column_[static_cast<std::size_t>(j) * nx + i];
        s.weight += w;
        s.slurry += w * a;
        s.slurry_z += w * a * g.cell_centre(i, j, k).z;
        s.momentum_x += w * u.x;
        s.momentum_y += w * u.y;
      }
  // Pass 2: the columns into the map, in column order. Lab positions and velocities: the
  // solver's own in the lab frame, turned back by the frame's angle from a rotating frame
  // (docs/fluid.md); both are linear in the summed quantities, so the sums are turned.
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const Column& s = column_[static_cast<std::size_t>(j) * nx + i];
      if (s.weight == 0.0) continue;
      const Vec3 centre = g.cell_centre(i, j, 0);
      // sum of w * turn.velocity(centre, u) = R (sum of w u + w (-rate y, rate x))
      const double rx = s.momentum_x - turn.rate * centre.y * s.weight;
      const double ry = s.momentum_y + turn.rate * centre.x * s.weight;
      const double vx = turn.cos * rx - turn.sin * ry, vy = turn.sin * rx + turn.cos * ry;
      slurry_moment_ += turn.position({s.slurry * centre.x, s.slurry * centre.y, s.slurry_z});
      slurry_volume_time_ += s.slurry;
      constexpr double share = 1.0 / (split * split);
      for (int sx = 0; sx < split; ++sx)
        for (int sy = 0; sy < split; ++sy) {
          const Vec3 point = turn.position({centre.x + (sx + 0.5) * sub - 0.5 * g.h,
                                            centre.y + (sy + 0.5) * sub - 0.5 * g.h, centre.z});
          const int mx = static_cast<int>(std::floor((point.x + radius_) / cell_size_));
          const int my = static_cast<int>(std::floor((point.y + radius_) / cell_size_));
          if (mx < 0 || my < 0 || mx >= cells_ || my >= cells_) continue;
          const std::size_t m = static_cast<std::size_t>(my) * cells_ + mx;
          weight_[m] += share * s.weight;
          slurry_[m] += share * s.slurry;
          momentum_x_[m] += share * vx;
          momentum_y_[m] += share * vy;
        }
    }
  time_ += dt;
}

void FluidAverager::start_torque(const FlowSolver& flow) {
  torque_started_ = true;
  torque_time_ = 0.0;
  gravity_torque_integral_ = 0.0;
  start_angular_momentum_ = last_angular_momentum_ = flow.angular_momentum_z();
  wall_torque_integral_.clear();
  wall_torque_time_ = 0.0;
}

void FluidAverager::add_wall_torque(const std::vector<double>& by_part, double dt) {
  if (!torque_started_) return;
  wall_torque_integral_.resize(by_part.size(), 0.0);
  for (std::size_t p = 0; p < by_part.size(); ++p) wall_torque_integral_[p] += by_part[p] * dt;
  wall_torque_time_ += dt;
}

std::vector<double> FluidAverager::mean_wall_torque() const {
  std::vector<double> mean;
  if (!(wall_torque_time_ > 0.0)) return mean;
  for (double integral : wall_torque_integral_) mean.push_back(integral / wall_torque_time_);
  return mean;
}

void FluidAverager::add_torque(const FlowSolver& flow, double dt, double other_torque_z) {
  if (!torque_started_) return;
  torque_time_ += dt;
  gravity_torque_integral_ += (flow.gravity_torque_z() + other_torque_z) * dt;
  last_angular_momentum_ = flow.angular_momentum_z();
}

std::optional<double> FluidAverager::drive_torque() const {
  if (!torque_started_ || torque_time_ <= 0.0) return std::nullopt;
  return (last_angular_momentum_ - start_angular_momentum_ - gravity_torque_integral_) /
         torque_time_;
}

bool FluidAverager::has_fluid(int ix, int iy) const {
  return weight_[static_cast<std::size_t>(iy) * cells_ + ix] > 0.0;
}

double FluidAverager::slurry_fraction(int ix, int iy) const {
  const std::size_t m = static_cast<std::size_t>(iy) * cells_ + ix;
  return weight_[m] > 0.0 ? slurry_[m] / weight_[m] : 0.0;
}

Vec3 FluidAverager::velocity(int ix, int iy) const {
  const std::size_t m = static_cast<std::size_t>(iy) * cells_ + ix;
  if (weight_[m] <= 0.0) return {};
  return {momentum_x_[m] / weight_[m], momentum_y_[m] / weight_[m], 0.0};
}

Vec3 FluidAverager::slurry_centre_of_mass() const {
  return slurry_volume_time_ > 0.0 ? slurry_moment_ / slurry_volume_time_ : Vec3{};
}

void FluidAverager::save(std::ostream& out) const {
  write_value(out, time_);
  write_vector(out, weight_);
  write_vector(out, slurry_);
  write_vector(out, momentum_x_);
  write_vector(out, momentum_y_);
  write_value(out, slurry_moment_);
  write_value(out, slurry_volume_time_);
  write_value(out, torque_started_);
  write_value(out, torque_time_);
  write_value(out, start_angular_momentum_);
  write_value(out, last_angular_momentum_);
  write_value(out, gravity_torque_integral_);
  write_vector(out, wall_torque_integral_);
  write_value(out, wall_torque_time_);
}

void FluidAverager::load(std::istream& in) {
  time_ = read_value<double>(in);
  read_vector(in, weight_);
  read_vector(in, slurry_);
  read_vector(in, momentum_x_);
  read_vector(in, momentum_y_);
  slurry_moment_ = read_value<Vec3>(in);
  slurry_volume_time_ = read_value<double>(in);
  torque_started_ = read_value<bool>(in);
  torque_time_ = read_value<double>(in);
  start_angular_momentum_ = read_value<double>(in);
  last_angular_momentum_ = read_value<double>(in);
  gravity_torque_integral_ = read_value<double>(in);
  read_vector(in, wall_torque_integral_);
  wall_torque_time_ = read_value<double>(in);
}

std::vector<FluidProfilePoint> fluid_tangential_profile(const FluidAverager& a,
                                                        const Vec3& through) {
  std::vector<FluidProfilePoint> profile;
  const double distance = std::hypot(through.x, through.y);
  if (distance <= 0.0) return profile;
  const Vec3 e{through.x / distance, through.y / distance, 0.0};
  const Vec3 t{-e.y, e.x, 0.0};  // z x e: the shell's direction of motion at s = 0
  const double R = a.mill_radius(), ds = 0.5 * a.cell_size();
  for (double s = 0.0; s <= 2.0 * R + 1e-12; s += ds) {
    const Vec3 x = (R - s) * e;
    // Bilinear between map cell centres, where all four hold fluid.
    const double fx = (x.x + R) / a.cell_size() - 0.5, fy = (x.y + R) / a.cell_size() - 0.5;
    const int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
    FluidProfilePoint p{s, std::nullopt};
    const int n = a.cells_per_side();
    if (ix >= 0 && iy >= 0 && ix + 1 < n && iy + 1 < n) {
      bool ok = true;
      Vec3 v;
      for (int dy = 0; dy < 2 && ok; ++dy)
        for (int dx = 0; dx < 2 && ok; ++dx) {
          ok = a.has_fluid(ix + dx, iy + dy);
          const double w = (dx ? fx - ix : 1.0 - (fx - ix)) * (dy ? fy - iy : 1.0 - (fy - iy));
          v += w * a.velocity(ix + dx, iy + dy);
        }
      if (ok) p.fluid_vt = dot(v, t);
    }
    profile.push_back(p);
  }
  return profile;
}

std::vector<Vec3> averaged_free_surface(const FluidAverager& a) {
  std::vector<Vec3> points;
  const int n = a.cells_per_side();
  for (int ix = 0; ix < n; ++ix)
    for (int iy = n - 1; iy > 0; --iy) {
      if (!a.has_fluid(ix, iy) || !a.has_fluid(ix, iy - 1)) continue;
      const double upper = a.slurry_fraction(ix, iy), lower = a.slurry_fraction(ix, iy - 1);
      if (upper < 0.5 && lower >= 0.5) {
        const double f = (0.5 - upper) / (lower - upper);
        points.push_back({a.cell_centre(ix), a.cell_centre(iy) - f * a.cell_size(), 0.0});
        break;
      }
    }
  return points;
}

}  // namespace millsim
