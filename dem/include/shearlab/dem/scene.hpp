// A DEM scene: everything the engine needs to start a run, as plain options
// structs with documented in-class defaults, read from JSON key by key
// (unknown keys are errors) and validated once before any step runs.
//
// Units are SI throughout (m, kg, s, N, rad unless a key says _deg). The JSON
// layout and every key are documented in docs/dem.md.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "shearlab/core/fields.hpp"

namespace shearlab::dem {

using Vec3 = std::array<double, 3>;

/// Bounds of every coordinate (bead centres, walls, the domain) and of every
/// initial velocity component. Beyond them a scene is a unit slip, not an
/// experiment (a bead at 1e308 m or 9e18 m/s would run on as NaN); within
/// them doubles resolve the sub-um overlaps of mm beads. docs/dem.md.
inline constexpr double kMaxCoordinate_m = 1.0e3;
inline constexpr double kMaxSpeed_m_s = 1.0e3;
inline constexpr double kMaxAngularSpeed_rad_s = 1.0e6;
/// Memory the engine needs per bead, bytes: `dem check` of the direct shear
/// scene measured 1.0 kB per bead (32k to 512k beads, loose or in chains, at
/// the growth packing 0.16); the contacts of a consolidated packing add
/// about as much again. Scenes and grown samples beyond the machine's
/// memory at this rate are refused before anything is allocated.
inline constexpr double kEngineBytesPerBead = 2048.0;

/// Contact law of a frictional contact (bead-bead or bead-wall): linear
/// spring-dashpot normal force, tangential spring with Coulomb limit and
/// rolling resistance "type C" of Ai et al., Powder Technol. 206 (2011) 269.
/// A contact model is its index in the engine's law registry
/// (dem/src/laws/registry.hpp), named by the law's kName; the enumerators
/// name the built-in ones, and a law added to the registry needs none.
enum class ContactModel : int { Linear = 0, HertzMindlin = 1 };
const std::vector<std::pair<ContactModel, const char*>>& contact_model_names();

struct ContactLaw {
  /// "linear" (linear spring-dashpot, the keys kn_N_m, kt_over_kn) or
  /// "hertz_mindlin" (Hertz normal and Mindlin tangential stiffness from
  /// youngs_modulus_Pa and poisson_ratio, Tsuji damping from restitution;
  /// LIGGGHTS's default). contact and wall_contact use the same model.
  ContactModel model = ContactModel::Linear;
  /// hertz_mindlin: Young's modulus E of the beads, Pa, > 0 (brass about
  /// 1e11; a softer value allows a longer step). Walls are rigid.
  double youngs_modulus_Pa = 1.0e10;
  /// hertz_mindlin: Poisson's ratio nu, in [0, 0.5).
  double poisson_ratio = 0.3;
  /// Normal spring stiffness k_n, N/m, > 0.
  double kn_N_m = 1.0e5;
  /// Tangential spring stiffness k_t = kt_over_kn * k_n, in [0, 10].
  double kt_over_kn = 2.0 / 7.0;
  /// Normal coefficient of restitution e in (0, 1]; sets the viscous normal
  /// damping c_n = 2 zeta sqrt(m_eff k_n), zeta = -ln e / sqrt(pi^2 + ln^2 e).
  /// e = 1 switches damping off.
  double restitution = 0.5;
  /// Tangential viscous damping c_t = ratio * c_n (LAMMPS gran/hooke uses
  /// gamma_t = gamma_n / 2), in [0, 1].
  double tangential_damping_ratio = 0.5;
  /// Sliding friction coefficient mu_s >= 0 (Coulomb limit |F_t| <= mu_s F_n).
  double mu_s = 0.5;
  /// Rolling friction coefficient mu_r >= 0: rolling torque limit
  /// mu_r R* F_n with R* = r_i r_j / (r_i + r_j) (R* = r for a wall).
  /// 0 switches rolling resistance off (no cost).
  double mu_r = 0.0;
  /// Rolling spring stiffness k_r, N m/rad, >= 0; 0 = Ai et al.'s choice
  /// k_r = 2.25 k_n mu_r^2 R*^2.
  double kr_Nm_rad = 0.0;
  /// Rolling viscous damping as a fraction eta_r of the critical value
  /// 2 sqrt(I_r k_r), in [0, 1] (Ai et al. model C; off at full mobilisation).
  double rolling_damping_ratio = 0.3;
};

/// The paper's I-shaped chain links between consecutive beads of a chain.
/// With d = r_i + r_j: no force for d <= s <= d + gap_max (s = centre distance);
/// beyond, a tensile spring k_link with damping; below d the beads touch and
/// the compressive normal force (k_n and damping of `contact`, no friction) is
/// booked as a link force. Bending between consecutive bond vectors is free up
/// to theta_max and resisted beyond by a stiff, damped stop (three-body
/// forces on positions only; docs/dem.md, "Links and bends").
struct LinkLaw {
  /// Free extension beyond touching, m, >= 0 (the paper's links: 1 mm).
  double gap_max_m = 1.0e-3;
  /// Tensile spring stiffness beyond d + gap_max, N/m, > 0.
  double k_link_N_m = 1.0e6;
  /// Damping of the tensile spring as a fraction of critical
  /// (2 sqrt(m_eff k_link)), in [0, 1].
  double link_damping_ratio = 0.2;
  /// Bending angle (between consecutive bond vectors) below which bending is
  /// free, degrees, in [0, 180).
  double theta_max_deg = 40.0;
  /// Stiffness of the bending stop beyond theta_max, N m/rad, >= 0 (0:
  /// bending free). The default holds the 40 deg limit (fewer than 1 % of
  /// bends beyond 42 deg, none beyond 45 deg) up to about 100 kPa with 2 mm
  /// beads: the rule is k_theta >= 400 sigma_n d^3 (docs/dem.md, "Links and
  /// bends"). With k_n = 1e5 N/m it sets the stable time step (1.62x more
  /// steps than k_n alone).
  double k_theta_Nm_rad = 0.35;
  /// Dashpot of the stop as a fraction of its critical value (ChainLinkLaw::
  /// bend_dashpot), in [0, 1].
  double bend_damping_ratio = 0.5;
};

enum class WallType { Plane, Rect };
enum class GroupMode { Fixed, Velocity, Servo, Load };

const std::vector<std::pair<WallType, const char*>>& wall_type_names();
const std::vector<std::pair<GroupMode, const char*>>& group_mode_names();

/// A wall: an infinite plane (one-sided: particles live on the side its
/// normal points to) or a finite rectangle (two-sided thin plate).
struct Wall {
  WallType type = WallType::Plane;
  /// Plane: a point on it; rectangle: its centre, m.
  Vec3 point_m{0, 0, 0};
  /// Plane: normal pointing into the particle side (normalised on read).
  Vec3 normal{0, 0, 1};
  /// Rectangle: half-edge vectors (orthogonal), m; unused for planes.
  Vec3 half_u_m{0, 0, 0};
  Vec3 half_v_m{0, 0, 0};
  /// Name of the rigid body (group) the wall belongs to; "" = the implicit
  /// fixed group "fixed".
  std::string group;
};

/// A rigid body of walls: fixed, moving with a prescribed velocity (plus an
/// optional sinusoidal oscillation, for tapping), servo-controlled along an
/// axis so that the force it applies to the particles approaches a target,
/// or a loaded mass free to move along an axis under a constant force (a
/// dead load: M dv/dt = F_load - F, F the force it applies to the beads).
struct WallGroup {
  std::string name;
  GroupMode mode = GroupMode::Fixed;
  /// Velocity mode: constant velocity, m/s.
  Vec3 velocity_m_s{0, 0, 0};
  /// Velocity mode: displacement amplitude vector of an added oscillation
  /// A sin(2 pi f t), m (0 = none).
  Vec3 oscillation_amplitude_m{0, 0, 0};
  /// Velocity mode: oscillation frequency f, Hz, >= 0.
  double oscillation_frequency_hz = 0.0;
  /// Servo and load modes: direction the group moves to push harder
  /// (normalised); a loaded group moves along it only.
  Vec3 servo_axis{0, 0, -1};
  /// Servo mode: target force the walls apply to the particles along the
  /// axis, N, >= 0.
  double servo_target_force_N = 0.0;
  /// Servo mode: speed per unit force error v = gain (F_target - F), m/(s N).
  double servo_gain_m_s_N = 1.0e-3;
  /// Servo mode: speed limit, m/s, > 0.
  double servo_max_speed_m_s = 0.01;
  /// Servo mode: integral time T_i, s; > 0 adds integral action
  /// v = gain (e + (1/T_i) int e dt), which removes the steady lag of a
  /// proportional servo while the sample dilates; 0 = proportional only.
  double servo_integral_time_s = 0.0;
  /// Load mode: the constant force that pushes the group along the axis, N,
  /// >= 0 (its own weight included: gravity does not act on walls).
  double load_force_N = 0.0;
  /// Load mode: the group's mass, kg, > 0 (its inertia along the axis).
  double mass_kg = 0.0;
};

/// Where the beads start.
struct ParticleInput {
  /// Text file, one bead per line: "x y z r" or "x y z r vx vy vz" (m, m/s);
  /// '#' starts a comment. Relative to the scene file. "" = none.
  std::string file;
  /// Inline positions [[x, y, z], ...], m (appended after the file's beads).
  std::vector<Vec3> positions_m;
  /// Inline radii: one per inline position, a single value for all, or
  /// empty for 1 mm (2 mm beads), m.
  std::vector<double> radius_m;
  /// Inline velocities (one per inline position or none), m/s.
  std::vector<Vec3> velocities_m_s;
  /// Inline angular velocities (one per inline position or none), rad/s.
  std::vector<Vec3> angular_velocities_rad_s;
  /// Added to every bead's initial velocity, m/s.
  Vec3 initial_velocity_m_s{0, 0, 0};
  /// Bead material density, kg/m^3, > 0 (nickel-coated brass: 8500).
  double density_kg_m3 = 8500.0;
  /// Density scaling factor (> 0): multiplies the inertia (mass and moment
  /// of inertia, so the stable time step grows by its root) but not the
  /// weight, which gravity computes from the true mass; reported, since it
  /// changes the inertial number.
  double density_scale = 1.0;
  /// Beads (input order) held fixed: never move, take any force (clamps,
  /// anchors). Their velocities are set to zero.
  std::vector<std::int64_t> fixed;
  /// Initial overlaps larger than this are an input error, m, >= 0.
  double overlap_tolerance_m = 1.0e-6;
};

struct ChainInput {
  /// Consecutive groups of this many beads (in input order) form chains;
  /// 0 = use `lists` only, 1 = no chains.
  int chain_length = 0;
  /// Explicit chains, each the list of bead indices (input order) from one
  /// end to the other.
  std::vector<std::vector<std::int64_t>> lists;
};

struct NeighborOptions {
  /// Verlet skin, m, > 0: pairs closer than r_i + r_j + skin are listed; the
  /// list is rebuilt when a bead has moved more than skin / 2.
  double skin_m = 2.0e-4;
  /// Reorder beads by cell every this many rebuilds (cache locality), >= 0
  /// (0 = never).
  int sort_every_rebuilds = 20;
};

struct DomainOptions {
  /// Box of the cell grid, m. Beads may leave it (they are binned at its
  /// border); min == max (default) = the beads' bounding box. Periodic
  /// directions wrap at these bounds.
  Vec3 min_m{0, 0, 0};
  Vec3 max_m{0, 0, 0};
  bool periodic_x = false;
  bool periodic_y = false;
};

struct TimeOptions {
  /// Time step, s; 0 = dt_safety * the stability limit. A step above the
  /// limit is refused.
  double dt_s = 0.0;
  /// Fraction of the stability limit used when dt_s = 0, in (0, 1].
  double dt_safety = 0.1;
  /// Number of steps `shearlab dem run` takes, >= 0.
  std::int64_t steps = 1000;
};

struct OutputOptions {
  /// Time-series row every this many steps (0 = none).
  std::int64_t series_every = 100;
  /// Snapshot every this many steps (0 = only the final state).
  std::int64_t snapshot_every = 0;
  /// Write contact lists with snapshots.
  bool contacts = true;
  /// Checkpoint every this many steps (0 = none).
  std::int64_t checkpoint_every = 0;
};

struct Scene {
  /// Gravity, m/s^2.
  Vec3 gravity_m_s2{0, 0, -9.81};
  /// Local non-viscous damping coefficient alpha (PFC): each force and torque
  /// component is reduced by alpha |F| sign(v); in [0, 1), 0 = off (no cost).
  double local_damping = 0.0;
  /// OpenMP threads, 0 = OMP default. Results are bit-identical for the same
  /// scene and thread count.
  int threads = 0;
  ContactLaw contact;
  ContactLaw wall_contact;
  LinkLaw links;
  ParticleInput particles;
  ChainInput chains;
  std::vector<Wall> walls;
  std::vector<WallGroup> groups;
  NeighborOptions neighbor;
  DomainOptions domain;
  TimeOptions time;
  OutputOptions output;

  /// Folder that relative file names are resolved against (not in JSON).
  std::string base_dir = ".";

  /// Checks ranges and consistency of the options and of the inline beads
  /// (positions, velocities; a bead file is checked by the engine when it
  /// loads it). Throws one ConfigError naming every violation.
  void validate() const;
};

/// The keys of the laws and the neighbour list, shared with the direct shear
/// protocol, and of the whole scene (core/fields.hpp).
const core::Fields<ContactLaw>& contact_law_fields();
const core::Fields<LinkLaw>& link_law_fields();
const core::Fields<NeighborOptions>& neighbor_fields();
const core::Fields<Scene>& scene_fields();

core::Json to_json(const Scene& scene);
core::Json to_json(const ContactLaw& law);
core::Json to_json(const LinkLaw& law);
/// Readers and checks of the laws, shared with the direct shear protocol;
/// path prefixes the key names in messages.
void read_contact_law(core::JsonReader reader, ContactLaw& law);
void read_link_law(core::JsonReader reader, LinkLaw& law);
void validate_contact_law(const std::string& path, const ContactLaw& law);
/// contact and wall_contact must use one model (one law type per step).
void validate_same_contact_model(const std::string& path, const ContactLaw& contact, const ContactLaw& wall);
void validate_link_law(const std::string& path, const LinkLaw& law);
/// Defaults + the keys present in j, then validate(): one ConfigError for
/// every unknown key, wrong type and invalid value.
Scene scene_from_json(const core::Json& j, const std::string& base_dir = ".");

}  // namespace shearlab::dem
