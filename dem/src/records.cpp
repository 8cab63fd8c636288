// The engine's records, computed through the same law functions as the step
// (contacts, links, energies, snapshots), its accessors and wall group
// controls, and its checkpoint: each part saves its own fields by name.
#include <algorithm>
#include <cmath>

#include "engine_impl.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/json_options.hpp"

namespace shearlab::dem {

namespace {

constexpr double kPi = 3.14159265358979323846;
using Hist = laws::ContactHistory;
using CF = laws::ContactForce;

// 1: positional /d0../d25, /i0../i11, 26-double group records; 2: by name;
// 3: + the walls within each bead's reach (walls/reach_offsets, walls/reach);
// 4: the positions at the last build under neighbors/ (the list owns them);
// 5: + groups/load_force_N, groups/mass_kg (the dead-load platen);
// 6: + state/contact_mu_s, state/contact_mu_r (the friction in force);
// 7: + state/k_theta_Nm_rad (the bending stop, which the direct shear test
//    derives from sigma_n since 2026-12-24), checked on load with dt_s.
constexpr std::int64_t kCheckpointLayout = 7;

}  // namespace

void Engine::step(std::int64_t n) { step(n, {}); }
void Engine::step(std::int64_t n, const std::function<void()>& between) {
  impl_->require_step_boundary("step");
  impl_->run_steps(n, between);
}

std::int64_t Engine::step_count() const { return impl_->step; }
double Engine::time_s() const { return impl_->time; }
const EngineInfo& Engine::info() const { return impl_->info; }
const Scene& Engine::scene() const { return impl_->sc; }
std::size_t Engine::size() const { return static_cast<std::size_t>(impl_->N); }
StageTimes Engine::stage_times() const { return impl_->times; }
std::int64_t Engine::rebuild_count() const { return impl_->rebuilds; }

Vec3 Engine::position(std::size_t i) const {
  impl_->require_step_boundary("position");
  const auto k = impl_->b.where.at(i);
  return {impl_->b.x[k], impl_->b.y[k], impl_->b.z[k]};
}
Vec3 Engine::velocity(std::size_t i) const {
  impl_->require_step_boundary("velocity");
  const auto k = impl_->b.where.at(i);
  return {impl_->b.vx[k], impl_->b.vy[k], impl_->b.vz[k]};
}
Vec3 Engine::angular_velocity(std::size_t i) const {
  impl_->require_step_boundary("angular_velocity");
  const auto k = impl_->b.where.at(i);
  return {impl_->b.wx[k], impl_->b.wy[k], impl_->b.wz[k]};
}
Vec3 Engine::force(std::size_t i) const {
  impl_->require_step_boundary("force");
  const auto k = impl_->b.where.at(i);
  return {impl_->b.fx[k], impl_->b.fy[k], impl_->b.fz[k]};
}
Vec3 Engine::torque(std::size_t i) const {
  impl_->require_step_boundary("torque");
  const auto k = impl_->b.where.at(i);
  return {impl_->b.tx[k], impl_->b.ty[k], impl_->b.tz[k]};
}

int Engine::group_index(const std::string& name) const {
  for (std::size_t g = 0; g < impl_->ws.groups.size(); ++g)
    if (impl_->ws.groups[g].cfg.name == name) return static_cast<int>(g);
  throw ConfigError("no wall group named '" + name + "'");
}
std::size_t Engine::group_count() const { return impl_->ws.groups.size(); }
GroupState Engine::group_state(int g) const {
  const auto& r = impl_->ws.groups.at(g);
  GroupState s;
  s.name = r.cfg.name;
  s.mode = r.cfg.mode;
  for (int a = 0; a < 3; ++a) {
    s.displacement_m[a] = r.disp[a];
    s.velocity_m_s[a] = r.vel[a];
    s.force_N[a] = r.force[a];
  }
  return s;
}
void Engine::set_group_velocity(int g, const Vec3& v) { set_group_motion(g, v); }
void Engine::set_servo_target(int g, double f) { impl_->ws.groups.at(g).cfg.servo_target_force_N = f; }
void Engine::set_group_motion(int g, const Vec3& v, const Vec3& amplitude, double frequency_hz) {
  auto& r = impl_->ws.groups.at(g);
  r.cfg.mode = GroupMode::Velocity;
  r.cfg.velocity_m_s = v;
  r.cfg.oscillation_amplitude_m = amplitude;
  r.cfg.oscillation_frequency_hz = frequency_hz;
  r.osc_t0 = impl_->time;
}
void Engine::set_group_servo(int g, const Vec3& axis, double target_force_N, double gain_m_s_N,
                             double max_speed_m_s, double integral_time_s) {
  auto& r = impl_->ws.groups.at(g);
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(n > 0)) throw ConfigError("servo axis must be a non-zero vector");
  r.cfg.mode = GroupMode::Servo;
  for (int a = 0; a < 3; ++a) r.cfg.servo_axis[a] = axis[a] / n;
  r.cfg.servo_target_force_N = target_force_N;
  r.cfg.servo_gain_m_s_N = gain_m_s_N;
  r.cfg.servo_max_speed_m_s = max_speed_m_s;
  r.cfg.servo_integral_time_s = integral_time_s;
  r.integral = 0;
}
void Engine::set_group_load(int g, const Vec3& axis, double load_force_N, double mass_kg) {
  auto& r = impl_->ws.groups.at(g);
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(n > 0)) throw ConfigError("load axis must be a non-zero vector");
  if (!(mass_kg > 0)) throw ConfigError("a loaded group needs a positive mass");
  // The group keeps its velocity along the axis (a servo handing over).
  r.cfg.mode = GroupMode::Load;
  for (int a = 0; a < 3; ++a) r.cfg.servo_axis[a] = axis[a] / n;
  r.cfg.load_force_N = load_force_N;
  r.cfg.mass_kg = mass_kg;
}
void Engine::shift_group(int g, const Vec3& delta) {
  auto& r = impl_->ws.groups.at(g);
  for (int a = 0; a < 3; ++a) r.disp[a] += delta[a];
  // The neighbour test compares against the displacement at the last
  // rebuild, so the next step rebuilds the wall candidates.
}
void Engine::set_local_damping(double alpha) {
  if (!(alpha >= 0 && alpha < 1)) throw ConfigError("local damping must lie in [0, 1)");
  impl_->sc.local_damping = alpha;
}
void Engine::set_contact_friction(double mu_s, double mu_r) {
  if (!(mu_s >= 0 && mu_r >= 0 && std::isfinite(mu_s) && std::isfinite(mu_r)))
    throw ConfigError("contact friction coefficients must be finite and >= 0 (mu_s " + std::to_string(mu_s) +
                      ", mu_r " + std::to_string(mu_r) + ")");
  auto& m = *impl_;
  m.sc.contact.mu_s = mu_s;
  m.sc.contact.mu_r = mu_r;
  // The law's constants are derived from its parameters once; the time
  // step was set with the scene's own, and a lower mu_r only softens k_r.
  m.laws = laws::make_laws(m.sc.contact, m.sc.wall_contact);
}

std::size_t Engine::frictional_contact_count() const { return impl_->nl.touching(); }

BendStatistics Engine::bend_statistics() const {
  impl_->require_step_boundary("bend_statistics");
  return impl_->cl.bend_statistics(impl_->b, impl_->dom);
}

Energies Engine::energies() const {
  impl_->require_step_boundary("energies");
  const auto& m = *impl_;
  Energies e;
  for (std::int64_t i = 0; i < m.N; ++i) {
    e.kinetic_translational_J +=
        0.5 * m.b.mass[i] * (m.b.vx[i] * m.b.vx[i] + m.b.vy[i] * m.b.vy[i] + m.b.vz[i] * m.b.vz[i]);
    e.kinetic_rotational_J +=
        0.5 * m.b.inert[i] * (m.b.wx[i] * m.b.wx[i] + m.b.wy[i] * m.b.wy[i] + m.b.wz[i] * m.b.wz[i]);
    e.potential_gravity_J -=  // the true mass: density scaling leaves the weight alone
        m.b.mass[i] / m.sc.particles.density_scale *
        (m.sc.gravity_m_s2[0] * m.b.x[i] + m.sc.gravity_m_s2[1] * m.b.y[i] + m.sc.gravity_m_s2[2] * m.b.z[i]);
  }
  double el = 0;
  for (std::int64_t i = 0; i < m.N; ++i) {
    for (std::int64_t k = m.nl.off[i]; k < m.nl.off[i + 1]; ++k) {
      const auto j = m.nl.j[k];
      double dx = m.b.x[i] - m.b.x[j], dy = m.b.y[i] - m.b.y[j];
      const double dz = m.b.z[i] - m.b.z[j];
      m.dom.min_image(dx, dy);
      const double ov = m.b.rad[i] + m.b.rad[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (ov <= 0) continue;
      const double rstar = m.b.rad[i] * m.b.rad[j] / (m.b.rad[i] + m.b.rad[j]);
      el += m.with_laws([&](const auto& lp, const auto&) { return lp.normal_energy(ov, rstar); });
      if (m.nl.active[k])
        el += m.with_laws(
            [&](const auto& lp, const auto&) { return lp.history_energy(m.nl.hist[k], rstar, ov); });
    }
    for (int q = 0; q < WallSet::kSlots; ++q) {
      const auto w = m.ws.slot[static_cast<std::size_t>(i) * WallSet::kSlots + q];
      if (w < 0) continue;
      double n[3];
      const double ov = m.b.rad[i] - m.wall_distance_of(i, w, n);
      if (ov > 0)
        el += m.with_laws([&](const auto&, const auto& lw) { return lw.normal_energy(ov, m.b.rad[i]); });
      el += m.with_laws([&](const auto&, const auto& lw) {
        return lw.history_energy(m.ws.history[static_cast<std::size_t>(i) * WallSet::kSlots + q], m.b.rad[i],
                                 ov);
      });
    }
  }
  for (const auto& l : links()) {
    el += m.cl.law.energy(l.distance_m, m.b.rad[m.b.where[l.a]] + m.b.rad[m.b.where[l.b]]);
  }
  if (m.cl.law.k_theta > 0) {
    // From the snapshot's angles, the ones a user reads.
    const auto s = snapshot();
    for (double th : s.bend_angle_deg) el += m.cl.law.bend_energy(th * kPi / 180.0);
  }
  e.elastic_J = el;
  return e;
}

std::vector<LinkRecord> Engine::links() const {
  impl_->require_step_boundary("links");
  const auto& m = *impl_;
  std::vector<LinkRecord> out;
  for (std::size_t l = 0; l < m.cl.a.size(); ++l) {
    const auto a = m.cl.a[l], b = m.cl.b[l];
    double dx = m.b.x[a] - m.b.x[b], dy = m.b.y[a] - m.b.y[b];
    const double dz = m.b.z[a] - m.b.z[b];
    m.dom.min_image(dx, dy);
    const double s = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double rs = m.b.rad[a] + m.b.rad[b];
    LinkRecord r;
    r.a = m.b.id[a];
    r.b = m.b.id[b];
    r.distance_m = s;
    if (m.cl.law.loaded(s, rs)) {
      const double d[3] = {dx, dy, dz},
                   dv[3] = {m.b.vx[a] - m.b.vx[b], m.b.vy[a] - m.b.vy[b], m.b.vz[a] - m.b.vz[b]};
      double n[3];
      r.force_N = m.cl.law.force(d, s, rs, dv, m.cl.sqrt_meff[l], n);
    }
    out.push_back(r);
  }
  std::sort(out.begin(), out.end(), [](const LinkRecord& p, const LinkRecord& q) { return p.a < q.a; });
  return out;
}

std::vector<BendRecord> Engine::bends() const {
  impl_->require_step_boundary("bends");
  const auto& m = *impl_;
  const auto& cl = m.cl;
  std::vector<BendRecord> out;
  if (!(cl.law.k_theta > 0)) return out;
  for (std::size_t k = 0; k < cl.ba.size(); ++k) {
    double fa[3], fc[3], M = 0;
    if (!cl.forces_of_bend<true>(m.b, m.dom, k, fa, fc, &M) || !(M > 0)) continue;
    BendRecord rec;
    rec.a = m.b.id[cl.ba[k]];
    rec.b = m.b.id[cl.bb[k]];
    rec.c = m.b.id[cl.bc[k]];
    rec.angle_deg = cl.angle(m.b, m.dom, k) * 180.0 / kPi;
    rec.moment_Nm = M;
    for (int d = 0; d < 3; ++d) {
      rec.force_a_N[d] = fa[d];
      rec.force_c_N[d] = fc[d];
      rec.force_b_N[d] = -(fa[d] + fc[d]);
    }
    out.push_back(rec);
  }
  std::sort(out.begin(), out.end(), [](const BendRecord& x, const BendRecord& y) { return x.b < y.b; });
  return out;
}

std::vector<ContactRecord> Engine::contacts() const {
  impl_->require_step_boundary("contacts");
  const auto& m = *impl_;
  std::vector<ContactRecord> out;
  auto law_record = [&](const auto& L, const double* n, double ov, const double* vr, const double* sw,
                        double meff, double rstar, Hist h, ContactRecord& r) {
    const double wr[3] = {0, 0, 0};
    const CF o = L.template force<false>(n, ov, vr, sw, wr, std::sqrt(meff), rstar, 0, 0.0, h);
    for (int a = 0; a < 3; ++a) {
      r.normal_force_N[a] = o.fn * n[a];
      r.tangential_force_N[a] = o.ft[a];
    }
  };
  for (std::int64_t i = 0; i < m.N; ++i) {
    for (std::int64_t k = m.nl.off[i]; k < m.nl.off[i + 1]; ++k) {
      if (!m.nl.active[k]) continue;
      const auto j = m.nl.j[k];
      double dx = m.b.x[i] - m.b.x[j], dy = m.b.y[i] - m.b.y[j];
      const double dz = m.b.z[i] - m.b.z[j];
      m.dom.min_image(dx, dy);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double ov = m.b.rad[i] + m.b.rad[j] - r;
      if (ov <= 0) continue;
      ContactRecord c;
      // a = the smaller id, so lists are stable whatever the internal order
      const bool flip = m.b.id[i] > m.b.id[j];
      const std::int64_t a = flip ? j : i, b = flip ? i : j;
      c.a = m.b.id[a];
      c.b = m.b.id[b];
      c.kind = ContactKind::Frictional;
      double n[3] = {dx / r, dy / r, dz / r};
      if (flip)
        for (auto& v : n) v = -v;
      const double vr[3] = {m.b.vx[a] - m.b.vx[b], m.b.vy[a] - m.b.vy[b], m.b.vz[a] - m.b.vz[b]};
      const double sw[3] = {m.b.rad[a] * m.b.wx[a] + m.b.rad[b] * m.b.wx[b],
                            m.b.rad[a] * m.b.wy[a] + m.b.rad[b] * m.b.wy[b],
                            m.b.rad[a] * m.b.wz[a] + m.b.rad[b] * m.b.wz[b]};
      Hist h = m.nl.hist[k];
      if (flip)
        for (int q = 0; q < 3; ++q) h.s[q] = -h.s[q];
      m.with_laws([&](const auto& lp, const auto&) {
        law_record(lp, n, ov, vr, sw, m.b.mass[a] * m.b.mass[b] / (m.b.mass[a] + m.b.mass[b]),
                   m.b.rad[a] * m.b.rad[b] / (m.b.rad[a] + m.b.rad[b]), h, c);
        return 0;
      });
      for (int q = 0; q < 3; ++q) c.branch_m[q] = n[q] * r;
      c.overlap_m = ov;
      out.push_back(c);
    }
    for (int q = 0; q < WallSet::kSlots; ++q) {
      const auto w = m.ws.slot[static_cast<std::size_t>(i) * WallSet::kSlots + q];
      if (w < 0) continue;
      double n[3];
      const double d = m.wall_distance_of(i, w, n);
      if (d >= m.b.rad[i]) continue;
      ContactRecord c;
      c.a = m.b.id[i];
      c.b = w;
      c.kind = ContactKind::Wall;
      const auto& g = m.ws.groups[m.ws.walls[w].group];
      const double vr[3] = {m.b.vx[i] - g.vel[0], m.b.vy[i] - g.vel[1], m.b.vz[i] - g.vel[2]};
      const double sw[3] = {m.b.rad[i] * m.b.wx[i], m.b.rad[i] * m.b.wy[i], m.b.rad[i] * m.b.wz[i]};
      m.with_laws([&](const auto&, const auto& lw) {
        law_record(lw, n, m.b.rad[i] - d, vr, sw, m.b.mass[i], m.b.rad[i],
                   m.ws.history[static_cast<std::size_t>(i) * WallSet::kSlots + q], c);
        return 0;
      });
      for (int k = 0; k < 3; ++k) c.branch_m[k] = -n[k] * d;  // centre to contact point
      c.overlap_m = m.b.rad[i] - d;
      out.push_back(c);
    }
  }
  for (const auto& l : links()) {
    const auto a = m.b.where[l.a], b = m.b.where[l.b];
    double dx = m.b.x[a] - m.b.x[b], dy = m.b.y[a] - m.b.y[b];
    const double dz = m.b.z[a] - m.b.z[b];
    m.dom.min_image(dx, dy);
    ContactRecord c;
    c.a = l.a;
    c.b = l.b;
    c.kind = ContactKind::Link;
    const double n[3] = {dx / l.distance_m, dy / l.distance_m, dz / l.distance_m};
    for (int q = 0; q < 3; ++q) {
      c.normal_force_N[q] = l.force_N * n[q];
      c.branch_m[q] = n[q] * l.distance_m;
    }
    c.overlap_m = m.b.rad[a] + m.b.rad[b] - l.distance_m;
    out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(), [](const ContactRecord& p, const ContactRecord& q) {
    if (p.kind != q.kind) return p.kind < q.kind;
    return p.a != q.a ? p.a < q.a : p.b < q.b;
  });
  return out;
}

Snapshot Engine::snapshot() const {
  impl_->require_step_boundary("snapshot");
  const auto& m = *impl_;
  Snapshot s;
  s.step = m.step;
  s.time_s = m.time;
  const std::size_t n = static_cast<std::size_t>(m.N);
  s.position_m.resize(3 * n);
  s.velocity_m_s.resize(3 * n);
  s.angular_velocity_rad_s.resize(3 * n);
  s.rotation_rad.resize(3 * n);
  s.radius_m.resize(n);
  s.chain_id.resize(n);
  s.chain_index.resize(n);
  s.bend_angle_deg.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = m.b.where[k];
    s.position_m[3 * k] = m.b.x[i];
    s.position_m[3 * k + 1] = m.b.y[i];
    s.position_m[3 * k + 2] = m.b.z[i];
    s.velocity_m_s[3 * k] = m.b.vx[i];
    s.velocity_m_s[3 * k + 1] = m.b.vy[i];
    s.velocity_m_s[3 * k + 2] = m.b.vz[i];
    s.angular_velocity_rad_s[3 * k] = m.b.wx[i];
    s.angular_velocity_rad_s[3 * k + 1] = m.b.wy[i];
    s.angular_velocity_rad_s[3 * k + 2] = m.b.wz[i];
    s.rotation_rad[3 * k] = m.b.rotx[i];
    s.rotation_rad[3 * k + 1] = m.b.roty[i];
    s.rotation_rad[3 * k + 2] = m.b.rotz[i];
    s.radius_m[k] = m.b.rad[i];
    s.chain_id[k] = m.b.chain[i];
    s.chain_index[k] = m.b.cidx[i];
  }
  for (std::size_t q = 0; q < m.cl.ba.size(); ++q)
    s.bend_angle_deg[m.b.id[m.cl.bb[q]]] = m.cl.angle(m.b, m.dom, q) * 180.0 / kPi;
  return s;
}

void Engine::save_state(core::H5File& f, const std::string& g) const {
  impl_->require_step_boundary("save_state");
  const auto& m = *impl_;
  f.create_group(g);
  f.set_attr(g, "layout", "shearlab.dem.checkpoint");
  f.set_attr(g, "layout_version", kCheckpointLayout);
  m.b.save(f, g);
  m.ws.save(f, g);
  m.nl.save(f, g);
  m.cl.save(f, g);
  f.write(g + "/state/step", std::vector<std::int64_t>{m.step});
  f.write(g + "/state/rebuilds", std::vector<std::int64_t>{m.rebuilds});
  f.write(g + "/state/beads", std::vector<std::int64_t>{m.N});
  f.write(g + "/state/threads", std::vector<std::int64_t>{static_cast<std::int64_t>(m.T)});
  f.write(g + "/state/time_s", std::vector<double>{m.time});
  f.write(g + "/state/dt_s", std::vector<double>{m.dt});
  f.write(g + "/state/local_damping", std::vector<double>{m.sc.local_damping});
  f.write(g + "/state/contact_mu_s", std::vector<double>{m.sc.contact.mu_s});
  f.write(g + "/state/contact_mu_r", std::vector<double>{m.sc.contact.mu_r});
  f.write(g + "/state/k_theta_Nm_rad", std::vector<double>{m.sc.links.k_theta_Nm_rad});
}

void Engine::load_state(const core::H5File& f, const std::string& g) {
  impl_->require_step_boundary("load_state");
  auto& m = *impl_;
  const CheckpointReader r(f, g);
  const std::int64_t layout = f.has_attr(g, "layout_version") ? f.attr_int(g, "layout_version") : 1;
  if (layout != kCheckpointLayout)
    throw InputError("checkpoint '" + f.path() + "' has layout version " + std::to_string(layout) +
                     ", this build reads version " + std::to_string(kCheckpointLayout) +
                     ": it was written by another version of shearlab; start the run again without --resume");
  const std::int64_t beads = r.read<std::int64_t>("state/beads", 1)[0];
  if (beads != m.N)
    throw InputError("checkpoint '" + f.path() + "' holds " + std::to_string(beads) + " beads, the scene " +
                     std::to_string(m.N) + ": it belongs to another scene");
  const std::int64_t threads = r.read<std::int64_t>("state/threads", 1)[0];
  if (threads != m.T)
    throw InputError("checkpoint '" + f.path() + "' was written with " + std::to_string(threads) +
                     " threads, this run uses " + std::to_string(m.T) +
                     ": use the same thread count (--threads) to continue bit for bit");
  // A scene whose springs changed since the checkpoint (its own step, the
  // bending stop) would continue another run: refuse it, naming the field.
  // to_message prints the shortest digits that tell two doubles apart.
  const auto same = [&](const char* field, double saved, double scene, const char* unit) {
    if (saved != scene)
      throw InputError("checkpoint '" + f.path() + "' has " + field + " = " + core::to_message(saved) + " " +
                       unit + ", the scene " + core::to_message(scene) + " " + unit +
                       ": it was written with other settings; start the run again without --resume");
  };
  same("state/dt_s", r.read<double>("state/dt_s", 1)[0], m.dt, "s");
  same("state/k_theta_Nm_rad", r.read<double>("state/k_theta_Nm_rad", 1)[0], m.sc.links.k_theta_Nm_rad,
       "N m/rad");
  m.b.load(r);
  m.ws.load(r, m.N);
  m.nl.load(r, m.N);
  m.cl.load(r, m.b);
  m.balance();  // from the loaded list, reach and links: the split of the uninterrupted run
  m.step = r.read<std::int64_t>("state/step", 1)[0];
  m.rebuilds = r.read<std::int64_t>("state/rebuilds", 1)[0];
  m.time = r.read<double>("state/time_s", 1)[0];
  m.dt = r.read<double>("state/dt_s", 1)[0];
  m.sc.local_damping = r.read<double>("state/local_damping", 1)[0];
  m.sc.contact.mu_s = r.read<double>("state/contact_mu_s", 1)[0];
  m.sc.contact.mu_r = r.read<double>("state/contact_mu_r", 1)[0];
  m.laws = laws::make_laws(m.sc.contact, m.sc.wall_contact);
  m.info.dt_s = m.dt;
}

}  // namespace shearlab::dem
