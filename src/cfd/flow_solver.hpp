// Incompressible two-phase (slurry and air) flow on the MAC grid with the embedded wall:
// VOF transport of the slurry fraction, a momentum predictor and a pressure projection, in
// the balanced-force form that keeps a fluid at rest at rest (docs/fluid.md gives every
// discrete equation; the step below follows its numbered list).
#pragma once

#include <array>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "cfd/embedded_wall.hpp"
#include "cfd/fluid_grid.hpp"
#include "cfd/pressure_solver.hpp"
#include "cfd/vof_advection.hpp"
#include "core/timers.hpp"
#include "core/vec3.hpp"

namespace millsim {

class RealizableKEpsilon;

struct FluidProperties {
  double slurry_density = 1280.0;    // kg/m3
  double slurry_viscosity = 1.2e-3;  // Pa s
  double air_density = 1.2;          // kg/m3
  double air_viscosity = 1.8e-5;     // Pa s
  double surface_tension = 0.07;     // N/m
  Vec3 gravity{0.0, -9.81, 0.0};     // m/s2
};

struct FlowOptions {
  double courant = 0.4;      // face CFL limit of the momentum step
  double vof_courant = 0.9;  // cell Courant limit of the VOF step (bounded up to 1)
  double max_step = 1e-2;    // s
  bool turbulence = false;   // realizable k-epsilon
  // The k-epsilon transport is explicit; its stable step is often shorter than the flow's (its
  // advection sees the cut cells' small volumes). Up to this many sub-steps of it per fluid
  // step, each within its own limit, on the step's final velocity.
  int turbulence_substeps = 1;
  // > 0: the k-epsilon transport is semi-implicit (that many Jacobi sweeps of its implicit
  // system, RealizableKEpsilon::Options::implicit_sweeps): it sets no step limit, and the
  // sub-steps above are not used.
  int turbulence_implicit_sweeps = 0;
  int curvature_smoothing = 2;
  double min_open_fraction = 0.3;  // smaller cut cells are closed (docs/fluid.md)
  // Solve in a frame that turns about +z at set_frame_rate() (the mill frame, docs/fluid.md
  // "Lifters in the fluid: the mill frame"): Coriolis, centrifugal and turning gravity; the
  // wall must be at rest in that frame (MillFrameWall).
  bool rotating_frame = false;
  // The multigrid (faster than HYPRE's PCG + PFMG here, and threaded: docs/performance.md) to a
  // relative residual of 1e-7, which keeps each cell's continuity residual below about 1e-6 of
  // its volume per step on the seed mill and a pool at rest hydrostatic to 1e-6; the VOF step is
  // bounded and conservative whatever it is (docs/fluid.md, "The tolerance").
  PressureSolver::Options pressure{.method = PressureSolver::Method::multigrid, .tolerance = 1e-7};
  // Alpha within 1e-6 of 0 or 1 is made pure after each VOF step (VofOptions::snap_fraction):
  // the interface band then stays a few cells thick.
  VofOptions vof{.snap_fraction = 1e-6};
};

// What can set the fluid step (FlowSolver::stable_step); step_limit_names names them in the
// same order.
enum class StepLimit : int { max_step, courant, vof_cell_courant, viscous, capillary, turbulence };
inline constexpr std::array<const char*, 6> step_limit_names{
    "max_step", "courant", "vof_cell_courant", "viscous", "capillary", "turbulence"};

// The turn from a rotating frame back to the lab at one instant: positions by the frame's
// angle, velocities with the frame's own motion omega z x q added (the identity in the lab).
struct FrameTurn {
  double cos = 1.0, sin = 0.0, rate = 0.0;
  Vec3 position(const Vec3& q) const { return {cos * q.x - sin * q.y, sin * q.x + cos * q.y, q.z}; }
  Vec3 velocity(const Vec3& q, const Vec3& relative) const {
    const double x = relative.x - rate * q.y, y = relative.y + rate * q.x;
    return {cos * x - sin * y, sin * x + cos * y, relative.z};
  }
};

struct FlowStepInfo {
  double dt = 0.0;
  int pressure_iterations = 0;
  double pressure_residual = 0.0;
  double max_courant = 0.0;
  double clipped_volume = 0.0;
  double volume_correction = 0.0;  // slurry volume (m^3) the VOF step gave back (docs/fluid.md)
  // Largest dt |D_c| / V_c: the share of a cell's fluid volume that the projection's continuity
  // residual D_c would make or lose over the step.
  double max_volume_residual = 0.0;
  std::size_t band_cells = 0;  // cells of the VOF step's interface band
  int turbulence_substeps = 0;
};

class FlowSolver {
 public:
  FlowSolver(const FluidGrid& grid, const WallShape& wall, const FluidProperties& fluid,
             const FlowOptions& options);
  ~FlowSolver();
  FlowSolver(const FlowSolver&) = delete;
  FlowSolver& operator=(const FlowSolver&) = delete;

  // Slurry below the horizontal plane y = level (cells cut by the plane partly filled).
  void fill_below(double level);
  // The level whose flat surface holds `volume` of slurry in the open cells, and fill it.
  double fill_volume(double volume);

  // Replaces the slurry fraction (one value per cell; closed cells are ignored).
  void set_slurry_fraction(std::vector<double> alpha);

  // Momentum exchange with a dispersed phase (the coupling's drag, docs/fluid.md): per face,
  // a coefficient beta >= 0 (kg m^-3 s^-1) and a velocity v; the fluid then feels
  // beta (v - u) per unit volume, implicit in the new velocity (docs/coupling.md section 4, model
  // A).
  void set_momentum_exchange(FaceField coefficient, FaceField velocity);
  // The same from arrays the caller keeps: they are swapped with the solver's, so the caller
  // gets the last exchange's arrays back to fill next time (no allocation in a step).
  void swap_momentum_exchange(FaceField& coefficient, FaceField& velocity);
  void clear_momentum_exchange() { exchange_ = false; }

  // The fluid fraction eps of model A (docs/coupling.md section 5), one value per cell in
  // (0, 1]. start_fluid_fraction sets the present state (fill the slurry after it: the slurry
  // volume counts eps); set_fluid_fraction the value at the end of the next step, whose
  // projection then carries d(eps)/dt. Without either the solver runs with eps = 1.
  void start_fluid_fraction(const std::vector<double>& eps);
  void set_fluid_fraction(const std::vector<double>& eps);
  bool porous() const { return porous_; }
  // eps of the next step's end (1 everywhere without particles).
  const std::vector<double>& fluid_fraction() const { return fraction_next_; }
  // Faces whose momentum is predicted (1) or set by the wall or unused (0).
  const std::array<std::vector<unsigned char>, 3>& active_faces() const { return active_; }

  // Largest stable step for the current state (docs/fluid.md, step 1).
  double stable_step() const;
  // Which limit set the last stable_step(): courant, vof_cell_courant, viscous, capillary,
  // turbulence or max_step.
  StepLimit step_limit() const { return step_limit_; }
  const char* step_limit_name() const { return step_limit_names[static_cast<int>(step_limit_)]; }

  // The rotating frame (FlowOptions::rotating_frame): its rate about +z (rad/s) and the angle
  // it has turned (rad). A change of rate keeps the lab velocity: the relative one jumps by
  // -d(omega) z x q and is projected (an impulsive start). Positions and velocities of the
  // solver are relative to the frame; to_lab() turns them back.
  void set_frame_rate(double omega);
  bool rotating_frame() const { return options_.rotating_frame; }
  double frame_rate() const { return frame_rate_; }
  double frame_angle() const { return frame_angle_; }
  FrameTurn to_lab() const;
  // Gravity as the frame sees it at its current angle.
  Vec3 frame_gravity() const { return frame_gravity_at(frame_angle_); }
  // One step of length dt.
  FlowStepInfo step(double dt);

  const FluidGrid& grid() const { return grid_; }
  const OpenGeometry& geometry() const { return geometry_; }
  const FluidProperties& fluid() const { return fluid_; }
  std::vector<double>& slurry_fraction() { return alpha_; }
  const std::vector<double>& slurry_fraction() const { return alpha_; }
  const FaceField& velocity() const { return velocity_; }
  // Pressure p = p_rgh + rho Phi per cell (Pa, gauge fixed by the solver), 0 in closed cells;
  // Phi = g . x, plus omega^2 (x^2 + y^2) / 2 with g turning in a rotating frame.
  std::vector<double> pressure() const;
  void pressure(std::vector<double>& p) const;  // the same into p (resized), threaded
  const std::vector<double>& reduced_pressure() const { return pressure_rgh_; }
  const std::vector<double>& density() const { return density_; }
  Vec3 cell_velocity(std::size_t cell) const;  // mean of the face velocities of the cell
  // The same for the cell (i, j, k), without the division of a flat index into (i, j, k).
  Vec3 cell_velocity(int i, int j, int k) const {
    Vec3 v;
    for (int d = 0; d < 3; ++d) {
      const std::size_t f = grid_.face(d, i, j, k);
      v[d] = 0.5 * (velocity_[d][f] + velocity_[d][f + face_stride(grid_, d)]);
    }
    return v;
  }

  double slurry_volume() const;
  double open_volume() const;
  // Fluid volume of each cell over h^3: the open fraction times eps of the slurry fraction's
  // cells (the open fraction alone without particles).
  const std::vector<double>& fluid_open() const {
    return porous_ ? vof_geometry_.open : geometry_.open;
  }
  double fluid_mass() const;
  // Angular momentum about the mill axis (z) and the torque of gravity on the fluid about it,
  // both of the lab motion (also in a rotating frame).
  double angular_momentum_z() const;
  double gravity_torque_z() const;
  // Volume fluxes through the open face parts (m^3/s), as the VOF step uses them.
  const FaceField& volume_flux() const { return vof_flux_; }
  // Max |u| over open faces.
  double max_speed() const;
  std::size_t open_cells() const { return open_cells_; }
  const StageTimers& timers() const { return timers_; }
  const RealizableKEpsilon* turbulence() const { return turbulence_.get(); }
  double time() const { return time_; }
  void set_time(double t) { time_ = t; }

  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  struct GhostFace {
    std::size_t face;
    Vec3 wall_point;
    double factor;  // signed distance of the face / distance of the image point
    std::array<std::size_t, 8> stencil;
    std::array<double, 8> weight;
  };
  struct MirrorFace {
    std::size_t face;
    std::size_t source;  // SIZE_MAX: zero normal velocity
  };

  // A run of consecutive cells (or faces of one direction) along x at fixed j, k: flat indices
  // [begin, end). Loops run over such runs of open cells or faces, not over the whole box.
  struct RowRun {
    std::size_t begin = 0, end = 0;
    int j = 0, k = 0;
  };
  // A closed cell next to the fluid takes the mean of these cells (docs/fluid.md, step 3).
  struct Extension {
    std::size_t cell = 0;
    std::array<std::size_t, 6> from{};
    int count = 0;
  };

  // fn(cell, i, j, k, centre) for every open cell, in index order.
  template <typename Fn>
  void for_each_open_cell(Fn fn) const {
    const FluidGrid& g = grid_;
    for (const RowRun& run : open_rows_) {
      const std::size_t row_start = g.cell(0, run.j, run.k);
      for (std::size_t c = run.begin; c < run.end; ++c) {
        const int i = static_cast<int>(c - row_start);
        fn(c, i, run.j, run.k, g.cell_centre(i, run.j, run.k));
      }
    }
  }
  void classify_faces();
  void find_cut_cells();
  void build_runs();
  // The VOF fluxes a_f eps_f h^2 u_f + G_f of the present velocity, and the step limits that
  // follow from them (largest speed, largest cell outflow rate).
  void update_volume_flux();
  // Apertures times eps_f of the fluxes of the present velocity, and of the next projection.
  const FaceField& flux_aperture() const { return porous_ ? flux_aperture_ : geometry_.aperture; }
  const FaceField& next_aperture() const { return porous_ ? next_aperture_ : geometry_.aperture; }
  // The apertures times eps at the faces, into a (threaded).
  void porous_aperture(const std::vector<double>& eps, FaceField& a) const;
  // The wall's flux balance of each cut cell, sum_f a_f h^2 u_wall(x_f) . n_out (m^3/s), into
  // wall_source_: the divergence the projection gives cut cells, so that the wall's rigid motion
  // is admissible.
  void update_wall_source();
  // The fluxes that cancel wall_source() for the VOF step (docs/fluid.md, "Cut cells").
  void update_wall_flux_correction();
  void update_properties();
  void fill_wall_values(FaceField& u);
  void extend_into_closed(std::vector<double>& field) const;
  void update_edge_viscosity();
  void build_extensions();
  void compute_curvature();
  void predict_momentum(double dt);
  Vec3 frame_gravity_at(double angle) const;
  // Body potential Phi (m^2/s^2) at q with gravity g' as the frame sees it:
  // g' . q + omega^2 r^2 / 2.
  double body_potential(const Vec3& q, const Vec3& gravity) const {
    return dot(gravity, q) + 0.5 * frame_rate_ * frame_rate_ * (q.x * q.x + q.y * q.y);
  }
  PressureSolver::Stats project(double dt);

  FluidGrid grid_;
  const WallShape& wall_;
  FluidProperties fluid_;
  FlowOptions options_;
  OpenGeometry geometry_;
  std::vector<double> wall_distance_;
  std::array<std::vector<unsigned char>, 3> active_;  // momentum predicted here
  std::array<std::vector<GhostFace>, 3> ghosts_;
  std::array<std::vector<MirrorFace>, 3> mirrors_;
  std::array<std::vector<std::size_t>, 3> ghosts_again_;    // indices of ghosts_ (fill_wall_values)
  std::array<std::vector<double>, 3> ghost_wall_velocity_;  // per ghost, of the last fill
  std::vector<std::size_t> cut_cells_;
  std::vector<RowRun> open_rows_;                                    // open cells
  std::array<std::vector<RowRun>, 3> active_rows_, open_face_rows_;  // active / open faces
  std::array<std::vector<std::size_t>, 3> open_ghost_faces_;         // open but not active
  std::array<std::vector<Extension>, 2> extensions_;                 // the two layers, in order
  std::vector<double> wall_source_;  // per cell, nonzero in cut cells only
  FaceField vof_flux_, coefficient_;
  std::vector<double> rhs_, smooth_, smooth_next_;
  FaceField normal_;
  std::array<std::vector<double>, 3> edge_viscosity_;  // per cell, edges along x, y, z
  // 1 / viscosity_ of the cells the edge means read (open cells and the closed cells extended
  // from them; the others keep the reciprocal of their unchanged viscosity).
  std::vector<double> inverse_viscosity_;
  std::vector<double> open_after_;
  std::array<std::vector<double>, 3> wall_values_saved_;
  // The faces of wall_values_saved_: each direction's ghost faces, then its mirror faces (their
  // indices apart from the ghosts' stencils, so that the copies read 8 bytes per face, not 168).
  std::array<std::vector<std::size_t>, 3> wall_value_faces_;
  double max_speed_ = 0.0, vof_rate_ = 0.0;  // of vof_flux_'s velocity
  double nu_max_ = 0.0;                      // largest (mu + mu_t) / rho of the open cells
  double continuity_residual_rate_ = 0.0;    // largest |D_c| / V_c of the last projection, 1/s
  std::unique_ptr<PressureSolver> correction_solver_;
  std::vector<double> correction_potential_, correction_source_;
  FaceField wall_flux_correction_;
  bool wall_flux_correction_zero_ = true;
  std::size_t open_cells_ = 0;

  std::vector<double> alpha_, density_, molecular_viscosity_, viscosity_, curvature_, pressure_rgh_;
  FaceField velocity_, predicted_;
  // Model A: eps the present velocity's divergence leads to, eps at the next step's end, and
  // the geometry of the slurry fraction's cells (open fraction times its eps).
  bool porous_ = false;
  std::vector<double> volume_rate_, fraction_next_;  // m^3/s per cell; eps at the next end
  OpenGeometry vof_geometry_;
  FaceField flux_aperture_, next_aperture_;
  bool exchange_ = false;
  FaceField exchange_coefficient_, exchange_velocity_;
  std::unique_ptr<PressureSolver> pressure_solver_;
  std::unique_ptr<RealizableKEpsilon> turbulence_;
  VofWorkspace vof_workspace_;
  StageTimers timers_;
  int stage_vof_, stage_properties_, stage_momentum_, stage_pressure_, stage_turbulence_;
  double time_ = 0.0;
  double frame_rate_ = 0.0, frame_angle_ = 0.0;
  double body_angle_ = 0.0;  // frame angle of the last predictor's body potential
  mutable StepLimit step_limit_ = StepLimit::max_step;
};

}  // namespace millsim
