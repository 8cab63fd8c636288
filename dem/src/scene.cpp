#include "shearlab/dem/scene.hpp"

#include <cmath>
#include <set>

namespace shearlab::dem {

using core::check;
using core::check_range;
using core::Json;
using core::JsonReader;

const std::vector<std::pair<WallType, const char*>>& wall_type_names() {
  static const std::vector<std::pair<WallType, const char*>> n{{WallType::Plane, "plane"},
                                                               {WallType::Rect, "rect"}};
  return n;
}
const std::vector<std::pair<GroupMode, const char*>>& group_mode_names() {
  static const std::vector<std::pair<GroupMode, const char*>> n{
      {GroupMode::Fixed, "fixed"}, {GroupMode::Velocity, "velocity"}, {GroupMode::Servo, "servo"}};
  return n;
}

const std::vector<std::pair<ContactModel, const char*>>& contact_model_names() {
  static const std::vector<std::pair<ContactModel, const char*>> n = {
      {ContactModel::Linear, "linear"}, {ContactModel::HertzMindlin, "hertz_mindlin"}};
  return n;
}

Json to_json(const ContactLaw& c) {
  return Json{{"model", core::enum_name(c.model, contact_model_names())},
              {"kn_N_m", c.kn_N_m},
              {"kt_over_kn", c.kt_over_kn},
              {"restitution", c.restitution},
              {"tangential_damping_ratio", c.tangential_damping_ratio},
              {"mu_s", c.mu_s},
              {"mu_r", c.mu_r},
              {"kr_Nm_rad", c.kr_Nm_rad},
              {"rolling_damping_ratio", c.rolling_damping_ratio},
              {"youngs_modulus_Pa", c.youngs_modulus_Pa},
              {"poisson_ratio", c.poisson_ratio}};
}

void read_contact_law(JsonReader r, ContactLaw& c) {
  r.get_enum("model", c.model, [](const std::string& t, const std::string& where) {
    return core::parse_enum(t, where, contact_model_names());
  });
  r.get("youngs_modulus_Pa", c.youngs_modulus_Pa);
  r.get("poisson_ratio", c.poisson_ratio);
  r.get("kn_N_m", c.kn_N_m);
  r.get("kt_over_kn", c.kt_over_kn);
  r.get("restitution", c.restitution);
  r.get("tangential_damping_ratio", c.tangential_damping_ratio);
  r.get("mu_s", c.mu_s);
  r.get("mu_r", c.mu_r);
  r.get("kr_Nm_rad", c.kr_Nm_rad);
  r.get("rolling_damping_ratio", c.rolling_damping_ratio);
  r.finish();
}

void validate_same_contact_model(const std::string& p, const ContactLaw& c, const ContactLaw& w) {
  if (c.model == w.model) return;
  throw ConfigError(p + ".wall_contact.model = \"" + core::enum_name(w.model, contact_model_names()) +
                    "\" differs from " + p + ".contact.model = \"" +
                    core::enum_name(c.model, contact_model_names()) +
                    "\": use one contact model for beads and walls");
}

void validate_contact_law(const std::string& p, const ContactLaw& c) {
  check_range(p + ".kn_N_m", c.kn_N_m, 0.0, 1e12, false, true, "the normal stiffness must be positive");
  check_range(p + ".kt_over_kn", c.kt_over_kn, 0.0, 10.0);
  check_range(p + ".restitution", c.restitution, 0.0, 1.0, false, true);
  check_range(p + ".tangential_damping_ratio", c.tangential_damping_ratio, 0.0, 1.0);
  check_range(p + ".mu_s", c.mu_s, 0.0, 100.0);
  check_range(p + ".mu_r", c.mu_r, 0.0, 100.0);
  check_range(p + ".kr_Nm_rad", c.kr_Nm_rad, 0.0, 1e12);
  check_range(p + ".rolling_damping_ratio", c.rolling_damping_ratio, 0.0, 1.0);
  check_range(p + ".youngs_modulus_Pa", c.youngs_modulus_Pa, 0.0, 1e13, false, true,
              "Young's modulus must be positive");
  check_range(p + ".poisson_ratio", c.poisson_ratio, 0.0, 0.5, true, false);
}

Json to_json(const LinkLaw& l) {
  return Json{{"gap_max_m", l.gap_max_m},
              {"k_link_N_m", l.k_link_N_m},
              {"link_damping_ratio", l.link_damping_ratio},
              {"theta_max_deg", l.theta_max_deg},
              {"k_theta_Nm_rad", l.k_theta_Nm_rad}};
}

void read_link_law(JsonReader c, LinkLaw& l) {
  c.get("gap_max_m", l.gap_max_m);
  c.get("k_link_N_m", l.k_link_N_m);
  c.get("link_damping_ratio", l.link_damping_ratio);
  c.get("theta_max_deg", l.theta_max_deg);
  c.get("k_theta_Nm_rad", l.k_theta_Nm_rad);
  c.finish();
}

void validate_link_law(const std::string& p, const LinkLaw& l) {
  check_range(p + ".gap_max_m", l.gap_max_m, 0.0, 1.0);
  check_range(p + ".k_link_N_m", l.k_link_N_m, 0.0, 1e12, false, true, "the link stiffness must be positive");
  check_range(p + ".link_damping_ratio", l.link_damping_ratio, 0.0, 1.0);
  check_range(p + ".theta_max_deg", l.theta_max_deg, 0.0, 180.0, true, false);
  check_range(p + ".k_theta_Nm_rad", l.k_theta_Nm_rad, 0.0, 1e9);
}

namespace {

double norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

}  // namespace

Json to_json(const Scene& s) {
  Json j;
  j["gravity_m_s2"] = s.gravity_m_s2;
  j["local_damping"] = s.local_damping;
  j["threads"] = s.threads;
  j["contact"] = to_json(s.contact);
  j["wall_contact"] = to_json(s.wall_contact);
  j["links"] = to_json(s.links);
  const auto& p = s.particles;
  j["particles"] = Json{{"file", p.file},
                        {"positions_m", p.positions_m},
                        {"radius_m", p.radius_m},
                        {"velocities_m_s", p.velocities_m_s},
                        {"angular_velocities_rad_s", p.angular_velocities_rad_s},
                        {"initial_velocity_m_s", p.initial_velocity_m_s},
                        {"density_kg_m3", p.density_kg_m3},
                        {"density_scale", p.density_scale},
                        {"fixed", p.fixed},
                        {"overlap_tolerance_m", p.overlap_tolerance_m}};
  j["chains"] = Json{{"chain_length", s.chains.chain_length}, {"lists", s.chains.lists}};
  Json walls = Json::array();
  for (const auto& w : s.walls) {
    Json jw{{"type", core::enum_name(w.type, wall_type_names())}, {"point_m", w.point_m}};
    if (w.type == WallType::Plane) {
      jw["normal"] = w.normal;
    } else {
      jw["half_u_m"] = w.half_u_m;
      jw["half_v_m"] = w.half_v_m;
    }
    jw["group"] = w.group;
    walls.push_back(jw);
  }
  j["walls"] = walls;
  Json groups = Json::array();
  for (const auto& g : s.groups) {
    groups.push_back(Json{{"name", g.name},
                          {"mode", core::enum_name(g.mode, group_mode_names())},
                          {"velocity_m_s", g.velocity_m_s},
                          {"oscillation_amplitude_m", g.oscillation_amplitude_m},
                          {"oscillation_frequency_hz", g.oscillation_frequency_hz},
                          {"servo_axis", g.servo_axis},
                          {"servo_target_force_N", g.servo_target_force_N},
                          {"servo_gain_m_s_N", g.servo_gain_m_s_N},
                          {"servo_max_speed_m_s", g.servo_max_speed_m_s},
                          {"servo_integral_time_s", g.servo_integral_time_s}});
  }
  j["groups"] = groups;
  j["neighbor"] =
      Json{{"skin_m", s.neighbor.skin_m}, {"sort_every_rebuilds", s.neighbor.sort_every_rebuilds}};
  j["domain"] = Json{{"min_m", s.domain.min_m},
                     {"max_m", s.domain.max_m},
                     {"periodic_x", s.domain.periodic_x},
                     {"periodic_y", s.domain.periodic_y}};
  j["time"] = Json{{"dt_s", s.time.dt_s}, {"dt_safety", s.time.dt_safety}, {"steps", s.time.steps}};
  j["output"] = Json{{"series_every", s.output.series_every},
                     {"snapshot_every", s.output.snapshot_every},
                     {"contacts", s.output.contacts},
                     {"checkpoint_every", s.output.checkpoint_every}};
  return j;
}

Scene scene_from_json(const Json& j, const std::string& base_dir) {
  Scene s;
  s.base_dir = base_dir;
  if (!j.is_object()) throw ConfigError("dem scene must be a JSON object");
  JsonReader r(j, "dem");
  r.get("gravity_m_s2", s.gravity_m_s2);
  r.get("local_damping", s.local_damping);
  r.get("threads", s.threads);
  read_contact_law(r.child("contact"), s.contact);
  read_contact_law(r.child("wall_contact"), s.wall_contact);
  read_link_law(r.child("links"), s.links);
  {
    auto c = r.child("particles");
    auto& p = s.particles;
    c.get("file", p.file);
    c.get("positions_m", p.positions_m);
    c.get("radius_m", p.radius_m);
    c.get("velocities_m_s", p.velocities_m_s);
    c.get("angular_velocities_rad_s", p.angular_velocities_rad_s);
    c.get("initial_velocity_m_s", p.initial_velocity_m_s);
    c.get("density_kg_m3", p.density_kg_m3);
    c.get("density_scale", p.density_scale);
    c.get("fixed", p.fixed);
    c.get("overlap_tolerance_m", p.overlap_tolerance_m);
    c.finish();
  }
  {
    auto c = r.child("chains");
    c.get("chain_length", s.chains.chain_length);
    c.get("lists", s.chains.lists);
    c.finish();
  }
  if (r.has("walls")) {
    Json arr;
    r.get("walls", arr);
    if (!arr.is_array()) throw ConfigError("dem.walls must be an array of wall objects");
    for (std::size_t k = 0; k < arr.size(); ++k) {
      JsonReader w(arr[k], "dem.walls." + std::to_string(k));
      Wall wall;
      w.get_enum("type", wall.type, [](const std::string& t, const std::string& where) {
        return core::parse_enum(t, where, wall_type_names());
      });
      w.get("point_m", wall.point_m);
      w.get("normal", wall.normal);
      w.get("half_u_m", wall.half_u_m);
      w.get("half_v_m", wall.half_v_m);
      w.get("group", wall.group);
      w.finish();
      s.walls.push_back(wall);
    }
  }
  if (r.has("groups")) {
    Json arr;
    r.get("groups", arr);
    if (!arr.is_array()) throw ConfigError("dem.groups must be an array of group objects");
    for (std::size_t k = 0; k < arr.size(); ++k) {
      JsonReader g(arr[k], "dem.groups." + std::to_string(k));
      WallGroup grp;
      g.get("name", grp.name);
      g.get_enum("mode", grp.mode, [](const std::string& t, const std::string& where) {
        return core::parse_enum(t, where, group_mode_names());
      });
      g.get("velocity_m_s", grp.velocity_m_s);
      g.get("oscillation_amplitude_m", grp.oscillation_amplitude_m);
      g.get("oscillation_frequency_hz", grp.oscillation_frequency_hz);
      g.get("servo_axis", grp.servo_axis);
      g.get("servo_target_force_N", grp.servo_target_force_N);
      g.get("servo_gain_m_s_N", grp.servo_gain_m_s_N);
      g.get("servo_max_speed_m_s", grp.servo_max_speed_m_s);
      g.get("servo_integral_time_s", grp.servo_integral_time_s);
      g.finish();
      s.groups.push_back(grp);
    }
  }
  {
    auto c = r.child("neighbor");
    c.get("skin_m", s.neighbor.skin_m);
    c.get("sort_every_rebuilds", s.neighbor.sort_every_rebuilds);
    c.finish();
  }
  {
    auto c = r.child("domain");
    c.get("min_m", s.domain.min_m);
    c.get("max_m", s.domain.max_m);
    c.get("periodic_x", s.domain.periodic_x);
    c.get("periodic_y", s.domain.periodic_y);
    c.finish();
  }
  {
    auto c = r.child("time");
    c.get("dt_s", s.time.dt_s);
    c.get("dt_safety", s.time.dt_safety);
    c.get("steps", s.time.steps);
    c.finish();
  }
  {
    auto c = r.child("output");
    c.get("series_every", s.output.series_every);
    c.get("snapshot_every", s.output.snapshot_every);
    c.get("contacts", s.output.contacts);
    c.get("checkpoint_every", s.output.checkpoint_every);
    c.finish();
  }
  r.finish();
  // Normalise directions once so the engine can trust them.
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    auto& w = s.walls[k];
    if (w.type == WallType::Plane) {
      double n = norm(w.normal);
      check(n > 0, "dem.walls." + std::to_string(k) + ".normal", core::to_message(Json(w.normal)),
            "a non-zero vector");
      for (auto& c : w.normal) c /= n;
    }
  }
  for (std::size_t k = 0; k < s.groups.size(); ++k) {
    auto& g = s.groups[k];
    double n = norm(g.servo_axis);
    check(n > 0, "dem.groups." + std::to_string(k) + ".servo_axis", core::to_message(Json(g.servo_axis)),
          "a non-zero vector");
    for (auto& c : g.servo_axis) c /= n;
  }
  s.validate();
  return s;
}

void Scene::validate() const {
  for (int a = 0; a < 3; ++a)
    check(std::isfinite(gravity_m_s2[a]), "dem.gravity_m_s2", core::to_message(Json(gravity_m_s2)), "finite");
  check_range("dem.local_damping", local_damping, 0.0, 1.0, true, false);
  check_range("dem.threads", threads, 0, 4096);
  validate_contact_law("dem.contact", contact);
  validate_contact_law("dem.wall_contact", wall_contact);
  validate_same_contact_model("dem", contact, wall_contact);
  validate_link_law("dem.links", links);
  check_range("dem.particles.density_kg_m3", particles.density_kg_m3, 0.0, 1e6, false, true,
              "the density (and so the mass) must be positive");
  check_range("dem.particles.density_scale", particles.density_scale, 0.0, 1e12, false, true);
  check_range("dem.particles.overlap_tolerance_m", particles.overlap_tolerance_m, 0.0, 1.0);
  for (std::size_t k = 0; k < particles.radius_m.size(); ++k)
    check_range("dem.particles.radius_m." + std::to_string(k), particles.radius_m[k], 0.0, 1.0, false, true,
                "radii must be positive");
  const std::size_t np = particles.positions_m.size();
  if (np > 0) {
    check(particles.radius_m.size() <= 1 || particles.radius_m.size() == np, "dem.particles.radius_m",
          std::to_string(particles.radius_m.size()) + " values",
          "empty (1 mm), one value or one per position (" + std::to_string(np) + ")");
    check(particles.velocities_m_s.empty() || particles.velocities_m_s.size() == np,
          "dem.particles.velocities_m_s", std::to_string(particles.velocities_m_s.size()) + " values",
          "empty or one per position (" + std::to_string(np) + ")");
    check(particles.angular_velocities_rad_s.empty() || particles.angular_velocities_rad_s.size() == np,
          "dem.particles.angular_velocities_rad_s",
          std::to_string(particles.angular_velocities_rad_s.size()) + " values",
          "empty or one per position (" + std::to_string(np) + ")");
  }
  check_range("dem.chains.chain_length", chains.chain_length, 0, 1000000);
  check_range("dem.neighbor.skin_m", neighbor.skin_m, 0.0, 1.0, false, true);
  check_range("dem.neighbor.sort_every_rebuilds", neighbor.sort_every_rebuilds, 0, 1000000);
  for (int a = 0; a < 3; ++a)
    check(domain.max_m[a] >= domain.min_m[a], "dem.domain.max_m", core::to_message(Json(domain.max_m)),
          "component-wise >= dem.domain.min_m");
  if (domain.periodic_x)
    check(domain.max_m[0] > domain.min_m[0], "dem.domain.max_m", core::to_message(Json(domain.max_m)),
          "larger than min_m along x when periodic_x is set");
  if (domain.periodic_y)
    check(domain.max_m[1] > domain.min_m[1], "dem.domain.max_m", core::to_message(Json(domain.max_m)),
          "larger than min_m along y when periodic_y is set");
  check_range("dem.time.dt_s", time.dt_s, 0.0, 1.0);
  check_range("dem.time.dt_safety", time.dt_safety, 0.0, 1.0, false, true);
  check_range<std::int64_t>("dem.time.steps", time.steps, 0, std::int64_t(1) << 50);
  check_range<std::int64_t>("dem.output.series_every", output.series_every, 0, std::int64_t(1) << 50);
  check_range<std::int64_t>("dem.output.snapshot_every", output.snapshot_every, 0, std::int64_t(1) << 50);
  check_range<std::int64_t>("dem.output.checkpoint_every", output.checkpoint_every, 0, std::int64_t(1) << 50);
  std::set<std::string> names{"fixed"};
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const auto& g = groups[k];
    const std::string p = "dem.groups." + std::to_string(k);
    check(!g.name.empty() && names.insert(g.name).second, p + ".name", "\"" + g.name + "\"",
          "a non-empty name used by no other group (\"fixed\" is reserved)");
    check_range(p + ".oscillation_frequency_hz", g.oscillation_frequency_hz, 0.0, 1e9);
    check_range(p + ".servo_target_force_N", g.servo_target_force_N, 0.0, 1e12);
    check_range(p + ".servo_gain_m_s_N", g.servo_gain_m_s_N, 0.0, 1e12);
    check_range(p + ".servo_max_speed_m_s", g.servo_max_speed_m_s, 0.0, 1e6, false, true);
    check_range(p + ".servo_integral_time_s", g.servo_integral_time_s, 0.0, 1e6);
  }
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const auto& w = walls[k];
    const std::string p = "dem.walls." + std::to_string(k);
    check(w.group.empty() || names.count(w.group) > 0, p + ".group", "\"" + w.group + "\"",
          "the name of a group in dem.groups (or empty for fixed)");
    if (w.type == WallType::Rect) {
      double nu = norm(w.half_u_m), nv = norm(w.half_v_m);
      check(nu > 0 && nv > 0, p + ".half_u_m", core::to_message(Json(w.half_u_m)),
            "non-zero, as must half_v_m, for a rectangle");
      double dot =
          w.half_u_m[0] * w.half_v_m[0] + w.half_u_m[1] * w.half_v_m[1] + w.half_u_m[2] * w.half_v_m[2];
      check(std::abs(dot) <= 1e-9 * nu * nv, p + ".half_v_m", core::to_message(Json(w.half_v_m)),
            "orthogonal to half_u_m");
    }
  }
}

}  // namespace shearlab::dem
