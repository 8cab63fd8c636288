// The rig: what the direct shear box measures and sets on the engine (platen
// height and stress, shear displacement, packing, escaped beads, the
// deformation region; the stage transitions' wall motions and servo)
// (internal).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "geometry.hpp"
#include "protocol.hpp"
#include "shearlab/dem/engine.hpp"

namespace shearlab::dem::ds {

class ShearRig {
 public:
  ShearRig(const DirectShearOptions& o, Engine& e)
      : o_(o),
        e_(e),
        G_(geometry(o)),
        lower_(e.group_index("lower")),
        upper_(e.group_index("upper")),
        platen_(e.group_index("platen")) {
    beads_volume_ = static_cast<double>(e.size()) * G_.bead_volume;
    links_ = e.info().links;
    area_ = G_.L * G_.W;
    dt_ = e.info().dt_s;
    d_ = 2 * G_.r;
    ramp_s_ = 2 * o.shear.ramp_strain * G_.L / o.shear.speed_m_s;
  }

  const Geometry& geo() const { return G_; }
  double dt() const { return dt_; }
  double bottom_z() const { return e_.group_state(lower_).displacement_m[2]; }
  double platen_z() const { return G_.z_top + e_.group_state(platen_).displacement_m[2]; }
  double height() const { return platen_z() - bottom_z(); }
  double shear_disp(const Protocol& p) const { return e_.group_state(lower_).displacement_m[0] - p.x0; }
  double contact_area(double delta) const { return (G_.L - std::abs(delta)) * G_.W; }
  double platen_stress() const { return e_.group_state(platen_).force_N[2] / area_; }

  double sample_top() const;

  /// Mean |net force| on a bead over the mean contact force magnitude (the
  /// PFC "unbalanced force ratio"); 1 when nothing touches.
  double unbalanced_ratio() const;

  double z_nc() const { return 2.0 * static_cast<double>(e_.frictional_contact_count()) / e_.size(); }
  double z_total() const { return z_nc() + 2.0 * static_cast<double>(links_) / e_.size(); }
  double packing(double h) const { return h > 0 ? beads_volume_ / (area_ * h) : 0; }

  /// Beads whose centre is outside the container: over a side wall, under
  /// the bottom, above the platen, or through the gap into the region the
  /// lower half has left.
  std::size_t escaped() const;

  void sample_forces(ForceMeans& m) const;

  std::vector<double> shear_row(const Protocol& p, const ForceMeans& m) const;

  /// I = (v / h_r) d sqrt(rho_s / sigma), h_r the deformation-region
  /// thickness; infinite without a normal stress.
  double inertial_number(double sigma) const;

  /// Servo gain: servo_gain_fraction of 1 / (n_c (k dt + c)), k and c the
  /// wall contact's stiffness and damping at a bead's share of the target
  /// force, n_c the beads of one close-packed layer under the platen.
  double servo_gain() const;
  /// The wall contact's stiffness and damping at a bead's share of the
  /// target force, and n_c (servo_gain's).
  struct PlatenContacts {
    double nc, stiffness_N_m, damping_N_s_m;
  };
  PlatenContacts platen_contacts() const;

  /// The dead load's platen mass, kg: shear.platen_mass_kg times the
  /// density scale, or for 0 the lightest platen the step resolves, omega dt
  /// = kAutoPlatenOmegaDt on its n_c wall contacts.
  double platen_mass() const;
  /// With shear.platen = "dead_load": a ConfigError unless the platen on
  /// its n_c wall contacts rings slowly enough for the step (omega dt <=
  /// kMaxPlatenOmegaDt, omega = sqrt(n_c k / M)).
  void check_platen() const;
  static constexpr double kMaxPlatenOmegaDt = 0.2, kAutoPlatenOmegaDt = 0.1;

  /// The pour, from the grown sample: bead-bead friction at
  /// preparation.friction_scale of the contact's.
  void start_pour();

  void start_tap_phase(Protocol& p);

  void start_consolidation(Protocol& p);

  void start_shear(Protocol& p);

  /// Steps from the start of shearing until the lower half has moved delta,
  /// with the speed ramp: delta = v t^2 / (2 t_r) during the ramp, v (t -
  /// t_r / 2) after it.
  std::int64_t steps_to(double delta) const;
  /// Sets the lower half's speed for the step about to run (the ramp's
  /// value at the step's midpoint, so the displacement is exact).
  void drive(const Protocol& p);

  /// Step at which shear row k (k = 0 at the start) is due.
  std::int64_t row_step(const Protocol& p, std::int64_t k) const;
  std::int64_t snapshot_step(const Protocol& p, std::int64_t k) const;
  /// Step of wall-view frame k (frames equally spaced in time); INT64_MAX
  /// when the wall view is off or frame k falls after the end of shearing.
  std::int64_t wall_frame_step(const Protocol& p, std::int64_t k) const;
  /// Steps between wall-view frames (wall_every_strain at the full speed).
  std::int64_t wall_frame_steps() const;

  /// The deformation region for the current state: a band
  /// region_thickness_diameters bead diameters thick centred on the gap,
  /// over the length where the halves overlap.
  std::vector<std::uint8_t> region_mask(double delta) const;
  /// Its bounds in the engine's frame (m): {x_min, x_max, z_min, z_max}.
  std::array<double, 4> region_bounds(double delta) const;

 private:
  const DirectShearOptions& o_;
  Engine& e_;
  Geometry G_;
  int lower_, upper_, platen_;
  /// Step of the k-th event every every_strain of shear strain (rows,
  /// snapshots), capped at the end of shearing.
  std::int64_t every_strain_step(const Protocol& p, std::int64_t k, double every_strain) const;

  double beads_volume_ = 0, area_ = 0, dt_ = 0, d_ = 0;
  double ramp_s_ = 0;      ///< duration of the speed ramp t_r
  bool at_speed_ = false;  ///< the ramp is over and the full speed set
  std::size_t links_ = 0;
};

}  // namespace shearlab::dem::ds
