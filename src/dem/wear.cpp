#include "dem/wear.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/binary_io.hpp"

namespace millsim {

WearMap::WearMap(const WearSpec& spec, const Mill& mill, const std::vector<Liner>& liners)
    : spec_(spec), radius_(mill.radius()), half_length_(0.5 * mill.length()) {
  const int na = spec.angle_bins, nz = spec.axial_bins, ns = spec.face_bins;
  const double d_angle = 2.0 * M_PI / na, dz = mill.length() / nz, r = radius_;
  const auto add_part = [&](std::string name, WearSurface surface, int columns) {
    parts_.push_back({std::move(name), surface, static_cast<int>(cells_.size()), 0, columns});
  };
  const auto close_part = [&] {
    parts_.back().cells = static_cast<int>(cells_.size()) - parts_.back().first_cell;
  };

  add_part("shell", WearSurface::shell, na);
  for (int k = 0; k < nz; ++k)
    for (int a = 0; a < na; ++a) {
      const double phi = -M_PI + (a + 0.5) * d_angle, z = -half_length_ + (k + 0.5) * dz;
      cells_.push_back({{r * std::sin(phi), -r * std::cos(phi), z},
                        {-std::sin(phi), std::cos(phi), 0.0},
                        r * d_angle * dz});
    }
  close_part();
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? -1.0 : 1.0, dr = r / nz;
    add_part(side == 0 ? "low_end" : "high_end", WearSurface::end_plate, na);
    for (int k = 0; k < nz; ++k)
      for (int a = 0; a < na; ++a) {
        const double phi = -M_PI + (a + 0.5) * d_angle, rho = (k + 0.5) * dr;
        cells_.push_back({{rho * std::sin(phi), -rho * std::cos(phi), sign * half_length_},
                          {0.0, 0.0, -sign},
                          0.5 * d_angle * ((k + 1) * (k + 1) - k * k) * dr * dr});
      }
    close_part();
  }

  for (int b = 0; b < mill.lifter_count(); ++b) {
    const Mill::Polygon& p = mill.lifter_polygons()[b];
    // The base edge is the one farthest from the axis (it lies on the shell).
    int base = 0;
    double farthest = -1.0;
    for (int e = 0; e < 4; ++e) {
      const double mx = p[e][0] + p[(e + 1) % 4][0], my = p[e][1] + p[(e + 1) % 4][1];
      if (mx * mx + my * my > farthest) farthest = mx * mx + my * my, base = e;
    }
    Section s;
    for (int c = 0; c < 4; ++c) s.corner[c] = p[(base + 1 + c) % 4];
    for (int e = 0; e < 3; ++e) {
      s.length[e] =
          std::hypot(s.corner[e + 1][0] - s.corner[e][0], s.corner[e + 1][1] - s.corner[e][1]);
      s.total += s.length[e];
    }
    sections_.push_back(s);
    add_part("lifter_" + std::to_string(b), WearSurface::bar, ns);
    const double ds = s.total / ns;
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ns; ++j) {
        double at = (j + 0.5) * ds;
        int e = 0;
        while (e < 2 && at > s.length[e]) at -= s.length[e++];
        const auto& a = s.corner[e];
        const auto& c = s.corner[e + 1];
        const double t = at / s.length[e], ex = (c[0] - a[0]) / s.length[e],
                     ey = (c[1] - a[1]) / s.length[e];
        // Counter-clockwise edges: the outward normal is the edge turned clockwise.
        cells_.push_back(
            {{a[0] + t * (c[0] - a[0]), a[1] + t * (c[1] - a[1]), -half_length_ + (k + 0.5) * dz},
             {ey, -ex, 0.0},
             ds * dz});
      }
    close_part();
  }

  liner_first_ = lifter_first + mill.lifter_count();
  for (const Liner& l : liners) {
    const TriangleMesh& m = l.mesh();
    add_part(l.part(), WearSurface::liner, 1);
    for (int f = 0; f < m.facet_count(); ++f) {
      const auto& v = m.facet(f);
      const Vec3 &a = m.vertex(v[0]), &b = m.vertex(v[1]), &c = m.vertex(v[2]);
      cells_.push_back({(a + b + c) / 3.0, m.facet_normal(f), 0.5 * norm(cross(b - a, c - a))});
    }
    close_part();
  }
  shear_work_.assign(cells_.size(), 0.0);
  impact_energy_.assign(cells_.size(), 0.0);
}

int WearMap::bin(double value, double low, double high, int bins) const {
  const int b = static_cast<int>(std::floor((value - low) / (high - low) * bins));
  return std::clamp(b, 0, bins - 1);
}

double WearMap::angle_of(const Vec3& p) const {
  return std::atan2(p.x, -p.y);
}

int WearMap::cell(int part, const Vec3& p, int facet) const {
  const int na = spec_.angle_bins, nz = spec_.axial_bins;
  const auto axial = [&] { return bin(p.z, -half_length_, half_length_, nz); };
  if (part == shell_part)
    return parts_[0].first_cell + axial() * na + bin(angle_of(p), -M_PI, M_PI, na);
  if (part == low_end_part || part == high_end_part)
    return parts_[part].first_cell + bin(std::hypot(p.x, p.y), 0.0, radius_, nz) * na +
           bin(angle_of(p), -M_PI, M_PI, na);
  if (part < liner_first_) {
    const int b = part - lifter_first;
    const Section& s = sections_[b];
    // The nearest of the section's edges (the point lies on one), and the distance along the
    // section to the point's projection on it.
    double best = 1e300, along = 0.0, before = 0.0;
    for (int e = 0; e < 3; ++e) {
      const auto& a = s.corner[e];
      const auto& c = s.corner[e + 1];
      const double ex = c[0] - a[0], ey = c[1] - a[1];
      const double t =
          std::clamp(((p.x - a[0]) * ex + (p.y - a[1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
      const double dx = p.x - a[0] - t * ex, dy = p.y - a[1] - t * ey;
      if (dx * dx + dy * dy < best) best = dx * dx + dy * dy, along = before + t * s.length[e];
      before += s.length[e];
    }
    const WearPart& w = parts_[3 + b];
    return w.first_cell + axial() * w.columns + bin(along, 0.0, s.total, w.columns);
  }
  const std::size_t l = 3 + sections_.size() + static_cast<std::size_t>(part - liner_first_);
  return l < parts_.size() ? parts_[l].first_cell + facet : -1;
}

void WearMap::save(std::ostream& out) const {
  write_vector(out, shear_work_);
  write_vector(out, impact_energy_);
}

void WearMap::load(std::istream& in) {
  std::vector<double> shear, impact;
  read_vector(in, shear);
  read_vector(in, impact);
  if (shear.size() != cells_.size() || impact.size() != cells_.size())
    throw std::runtime_error("the checkpoint's wear cells (" + std::to_string(shear.size()) +
                             ") do not match the case's (" + std::to_string(cells_.size()) +
                             "): were the [wear] bins changed?");
  shear_work_ = std::move(shear);
  impact_energy_ = std::move(impact);
}

}  // namespace millsim
