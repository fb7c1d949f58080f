#include "analysis/charge_statistics.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/binary_io.hpp"
#include "dem/sample_points.hpp"

namespace millsim {

namespace {
constexpr int shell_bin_count = 180;         // 2 degrees each
constexpr double charge_threshold = 0.3;     // a cell belongs to the charge above this
constexpr double velocity_threshold = 1e-3;  // below this fraction a cell has no velocity

double angle_from_bottom(double x, double y) {
  return std::atan2(x, -y);
}  // radians

// The maps are transverse (x, y): the ball's sample points seen along the axis. Points that
// differ only in z fall in the same cell and band bin, so each distinct (x, y) offset is binned
// once with the number of points it stands for (17 offsets for the 29 points).
struct PlanarPoint {
  double x, y, weight;
};

std::vector<PlanarPoint> planar_sample_points() {
  std::vector<PlanarPoint> out;
  for (const Vec3& u : unit_sample_points()) {
    auto same = std::find_if(out.begin(), out.end(),
                             [&](const PlanarPoint& q) { return q.x == u.x && q.y == u.y; });
    if (same != out.end())
      same->weight += 1.0;
    else
      out.push_back({u.x, u.y, 1.0});
  }
  return out;
}
}  // namespace

ChargeAverager::ChargeAverager(double mill_radius, double mill_length, double cell_size,
                               double particle_diameter)
    : radius_(mill_radius), length_(mill_length), diameter_(particle_diameter) {
  cells_ = std::max(1, static_cast<int>(std::ceil(2.0 * mill_radius / cell_size)));
  cell_size_ = 2.0 * mill_radius / cells_;
  const std::size_t n = static_cast<std::size_t>(cells_) * cells_;
  volume_.assign(n, 0.0);
  momentum_x_.assign(n, 0.0);
  momentum_y_.assign(n, 0.0);
  shell_volume_.assign(shell_bin_count, 0.0);
}

void ChargeAverager::accumulate(const Particles& p, std::size_t begin, std::size_t end,
                                double* volume, double* momentum_x, double* momentum_y,
                                double* shell_volume, Vec3& com, double& total_mass) const {
  static const std::vector<PlanarPoint> unit = planar_sample_points();
  const double inner_shell = radius_ - 2.0 * diameter_;
  const double inner_shell2 = inner_shell * inner_shell, radius2 = radius_ * radius_;
  const double inverse_cell = 1.0 / cell_size_;
  for (std::size_t i = begin; i < end; ++i) {
    const double r = p.radius[i];
    const double point_volume = 4.0 / 3.0 * M_PI * r * r * r / sample_point_count;
    const Vec3& v = p.velocity[i];
    // A ball whose centre is more than 1.01 radii inside the shell band cannot put a sample
    // point in it (the points lie one radius from the centre): skip the band's hypot there.
    const Vec3& c0 = p.position[i];
    const double clear = inner_shell - 1.01 * r;
    const bool near_band = clear <= 0.0 || c0.x * c0.x + c0.y * c0.y >= clear * clear;
    for (const PlanarPoint& u : unit) {
      const double x = c0.x + r * u.x, y = c0.y + r * u.y;
      const double point = u.weight * point_volume;
      const int ix = static_cast<int>(std::floor((x + radius_) * inverse_cell));
      const int iy = static_cast<int>(std::floor((y + radius_) * inverse_cell));
      if (ix >= 0 && iy >= 0 && ix < cells_ && iy < cells_) {
        const std::size_t c = static_cast<std::size_t>(iy) * cells_ + ix;
        volume[c] += point;
        momentum_x[c] += point * v.x;
        momentum_y[c] += point * v.y;
      }
      if (!near_band) continue;
      const double rho2 = x * x + y * y;  // the band by squares: no root per point
      if (rho2 >= inner_shell2 && rho2 < radius2) {
        const double a = angle_from_bottom(x, y);  // (-pi, pi]
        int b = static_cast<int>(std::floor((a + M_PI) / (2.0 * M_PI) * shell_bin_count));
        b = std::clamp(b, 0, shell_bin_count - 1);
        shell_volume[b] += point;
      }
    }
    com += p.mass[i] * p.position[i];
    total_mass += p.mass[i];
  }
}

void ChargeAverager::sample(const Particles& p) {
  const std::size_t n = p.size(), cells = volume_.size();
  const int threads = n >= 4096 ? omp_get_max_threads() : 1;
  Vec3 com{};
  double total_mass = 0.0;
  if (threads == 1) {
    accumulate(p, 0, n, volume_.data(), momentum_x_.data(), momentum_y_.data(),
               shell_volume_.data(), com, total_mass);
  } else {
    // Each thread bins its share of the balls into its own maps, zeroed by that thread (so they
    // stay in its cache); the maps are then added in thread order, each thread adding its range
    // of cells, so a thread count gives the same bits on every run (and the same as adding the
    // maps one after another).
    const std::size_t stride = 3 * cells + shell_bin_count;
    scratch_.resize(threads * stride);
    std::vector<Vec3> coms(threads);
    std::vector<double> masses(threads, 0.0);
#pragma omp parallel num_threads(threads)
    {
      const std::size_t t = omp_get_thread_num();
      double* mine = scratch_.data() + t * stride;
      std::fill(mine, mine + stride, 0.0);
      accumulate(p, n * t / threads, n * (t + 1) / threads, mine, mine + cells, mine + 2 * cells,
                 mine + 3 * cells, coms[t], masses[t]);
#pragma omp barrier
      const std::size_t begin = cells * t / threads, end = cells * (t + 1) / threads;
      for (int u = 0; u < threads; ++u) {
        const double* maps = scratch_.data() + u * stride;
        for (std::size_t c = begin; c < end; ++c) {
          volume_[c] += maps[c];
          momentum_x_[c] += maps[cells + c];
          momentum_y_[c] += maps[2 * cells + c];
        }
      }
    }
    for (int t = 0; t < threads; ++t) {
      const double* mine = scratch_.data() + t * stride;
      for (int b = 0; b < shell_bin_count; ++b) shell_volume_[b] += mine[3 * cells + b];
      com += coms[t];
      total_mass += masses[t];
    }
  }
  if (total_mass > 0.0) centre_of_mass_sum_ += com / total_mass;
  ++samples_;
}

void ChargeAverager::add_torque(const WallTorque& torque, double dt) {
  torque_sum_.shell += torque.shell * dt;
  torque_sum_.ends += torque.ends * dt;
  torque_sum_.lifters += torque.lifters * dt;
  for (int k = 0; k < max_dem_liners; ++k) torque_sum_.liners[k] += torque.liners[k] * dt;
  torque_time_ += dt;
}

bool ChargeAverager::inside_mill(int ix, int iy) const {
  return std::hypot(cell_centre(ix), cell_centre(iy)) < radius_;
}

double ChargeAverager::solid_fraction(int ix, int iy) const {
  if (samples_ == 0) return 0.0;
  const std::size_t c = static_cast<std::size_t>(iy) * cells_ + ix;
  return volume_[c] / (samples_ * cell_size_ * cell_size_ * length_);
}

bool ChargeAverager::has_velocity(int ix, int iy) const {
  return solid_fraction(ix, iy) > velocity_threshold;
}

Vec3 ChargeAverager::velocity(int ix, int iy) const {
  const std::size_t c = static_cast<std::size_t>(iy) * cells_ + ix;
  if (volume_[c] <= 0.0) return {};
  return {momentum_x_[c] / volume_[c], momentum_y_[c] / volume_[c], 0.0};
}

double ChargeAverager::shell_bin_angle_deg(int b) const {
  return -180.0 + (b + 0.5) * 360.0 / shell_bin_count;
}

double ChargeAverager::shell_solid_fraction(int b) const {
  if (samples_ == 0) return 0.0;
  const double inner = radius_ - 2.0 * diameter_;
  const double bin_volume = M_PI * (radius_ * radius_ - inner * inner) / shell_bin_count * length_;
  return shell_volume_[b] / (samples_ * bin_volume);
}

Vec3 ChargeAverager::centre_of_mass() const {
  return samples_ ? centre_of_mass_sum_ / static_cast<double>(samples_) : Vec3{};
}

WallTorque ChargeAverager::mean_torque() const {
  if (torque_time_ <= 0.0) return {};
  WallTorque mean{torque_sum_.shell / torque_time_, torque_sum_.ends / torque_time_,
                  torque_sum_.lifters / torque_time_};
  for (int k = 0; k < max_dem_liners; ++k) mean.liners[k] = torque_sum_.liners[k] / torque_time_;
  return mean;
}

void ChargeAverager::save(std::ostream& out) const {
  write_value(out, samples_);
  write_vector(out, volume_);
  write_vector(out, momentum_x_);
  write_vector(out, momentum_y_);
  write_vector(out, shell_volume_);
  write_value(out, centre_of_mass_sum_);
  write_value(out, torque_time_);
  write_value(out, torque_sum_);
}

void ChargeAverager::load(std::istream& in) {
  samples_ = read_value<std::uint64_t>(in);
  read_vector(in, volume_);
  read_vector(in, momentum_x_);
  read_vector(in, momentum_y_);
  read_vector(in, shell_volume_);
  centre_of_mass_sum_ = read_value<Vec3>(in);
  torque_time_ = read_value<double>(in);
  torque_sum_ = read_value<WallTorque>(in);
  if (volume_.size() != static_cast<std::size_t>(cells_) * cells_)
    throw std::runtime_error("checkpoint map does not match the case's map grid");
}

namespace {

// Cells of the charge whose neighbours within two cells are all charge cells.
std::vector<std::pair<int, int>> interior_cells(const ChargeAverager& a) {
  const int n = a.cells_per_side();
  std::vector<std::pair<int, int>> cells;
  for (int iy = 2; iy < n - 2; ++iy)
    for (int ix = 2; ix < n - 2; ++ix) {
      bool interior = true;
      for (int dy = -2; dy <= 2 && interior; ++dy)
        for (int dx = -2; dx <= 2 && interior; ++dx)
          interior = a.inside_mill(ix + dx, iy + dy) &&
                     a.solid_fraction(ix + dx, iy + dy) > charge_threshold;
      if (interior) cells.emplace_back(ix, iy);
    }
  return cells;
}

// First crossing of `level` walking from bin `start` in direction `step` (+1 or -1), as an
// interpolated angle in degrees; none if the profile never falls below the level.
std::optional<double> crossing(const ChargeAverager& a, int start, int step, double level) {
  const int n = a.shell_bins();
  double previous = a.shell_solid_fraction(start);
  double previous_angle = a.shell_bin_angle_deg(start);
  for (int k = 1; k < n; ++k) {
    const int b = ((start + step * k) % n + n) % n;
    const double f = a.shell_solid_fraction(b);
    const double angle = previous_angle + step * 360.0 / n;
    if (f < level) {
      const double w = (previous - level) / (previous - f);
      return previous_angle + w * (angle - previous_angle);
    }
    previous = f;
    previous_angle = angle;
  }
  return std::nullopt;
}

// Bilinear interpolation of the velocity map at (x, y); none where a corner is undefined.
std::optional<Vec3> velocity_at(const ChargeAverager& a, double x, double y) {
  const double h = a.cell_size();
  const double fx = (x + a.mill_radius()) / h - 0.5, fy = (y + a.mill_radius()) / h - 0.5;
  const int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
  const int n = a.cells_per_side();
  if (ix < 0 || iy < 0 || ix + 1 >= n || iy + 1 >= n) return std::nullopt;
  const double wx = fx - ix, wy = fy - iy;
  Vec3 v{};
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      if (!a.inside_mill(ix + dx, iy + dy) || !a.has_velocity(ix + dx, iy + dy))
        return std::nullopt;
      const double w = (dx ? wx : 1.0 - wx) * (dy ? wy : 1.0 - wy);
      v += w * a.velocity(ix + dx, iy + dy);
    }
  return v;
}

}  // namespace

std::optional<double> bulk_solid_fraction(const ChargeAverager& a) {
  const auto cells = interior_cells(a);
  if (cells.empty()) return std::nullopt;
  std::vector<double> values;
  for (const auto& [ix, iy] : cells) values.push_back(a.solid_fraction(ix, iy));
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

ChargeSummary summarise(const ChargeAverager& a, double angular_velocity) {
  ChargeSummary s;
  s.centre_of_mass = a.centre_of_mass();
  s.torque_by_part = a.mean_torque();
  s.drive_torque = -s.torque_by_part.total();
  s.power = s.drive_torque * angular_velocity;
  s.bulk_solid_fraction = bulk_solid_fraction(a);

  // Shoulder and toe: walk the near-shell profile from the charge's side of the mill.
  const double com_angle = std::atan2(s.centre_of_mass.x, -s.centre_of_mass.y) * 180.0 / M_PI;
  if (s.bulk_solid_fraction) {
    // Start from the fullest bin within 45 degrees of the centre of mass's direction.
    const int n = a.shell_bins();
    const int centre = std::clamp(static_cast<int>((com_angle + 180.0) / 360.0 * n), 0, n - 1);
    int start = centre;
    for (int k = -n / 8; k <= n / 8; ++k) {
      const int b = ((centre + k) % n + n) % n;
      if (a.shell_solid_fraction(b) > a.shell_solid_fraction(start)) start = b;
    }
    const double level = 0.5 * *s.bulk_solid_fraction;
    if (a.shell_solid_fraction(start) >= level) {
      s.shoulder_angle_deg = crossing(a, start, +1, level);
      s.toe_angle_deg = crossing(a, start, -1, level);
    }
  }

  // Centre of circulation: the slowest interior cell, refined by one Newton step on v = 0.
  const auto cells = interior_cells(a);
  if (!cells.empty()) {
    double best = 1e300;
    std::pair<int, int> c{};
    for (const auto& [ix, iy] : cells) {
      const double speed = norm(a.velocity(ix, iy));
      if (speed < best) {
        best = speed;
        c = {ix, iy};
      }
    }
    const auto [ix, iy] = c;
    Vec3 point{a.cell_centre(ix), a.cell_centre(iy), 0.0};
    const Vec3 v = a.velocity(ix, iy);
    const double h = a.cell_size();
    const Vec3 dvdx = (a.velocity(ix + 1, iy) - a.velocity(ix - 1, iy)) / (2.0 * h);
    const Vec3 dvdy = (a.velocity(ix, iy + 1) - a.velocity(ix, iy - 1)) / (2.0 * h);
    const double det = dvdx.x * dvdy.y - dvdy.x * dvdx.y;
    if (std::abs(det) > 0.0) {
      const double dx = -(dvdy.y * v.x - dvdy.x * v.y) / det;
      const double dy = -(-dvdx.y * v.x + dvdx.x * v.y) / det;
      if (std::hypot(dx, dy) < h) point += Vec3{dx, dy, 0.0};
    }
    s.centre_of_circulation = point;
  }

  // Tangential velocity along the line through the axis and the centre of mass.
  const double com_distance = std::hypot(s.centre_of_mass.x, s.centre_of_mass.y);
  if (com_distance > 0.0) {
    const Vec3 e{s.centre_of_mass.x / com_distance, s.centre_of_mass.y / com_distance, 0.0};
    const Vec3 t{-e.y, e.x, 0.0};  // z x e: the shell's direction of motion at s = 0
    const double R = a.mill_radius();
    const double ds = 0.5 * a.cell_size();
    for (double sv = 0.0; sv <= 2.0 * R + 1e-12; sv += ds) {
      const Vec3 x = (R - sv) * e;
      const auto v = velocity_at(a, x.x, x.y);
      TangentialProfilePoint point{sv, std::nullopt};
      if (v) point.particle_vt = dot(*v, t);
      s.tangential_profile.push_back(point);
    }
  }
  return s;
}

}  // namespace millsim
