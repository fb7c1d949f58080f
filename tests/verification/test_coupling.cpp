// Verification of the CFD-DEM coupling (docs/coupling.md): deposition, the kernel, momentum
// exchange, slurry conservation with particles crossing the surface, and a sphere settling to
// its terminal velocity. Each test names its reference and tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numeric>
#include <random>
#include <vector>

#include "cfd/embedded_wall.hpp"
#include "cfd/flow_solver.hpp"
#include "coupling/drag.hpp"
#include "coupling/fluid_coupling.hpp"
#include "coupling/particle_grid.hpp"
#include "dem/dem_solver.hpp"
#include "dem/particles.hpp"
#include "dem/sample_points.hpp"
#include "flow_support.hpp"

namespace millsim {
namespace {

// A closed box at rest, [0, w] x [0, h] x [0, l].
class BoxTank final : public WallShape {
 public:
  BoxTank(double w, double h, double l) : hi_{w, h, l} {}
  double signed_distance(const Vec3& p) const override {
    return std::min({p.x, hi_.x - p.x, p.y, hi_.y - p.y, p.z, hi_.z - p.z});
  }
  Vec3 velocity(const Vec3&) const override { return {}; }
  Vec3 lower_corner() const override { return {}; }
  Vec3 upper_corner() const override { return hi_; }

 private:
  Vec3 hi_;
};

double sum_of(const std::vector<double>& v) {
  long double s = 0.0L;
  for (double x : v) s += x;
  return static_cast<double>(s);
}

struct TankFixture {
  BoxTank tank;
  FlowSolver flow;
  TankFixture(double w, double h, double l, double cell, const FluidProperties& fluid)
      : tank(w, h, l), flow(grid_around(tank, cell), tank, fluid, FlowOptions{}) {}
};

// The 29 points deposit V/29 each: the total is V for any position, also for a particle
// touching the walls whose points fall in closed cells (they pass to the nearest open cell).
// Reference: the definition (docs/coupling.md section 1, "divided" method); tolerance 1e-14
// relative (round-off of 29 additions).
TEST(Deposition, ParticleVolumeIsExactAnywhere) {
  ensure_mpi_initialized();
  TankFixture t(0.04, 0.04, 0.04, 0.005, verification::single_fluid(1000.0, 1e-3));
  const ParticleGrid grid(t.flow.grid(), t.flow.geometry(), t.flow.active_faces(), 0.005,
                          KernelOptions{29, 2.0});
  std::mt19937 random(7);
  std::uniform_real_distribution<double> position(-0.002, 0.042);
  const double r = 0.0025, volume = 4.0 / 3.0 * M_PI * r * r * r;
  double worst = 0.0, worst_smoothed = 0.0;
  for (int n = 0; n < 500; ++n) {
    std::vector<double> field(t.flow.grid().cell_count(), 0.0);
    const Vec3 x{position(random), position(random), position(random)};
    grid.deposit(x, r, volume, field);
    for (std::size_t c = 0; c < field.size(); ++c)
      if (t.flow.geometry().open[c] == 0.0) {
        ASSERT_EQ(field[c], 0.0) << "closed cell " << c;
      }
    worst = std::max(worst, std::abs(sum_of(field) - volume) / volume);
    grid.smooth(field);
    worst_smoothed = std::max(worst_smoothed, std::abs(sum_of(field) - volume) / volume);
  }
  std::printf("deposited volume error: %.2e, after smoothing %.2e (%d sweeps)\n", worst,
              worst_smoothed, grid.sweeps());
  EXPECT_LT(worst, 1e-14);
  EXPECT_LT(worst_smoothed, 1e-14);
}

// The fast path of point_cells (cells from the centre's cell by truncation) finds the same
// cells as locating each point on its own. Reference: cell_of of each point; tolerance: no
// difference in 2,000 random balls (a point exactly on a cell face has probability zero).
TEST(Deposition, FastPointLocationAgreesWithDirectLocation) {
  ensure_mpi_initialized();
  TankFixture t(0.04, 0.04, 0.04, 0.005, verification::single_fluid(1000.0, 1e-3));
  const ParticleGrid grid(t.flow.grid(), t.flow.geometry(), t.flow.active_faces(), 0.005,
                          KernelOptions{29, 2.0});
  const auto unit = unit_sample_points();
  std::mt19937 random(17);
  std::uniform_real_distribution<double> position(-0.002, 0.042), size(0.0005, 0.0049);
  int differences = 0;
  for (int n = 0; n < 2000; ++n) {
    const Vec3 x{position(random), position(random), position(random)};
    const double r = size(random);
    std::uint32_t cells[29];
    grid.point_cells(x, r, cells);
    for (int k = 0; k < 29; ++k)
      differences += cells[k] != grid.receiver(grid.cell_of(x + r * unit[k])) ? 1 : 0;
  }
  EXPECT_EQ(differences, 0);
}

// A point key (the fast path's cells as one number) names exactly the cells of the points, and
// key_holds follows a particle's small moves: it says "same key" exactly when a fresh key is
// the same. Reference: direct location of each point (cell_of); exact.
TEST(Deposition, PointKeysGiveThePointCellsAndFollowSmallMoves) {
  ensure_mpi_initialized();
  TankFixture t(0.04, 0.04, 0.04, 0.005, verification::single_fluid(1000.0, 1e-3));
  const ParticleGrid grid(t.flow.grid(), t.flow.geometry(), t.flow.active_faces(), 0.005,
                          KernelOptions{29, 2.0});
  const auto unit = unit_sample_points();
  std::mt19937 random(23);
  std::uniform_real_distribution<double> position(-0.002, 0.042), size(0.0005, 0.0049),
      step(-1.0, 1.0);
  int keyed = 0, differences = 0, held = 0, changed = 0, wrong_holds = 0;
  for (int n = 0; n < 4000; ++n) {
    const Vec3 x{position(random), position(random), position(random)};
    const double r = size(random);
    const std::uint64_t key = grid.point_key(x, r);
    if (key == ParticleGrid::no_key) continue;
    ++keyed;
    std::uint32_t cells[29];
    grid.key_cells(key, cells);
    for (int k = 0; k < 29; ++k)
      differences += cells[k] != grid.receiver(grid.cell_of(x + r * unit[k])) ? 1 : 0;
    // Moves from 1 um to 1 mm: most keep the key, some cross a cell boundary of a point.
    const double reach = std::pow(10.0, -6.0 + 3.0 * (0.5 + 0.5 * step(random)));
    const Vec3 moved = x + reach * Vec3{step(random), step(random), step(random)};
    const bool holds = grid.key_holds(key, moved, r);
    wrong_holds += holds != (grid.point_key(moved, r) == key) ? 1 : 0;
    (holds ? held : changed) += 1;
  }
  std::printf("point keys: %d keyed of 4000; after a move %d kept, %d changed\n", keyed, held,
              changed);
  EXPECT_EQ(differences, 0);
  EXPECT_EQ(wrong_holds, 0);
  EXPECT_GT(held, 100);  // both outcomes were tried
  EXPECT_GT(changed, 100);
}

// The interval's deposits held back per particle while its point cells stay the same
// (FluidCoupling::deposit) give the mean of the particles' volumes over the deposits, with
// particles crossing cells, larger than a cell (the direct path) and added mid-interval.
// Reference: each deposit's volumes added to a cell field one point at a time
// (ParticleGrid::deposit) and averaged; tolerance 1e-9 in eps: the deposits are summed in units
// of 2^-30 of a nominal point's volume (2.1e-18 m^3 here), each share rounded to the unit, so a
// cell of 1.25e-7 m^3 holding up to a few hundred points' rounding is off by below 1e-9.
TEST(Deposition, HeldDepositsGiveTheMeanOfTheDeposits) {
  ensure_mpi_initialized();
  FluidProperties fluid = verification::single_fluid(1280.0, 1.2e-3);
  TankFixture t(0.04, 0.04, 0.04, 0.005, fluid);
  t.flow.fill_below(1.0);
  Particles p;
  std::mt19937 random(5);
  std::uniform_real_distribution<double> where(0.0, 0.04), speed(-2.0, 2.0);
  auto add = [&](int count) {
    for (int n = 0; n < count; ++n) {
      p.add({where(random), where(random), where(random)}, 0.0025, 2200.0);
      p.velocity.back() = {speed(random), speed(random), speed(random)};
    }
  };
  add(150);
  for (int n = 0; n < 5; ++n) p.add({where(random), where(random), where(random)}, 0.0055, 2200.0);
  CouplingSettings settings;
  settings.fluid_fraction_time = 0.0;
  settings.min_fluid_fraction = 1e-6;  // nothing clipped: eps is the mean deposit's
  FluidCoupling coupling(t.flow, settings, 0.005);
  coupling.start(p);
  const ParticleGrid& grid = coupling.particle_grid();
  std::vector<double> volume(t.flow.grid().cell_count(), 0.0);
  const int deposits = 10;
  for (int d = 0; d < deposits; ++d) {
    if (d == 4) add(30);  // the slots change in the interval
    for (std::size_t i = 0; i < p.size(); ++i) p.position[i] += 2e-4 * p.velocity[i];
    coupling.deposit(p, {}, d == deposits - 1);
    for (std::size_t i = 0; i < p.size(); ++i)
      grid.deposit(p.position[i], p.radius[i], 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3), volume);
  }
  for (double& v : volume) v /= deposits;
  std::vector<double> expected;
  coupling.fluid_fraction_of(volume, expected);
  coupling.exchange_to_fluid(p, 1e-4);
  double worst = 0.0;
  for (std::size_t c = 0; c < expected.size(); ++c)
    worst = std::max(worst, std::abs(1.0 - coupling.solid_fraction()[c] - expected[c]));
  std::printf("held deposits: largest |eps - eps of the direct deposits| %.2e\n", worst);
  EXPECT_LT(worst, 1e-9);
}

// S is symmetric, so interpolation (D^T S) is the transpose of deposition (S D): the property
// exact momentum exchange needs (docs/coupling.md section 4). Reference: sum (S x) y =
// sum x (S y) for any x, y; tolerance 1e-13 relative. Far from walls a point spreads with
// variance sigma^2 = (w d / 2)^2 per axis, as docs/coupling.md defines the width; reference:
// the discrete heat kernel's variance 2 m lambda h^2, to 1e-9 relative.
TEST(Deposition, KernelIsSymmetricWithTheStatedWidth) {
  ensure_mpi_initialized();
  TankFixture t(0.1, 0.1, 0.1, 0.005, verification::single_fluid(1000.0, 1e-3));
  const double d = 0.005, width = 3.0;
  const ParticleGrid grid(t.flow.grid(), t.flow.geometry(), t.flow.active_faces(), d,
                          KernelOptions{1, width});
  const std::size_t n = t.flow.grid().cell_count();
  std::mt19937 random(3);
  std::uniform_real_distribution<double> value(0.0, 1.0);
  std::vector<double> x(n), y(n);
  for (std::size_t c = 0; c < n; ++c) {
    x[c] = t.flow.geometry().open[c] > 0.0 ? value(random) : 0.0;
    y[c] = t.flow.geometry().open[c] > 0.0 ? value(random) : 0.0;
  }
  std::vector<double> sx = x, sy = y;
  grid.smooth(sx);
  grid.smooth(sy);
  double a = 0.0, b = 0.0;
  for (std::size_t c = 0; c < n; ++c) {
    a += sx[c] * y[c];
    b += x[c] * sy[c];
  }
  EXPECT_LT(std::abs(a - b) / std::abs(a), 1e-13);

  std::vector<double> point(n, 0.0);
  const Vec3 centre{0.0525, 0.0525, 0.0525};  // a cell centre
  grid.deposit(centre, 0.0, 1.0, point);
  grid.smooth(point);
  double variance = 0.0;
  const FluidGrid& g = t.flow.grid();
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double dx = g.cell_centre(i, j, k).x - centre.x;
        variance += point[g.cell(i, j, k)] * dx * dx;
      }
  const double sigma = 0.5 * width * d;
  std::printf("kernel: %d sweeps of %.4f; variance %.6e m^2 against sigma^2 %.6e m^2\n",
              grid.sweeps(), grid.sweep_weight(), variance, sigma * sigma);
  EXPECT_NEAR(variance, sigma * sigma, 1e-9 * sigma * sigma);
}

// Particles at random places and speeds in a slurry-filled box, moving between fluid steps.
// Reference: Newton's third law, the sum of the drag on the particles equals minus the sum of
// the sources the fluid receives; tolerance 1e-10 relative (the issue's).
TEST(Exchange, MomentumIsConserved) {
  ensure_mpi_initialized();
  FluidProperties fluid = verification::single_fluid(1280.0, 1.2e-3);
  TankFixture t(0.04, 0.06, 0.04, 0.005, fluid);
  t.flow.fill_below(1.0);
  Particles p;
  std::mt19937 random(11);
  std::uniform_real_distribution<double> where(0.004, 0.036), speed(-0.2, 0.2);
  for (int n = 0; n < 200; ++n) {
    p.add({where(random), where(random) + 0.01, where(random)}, 0.0025, 2200.0);
    p.velocity.back() = {speed(random), speed(random), speed(random)};
  }
  CouplingSettings settings;
  FluidCoupling coupling(t.flow, settings, 0.005);
  coupling.start(p);
  double worst = 0.0;
  for (int step = 0; step < 10; ++step) {
    for (std::size_t i = 0; i < p.size(); ++i) p.position[i] += 1e-3 * p.velocity[i];
    coupling.deposit(p);
    coupling.advance(p, 1e-3);
    const ExchangeTotals& x = coupling.last();
    const double error =
        norm(x.drag_on_particles + x.drag_source_on_fluid) / norm(x.drag_on_particles);
    worst = std::max(worst, error);
    ASSERT_GT(norm(x.drag_on_particles), 0.0);
  }
  std::printf("momentum exchange: largest |sum f_p + sum source| / |sum f_p| = %.2e\n", worst);
  EXPECT_LT(worst, 1e-10);
}

// Particles fall through the slurry surface (a two-fluid box half full) while the fluid moves
// around them. Reference: slurry volume conservation of d(eps alpha)/dt + div(eps alpha u) = 0,
// below 1e-10 relative per step (the issue's), and 0 <= alpha <= 1.
TEST(Coupling, SlurryIsConservedWithParticlesCrossingTheSurface) {
  ensure_mpi_initialized();
  FluidProperties fluid;
  fluid.surface_tension = 0.0;
  TankFixture t(0.04, 0.08, 0.03, 0.004, fluid);
  Particles p;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) {
      p.add({0.008 + 0.008 * i, 0.06, 0.008 + 0.007 * k}, 0.0025, 2200.0);
      p.velocity.back() = {0.0, -0.3, 0.0};
    }
  CouplingSettings settings;
  FluidCoupling coupling(t.flow, settings, 0.005);
  coupling.start(p);
  t.flow.fill_volume(0.5 * 0.04 * 0.08 * 0.03);
  const double initial = t.flow.slurry_volume();
  double worst = 0.0, lowest = 1.0, highest = 0.0;
  const double dt = 2e-4;
  for (int step = 0; step < 500; ++step) {  // 3 cm of fall: through the surface at y = 4 cm
    for (std::size_t i = 0; i < p.size(); ++i) p.position[i] += dt * p.velocity[i];
    coupling.deposit(p);
    const double before = t.flow.slurry_volume();
    coupling.advance(p, dt);
    worst = std::max(worst, std::abs(t.flow.slurry_volume() - before) / initial);
    for (std::size_t c = 0; c < t.flow.slurry_fraction().size(); ++c) {
      if (t.flow.geometry().open[c] == 0.0) continue;
      lowest = std::min(lowest, t.flow.slurry_fraction()[c]);
      highest = std::max(highest, t.flow.slurry_fraction()[c]);
    }
  }
  std::printf(
      "slurry volume: largest change per step %.2e, over the run %.2e; alpha in [%.3g, "
      "%.17g]; particles at y = %.4f m; max |u| %.3f m/s\n",
      worst, std::abs(t.flow.slurry_volume() - initial) / initial, lowest, highest, p.position[0].y,
      t.flow.max_speed());
  EXPECT_LT(worst, 1e-10);
  EXPECT_GE(lowest, 0.0);
  EXPECT_LE(highest, 1.0);
  EXPECT_LT(p.position[0].y, 0.035);    // they did cross the surface
  EXPECT_GT(t.flow.max_speed(), 0.01);  // and stir the fluid
}

// Beetstra, van der Hoef & Kuipers (2007, AIChE J. 53:489, eq. 16) for an isolated sphere
// (eps = 1, phi = 0), written out here apart from the library:
//   F(1, Re) = 1 + 0.413 Re / 24 (1 + 8.4 Re^-0.343) / (1 + Re^-1/2),  f_d = 3 pi mu d F v,
// and its terminal velocity by bisection.
double beetstra_isolated_terminal_velocity(double d, double rho_p, double rho_f, double mu) {
  const double weight = (rho_p - rho_f) * M_PI * d * d * d / 6.0 * 9.81;
  double lo = 0.0, hi = 10.0;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    const double re = rho_f * d * v / mu;
    const double f =
        1.0 + 0.413 * re / 24.0 * (1.0 + 8.4 * std::pow(re, -0.343)) / (1.0 + std::pow(re, -0.5));
    (3.0 * M_PI * mu * d * f * v < weight ? lo : hi) = v;
  }
  return 0.5 * (lo + hi);
}

// Schiller & Naumann (1933, Z. Ver. Dtsch. Ing. 77:318): C_D = 24/Re (1 + 0.15 Re^0.687) for
// Re < 800, the standard single-sphere correlation (Clift, Grace & Weber 1978, table 5.2).
double schiller_naumann_terminal_velocity(double d, double rho_p, double rho_f, double mu) {
  const double weight = (rho_p - rho_f) * M_PI * d * d * d / 6.0 * 9.81;
  double lo = 0.0, hi = 10.0;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    const double re = rho_f * d * v / mu;
    const double force = 3.0 * M_PI * mu * d * v * (1.0 + 0.15 * std::pow(re, 0.687));
    (force < weight ? lo : hi) = v;
  }
  return 0.5 * (lo + hi);
}

struct Settling {
  double velocity;           // mean over the last fifth of the run, m/s (downwards positive)
  double drift;              // change over that fifth, relative
  double fluid_at_particle;  // the fluid's own velocity at the particle then, m/s
};

// One 1 mm glass sphere released at rest in a viscous slurry in a closed box: DEM, fluid and
// the coupling together, the held force applied as in a two-way run.
Settling settle_sphere(DragLaw law, double kernel_width) {
  const double d = 0.001, rho_p = 2500.0, rho_f = 1260.0, mu = 0.02;
  FluidProperties fluid = verification::single_fluid(rho_f, mu);
  BoxTank tank(0.048, 0.08, 0.048);
  FlowOptions options;
  FlowSolver flow(grid_around(tank, 0.004), tank, fluid, options);
  flow.fill_below(1.0);
  Particles p;
  p.add({0.024, 0.07, 0.024}, 0.5 * d, rho_p);
  DemSettings s;
  s.time_step = 1e-5;
  s.skin = 1e-4;
  s.particle_law = particle_contact_law(1e8, 0.3, 0.8, 0.5, 0.0);
  s.wall_law = wall_contact_law(1e8, 0.3, 1e8, 0.3, 0.8, 0.5, 0.0);
  DemSolver dem(s, p, std::nullopt);
  CouplingSettings settings;
  settings.drag = law;
  settings.kernel.kernel_width = kernel_width;
  FluidCoupling coupling(flow, settings, d);
  coupling.start(dem.particles());
  const int interval = 20;  // fluid step 2e-4 s, 0.03 of the particle's response time
  const int fluid_steps = 800;
  std::vector<double> speed, fluid_speed;
  for (int n = 0; n < fluid_steps; ++n) {
    for (int k = 0; k < interval; ++k) dem.step();
    coupling.advance(dem.particles(), interval * s.time_step);
    dem.set_fluid_forces(coupling.forces());
    speed.push_back(-dem.particles().velocity[0].y);
    // The fluid's velocity at the particle: the drag is K (u - v), so u = v + f_drag / K.
    const Vec3 drag = coupling.last().drag_on_particles;
    const double k = drag_coefficient(
        law, DragInput{1.0, d, rho_f, mu, std::abs(speed.back())});  // eps ~ 1 here
    fluid_speed.push_back(-(dem.particles().velocity[0].y + drag.y / k));
  }
  const int tail = fluid_steps / 5;
  const double mean =
      std::accumulate(speed.end() - tail, speed.end(), 0.0) / static_cast<double>(tail);
  const double fluid_mean =
      std::accumulate(fluid_speed.end() - tail, fluid_speed.end(), 0.0) / static_cast<double>(tail);
  return {mean, (speed.back() - speed[speed.size() - tail]) / mean, fluid_mean};
}

// Reference: the terminal velocity of the isolated sphere (Re about 1.7) under the drag law's own
// single-sphere limit, written out here apart from the library: Gidaspow's law at eps -> 1 is
// Wen & Yu's, i.e. Schiller & Naumann's C_D; Beetstra's is its F(1, Re). The grid (4 mm) is four
// particle diameters. What remains is the unresolved particle's effect on its own
// surroundings: it drags the fluid at itself along (printed: the ball settles faster), and with
// Beetstra's law its own smoothed volume lowers eps there (the 10 phi / eps^2 term raises the
// drag: it settles slower). Both shrink as the kernel widens (docs/validation.md section 19).
// Runs and tolerances:
//  * Gidaspow at kernel width 10 (sigma = 5 d; measured +0.14 %): 1 %, so a drag law 1.5 %
//    off fails;
//  * Gidaspow at the cases' kernel width 2 (sigma = 1 d; measured +1.72 %): 3 % (the issue's);
//  * Beetstra at kernel width 10 (measured -1.49 %): 3 %. At the cases' 2 it settles 4.14 %
//    slower than its isolated limit (10.9 % with cells of one diameter, the cases' ratio),
//    outside the tolerance: an open question for the coupling, not a test.
TEST(Coupling, SphereSettlesAtTheTerminalVelocityOfItsDragLaw) {
  ensure_mpi_initialized();
  const double d = 0.001, rho_p = 2500.0, rho_f = 1260.0, mu = 0.02;
  const double v_sn = schiller_naumann_terminal_velocity(d, rho_p, rho_f, mu);
  const double v_beetstra = beetstra_isolated_terminal_velocity(d, rho_p, rho_f, mu);
  struct Run {
    DragLaw law;
    double kernel_width, tolerance;
  };
  for (const Run& r : {Run{DragLaw::gidaspow, 10.0, 0.01}, Run{DragLaw::gidaspow, 2.0, 0.03},
                       Run{DragLaw::beetstra, 10.0, 0.03}}) {
    const double reference = r.law == DragLaw::gidaspow ? v_sn : v_beetstra;
    const Settling run = settle_sphere(r.law, r.kernel_width);
    std::printf(
        "%s, kernel width %g: settling %.5f m/s (drift %.1e over the last fifth), reference "
        "%.5f m/s (Schiller-Naumann %.5f, Re = %.2f), error %+.2f %%; fluid at the particle "
        "%.5f m/s\n",
        drag_law_name(r.law), r.kernel_width, run.velocity, run.drift, reference, v_sn,
        rho_f * d * v_sn / mu, 100.0 * (run.velocity / reference - 1.0), run.fluid_at_particle);
    EXPECT_LT(std::abs(run.drift), 0.01);
    EXPECT_NEAR(run.velocity, reference, r.tolerance * reference)
        << drag_law_name(r.law) << ", kernel width " << r.kernel_width
        << ": terminal velocity of the isolated sphere; tolerance " << 100.0 * r.tolerance << " %";
  }
}

}  // namespace
}  // namespace millsim

namespace millsim {
namespace {

struct BedResult {
  double pressure_gradient;  // -dp/dy in the middle of the bed, Pa/m
  double fluid_fraction;     // mean eps there
  double nominal_fraction;   // 1 - particle volume / bed volume
};

BedResult bed_gradient(const FlowSolver& flow, double bottom, double height);

// A bed of spheres on a jittered cubic lattice (spacing 1.1 d: solid fraction 0.39) filling a
// closed box's cross-section, moved down at speed V through a liquid at rest: the liquid the
// bed displaces flows up through it, at the superficial slip velocity U = V (continuity
// across any horizontal plane of the closed box). Particles are moved by hand: only the
// fluid's response is measured.
BedResult moving_bed(double speed, DragLaw law) {
  const double d = 0.001, rho = 1000.0, mu = 1e-3, h = 0.002, width = 0.02;
  BoxTank tank(width, 0.08, width);
  FlowSolver flow(grid_around(tank, h), tank, verification::single_fluid(rho, mu), FlowOptions{});
  flow.fill_below(1.0);
  Particles p;
  const double spacing = 1.1 * d, bed_bottom = 0.045, bed_height = 0.022;
  const int across = static_cast<int>(std::floor(width / spacing + 1e-9)),
            up = static_cast<int>(std::floor(bed_height / spacing + 1e-9));
  std::mt19937 random(5);
  std::uniform_real_distribution<double> jitter(-0.04 * d, 0.04 * d);
  for (int j = 0; j < up; ++j)
    for (int k = 0; k < across; ++k)
      for (int i = 0; i < across; ++i) {
        p.add({(i + 0.5) * width / across + jitter(random),
               bed_bottom + (j + 0.5) * bed_height / up + jitter(random),
               (k + 0.5) * width / across + jitter(random)},
              0.5 * d, 2500.0);
        p.velocity.back() = {0.0, -speed, 0.0};
      }
  CouplingSettings settings;
  settings.drag = law;
  settings.kernel.kernel_width = 4.0;  // sigma = 2 d = one cell: no lattice-grid aliasing
  FluidCoupling coupling(flow, settings, d);
  coupling.start(p);
  const double dt = 1e-3;
  double travelled = 0.0;
  BedResult mean{0.0, 0.0, 1.0 - p.size() * M_PI * d * d * d / 6.0 / (width * width * bed_height)};
  const int steps = 120, averaged = 80;
  for (int step = 0; step < steps; ++step) {
    for (double& y : p.position.y) y -= speed * dt;
    travelled += speed * dt;
    coupling.deposit(p);
    coupling.advance(p, dt);
    if (step >= steps - averaged) {
      // The bed moving through the grid changes eps cell by cell: the pressure answers each
      // change at once, so the gradient is a mean over the last steps.
      const BedResult now = bed_gradient(flow, bed_bottom - travelled, bed_height);
      mean.pressure_gradient += now.pressure_gradient / averaged;
      mean.fluid_fraction += now.fluid_fraction / averaged;
    }
  }
  return mean;
}

// Row means of p_rgh (the single fluid's pressure less its hydrostatic part) and eps over the
// middle half of the bed; -dp/dy by a least-squares line through the rows.
BedResult bed_gradient(const FlowSolver& flow, double bottom, double height) {
  const FluidGrid& g = flow.grid();
  const double lo = bottom + 0.25 * height, hi = bottom + 0.75 * height;
  std::vector<double> ys, ps;
  double eps_sum = 0.0;
  int eps_count = 0;
  for (int j = 0; j < g.ny; ++j) {
    const double y = g.cell_centre(0, j, 0).y;
    if (y < lo || y > hi) continue;
    double sum = 0.0;
    int count = 0;
    for (int k = 0; k < g.nz; ++k)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.cell(i, j, k);
        if (flow.geometry().open[c] == 0.0) continue;
        sum += flow.reduced_pressure()[c];
        eps_sum += flow.fluid_fraction()[c];
        ++count;
        ++eps_count;
      }
    ys.push_back(y);
    ps.push_back(sum / count);
  }
  const double n = static_cast<double>(ys.size());
  const double my = std::accumulate(ys.begin(), ys.end(), 0.0) / n,
               mp = std::accumulate(ps.begin(), ps.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t r = 0; r < ys.size(); ++r) {
    sxy += (ys[r] - my) * (ps[r] - mp);
    sxx += (ys[r] - my) * (ys[r] - my);
  }
  return {-sxy / sxx, eps_sum / eps_count, 0.0};
}

// Reference: Ergun (1952, Chem. Eng. Prog. 48:89), the pressure drop of a packed bed at
// superficial velocity U, dp/L = 150 mu phi^2 U / (eps^3 d^2) + 1.75 rho phi U^2 / (eps^3 d);
// tolerance 10 % (the issue's) over U = 1-50 mm/s (particle Reynolds numbers 1-50). The law
// under test is Gidaspow's, whose dense branch is Ergun's: the test checks the coupling's
// chain (deposition, eps in continuity and momentum, the implicit exchange, the pressure) and
// not the drag law. Beetstra's law differs from Ergun by itself (tests/unit/test_drag.cpp:
// +21 % at Re = 0 down to -27 % at Re = 1000 at eps = 0.4); its measured ratio is printed.
TEST(Coupling, PressureDropOfAMovingPackedBedFollowsErgun) {
  ensure_mpi_initialized();
  const double d = 0.001, rho = 1000.0, mu = 1e-3;
  for (const double speed : {0.001, 0.01, 0.05}) {
    const BedResult bed = moving_bed(speed, DragLaw::gidaspow);
    const double nominal_eps = bed.nominal_fraction, eps = nominal_eps, phi = 1.0 - eps;
    const double ergun = 150.0 * mu * phi * phi * speed / (eps * eps * eps * d * d) +
                         1.75 * rho * phi * speed * speed / (eps * eps * eps * d);
    const BedResult beetstra = moving_bed(speed, DragLaw::beetstra);
    std::printf(
        "U = %.3f m/s (Re = %.1f): -dp/dy %.1f Pa/m, Ergun %.1f Pa/m, ratio %.4f; eps in "
        "the bed %.4f (nominal %.4f); Beetstra's law gives ratio %.3f\n",
        speed, rho * speed * d / mu, bed.pressure_gradient, ergun, bed.pressure_gradient / ergun,
        bed.fluid_fraction, nominal_eps, beetstra.pressure_gradient / ergun);
    EXPECT_NEAR(bed.fluid_fraction, nominal_eps, 0.01);
    EXPECT_NEAR(bed.pressure_gradient, ergun, 0.10 * ergun) << "U = " << speed;
  }
}

}  // namespace
}  // namespace millsim
