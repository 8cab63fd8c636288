// The DEM engine: 3D spheres with frictional contacts, rolling resistance,
// chain links, walls grouped into rigid bodies, velocity-Verlet integration.
//
//   dem::Engine e(scene);          // validates everything, throws before any step
//   e.step(1000);
//   auto f = e.group_state(e.group_index("lid")).force_N;
//
// State is structure-of-arrays in SI units. Beads are reordered internally by
// cell for cache locality; every accessor here speaks the input order ("id",
// 0..N-1). One explicit step loop with named, timed stages:
//   kick+drift -> (neighbour rebuild) -> walls move -> pair forces ->
//   wall forces -> link and bend forces -> gather -> kick.
// With the same scene and thread count, results are bit-identical (forces
// are summed in per-thread buffers in a fixed order, never with atomics).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "shearlab/dem/scene.hpp"

namespace shearlab::core {
class H5File;
}

namespace shearlab::dem {

enum class ContactKind : std::uint8_t { Frictional = 0, Link = 1, Wall = 2 };

/// One interaction at the current state, for output and analysis. Forces are
/// those acting on bead `a` (the reaction acts on b / the wall). For bead-bead
/// contacts and links the normal points from b to a; for walls from the wall
/// to a. Recomputed from the state (velocities of the last full step), so
/// damping terms differ slightly from the half-step values the integrator
/// used.
struct ContactRecord {
  std::int64_t a = 0;  ///< bead id
  std::int64_t b = 0;  ///< bead id, or wall index for walls
  ContactKind kind = ContactKind::Frictional;
  Vec3 normal_force_N{0, 0, 0};
  Vec3 tangential_force_N{0, 0, 0};
  Vec3 branch_m{0, 0, 0};  ///< centre of a minus centre of b (contact point for walls)
  double overlap_m = 0;    ///< > 0 touching; for links: r_a + r_b - distance
};

/// A chain link between consecutive beads.
struct LinkRecord {
  std::int64_t a = 0, b = 0;  ///< bead ids, b follows a in the chain
  double distance_m = 0;      ///< centre distance
  /// Scalar link force, the paper's convention: > 0 compressive (beads
  /// pressed together, distance < r_a + r_b), < 0 tensile (stretched beyond
  /// r_a + r_b + gap_max), 0 in the free range.
  double force_N = 0;
};

/// A bend beyond links.theta_max_deg, acting as the bending stop: the
/// three-body forces on its beads (they sum to zero), from the same law
/// function the step uses (velocities of the last full step, like contacts).
struct BendRecord {
  std::int64_t a = 0, b = 0, c = 0;  ///< bead ids, b the middle bead (chain order a, b, c)
  double angle_deg = 0;              ///< angle between the bonds b - a and c - b
  double moment_Nm = 0;              ///< the stop's moment M >= 0
  Vec3 force_a_N{0, 0, 0}, force_b_N{0, 0, 0}, force_c_N{0, 0, 0};
};

struct Energies {
  double kinetic_translational_J = 0;
  double kinetic_rotational_J = 0;
  double potential_gravity_J = 0;  ///< -sum m g . x
  double elastic_J = 0;            ///< springs: normal, tangential, rolling, links, bending
  double total() const {
    return kinetic_translational_J + kinetic_rotational_J + potential_gravity_J + elastic_J;
  }
};

struct GroupState {
  std::string name;
  GroupMode mode = GroupMode::Fixed;
  Vec3 displacement_m{0, 0, 0};  ///< from the start
  Vec3 velocity_m_s{0, 0, 0};
  Vec3 force_N{0, 0, 0};  ///< total force the beads exert on the group's walls (last step)
};

/// Arrays in id order for snapshots.
struct Snapshot {
  std::int64_t step = 0;
  double time_s = 0;
  std::vector<double> position_m, velocity_m_s, angular_velocity_rad_s, rotation_rad;  ///< 3 per bead
  std::vector<double> radius_m;
  std::vector<std::int32_t> chain_id;     ///< -1 for free beads
  std::vector<std::int32_t> chain_index;  ///< position in its chain, -1 for free beads
  std::vector<double> bend_angle_deg;     ///< angle between the bonds at a chain bead (0 at ends/free)
};

/// Wall-clock time spent in each stage of the step loop, s.
struct StageTimes {
  double integrate = 0, neighbor = 0, pair = 0, wall = 0, link = 0, gather = 0;
};

/// Bend angles now (ChainLinks): the bending stop's check.
struct BendStatistics {
  std::size_t bends = 0;
  double fraction_beyond = 0;       ///< share of bends with angle > links.theta_max_deg
  double fraction_beyond_2deg = 0;  ///< share with angle > theta_max_deg + 2
  double max_deg = 0;               ///< largest bend angle, deg
};

struct EngineInfo {
  std::size_t beads = 0, chains = 0, links = 0, bends = 0, walls = 0, groups = 0;
  double dt_s = 0;
  double dt_limit_s = 0;        ///< stability limit 2 / omega_max
  std::string dt_limit_reason;  ///< which spring sets the limit
  double min_mass_kg = 0;
  double density_scale = 1;
  int threads = 1;
  int pair_simd_lanes = 1;  ///< doubles per SIMD lane group of the pair law (2 SSE2, 4 AVX2, 8 AVX-512)
  /// The most neighbour-list entries of one bead (its half row: partners j > i
  /// within r_i + r_j + skin) at the last rebuild. Any length works; rows longer
  /// than a pair batch (256 entries) are processed in pieces.
  std::int64_t max_neighbor_row = 0;
};

class Engine {
 public:
  /// Loads beads, chains and walls, validates everything (ConfigError for
  /// bad options, InputError for bad bead data) and computes the initial
  /// forces. No step runs.
  explicit Engine(const Scene& scene);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Advances n steps.
  void step(std::int64_t n = 1);
  /// Advances n steps and calls between() after each but the last, where
  /// a controller outside the engine reads and drives the wall groups
  /// (group_state, set_group_*, set_servo_target, shift_group, the
  /// friction and damping setters) as it would between step(1) calls, and
  /// with the same results bit for bit. The beads are half a step ahead
  /// there (the next drift rides in this step's parallel region, one
  /// fork/join fewer per step), so the bead accessors (position, velocity,
  /// force, energies, contacts, snapshot, save_state, ...) throw
  /// std::logic_error inside it. If between() throws, the step under way is
  /// finished first (the state stays whole) and the exception passes on.
  void step(std::int64_t n, const std::function<void()>& between);

  std::int64_t step_count() const;
  double time_s() const;
  const EngineInfo& info() const;
  const Scene& scene() const;
  std::size_t size() const;

  Vec3 position(std::size_t id) const;
  Vec3 velocity(std::size_t id) const;
  Vec3 angular_velocity(std::size_t id) const;
  /// Total force and torque from the last force evaluation (includes gravity).
  Vec3 force(std::size_t id) const;
  Vec3 torque(std::size_t id) const;

  /// Group index by name ("fixed" is group 0); throws ConfigError if absent.
  int group_index(const std::string& name) const;
  GroupState group_state(int group) const;
  std::size_t group_count() const;
  /// For controllers written outside the engine (issue 5): switch a group to
  /// prescribed velocity mode with this velocity from the next step on.
  void set_group_velocity(int group, const Vec3& velocity_m_s);
  /// Changes a servo group's target force.
  void set_servo_target(int group, double force_N);
  /// Prescribed velocity plus an oscillation A sin(2 pi f (t - t_now)) that
  /// starts now (tapping); amplitude 0 or f = 0 for none.
  void set_group_motion(int group, const Vec3& velocity_m_s, const Vec3& amplitude_m = {0, 0, 0},
                        double frequency_hz = 0.0);
  /// Switches a group to servo control with these settings (see WallGroup).
  void set_group_servo(int group, const Vec3& axis, double target_force_N, double gain_m_s_N,
                       double max_speed_m_s, double integral_time_s = 0.0);
  /// Switches a group to load mode: a mass free to move along the axis under
  /// a constant force (a dead load), keeping its velocity along the axis.
  void set_group_load(int group, const Vec3& axis, double load_force_N, double mass_kg);
  /// Moves a group by delta at once (parking a platen right above the beads
  /// instead of driving it down from far away). Only for walls out of
  /// contact: a jump into beads creates large overlaps.
  void shift_group(int group, const Vec3& delta_m);
  /// Local damping alpha in [0, 1) from the next step on (preparation vs
  /// shearing); saved with the state.
  void set_local_damping(double alpha);
  /// Bead-bead sliding and rolling friction coefficients from the next step
  /// on (a preparation at reduced friction packs denser); the wall contact
  /// keeps its own; saved with the state. Each must be finite and >= 0.
  void set_contact_friction(double mu_s, double mu_r);

  Energies energies() const;
  std::vector<ContactRecord> contacts() const;
  std::vector<LinkRecord> links() const;
  /// The bends that act now (beyond theta_max with a moment > 0), by the
  /// middle bead's id; empty without chains or with k_theta = 0.
  std::vector<BendRecord> bends() const;
  Snapshot snapshot() const;
  /// Number of touching bead-bead frictional contacts.
  std::size_t frictional_contact_count() const;
  BendStatistics bend_statistics() const;
  StageTimes stage_times() const;
  std::int64_t rebuild_count() const;

  /// Full dynamic state (positions, velocities, forces, contact history,
  /// neighbour lists, ordering, wall groups, step count) under a group of an
  /// HDF5 file, so a restarted run continues bit for bit.
  void save_state(core::H5File& file, const std::string& group) const;
  /// Restores a state written by save_state for the same scene; throws
  /// InputError if it does not fit (bead count, thread count).
  void load_state(const core::H5File& file, const std::string& group);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads "x y z r [vx vy vz]" lines ('#' comments). Throws InputError naming
/// file and line.
void read_bead_file(const std::string& path, std::vector<Vec3>& positions, std::vector<double>& radii,
                    std::vector<Vec3>& velocities);

}  // namespace shearlab::dem
