// Liner wear accounting (docs/model.md, "Liner wear"): the friction work and the normal impact
// energy that the wall contacts deliver, summed per cell of the mill's surfaces in the mill
// frame. A cell is a facet of an STL liner, or a bin of an analytic part: the shell by angle
// and axial position, an end plate by angle and radius, a lifter bar by position along its
// exposed section (leading face, top, trailing face) and axial position.
//
// The wall stage's pass 3 turns each contact into a WearRecord (its cell, the step's friction
// work |F_t . v_t| dt, and at a new contact its normal energy 0.5 m* v_n^2) in a list per
// thread; the lists are added to the map in thread order after the stage. The threads take
// the candidates' blocks in order (a static schedule), so the records are added in candidate
// order whatever the thread count: the sums are the same bits for any thread count.
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "core/vec3.hpp"
#include "geometry/liner.hpp"
#include "geometry/mill.hpp"

namespace millsim {

struct WearRecord {
  std::int32_t cell;
  double shear_work;     // J
  double impact_energy;  // J
};

enum class WearSurface { shell, end_plate, bar, liner };

struct WearPart {
  std::string name;  // shell, low_end, high_end, lifter_<k>, or the liner's part
  WearSurface surface;
  int first_cell = 0, cells = 0;
  int columns = 1;  // cells along the first coordinate (angle, section); the rest along z or r
};

// Where a cell lies, for the outputs: its centre and the normal into the charge (mill frame).
struct WearCell {
  Vec3 centre, normal;
  double area;  // m2
};

class WearMap {
 public:
  WearMap() = default;
  // The cells of every wall part: the shell, the end plates, each bar, then each liner (the wall
  // stage's part numbers, WallPartKind, bars from lifter_first, then the liners).
  WearMap(const WearSpec& spec, const Mill& mill, const std::vector<Liner>& liners);

  bool enabled() const { return !cells_.empty(); }
  const WearSpec& spec() const { return spec_; }
  double radius() const { return radius_; }  // the shell's
  const std::vector<WearPart>& parts() const { return parts_; }
  const std::vector<WearCell>& cells() const { return cells_; }
  const std::vector<double>& shear_work() const { return shear_work_; }        // J per cell
  const std::vector<double>& impact_energy() const { return impact_energy_; }  // J per cell

  // The cell of a contact with wall part `part` (numbered as the wall stage numbers them) at
  // the point `mill_point` of the mill frame; `facet` for a liner. -1 beyond the mill's parts
  // (test planes).
  int cell(int part, const Vec3& mill_point, int facet) const;
  void add(const WearRecord& r) {
    shear_work_[r.cell] += r.shear_work;
    impact_energy_[r.cell] += r.impact_energy;
  }

  // The sums only (the cells follow from the case).
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  // A bar's exposed section: the polygon's edges after its base edge, counter-clockwise, so
  // from the base of the leading face (for a positive speed) over the top to the trailing face.
  struct Section {
    std::array<std::array<double, 2>, 4> corner;  // the section's 4 corners, in order
    std::array<double, 3> length;                 // of its 3 edges
    double total = 0.0;
  };
  int bin(double value, double low, double high, int bins) const;
  double angle_of(const Vec3& p) const;  // from the downward vertical, in (-pi, pi]

  WearSpec spec_;
  double radius_ = 0.0, half_length_ = 0.0;
  int liner_first_ = 0;
  std::vector<Section> sections_;
  std::vector<WearPart> parts_;
  std::vector<WearCell> cells_;
  std::vector<double> shear_work_, impact_energy_;
};

}  // namespace millsim
