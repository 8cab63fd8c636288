// Measurements and stage transitions of the direct shear rig (rig.hpp).
#include "rig.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "../laws/registry.hpp"
#include "../run_io.hpp"
#include "series.hpp"
#include "shearlab/core/error.hpp"

namespace shearlab::dem::ds {

double ShearRig::sample_top() const {
  double top = -std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < e_.size(); ++i) top = std::max(top, e_.position(i)[2] + G_.r);
  return top;
}

double ShearRig::unbalanced_ratio() const { return detail::unbalanced_force_ratio(e_, e_.size()); }

std::size_t ShearRig::escaped() const {
  const double eps = 1e-9, xl = e_.group_state(lower_).displacement_m[0];
  const double zb = bottom_z(), zp = platen_z();
  std::size_t n = 0;
  for (std::size_t i = 0; i < e_.size(); ++i) {
    const auto p = e_.position(i);
    const double z = p[2] - zb;
    bool out = p[1] < -eps || p[1] > G_.W + eps || z < -eps || p[2] > zp + eps;
    if (z < G_.z_gap_lo)
      out = out || p[0] < xl - eps || p[0] > G_.L + xl + eps;
    else if (z > G_.z_gap_hi)
      out = out || p[0] < -eps || p[0] > G_.L + eps;
    else
      out = out || p[0] < std::min(0.0, xl) - eps || p[0] > G_.L + std::max(0.0, xl) + eps;
    n += out;
  }
  return n;
}

void ShearRig::sample_forces(ForceMeans& m) const {
  const auto u = e_.group_state(upper_), l = e_.group_state(lower_), p = e_.group_state(platen_);
  m.fu += u.force_N[0];
  m.fl += l.force_N[0];
  m.fpx += p.force_N[0];
  m.fpz += p.force_N[2];
  const double s = p.force_N[2] / area_;
  m.smin = m.n == 0 ? s : std::min(m.smin, s);
  m.smax = m.n == 0 ? s : std::max(m.smax, s);
  ++m.n;
}

std::vector<double> ShearRig::shear_row(const Protocol& p, const ForceMeans& m) const {
  std::vector<double> row(cCount, 0.0);
  const double n = std::max<std::int64_t>(1, m.n);
  const double delta = shear_disp(p), h = height(), A = contact_area(delta);
  const double fu = m.fu / n, fl = m.fl / n, fpx = m.fpx / n, fpz = m.fpz / n;
  // tau and sigma over the same (current) shear-plane area, so eta =
  // F_x / F_z; the servo's nominal stress F_z / (L W) is its own column.
  const double fx = 0.5 * (fu + fpx - fl);
  const double sigma = fpz / A, tau = fx / A;
  const auto en = e_.energies();
  const double ke = en.kinetic_translational_J + en.kinetic_rotational_J;
  row[cStep] = static_cast<double>(e_.step_count());
  row[cTime] = e_.time_s();
  row[cGamma] = delta / G_.L;
  row[cDelta] = delta;
  row[cTau] = tau;
  row[cSigma] = sigma;
  row[cSigmaNominal] = fpz / area_;
  row[cEta] = fpz > 0 ? fx / fpz : std::numeric_limits<double>::quiet_NaN();
  row[cDil] = std::numeric_limits<double>::quiet_NaN();  // filled at the end (centred window)
  row[cEv] = (h - p.h0) / p.h0;
  row[cPhi] = packing(h);
  row[cH] = h;
  row[cZ] = z_total();
  row[cZnc] = z_nc();
  row[cI] = inertial_number(sigma);
  row[cKe] = en.elastic_J > 0 ? ke / en.elastic_J : std::numeric_limits<double>::infinity();
  row[cArea] = A;
  row[cFu] = fu;
  row[cFl] = fl;
  row[cFpx] = fpx;
  row[cFpz] = fpz;
  const auto bs = e_.bend_statistics();
  row[cBendOver] = bs.fraction_beyond;
  row[cBendOver2] = bs.fraction_beyond_2deg;
  row[cBendMax] = bs.max_deg;
  row[cSmin] = m.smin;
  row[cSmax] = m.smax;
  row[cEsc] = static_cast<double>(escaped());
  return row;
}

double ShearRig::inertial_number(double sigma) const {
  if (!(sigma > 0)) return std::numeric_limits<double>::infinity();
  const double rho = o_.particles.density_kg_m3 * o_.particles.density_scale;
  const double hr = o_.shear.region_thickness_diameters * d_;
  return (o_.shear.speed_m_s / hr) * d_ * std::sqrt(rho / sigma);
}

ShearRig::PlatenContacts ShearRig::platen_contacts() const {
  // The beads of one close-packed layer under the platen, each carrying its
  // share of the target force: the response is the wall law's there, for
  // the bead's (scaled) mass.
  const double nc = std::max(1.0, area_ / (2 * std::sqrt(3.0) * G_.r * G_.r));
  const double m = o_.particles.density_kg_m3 * o_.particles.density_scale * G_.bead_volume;
  const double f = o_.shear.normal_stress_Pa * area_ / nc;
  const auto r = std::visit([&](const auto& lw) { return lw.second.normal_response(f, G_.r, m); },
                            laws::make_laws(o_.contact, o_.wall_contact));
  return {nc, r.stiffness_N_m, r.damping_N_s_m};
}

double ShearRig::servo_gain() const {
  // A platen speed change du changes the contacts' force by n_c k dt du
  // through their springs within the step and by n_c c du through their
  // dashpots at once; bounding only the first let the platen chatter with
  // period 2 once fraction c / (k dt) exceeded 2 (docs/dem.md, "Speed
  // against accuracy").
  const auto c = platen_contacts();
  return o_.shear.servo_gain_fraction / (c.nc * (c.stiffness_N_m * dt_ + c.damping_N_s_m));
}

double ShearRig::platen_mass() const {
  if (o_.shear.platen_mass_kg > 0) return o_.shear.platen_mass_kg * o_.particles.density_scale;
  // The lab shears ~2500x slower than the simulation, so on the simulation's
  // clock its platen is all but massless: take the lightest platen whose
  // swing on its contacts the step still resolves well (docs/dem.md).
  const auto c = platen_contacts();
  return c.nc * c.stiffness_N_m * dt_ * dt_ / (kAutoPlatenOmegaDt * kAutoPlatenOmegaDt);
}

void ShearRig::check_platen() const {
  if (o_.shear.platen != "dead_load") return;
  // Leapfrog on the platen's own oscillation on its contacts is stable for
  // omega dt < 2; resolving it by >= 30 steps per period keeps it accurate.
  const auto c = platen_contacts();
  const double M = platen_mass(), w_dt = std::sqrt(c.nc * c.stiffness_N_m / M) * dt_;
  if (w_dt <= kMaxPlatenOmegaDt) return;
  const double m_min = c.nc * c.stiffness_N_m * dt_ * dt_ / (kMaxPlatenOmegaDt * kMaxPlatenOmegaDt) /
                       o_.particles.density_scale;
  throw ConfigError("direct_shear.shear.platen_mass_kg: a platen of " + std::to_string(M) + " kg on its ~" +
                    std::to_string(static_cast<long long>(c.nc)) + " wall contacts rings at omega dt = " +
                    std::to_string(w_dt) + " > " + std::to_string(kMaxPlatenOmegaDt) + " for the time step " +
                    std::to_string(dt_) + " s; use at least " + std::to_string(m_min) +
                    " kg, or 0 for the lightest the step resolves");
}

void ShearRig::start_tap_phase(Protocol& p) {
  const auto& pr = o_.preparation;
  if (p.tap_phase == 0) {
    const Vec3 amp{0, 0, pr.tap_amplitude_m};
    e_.set_group_motion(lower_, {0, 0, 0}, amp, pr.tap_frequency_hz);
    e_.set_group_motion(upper_, {0, 0, 0}, amp, pr.tap_frequency_hz);
    p.phase_end_step =
        e_.step_count() + std::max<std::int64_t>(1, std::llround(1.0 / (pr.tap_frequency_hz * dt_)));
  } else {
    e_.set_group_motion(lower_, {0, 0, 0});
    e_.set_group_motion(upper_, {0, 0, 0});
    p.phase_end_step = e_.step_count() + std::llround(pr.tap_rest_s / dt_);
  }
}

void ShearRig::start_pour() {
  const double s = o_.preparation.friction_scale;
  e_.set_contact_friction(s * o_.contact.mu_s, s * o_.contact.mu_r);
}

void ShearRig::start_consolidation(Protocol& p) {
  e_.set_contact_friction(o_.contact.mu_s, o_.contact.mu_r);
  e_.set_group_motion(lower_, {0, 0, 0});
  e_.set_group_motion(upper_, {0, 0, 0});
  // Park the platen half a radius above the highest bead instead of
  // driving it down from the top of the growth box.
  const double dz = sample_top() + 0.5 * G_.r - platen_z();
  if (dz < 0) e_.shift_group(platen_, {0, 0, dz});
  e_.set_group_servo(platen_, {0, 0, -1}, o_.shear.normal_stress_Pa * area_, servo_gain(),
                     o_.preparation.platen_max_speed_m_s, o_.shear.servo_integral_time_s);
  p.stage = kConsolidate;
  p.stage_start_step = e_.step_count();
}

void ShearRig::start_shear(Protocol& p) {
  p.h0 = height();
  p.phi0 = packing(p.h0);
  p.sigma0 = platen_stress();
  p.x0 = e_.group_state(lower_).displacement_m[0];
  p.shear_start_step = e_.step_count();
  p.shear_end_step = p.shear_start_step + std::max<std::int64_t>(1, steps_to(o_.target_displacement()));
  e_.set_local_damping(o_.shear.local_damping);
  // The dead load takes over from the servo where it stands (the platen at
  // rest under sigma_n after the consolidation).
  if (o_.shear.platen == "dead_load")
    e_.set_group_load(platen_, {0, 0, -1}, o_.shear.normal_stress_Pa * area_, platen_mass());
  p.stage = kShear;
  p.stage_start_step = e_.step_count();
  drive(p);
}

std::int64_t ShearRig::steps_to(double delta) const {
  const double v = o_.shear.speed_m_s, tr = ramp_s_;
  const double t = delta < 0.5 * v * tr ? std::sqrt(2 * tr * delta / v) : delta / v + 0.5 * tr;
  return std::llround(t / dt_);
}

void ShearRig::drive(const Protocol& p) {
  const double v = o_.shear.speed_m_s;
  const double t = (static_cast<double>(e_.step_count() - p.shear_start_step) + 0.5) * dt_;
  if (t > ramp_s_) {  // past the ramp: full speed, set once
    if (!at_speed_) e_.set_group_motion(lower_, {v, 0, 0});
    at_speed_ = true;
    return;
  }
  e_.set_group_motion(lower_, {v * t / ramp_s_, 0, 0});
}

std::int64_t ShearRig::every_strain_step(const Protocol& p, std::int64_t k, double every_strain) const {
  // At least k steps by the k-th (a row averages the forces over its steps).
  const std::int64_t s = std::max(k, steps_to(static_cast<double>(k) * every_strain * G_.L));
  return std::min<std::int64_t>(p.shear_end_step, p.shear_start_step + s);
}

std::int64_t ShearRig::row_step(const Protocol& p, std::int64_t k) const {
  return every_strain_step(p, k, o_.output.series_every_strain);
}

std::int64_t ShearRig::snapshot_step(const Protocol& p, std::int64_t k) const {
  if (o_.output.snapshot_every_strain <= 0) return k == 0 ? p.shear_start_step : p.shear_end_step;
  return every_strain_step(p, k, o_.output.snapshot_every_strain);
}

std::int64_t ShearRig::wall_frame_step(const Protocol& p, std::int64_t k) const {
  // A camera films at a constant frame rate: frames are equally spaced in
  // time (wall_every_strain at the full speed), also during the ramp.
  constexpr std::int64_t never = std::numeric_limits<std::int64_t>::max();
  if (o_.output.wall_every_strain <= 0) return never;
  const std::int64_t s = p.shear_start_step + k * wall_frame_steps();
  return s <= p.shear_end_step ? s : never;
}

std::int64_t ShearRig::wall_frame_steps() const {
  const double interval = o_.output.wall_every_strain * G_.L / o_.shear.speed_m_s;
  return std::max<std::int64_t>(1, std::llround(interval / dt_));
}

std::array<double, 4> ShearRig::region_bounds(double delta) const {
  const double zc = bottom_z() + 0.5 * (G_.z_gap_lo + G_.z_gap_hi);
  const double hh = 0.5 * o_.shear.region_thickness_diameters * d_;
  return {std::max(0.0, delta), G_.L + std::min(0.0, delta), zc - hh, zc + hh};
}

std::vector<std::uint8_t> ShearRig::region_mask(double delta) const {
  const auto [x0, x1, z0, z1] = region_bounds(delta);
  std::vector<std::uint8_t> m(e_.size());
  for (std::size_t i = 0; i < e_.size(); ++i) {
    const auto q = e_.position(i);
    m[i] = q[2] >= z0 && q[2] <= z1 && q[0] >= x0 && q[0] <= x1;
  }
  return m;
}

}  // namespace shearlab::dem::ds
