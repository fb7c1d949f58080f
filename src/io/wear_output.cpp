#include "io/wear_output.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "dem/wear_kernels.hpp"
#include "io/output_files.hpp"
#include "io/vtk_writer.hpp"

namespace millsim {

namespace {

// One cell's rates over the window: W, W, m3/s, mm per 1000 h.
struct CellRates {
  double shear = 0.0, impact = 0.0, volume = 0.0, depth = 0.0;
};

CellRates cell_rates(const WearMap& w, int c, double window_s) {
  CellRates r;
  if (!(window_s > 0.0)) return r;
  const WearSpec& s = w.spec();
  r.shear = w.shear_work()[c] / window_s;
  r.impact = w.impact_energy()[c] / window_s;
  r.volume = archard_wear_volume(s.archard_coefficient, r.shear, s.hardness) +
             impact_wear_volume(s.impact_coefficient, r.impact, s.hardness);
  r.depth = depth_mm_per_1000h(r.volume, w.cells()[c].area);
  return r;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// A part name as a file name: letters, digits, '-', '_' and '.' kept, the rest '_'.
std::string file_name(const std::string& part) {
  std::string name = part;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_' && ch != '.')
      ch = '_';
  return name;
}

std::string cells_csv(const WearMap& w, double window_s) {
  std::string out =
      "part,cell,x_m,y_m,z_m,nx,ny,nz,area_m2,shear_work_rate_W,impact_energy_rate_W,"
      "wear_depth_rate_mm_per_1000h\n";
  for (const WearPart& p : w.parts())
    for (int c = p.first_cell; c < p.first_cell + p.cells; ++c) {
      const WearCell& cell = w.cells()[c];
      const CellRates r = cell_rates(w, c, window_s);
      out += p.name;
      out += ',';
      out += std::to_string(c - p.first_cell);
      for (double v : {cell.centre.x, cell.centre.y, cell.centre.z, cell.normal.x, cell.normal.y,
                       cell.normal.z, cell.area, r.shear, r.impact, r.depth})
        (out += ',') += number(v);
      out += '\n';
    }
  return out;
}

void write_liner_vtp(const std::filesystem::path& path, const WearMap& w, const WearPart& p,
                     const Liner& liner, double window_s) {
  const TriangleMesh& m = liner.mesh();
  SurfaceMesh surface;
  for (int v = 0; v < m.vertex_count(); ++v) surface.points.push_back(m.vertex(v));
  for (int f = 0; f < m.facet_count(); ++f) surface.triangles.push_back(m.facet(f));
  std::vector<double> area, shear, impact, depth;
  for (int c = p.first_cell; c < p.first_cell + p.cells; ++c) {
    const CellRates r = cell_rates(w, c, window_s);
    area.push_back(w.cells()[c].area);
    shear.push_back(r.shear);
    impact.push_back(r.impact);
    depth.push_back(r.depth);
  }
  write_surface_vtp(path.string(), surface,
                    {{"area_m2", 1, &area},
                     {"shear_work_rate_W", 1, &shear},
                     {"impact_energy_rate_W", 1, &impact},
                     {"wear_depth_rate_mm_per_1000h", 1, &depth}});
}

// The depth rate against the height above the shell on the leading and trailing faces of the
// analytic bars (all bars together) and of each liner (its facets, binned by the height of
// their centroids: the profile has the resolution of the mesh). A face is leading where its
// normal points in the direction of rotation (for a positive speed), within 60 degrees.
std::string face_profile_csv(const WearMap& w, double window_s) {
  struct Sum {
    double area = 0.0, height = 0.0, shear = 0.0, impact = 0.0, volume = 0.0;
  };
  const double radius = w.radius();
  std::string out =
      "part,face,height_m,area_m2,shear_work_rate_W,impact_energy_rate_W,"
      "wear_depth_rate_mm_per_1000h\n";
  const auto profile = [&](const std::string& name, const std::vector<const WearPart*>& parts) {
    double highest = 0.0;
    for (const WearPart* p : parts)
      for (int c = p->first_cell; c < p->first_cell + p->cells; ++c) {
        const Vec3& x = w.cells()[c].centre;
        highest = std::max(highest, radius - std::hypot(x.x, x.y));
      }
    if (!(highest > 0.0)) return;
    const int bins = w.spec().face_bins;
    std::map<std::pair<int, int>, Sum> sums;  // (face, bin): face 0 leading, 1 trailing
    for (const WearPart* p : parts)
      for (int c = p->first_cell; c < p->first_cell + p->cells; ++c) {
        const WearCell& cell = w.cells()[c];
        const double rho = std::hypot(cell.centre.x, cell.centre.y);
        if (!(rho > 0.0)) continue;
        const double along = (cell.normal.y * cell.centre.x - cell.normal.x * cell.centre.y) / rho;
        if (std::abs(along) < 0.5) continue;  // a top, the shell side or an end cap
        const double height = radius - rho;
        const int b = std::clamp(static_cast<int>(height / highest * bins), 0, bins - 1);
        Sum& s = sums[{along > 0.0 ? 0 : 1, b}];
        const CellRates r = cell_rates(w, c, window_s);
        s.area += cell.area;
        s.height += cell.area * height;
        s.shear += r.shear;
        s.impact += r.impact;
        s.volume += r.volume;
      }
    for (const auto& [key, s] : sums) {
      out += name;
      out += key.first == 0 ? ",leading," : ",trailing,";
      out += number(s.height / s.area);
      for (double v : {s.area, s.shear, s.impact, depth_mm_per_1000h(s.volume, s.area)})
        (out += ',') += number(v);
      out += '\n';
    }
  };
  std::vector<const WearPart*> bars;
  for (const WearPart& p : w.parts())
    if (p.surface == WearSurface::bar) bars.push_back(&p);
  if (!bars.empty()) profile("lifter_bars", bars);
  for (const WearPart& p : w.parts())
    if (p.surface == WearSurface::liner) profile(p.name, {&p});
  return out;
}

}  // namespace

nlohmann::json wear_summary(const WearMap& w, double window_s) {
  const WearSpec& s = w.spec();
  nlohmann::json j;
  j["hardness_Pa"] = s.hardness;
  j["archard_coefficient"] = s.archard_coefficient;
  j["impact_coefficient"] = s.impact_coefficient;
  j["window_s"] = window_s;
  nlohmann::json parts = nlohmann::json::object();
  for (const WearPart& p : w.parts()) {
    double area = 0.0, shear = 0.0, impact = 0.0, volume = 0.0, deepest = 0.0;
    for (int c = p.first_cell; c < p.first_cell + p.cells; ++c) {
      const CellRates r = cell_rates(w, c, window_s);
      area += w.cells()[c].area;
      shear += r.shear;
      impact += r.impact;
      volume += r.volume;
      deepest = std::max(deepest, r.depth);
    }
    parts[p.name] = {{"area_m2", area},
                     {"shear_work_rate_W", shear},
                     {"impact_energy_rate_W", impact},
                     {"wear_volume_mm3_per_1000h", volume * seconds_per_1000_hours * 1e9},
                     {"mean_wear_depth_mm_per_1000h", depth_mm_per_1000h(volume, area)},
                     {"max_wear_depth_mm_per_1000h", deepest}};
  }
  j["by_part"] = parts;
  j["definitions"] =
      "rates over window_s at the case's speed: shear_work_rate_W the friction work of the wall "
      "contacts (sum of |F_t . v_t| dt), impact_energy_rate_W their normal impact energy (0.5 m* "
      "v_n^2 at each new contact); wear volume V = (archard_coefficient W_shear + "
      "impact_coefficient E_n) / hardness_Pa; depth = volume / area, mean over the part and "
      "largest over its cells (wear/cells.csv, docs/model.md \"Liner wear\")";
  return j;
}

void write_wear_files(const std::filesystem::path& dir, const WearMap& w,
                      const std::vector<Liner>& liners, double window_s) {
  std::filesystem::create_directories(dir / "wear");
  write_text_atomic((dir / "wear" / "cells.csv").string(), cells_csv(w, window_s));
  std::size_t l = 0;
  for (const WearPart& p : w.parts())
    if (p.surface == WearSurface::liner) {
      write_liner_vtp(dir / "wear" / (file_name(p.name) + ".vtp"), w, p, liners[l++], window_s);
    }
  write_text_atomic((dir / "profiles" / "lifter_wear_profile.csv").string(),
                    face_profile_csv(w, window_s));
}

}  // namespace millsim
