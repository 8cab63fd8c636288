#include "shearlab/dem/scene.hpp"

#include <cmath>
#include <set>

#include "laws/registry.hpp"
#include "shearlab/core/memory.hpp"

namespace shearlab::dem {

using core::Json;
using core::JsonReader;

const std::vector<std::pair<WallType, const char*>>& wall_type_names() {
  static const std::vector<std::pair<WallType, const char*>> n{{WallType::Plane, "plane"},
                                                               {WallType::Rect, "rect"}};
  return n;
}
const std::vector<std::pair<GroupMode, const char*>>& group_mode_names() {
  static const std::vector<std::pair<GroupMode, const char*>> n{{GroupMode::Fixed, "fixed"},
                                                                {GroupMode::Velocity, "velocity"},
                                                                {GroupMode::Servo, "servo"},
                                                                {GroupMode::Load, "load"}};
  return n;
}

const std::vector<std::pair<ContactModel, const char*>>& contact_model_names() {
  static const std::vector<std::pair<ContactModel, const char*>> n = laws::model_names();
  return n;
}

namespace {

using core::above;
using core::at_least;
using core::closed;
using core::closed_open;
using core::open_closed;
using core::Violations;

double norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/// The box every coordinate stays in (bead positions, walls, the domain).
const core::Range kCoordinate = closed(-kMaxCoordinate_m, kMaxCoordinate_m)
                                    .hint("positions must lie within 1 km of the origin (docs/dem.md)");
const core::Range kVelocity =
    closed(-kMaxSpeed_m_s, kMaxSpeed_m_s).hint("velocity components must be within 1 km/s (docs/dem.md)");

void check_non_zero(const Vec3& v, const std::string& name, Violations& out) {
  out.check(norm(v) > 0 || !std::isfinite(norm(v)), name, core::to_message(Json(v)), "a non-zero vector");
}

}  // namespace

const core::Fields<ContactLaw>& contact_law_fields() {
  static const core::Fields<ContactLaw> table = [] {
    using C = ContactLaw;
    core::Fields<C> f;
    f.add_enum("model", &C::model, contact_model_names(),
               "linear (spring-dashpot) or hertz_mindlin; contact and wall_contact use one model");
    f.add("kn_N_m", &C::kn_N_m, "N/m", "linear: normal spring stiffness")
        .range(open_closed(0, 1e12).hint("the normal stiffness must be positive"));
    f.add("kt_over_kn", &C::kt_over_kn, "", "linear: tangential over normal stiffness").range(closed(0, 10));
    f.add("restitution", &C::restitution, "", "Normal coefficient of restitution (1 = no damping)")
        .range(open_closed(0, 1));
    f.add("tangential_damping_ratio", &C::tangential_damping_ratio, "", "Tangential over normal damping")
        .range(closed(0, 1));
    f.add("mu_s", &C::mu_s, "", "Sliding friction coefficient").range(closed(0, 100));
    f.add("mu_r", &C::mu_r, "", "Rolling friction coefficient; 0 = no rolling resistance")
        .range(closed(0, 100));
    f.add("kr_Nm_rad", &C::kr_Nm_rad, "N m/rad", "Rolling stiffness; 0 = 2.25 k_n mu_r^2 R*^2 (Ai et al.)")
        .range(closed(0, 1e12));
    f.add("rolling_damping_ratio", &C::rolling_damping_ratio, "", "Rolling damping as a fraction of critical")
        .range(closed(0, 1));
    f.add("youngs_modulus_Pa", &C::youngs_modulus_Pa, "Pa", "hertz_mindlin: Young's modulus of the beads")
        .range(open_closed(0, 1e13).hint("Young's modulus must be positive"));
    f.add("poisson_ratio", &C::poisson_ratio, "", "hertz_mindlin: Poisson's ratio")
        .range(closed_open(0, 0.5));
    return f;
  }();
  return table;
}

const core::Fields<LinkLaw>& link_law_fields() {
  static const core::Fields<LinkLaw> table = [] {
    using L = LinkLaw;
    core::Fields<L> f;
    f.add("gap_max_m", &L::gap_max_m, "m", "Free extension of a link beyond touching").range(closed(0, 1));
    f.add("k_link_N_m", &L::k_link_N_m, "N/m", "Tensile spring stiffness beyond the free extension")
        .range(open_closed(0, 1e12).hint("the link stiffness must be positive"));
    f.add("link_damping_ratio", &L::link_damping_ratio, "",
          "Damping of the tensile spring (fraction of critical)")
        .range(closed(0, 1));
    f.add("theta_max_deg", &L::theta_max_deg, "deg", "Bending angle below which bending is free")
        .range(closed_open(0, 180));
    f.add("k_theta_Nm_rad", &L::k_theta_Nm_rad, "N m/rad",
          "Stiffness of the bending stop beyond theta_max (0: bending free)")
        .range(closed(0, 1e9));
    f.add("bend_damping_ratio", &L::bend_damping_ratio, "",
          "Dashpot of the bending stop (fraction of critical)")
        .range(closed(0, 1));
    return f;
  }();
  return table;
}

const core::Fields<NeighborOptions>& neighbor_fields() {
  static const core::Fields<NeighborOptions> table = [] {
    using N = NeighborOptions;
    core::Fields<N> f;
    f.add("skin_m", &N::skin_m, "m", "Verlet skin: pairs closer than r_i + r_j + skin are listed")
        .range(open_closed(0, 1));
    f.add("sort_every_rebuilds", &N::sort_every_rebuilds, "",
          "Reorder beads by cell every this many rebuilds")
        .range(closed(0, 1000000));
    return f;
  }();
  return table;
}

namespace {

const core::Fields<Wall>& wall_fields() {
  static const core::Fields<Wall> table = [] {
    core::Fields<Wall> f;
    f.add_enum("type", &Wall::type, wall_type_names(), "plane (infinite, one-sided) or rect (finite plate)");
    f.add("point_m", &Wall::point_m, "m", "Plane: a point on it; rect: its centre").range(kCoordinate);
    f.add("normal", &Wall::normal, "", "Plane: normal into the particle side (normalised on read)")
        .range(core::any_finite());
    f.add("half_u_m", &Wall::half_u_m, "m", "Rect: half-edge vector").range(kCoordinate);
    f.add("half_v_m", &Wall::half_v_m, "m", "Rect: half-edge vector, orthogonal to half_u_m")
        .range(kCoordinate);
    f.add("group", &Wall::group, "", "The group (rigid body) of the wall; \"\" = fixed");
    f.cross_check([](const Wall& w, const std::string& p, Violations& v) {
      if (w.type == WallType::Plane) {
        check_non_zero(w.normal, p + ".normal", v);
        return;
      }
      const double nu = norm(w.half_u_m), nv = norm(w.half_v_m);
      v.check(nu > 0 && nv > 0, p + ".half_u_m", core::to_message(Json(w.half_u_m)),
              "non-zero, as must half_v_m, for a rectangle");
      const double dot =
          w.half_u_m[0] * w.half_v_m[0] + w.half_u_m[1] * w.half_v_m[1] + w.half_u_m[2] * w.half_v_m[2];
      v.check(std::abs(dot) <= 1e-9 * nu * nv, p + ".half_v_m", core::to_message(Json(w.half_v_m)),
              "orthogonal to half_u_m");
    });
    return f;
  }();
  return table;
}

const core::Fields<WallGroup>& group_fields() {
  static const core::Fields<WallGroup> table = [] {
    using G = WallGroup;
    core::Fields<G> f;
    f.add("name", &G::name, "", "Name the walls refer to (\"fixed\" is reserved)");
    f.add_enum("mode", &G::mode, group_mode_names(),
               "fixed, velocity (prescribed), servo (force target) or load (a mass under a constant force)");
    f.add("velocity_m_s", &G::velocity_m_s, "m/s", "velocity: constant velocity").range(kVelocity);
    f.add("oscillation_amplitude_m", &G::oscillation_amplitude_m, "m",
          "velocity: amplitude vector of an added A sin(2 pi f t)")
        .range(kCoordinate);
    f.add("oscillation_frequency_hz", &G::oscillation_frequency_hz, "Hz", "velocity: oscillation frequency")
        .range(closed(0, 1e9));
    f.add("servo_axis", &G::servo_axis, "", "servo, load: direction that pushes harder (normalised on read)")
        .range(core::any_finite());
    f.add("servo_target_force_N", &G::servo_target_force_N, "N", "servo: target force on the particles")
        .range(closed(0, 1e12));
    f.add("servo_gain_m_s_N", &G::servo_gain_m_s_N, "m/(s N)", "servo: speed per unit force error")
        .range(closed(0, 1e12));
    f.add("servo_max_speed_m_s", &G::servo_max_speed_m_s, "m/s", "servo: speed limit")
        .range(open_closed(0, 1e6));
    f.add("servo_integral_time_s", &G::servo_integral_time_s, "s",
          "servo: integral time; 0 = proportional only")
        .range(closed(0, 1e6));
    f.add("load_force_N", &G::load_force_N, "N",
          "load: constant force pushing the group along servo_axis (its weight included)")
        .range(closed(0, 1e12));
    f.add("mass_kg", &G::mass_kg, "kg", "load: the group's mass (> 0 in load mode)").range(closed(0, 1e12));
    f.cross_check([](const G& g, const std::string& p, Violations& v) {
      check_non_zero(g.servo_axis, p + ".servo_axis", v);
      if (g.mode == GroupMode::Load)
        v.check(g.mass_kg > 0, p + ".mass_kg", core::to_message(Json(g.mass_kg)),
                "> 0 for a group in load mode (its inertia along servo_axis)");
    });
    return f;
  }();
  return table;
}

const core::Fields<ParticleInput>& particle_fields() {
  static const core::Fields<ParticleInput> table = [] {
    using P = ParticleInput;
    core::Fields<P> f;
    f.add("file", &P::file, "",
          "Text file of beads \"x y z r [vx vy vz]\", relative to the scene; \"\" = none");
    f.add("positions_m", &P::positions_m, "m", "Inline bead centres [[x, y, z], ...]").range(kCoordinate);
    f.add("radius_m", &P::radius_m, "m", "Inline radii: one per position, one for all, or [] for 1 mm")
        .range(open_closed(0, 1).hint("radii must be positive"));
    f.add("velocities_m_s", &P::velocities_m_s, "m/s", "Inline velocities, one per position or none")
        .range(kVelocity);
    f.add("angular_velocities_rad_s", &P::angular_velocities_rad_s, "rad/s",
          "Inline angular velocities, one per position or none")
        .range(closed(-kMaxAngularSpeed_rad_s, kMaxAngularSpeed_rad_s));
    f.add("initial_velocity_m_s", &P::initial_velocity_m_s, "m/s", "Added to every bead's velocity")
        .range(kVelocity);
    f.add("density_kg_m3", &P::density_kg_m3, "kg/m^3", "Bead material density")
        .range(open_closed(0, 1e6).hint("the density (and so the mass) must be positive"));
    f.add("density_scale", &P::density_scale, "",
          "Density scaling: multiplies the inertia (mass and moment of inertia), not the weight")
        .range(open_closed(0, 1e12));
    f.add("fixed", &P::fixed, "", "Beads (input order) held fixed").range(at_least(0));
    f.add("overlap_tolerance_m", &P::overlap_tolerance_m, "m", "Larger initial overlaps are input errors")
        .range(closed(0, 1));
    f.cross_check([](const P& p, const std::string& path, Violations& v) {
      const std::size_t np = p.positions_m.size();
      if (np == 0) return;
      v.check(p.radius_m.size() <= 1 || p.radius_m.size() == np, path + ".radius_m",
              std::to_string(p.radius_m.size()) + " values",
              "empty (1 mm), one value or one per position (" + std::to_string(np) + ")");
      v.check(p.velocities_m_s.empty() || p.velocities_m_s.size() == np, path + ".velocities_m_s",
              std::to_string(p.velocities_m_s.size()) + " values",
              "empty or one per position (" + std::to_string(np) + ")");
      v.check(p.angular_velocities_rad_s.empty() || p.angular_velocities_rad_s.size() == np,
              path + ".angular_velocities_rad_s",
              std::to_string(p.angular_velocities_rad_s.size()) + " values",
              "empty or one per position (" + std::to_string(np) + ")");
    });
    return f;
  }();
  return table;
}

const core::Fields<ChainInput>& chain_fields() {
  static const core::Fields<ChainInput> table = [] {
    core::Fields<ChainInput> f;
    f.add("chain_length", &ChainInput::chain_length, "beads",
          "Consecutive groups of this many beads form chains; 0 = lists only, 1 = none")
        .range(closed(0, 1000000));
    f.add("lists", &ChainInput::lists, "", "Explicit chains, each a list of bead indices").range(at_least(0));
    return f;
  }();
  return table;
}

const core::Fields<DomainOptions>& domain_fields() {
  static const core::Fields<DomainOptions> table = [] {
    using D = DomainOptions;
    core::Fields<D> f;
    f.add("min_m", &D::min_m, "m", "Corner of the cell grid's box; min == max = the beads' bounding box")
        .range(kCoordinate);
    f.add("max_m", &D::max_m, "m", "Opposite corner of the box").range(kCoordinate);
    f.add("periodic_x", &D::periodic_x, "", "Wrap at the box bounds along x");
    f.add("periodic_y", &D::periodic_y, "", "Wrap at the box bounds along y");
    f.cross_check([](const D& d, const std::string& p, Violations& v) {
      const std::string max = core::to_message(Json(d.max_m));
      bool ordered = true;
      for (int a = 0; a < 3; ++a) ordered = ordered && d.max_m[a] >= d.min_m[a];
      v.check(ordered, p + ".max_m", max, "component-wise >= " + p + ".min_m");
      if (d.periodic_x)
        v.check(d.max_m[0] > d.min_m[0], p + ".max_m", max,
                "larger than min_m along x when periodic_x is set");
      if (d.periodic_y)
        v.check(d.max_m[1] > d.min_m[1], p + ".max_m", max,
                "larger than min_m along y when periodic_y is set");
    });
    return f;
  }();
  return table;
}

const core::Fields<TimeOptions>& time_fields() {
  static const core::Fields<TimeOptions> table = [] {
    using T = TimeOptions;
    core::Fields<T> f;
    f.add("dt_s", &T::dt_s, "s", "Time step; 0 = dt_safety * the stability limit").range(closed(0, 1));
    f.add("dt_safety", &T::dt_safety, "", "Fraction of the stability limit when dt_s = 0")
        .range(open_closed(0, 1));
    f.add("steps", &T::steps, "", "Steps that 'shearlab dem run' takes")
        .range(closed(0, std::ldexp(1.0, 50)));
    return f;
  }();
  return table;
}

const core::Fields<OutputOptions>& output_fields() {
  static const core::Fields<OutputOptions> table = [] {
    using O = OutputOptions;
    const core::Range every = closed(0, std::ldexp(1.0, 50));
    core::Fields<O> f;
    f.add("series_every", &O::series_every, "steps", "Time-series row every this many steps; 0 = none")
        .range(every);
    f.add("snapshot_every", &O::snapshot_every, "steps",
          "Snapshot every this many steps; 0 = the final state only")
        .range(every);
    f.add("contacts", &O::contacts, "", "Write contact lists with snapshots");
    f.add("checkpoint_every", &O::checkpoint_every, "steps", "Checkpoint every this many steps; 0 = none")
        .range(every);
    return f;
  }();
  return table;
}

/// Bytes the engine holds per bead (state, forces, neighbour list with
/// contact history at a dense packing), measured on the direct shear scene
/// (docs/dem.md): what a scene of n beads needs before it is allocated.
double bytes_for_beads(double n) { return n * kEngineBytesPerBead; }

}  // namespace

const core::Fields<Scene>& scene_fields() {
  static const core::Fields<Scene> table = [] {
    core::Fields<Scene> f;
    f.add("gravity_m_s2", &Scene::gravity_m_s2, "m/s^2", "Gravity").range(closed(-1e4, 1e4));
    f.add("local_damping", &Scene::local_damping, "", "Local non-viscous damping alpha (PFC); 0 = off")
        .range(closed_open(0, 1));
    f.add("threads", &Scene::threads, "", "OpenMP threads; 0 = OpenMP's default").range(closed(0, 4096));
    f.group("contact", &Scene::contact, contact_law_fields());
    f.group("wall_contact", &Scene::wall_contact, contact_law_fields());
    f.group("links", &Scene::links, link_law_fields());
    f.group("particles", &Scene::particles, particle_fields());
    f.group("chains", &Scene::chains, chain_fields());
    f.list("walls", &Scene::walls, wall_fields(), "Walls: planes and rectangles");
    f.list("groups", &Scene::groups, group_fields(), "Rigid bodies of walls and their motion");
    f.group("neighbor", &Scene::neighbor, neighbor_fields());
    f.group("domain", &Scene::domain, domain_fields());
    f.group("time", &Scene::time, time_fields());
    f.group("output", &Scene::output, output_fields());
    f.cross_check([](const Scene& s, const std::string& p, Violations& v) {
      v.collect([&] { validate_same_contact_model(p, s.contact, s.wall_contact); });
      std::set<std::string> names{"fixed"};
      for (std::size_t k = 0; k < s.groups.size(); ++k) {
        const auto& g = s.groups[k];
        v.check(!g.name.empty() && names.insert(g.name).second, p + ".groups[" + std::to_string(k) + "].name",
                "\"" + g.name + "\"", "a non-empty name used by no other group (\"fixed\" is reserved)");
      }
      for (std::size_t k = 0; k < s.walls.size(); ++k) {
        const auto& w = s.walls[k];
        v.check(w.group.empty() || names.count(w.group) > 0, p + ".walls[" + std::to_string(k) + "].group",
                "\"" + w.group + "\"", "the name of a group in " + p + ".groups (or empty for fixed)");
      }
      // Refuse what cannot be allocated here, before the engine tries.
      const double need = bytes_for_beads(static_cast<double>(s.particles.positions_m.size()));
      const double have = core::physical_memory_bytes();
      if (have > 0 && need > have)
        v.add(p + ".particles.positions_m holds " + std::to_string(s.particles.positions_m.size()) +
              " beads, which need about " + core::format_bytes(need) +
              " to simulate, more than this machine's " + core::format_bytes(have) + ": use fewer beads");
    });
    return f;
  }();
  return table;
}

Json to_json(const ContactLaw& c) { return contact_law_fields().to_json(c); }
Json to_json(const LinkLaw& l) { return link_law_fields().to_json(l); }
Json to_json(const Scene& s) { return scene_fields().to_json(s); }

void read_contact_law(JsonReader r, ContactLaw& law) { contact_law_fields().read(r.object(), law, r.path()); }
void read_link_law(JsonReader r, LinkLaw& law) { link_law_fields().read(r.object(), law, r.path()); }

void validate_contact_law(const std::string& p, const ContactLaw& c) { contact_law_fields().validate(c, p); }
void validate_link_law(const std::string& p, const LinkLaw& l) { link_law_fields().validate(l, p); }

void validate_same_contact_model(const std::string& p, const ContactLaw& c, const ContactLaw& w) {
  if (c.model == w.model) return;
  throw ConfigError(p + ".wall_contact.model = \"" + core::enum_name(w.model, contact_model_names()) +
                    "\" differs from " + p + ".contact.model = \"" +
                    core::enum_name(c.model, contact_model_names()) +
                    "\": use one contact model for beads and walls");
}

Scene scene_from_json(const Json& j, const std::string& base_dir) {
  if (!j.is_object()) throw ConfigError("dem scene must be a JSON object");
  Scene s;
  Violations v;
  scene_fields().read(j, s, "dem", v);
  s.base_dir = base_dir;
  // Normalise directions once so the engine can trust them (zero ones are
  // reported by the check).
  for (auto& w : s.walls) {
    const double n = norm(w.normal);
    if (w.type == WallType::Plane && n > 0 && std::isfinite(n))
      for (auto& c : w.normal) c /= n;
  }
  for (auto& g : s.groups) {
    const double n = norm(g.servo_axis);
    if (n > 0 && std::isfinite(n))
      for (auto& c : g.servo_axis) c /= n;
  }
  scene_fields().check(s, "dem", v);
  v.throw_if_any("dem");
  return s;
}

void Scene::validate() const { scene_fields().validate(*this, "dem"); }

}  // namespace shearlab::dem
