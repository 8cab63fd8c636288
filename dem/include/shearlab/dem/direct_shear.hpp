// The paper's direct shear test in DEM (Sarate et al., Methods
// "Simulation", Figs. 2-3): a split box, chains grown as random walks, poured
// under gravity, tapped, consolidated by a servo-controlled platen to the
// normal stress sigma_n, then sheared by moving the lower half at constant
// speed while the servo holds sigma_n.
//
//   auto o = dem::direct_shear_from_json(json);       // validates
//   dem::DirectShearRun run(o, config_json, run_options);
//   auto summary = run.run();                         // writes run.h5 (+ CSV)
//
// Geometry (inner box, m): x along the shear direction, 0..L; y across,
// 0..W; z up, the lower half 0..H/2, the gap H/2..H/2+g, the upper half
// from H/2+g up. The lower half (bottom plate, four side walls and a flange
// that closes the opening left behind it) moves along +x; the upper half
// (four side walls, a flange over the opening ahead of the lower half) is
// held; the platen is a servo group pushing down. The transparent wall the
// camera films is the side wall at y = 0 (y_min) or y = W (y_max).
//
// Definitions (also in docs/dem.md): shear displacement delta = lower-half
// x displacement since shearing began; shear strain gamma = delta / L;
// shear stress tau = F_x / A with F_x = (F_upper,x + F_platen,x - F_lower,x) / 2,
// the mean of the horizontal forces the beads exert on the held and the
// moved halves, over the current contact area A = (L - delta) W; normal
// stress sigma = F_z / A, the platen force over the same area (the servo
// holds the nominal F_z / (L W)); stress ratio eta = tau / sigma = F_x / F_z;
// volumetric strain
// eps_v = (h - h0) / h0 (> 0 dilation) from the platen height h; dilatancy
// dh/d(delta) by a least-squares slope over a centred window; inertial
// number I = (v / h_r) d sqrt(rho / sigma), h_r the deformation-region
// thickness.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "shearlab/core/fields.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/dem/run.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::dem {

struct DirectShearBox {
  /// Inner length along the shear direction x, L, m (> 2 bead diameters).
  double length_m = 0.06;
  /// Inner width across, W, m (> 2 bead diameters).
  double width_m = 0.06;
  /// Inner depth of both halves together, H, m; the shear plane is the gap
  /// at H/2 (each half > 1 bead diameter deep).
  double depth_m = 0.04;
  /// Gap between the halves, m, in [0, 2r); < 0 = half the bead radius
  /// (the paper's simulation).
  double gap_m = -1.0;
  /// Side wall the camera films: "y_min" (y = 0) or "y_max" (y = W).
  std::string transparent_wall = "y_min";
};

struct DirectShearSample {
  /// Beads per chain N, >= 1 (1 = loose beads).
  int beads_per_chain = 1;
  /// Number of chains; 0 = enough beads to fill the box to depth_m at
  /// expected_packing.
  int chains = 0;
  /// Packing fraction expected after consolidation, used only when chains =
  /// 0; 0 = the built-in estimate for N (expected_packing_for).
  double expected_packing = 0.0;
  /// Bead radius r, m (the paper's beads: 1 mm).
  double radius_m = 1.0e-3;
  /// Packing fraction at which the chains are grown (random walks in a tall
  /// box over the shear box), in (0, 0.3]; lower grows faster, pours longer.
  double growth_packing = 0.16;
  /// Seed of the chain growth.
  std::uint64_t seed = 1;
  /// The bending stop's stiffness against the load, k_theta / (sigma_n d^3)
  /// with d = 2 radius_m: > 0 sets links.k_theta_Nm_rad to this times
  /// shear.normal_stress_Pa d^3 (437.5: 0.35 N m/rad at 100 kPa for 2 mm
  /// beads), so bends pass theta_max by the same few tenths of a degree at
  /// every sigma_n and a low sigma_n keeps the contact's time step; 0 =
  /// links.k_theta_Nm_rad as given (docs/dem.md, "Bending stop").
  double k_theta_per_sigma_d3 = 437.5;
};

struct DirectShearPreparation {
  /// Local (non-viscous) damping alpha during pouring, tapping and
  /// consolidation, in [0, 1) (quasi-static preparation, PFC style).
  double local_damping = 0.3;
  /// Pouring: at least this long, s (>= 0) ...
  double pour_min_s = 0.1;
  /// ... and at most this long, s (the run goes on with a warning).
  double pour_max_s = 2.0;
  /// Taps: vertical oscillations of the whole box, z = A sin(2 pi f t), one
  /// period each, followed by a rest. 0 = no tapping.
  int taps = 10;
  /// Tap amplitude A, m (>= 0).
  double tap_amplitude_m = 2.0e-4;
  /// Tap frequency f, Hz (> 0 when taps > 0).
  double tap_frequency_hz = 50.0;
  /// Rest after each tap, s (>= 0).
  double tap_rest_s = 0.02;
  /// Bead-bead mu_s and mu_r are multiplied by this while pouring and
  /// tapping, in [0, 1]; consolidation and shearing use contact.mu_s and
  /// mu_r. Below 1 the sample packs denser (YADE's compaction friction; the
  /// paper deposits its chains "at its maximum packing fraction").
  double friction_scale = 1.0;
  /// Consolidation under the servo platen: at least this long, s ...
  double consolidation_min_s = 0.02;
  /// ... at most this long, s (the run goes on with a warning).
  double consolidation_max_s = 1.0;
  /// Equilibrium: mean unbalanced force on a bead over the mean contact
  /// force below this, in (0, 1) ...
  double unbalanced_force_ratio = 0.01;
  /// ... and the platen stress within this relative tolerance of sigma_n.
  double stress_tolerance = 0.01;
  /// Platen approach / servo speed limit, m/s (> 0).
  double platen_max_speed_m_s = 0.05;
  /// Stage criteria (equilibrium, end of pour) are checked every this many
  /// steps (> 0).
  std::int64_t check_every_steps = 200;
  /// A pour that does not settle within pour_max_s, or a consolidation that
  /// does not reach equilibrium within consolidation_max_s: "error" stops
  /// the run with a one-line error naming the limit (exit 2; the partial
  /// file stays for a look at its preparation rows), "continue" goes on
  /// with a warning printed (also with -q) and recorded in the file.
  std::string on_timeout = "error";
};

struct DirectShearShear {
  /// Normal stress sigma_n held by the platen servo, Pa (> 0; the paper:
  /// 30.88 to 100.75 kPa).
  double normal_stress_Pa = 30.0e3;
  /// Speed of the lower half along +x, m/s (> 0).
  double speed_m_s = 0.01;
  /// Stop at this shear strain gamma = delta / L (> 0) ...
  double target_strain = 0.2;
  /// ... or at this shear displacement, m, when > 0 (then target_strain is
  /// ignored).
  double target_displacement_m = 0.0;
  /// The lower half's speed ramps linearly from 0 to speed_m_s while it
  /// covers this shear strain (the ramp takes twice as long as at full
  /// speed), so the servo follows the onset of dilation instead of a speed
  /// step; in [0, 1), below the target; 0 = full speed at once. Rows and
  /// snapshots stay at the same shear strains.
  double ramp_strain = 0.005;
  /// Local damping alpha while shearing, in [0, 1) (0: the contact dashpots
  /// only).
  double local_damping = 0.0;
  /// Servo gain as a fraction of the one-step bound 1 / (n_c (k dt + c)):
  /// k and c the wall contact's stiffness and damping at a bead's share of
  /// the target force, n_c = beads in one layer under the platen, in (0, 1].
  double servo_gain_fraction = 1.0;
  /// Integral time of the platen servo, s (> 0 removes the proportional
  /// servo's lag while the sample dilates; 0 = proportional only).
  double servo_integral_time_s = 0.001;
  /// What holds sigma_n while shearing: "servo" (the platen's speed follows
  /// the force error, servo_* keys) or "dead_load" (a platen of mass
  /// platen_mass_kg under the constant force sigma_n L W, free to move
  /// vertically: the lab's dead load). The consolidation uses the servo in
  /// both cases; the dead load takes over where shearing starts.
  std::string platen = "servo";
  /// Dead load: the platen's mass, kg (>= 0), scaled by
  /// particles.density_scale as the beads' inertia is. 0 = the lightest
  /// platen the time step resolves (its swing on one layer of wall contacts
  /// in 60 steps): the lab shears ~2500x slower, so on the simulation's
  /// clock its platen is nearly massless (docs/dem.md, "The platen").
  double platen_mass_kg = 0.0;
  /// Thickness of the deformation region centred on the shear plane, in bead
  /// diameters (the paper: 6).
  double region_thickness_diameters = 6.0;
  /// Dilatancy dh/d(delta): least-squares slope over a centred window of
  /// this shear strain, > 0.
  double dilatancy_window_strain = 0.01;
};

struct DirectShearOutput {
  /// One time-series row every this much shear strain, > 0.
  double series_every_strain = 0.002;
  /// Preparation rows (pour, tap, consolidation) every this long, s, > 0.
  double preparation_series_every_s = 0.01;
  /// A snapshot every this much shear strain (0 = start and end of shearing
  /// only).
  double snapshot_every_strain = 0.05;
  /// Write contact and link lists with snapshots.
  bool contacts = true;
  /// Checkpoint every this many seconds of wall-clock time (0 = only at the
  /// end of each stage).
  double checkpoint_every_wall_s = 60.0;
  /// The wall view (/wall, read by `shearlab dem render` and `shearlab
  /// strain`): the beads behind the transparent wall, their positions,
  /// velocities and spins, every this much shear strain; 0 = not recorded.
  double wall_every_strain = 0.001;
  /// Depth of that layer: beads whose centre lies within this many bead
  /// diameters of the wall, > 0 (1.5: the beads touching the wall and those
  /// seen in the gaps between them).
  double wall_depth_diameters = 1.5;
};

/// The engine's particles.* keys that a grown sample uses (the same keys,
/// units and meaning as in an engine scene).
struct DirectShearParticles {
  /// Bead density, kg/m^3 (> 0; nickel-coated brass).
  double density_kg_m3 = 8500.0;
  /// Density scaling, > 0: multiplies the inertia, never the weight (as the
  /// engine's particles.density_scale).
  double density_scale = 1.0;
};

/// The engine's time.* keys (time.steps has no meaning here: the protocol
/// decides when to stop).
struct DirectShearTime {
  /// Time step, s; 0 = dt_safety x the stability limit.
  double dt_s = 0.0;
  /// Fraction of the stability limit used when dt_s = 0, in (0, 1]. 0.15
  /// here against the engine's 0.1: 1.5x fewer steps, and the servo holds
  /// sigma_n within 2 % at it (docs/dem.md, "Direct shear").
  double dt_safety = 0.15;
};

struct DirectShearOptions {
  DirectShearBox box;
  DirectShearSample sample;
  DirectShearPreparation preparation;
  DirectShearShear shear;
  DirectShearOutput output;
  // The engine's keys, in the engine's shape (docs/dem.md, "Scene JSON").
  ContactLaw contact;
  ContactLaw wall_contact;
  LinkLaw links;
  DirectShearParticles particles;
  Vec3 gravity_m_s2{0, 0, -9.81};
  int threads = 0;
  NeighborOptions neighbor;
  DirectShearTime time;

  DirectShearOptions();
  /// Gap in m with the default resolved.
  double gap() const { return box.gap_m < 0 ? 0.5 * sample.radius_m : box.gap_m; }
  /// The bending stop's stiffness in force, N m/rad: links.k_theta_Nm_rad,
  /// or sample.k_theta_per_sigma_d3 sigma_n d^3 when that is > 0.
  double k_theta_Nm_rad() const {
    const double d = 2 * sample.radius_m;
    return sample.k_theta_per_sigma_d3 > 0 ? sample.k_theta_per_sigma_d3 * shear.normal_stress_Pa * d * d * d
                                           : links.k_theta_Nm_rad;
  }
  /// Target shear displacement, m.
  double target_displacement() const {
    return shear.target_displacement_m > 0 ? shear.target_displacement_m : shear.target_strain * box.length_m;
  }
  /// Throws ConfigError naming the key ("direct_shear.<...>").
  void validate() const;
};

/// The particles.* and time.* keys of a protocol scene (direct shear,
/// repose).
const core::Fields<DirectShearParticles>& direct_shear_particles_fields();
const core::Fields<DirectShearTime>& direct_shear_time_fields();

/// The keys of a direct shear configuration: one table (key, member, unit,
/// allowed values, default, doc) behind to_json, direct_shear_from_json,
/// validate, `config --defaults`/`--keys` and --set (core/fields.hpp).
const core::Fields<DirectShearOptions>& direct_shear_fields();

core::Json to_json(const DirectShearOptions& o);
/// Defaults + the keys present in j ("scene": "direct_shear" required);
/// unknown keys are ConfigErrors; validates.
DirectShearOptions direct_shear_from_json(const core::Json& j);
/// True if j is a direct-shear configuration ("scene": "direct_shear").
bool is_direct_shear(const core::Json& j);

/// Estimated packing fraction after consolidation for N, used for the
/// automatic bead count (0.60 for N = 1 down to 0.47 for N = 48).
double expected_packing_for(int beads_per_chain);

/// Columns of the shear series (HDF5 /direct_shear/series and the CSV), in
/// order; documented in docs/dem.md and docs/hdf5_schema.md.
const std::vector<std::string>& direct_shear_columns();

struct DirectShearSummary {
  RunSummary run;
  std::size_t beads = 0;
  /// Packing fraction, platen height and stress at the end of consolidation.
  double packing_fraction = 0, height_m = 0, normal_stress_Pa = 0;
  /// Largest relative deviation of the platen stress from sigma_n during
  /// shearing (after the first series_every_strain).
  double max_stress_error = 0;
  /// Largest inertial number seen while shearing.
  double max_inertial_number = 0;
  /// Beads outside the box at the end (through the gap or over a wall).
  std::size_t escaped = 0;
  double final_strain = 0, peak_stress_ratio = 0, final_stress_ratio = 0;
  /// Wall-clock seconds this invocation spent in each stage: pour, tap,
  /// consolidate, shear.
  double stage_wall_s[4] = {0, 0, 0, 0};
  std::vector<std::string> warnings;
};

/// Runs the whole protocol writing options.output_path (HDF5, atomic, with
/// checkpoints and --resume as dem::run_scene) and, if csv_path is not
/// empty, the shear series as CSV. config is recorded in the file and
/// compared on resume.
DirectShearSummary run_direct_shear(const DirectShearOptions& o, const core::Json& config,
                                    const RunOptions& options, const std::string& csv_path = "");

/// Least-squares slope of y over x over the m = floor(half_window / mean
/// spacing) rows on each side of each row (fewer at the ends; NaN for fewer
/// than 2 rows): the smoothed dilatancy dh/d(delta). x must be increasing.
std::vector<double> windowed_slope(const std::vector<double>& x, const std::vector<double>& y,
                                   double half_window);

/// The scene (walls, groups, grown beads) the protocol starts from; for
/// tests and for `shearlab dem check`.
Scene direct_shear_scene(const DirectShearOptions& o);

}  // namespace shearlab::dem
