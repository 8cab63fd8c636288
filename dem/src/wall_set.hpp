// Walls and wall groups: the geometry of a wall, the state of a rigid group
// of walls (prescribed velocity with an optional oscillation, or a PI servo
// on the force the beads exert) and how it advances, its fields in a
// checkpoint, and WallSet, which owns the walls, the groups, each bead's wall
// contact slots with their history and the walls within each bead's reach.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "bead_state.hpp"
#include "checkpoint.hpp"
#include "laws/friction.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::dem {

struct WallRt {
  WallType type;
  double p[3];        ///< point / centre at the start
  double n[3];        ///< plane normal
  double u[3], v[3];  ///< rectangle unit edge directions
  double hu = 0, hv = 0;
  int group = 0;
};

/// Distance from a bead centre to a wall at point p (plane: signed, along
/// its normal; rectangle: to the closest point), and the normal n from the
/// wall to the bead.
inline double wall_distance(const WallRt& w, const double* p, double xi, double yi, double zi, double* n) {
  const double dx = xi - p[0], dy = yi - p[1], dz = zi - p[2];
  if (w.type == WallType::Plane) {
    n[0] = w.n[0];
    n[1] = w.n[1];
    n[2] = w.n[2];
    return dx * n[0] + dy * n[1] + dz * n[2];
  }
  // Closest point of the rectangle (a two-sided plate, edges included).
  const double s = std::clamp(dx * w.u[0] + dy * w.u[1] + dz * w.u[2], -w.hu, w.hu);
  const double t = std::clamp(dx * w.v[0] + dy * w.v[1] + dz * w.v[2], -w.hv, w.hv);
  const double ex = dx - s * w.u[0] - t * w.v[0], ey = dy - s * w.u[1] - t * w.v[1],
               ez = dz - s * w.u[2] - t * w.v[2];
  const double d = std::sqrt(ex * ex + ey * ey + ez * ez);
  if (d > 0) {
    n[0] = ex / d;
    n[1] = ey / d;
    n[2] = ez / d;
  } else {
    n[0] = w.n[0];
    n[1] = w.n[1];
    n[2] = w.n[2];
  }
  return d;
}

/// The state of a rigid group of walls.
struct GroupRt {
  WallGroup cfg;
  double disp[3] = {0, 0, 0};
  double vel[3] = {0, 0, 0};
  double force[3] = {0, 0, 0};
  double osc_t0 = 0;    ///< time the oscillation started (its phase origin), s
  double integral = 0;  ///< servo: time integral of the force error, N s
};

/// Moves a group to the time of the coming force evaluation: velocity mode
/// at the mid-step velocity (the walls move by one step), servo mode by the
/// PI law on the force of the last step, clamped, load mode by leapfrog on
/// M dv/dt = F_load - F (vel is the mid-step velocity, as the beads'). advance
/// = false only sets the velocities (the initial force evaluation).
inline void advance_group(GroupRt& g, double time, double dt, bool advance) {
  constexpr double kPi = 3.14159265358979323846;
  const auto& c = g.cfg;
  if (c.mode == GroupMode::Velocity) {
    const double w = 2 * kPi * c.oscillation_frequency_hz;
    const double tm = time - 0.5 * dt - g.osc_t0;  // mid-step velocity moves the walls by a step
    for (int a = 0; a < 3; ++a) {
      const double vmid = c.velocity_m_s[a] + c.oscillation_amplitude_m[a] * w * std::cos(w * tm);
      if (advance) g.disp[a] += vmid * dt;
      g.vel[a] = vmid;
    }
  } else if (c.mode == GroupMode::Servo) {
    // PFC-style servo: speed proportional to the force error, clamped.
    double fapp = 0;
    for (int a = 0; a < 3; ++a) fapp -= g.force[a] * c.servo_axis[a];
    const double err = c.servo_target_force_N - fapp;
    double v = c.servo_gain_m_s_N * err;
    if (c.servo_integral_time_s > 0) {
      // PI: the integral only grows while the speed is not clamped (no
      // wind-up during a long approach).
      const double vi = c.servo_gain_m_s_N * (err + (g.integral + err * dt) / c.servo_integral_time_s);
      if (std::abs(vi) < c.servo_max_speed_m_s && advance) g.integral += err * dt;
      v = c.servo_gain_m_s_N * (err + g.integral / c.servo_integral_time_s);
    }
    v = std::clamp(v, -c.servo_max_speed_m_s, c.servo_max_speed_m_s);
    for (int a = 0; a < 3; ++a) {
      g.vel[a] = v * c.servo_axis[a];
      if (advance) g.disp[a] += g.vel[a] * dt;
    }
  } else if (c.mode == GroupMode::Load) {
    // The beads' force on the group along the axis is -F_app; the load
    // pushes along +axis. Motion off the axis is not free (a guided platen).
    double v = 0, fb = 0;
    for (int a = 0; a < 3; ++a) {
      v += g.vel[a] * c.servo_axis[a];
      fb += g.force[a] * c.servo_axis[a];
    }
    if (advance) v += dt * (c.load_force_N + fb) / c.mass_kg;
    for (int a = 0; a < 3; ++a) {
      g.vel[a] = v * c.servo_axis[a];
      if (advance) g.disp[a] += g.vel[a] * dt;
    }
  } else {
    for (int a = 0; a < 3; ++a) g.vel[a] = 0;
  }
}

/// One field of a wall group's state in a checkpoint: its name and width,
/// and how it is read from and written into the group.
struct GroupField {
  const char* name;
  int width;
  void (*get)(const GroupRt&, double*);
  void (*set)(GroupRt&, const double*);
};

template <std::size_t N>
void copy_to(const double (&a)[N], double* o) {
  for (std::size_t k = 0; k < N; ++k) o[k] = a[k];
}
inline void copy3(const Vec3& a, double* o) {
  for (int k = 0; k < 3; ++k) o[k] = a[k];
}
inline void set3(Vec3& a, const double* i) {
  for (int k = 0; k < 3; ++k) a[k] = i[k];
}

inline const std::vector<GroupField>& group_fields() {
  static const std::vector<GroupField> f = {
      {"displacement_m", 3, [](const GroupRt& g, double* o) { copy_to(g.disp, o); },
       [](GroupRt& g, const double* i) { std::copy(i, i + 3, g.disp); }},
      {"velocity_m_s", 3, [](const GroupRt& g, double* o) { copy_to(g.vel, o); },
       [](GroupRt& g, const double* i) { std::copy(i, i + 3, g.vel); }},
      {"force_N", 3, [](const GroupRt& g, double* o) { copy_to(g.force, o); },
       [](GroupRt& g, const double* i) { std::copy(i, i + 3, g.force); }},
      {"mode", 1,
       [](const GroupRt& g, double* o) { o[0] = static_cast<double>(static_cast<int>(g.cfg.mode)); },
       [](GroupRt& g, const double* i) { g.cfg.mode = static_cast<GroupMode>(static_cast<int>(i[0])); }},
      {"prescribed_velocity_m_s", 3, [](const GroupRt& g, double* o) { copy3(g.cfg.velocity_m_s, o); },
       [](GroupRt& g, const double* i) { set3(g.cfg.velocity_m_s, i); }},
      {"servo_target_force_N", 1, [](const GroupRt& g, double* o) { o[0] = g.cfg.servo_target_force_N; },
       [](GroupRt& g, const double* i) { g.cfg.servo_target_force_N = i[0]; }},
      {"oscillation_amplitude_m", 3,
       [](const GroupRt& g, double* o) { copy3(g.cfg.oscillation_amplitude_m, o); },
       [](GroupRt& g, const double* i) { set3(g.cfg.oscillation_amplitude_m, i); }},
      {"oscillation_frequency_hz", 1,
       [](const GroupRt& g, double* o) { o[0] = g.cfg.oscillation_frequency_hz; },
       [](GroupRt& g, const double* i) { g.cfg.oscillation_frequency_hz = i[0]; }},
      {"oscillation_start_s", 1, [](const GroupRt& g, double* o) { o[0] = g.osc_t0; },
       [](GroupRt& g, const double* i) { g.osc_t0 = i[0]; }},
      {"servo_axis", 3, [](const GroupRt& g, double* o) { copy3(g.cfg.servo_axis, o); },
       [](GroupRt& g, const double* i) { set3(g.cfg.servo_axis, i); }},
      {"servo_gain_m_s_N", 1, [](const GroupRt& g, double* o) { o[0] = g.cfg.servo_gain_m_s_N; },
       [](GroupRt& g, const double* i) { g.cfg.servo_gain_m_s_N = i[0]; }},
      {"servo_max_speed_m_s", 1, [](const GroupRt& g, double* o) { o[0] = g.cfg.servo_max_speed_m_s; },
       [](GroupRt& g, const double* i) { g.cfg.servo_max_speed_m_s = i[0]; }},
      {"servo_integral_time_s", 1, [](const GroupRt& g, double* o) { o[0] = g.cfg.servo_integral_time_s; },
       [](GroupRt& g, const double* i) { g.cfg.servo_integral_time_s = i[0]; }},
      {"servo_error_integral_N_s", 1, [](const GroupRt& g, double* o) { o[0] = g.integral; },
       [](GroupRt& g, const double* i) { g.integral = i[0]; }},
      {"load_force_N", 1, [](const GroupRt& g, double* o) { o[0] = g.cfg.load_force_N; },
       [](GroupRt& g, const double* i) { g.cfg.load_force_N = i[0]; }},
      {"mass_kg", 1, [](const GroupRt& g, double* o) { o[0] = g.cfg.mass_kg; },
       [](GroupRt& g, const double* i) { g.cfg.mass_kg = i[0]; }},
  };
  return f;
}

/// The walls, their groups, and the per-bead wall contact state: up to
/// kSlots simultaneous wall contacts per bead, each with its history, and the
/// walls each bead may touch before the next rebuild (within r + skin at the
/// last one), ascending, CSR: a bead at a box wall tries one or two walls
/// instead of all of them.
class WallSet {
 public:
  using Hist = laws::ContactHistory;
  static constexpr int kSlots = 6;  ///< simultaneous wall contacts one bead can remember

  /// The scene's walls and groups (group 0 is "fixed"), n beads.
  void setup(const Scene& sc, std::int64_t n);
  bool empty() const { return walls.empty(); }

  /// Moves the groups to the time of the coming force evaluation.
  void advance(double time, double dt, bool advance) {
    for (auto& g : groups) advance_group(g, time, dt, advance);
  }
  /// Distance from bead i to wall w where its group is now, and the normal.
  double distance(const WallRt& w, const BeadState& b, std::int64_t i, double* n) const {
    const auto& g = groups[w.group];
    const double p[3] = {w.p[0] + g.disp[0], w.p[1] + g.disp[1], w.p[2] + g.disp[2]};
    return wall_distance(w, p, b.x[i], b.y[i], b.z[i], n);
  }
  /// The current wall points (3 per wall), for the wall pass.
  void update_points();
  /// At a neighbour rebuild: the walls within each bead's reach, and the
  /// slots of walls out of reach freed (those contacts have ended).
  void refresh_reach(const BeadState& b, double skin, int T);
  /// Largest squared displacement of a group since the last rebuild, m^2.
  double moved2_since_build() const;
  /// Follows a re-sort of the beads (perm: new -> old index).
  void permute(const std::vector<std::int32_t>& perm) {
    dem::permute(slot, perm, kSlots);
    dem::permute(history, perm, kSlots);
  }

  void save(core::H5File& f, const std::string& g) const;
  void load(const CheckpointReader& r, std::int64_t n);

  std::vector<WallRt> walls;
  std::vector<GroupRt> groups;
  std::vector<std::int32_t> slot;       ///< n * kSlots: wall index or -1
  std::vector<Hist> history;            ///< n * kSlots: history of each slot
  std::vector<std::uint8_t> near;       ///< bead within r + skin of a wall at the last rebuild
  std::vector<std::int64_t> reach_off;  ///< CSR offsets into reach, n + 1
  std::vector<std::int32_t> reach;      ///< the walls within reach of each bead, ascending
  std::vector<double> points;           ///< current wall points, 3 per wall (update_points)
  /// Pair force and torque of the beads near a wall, left by the pair pass
  /// for the wall pass to add (6 per bead), so F[i] receives one sum as if
  /// both were one loop.
  std::vector<double> pair_sum;

 private:
  std::vector<double> disp_build_;  ///< group displacements at the last rebuild (3 per group)
};

}  // namespace shearlab::dem
