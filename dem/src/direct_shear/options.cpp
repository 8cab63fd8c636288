// Direct shear options: defaults, JSON, validation (direct_shear.hpp).
#include <algorithm>
#include <cmath>

#include "shearlab/core/error.hpp"
#include "shearlab/dem/direct_shear.hpp"

namespace shearlab::dem {

using core::check;
using core::check_range;
using core::Json;
using core::JsonReader;

namespace {
constexpr const char* kP = "direct_shear";

Json box_json(const DirectShearBox& b) {
  return Json{{"length_m", b.length_m},
              {"width_m", b.width_m},
              {"depth_m", b.depth_m},
              {"gap_m", b.gap_m},
              {"transparent_wall", b.transparent_wall}};
}

}  // namespace

DirectShearOptions::DirectShearOptions() {
  // Brass beads on brass (sliding) with a little rolling resistance; smooth
  // box walls (polished metal and the acrylic window). docs/dem.md, "Direct
  // shear", says where each number comes from.
  contact.kn_N_m = 1.0e5;
  contact.mu_s = 0.4;
  contact.mu_r = 0.05;
  wall_contact = contact;
  wall_contact.mu_s = 0.2;
  wall_contact.mu_r = 0.0;
  links.k_link_N_m = 1.0e5;  // = k_n: the links do not lower the stable time step
  neighbor.skin_m = 2.0e-4;
}

double expected_packing_for(int n) {
  // Estimates of the packing after pour, taps and consolidation, used only
  // to size the sample (the achieved packing is measured and reported;
  // docs/dem.md lists it per N: it came out 0.04-0.05 lower for N = 1 and
  // 0.00-0.01 lower for N = 12). Log-linear in N between the points.
  static const double kN[] = {1, 4, 12, 48};
  static const double kPhi[] = {0.60, 0.56, 0.52, 0.47};
  const double ln = std::log(std::max(1, n));
  if (n <= 1) return kPhi[0];
  for (int k = 0; k < 3; ++k) {
    const double a = std::log(kN[k]), b = std::log(kN[k + 1]);
    if (ln <= b) return kPhi[k] + (kPhi[k + 1] - kPhi[k]) * (ln - a) / (b - a);
  }
  return kPhi[3];
}

Json to_json(const DirectShearOptions& o) {
  Json j;
  j["scene"] = "direct_shear";
  j["box"] = box_json(o.box);
  const auto& s = o.sample;
  j["sample"] = Json{{"beads_per_chain", s.beads_per_chain},   {"chains", s.chains},
                     {"expected_packing", s.expected_packing}, {"radius_m", s.radius_m},
                     {"growth_packing", s.growth_packing},     {"seed", s.seed}};
  const auto& p = o.preparation;
  j["preparation"] = Json{{"local_damping", p.local_damping},
                          {"pour_min_s", p.pour_min_s},
                          {"pour_max_s", p.pour_max_s},
                          {"taps", p.taps},
                          {"tap_amplitude_m", p.tap_amplitude_m},
                          {"tap_frequency_hz", p.tap_frequency_hz},
                          {"tap_rest_s", p.tap_rest_s},
                          {"consolidation_min_s", p.consolidation_min_s},
                          {"consolidation_max_s", p.consolidation_max_s},
                          {"unbalanced_force_ratio", p.unbalanced_force_ratio},
                          {"stress_tolerance", p.stress_tolerance},
                          {"platen_max_speed_m_s", p.platen_max_speed_m_s},
                          {"check_every_steps", p.check_every_steps},
                          {"on_timeout", p.on_timeout}};
  const auto& h = o.shear;
  j["shear"] = Json{{"normal_stress_Pa", h.normal_stress_Pa},
                    {"speed_m_s", h.speed_m_s},
                    {"target_strain", h.target_strain},
                    {"target_displacement_m", h.target_displacement_m},
                    {"local_damping", h.local_damping},
                    {"servo_gain_fraction", h.servo_gain_fraction},
                    {"servo_integral_time_s", h.servo_integral_time_s},
                    {"region_thickness_diameters", h.region_thickness_diameters},
                    {"dilatancy_window_strain", h.dilatancy_window_strain}};
  const auto& u = o.output;
  j["output"] = Json{{"series_every_strain", u.series_every_strain},
                     {"preparation_series_every_s", u.preparation_series_every_s},
                     {"snapshot_every_strain", u.snapshot_every_strain},
                     {"contacts", u.contacts},
                     {"checkpoint_every_wall_s", u.checkpoint_every_wall_s}};
  j["contact"] = to_json(o.contact);
  j["wall_contact"] = to_json(o.wall_contact);
  j["links"] = to_json(o.links);
  j["particles"] =
      Json{{"density_kg_m3", o.particles.density_kg_m3}, {"density_scale", o.particles.density_scale}};
  j["gravity_m_s2"] = o.gravity_m_s2;
  j["threads"] = o.threads;
  j["neighbor"] =
      Json{{"skin_m", o.neighbor.skin_m}, {"sort_every_rebuilds", o.neighbor.sort_every_rebuilds}};
  j["time"] = Json{{"dt_s", o.time.dt_s}, {"dt_safety", o.time.dt_safety}};
  return j;
}

bool is_direct_shear(const Json& j) {
  return j.is_object() && j.contains("scene") && j["scene"].is_string() && j["scene"] == "direct_shear";
}

DirectShearOptions direct_shear_from_json(const Json& j) {
  if (!is_direct_shear(j))
    throw ConfigError(
        "direct_shear.scene must be \"direct_shear\" (print a template with 'shearlab config "
        "--defaults direct_shear')");
  DirectShearOptions o;
  JsonReader r(j, kP);
  std::string scene;
  r.get("scene", scene);
  {
    auto c = r.child("box");
    auto& b = o.box;
    c.get("length_m", b.length_m);
    c.get("width_m", b.width_m);
    c.get("depth_m", b.depth_m);
    c.get("gap_m", b.gap_m);
    c.get("transparent_wall", b.transparent_wall);
    c.finish();
  }
  {
    auto c = r.child("sample");
    auto& s = o.sample;
    c.get("beads_per_chain", s.beads_per_chain);
    c.get("chains", s.chains);
    c.get("expected_packing", s.expected_packing);
    c.get("radius_m", s.radius_m);
    c.get("growth_packing", s.growth_packing);
    c.get("seed", s.seed);
    c.finish();
  }
  {
    auto c = r.child("preparation");
    auto& p = o.preparation;
    c.get("local_damping", p.local_damping);
    c.get("pour_min_s", p.pour_min_s);
    c.get("pour_max_s", p.pour_max_s);
    c.get("taps", p.taps);
    c.get("tap_amplitude_m", p.tap_amplitude_m);
    c.get("tap_frequency_hz", p.tap_frequency_hz);
    c.get("tap_rest_s", p.tap_rest_s);
    c.get("consolidation_min_s", p.consolidation_min_s);
    c.get("consolidation_max_s", p.consolidation_max_s);
    c.get("unbalanced_force_ratio", p.unbalanced_force_ratio);
    c.get("stress_tolerance", p.stress_tolerance);
    c.get("platen_max_speed_m_s", p.platen_max_speed_m_s);
    c.get("check_every_steps", p.check_every_steps);
    c.get("on_timeout", p.on_timeout);
    c.finish();
  }
  {
    auto c = r.child("shear");
    auto& h = o.shear;
    c.get("normal_stress_Pa", h.normal_stress_Pa);
    c.get("speed_m_s", h.speed_m_s);
    c.get("target_strain", h.target_strain);
    c.get("target_displacement_m", h.target_displacement_m);
    c.get("local_damping", h.local_damping);
    c.get("servo_gain_fraction", h.servo_gain_fraction);
    c.get("servo_integral_time_s", h.servo_integral_time_s);
    c.get("region_thickness_diameters", h.region_thickness_diameters);
    c.get("dilatancy_window_strain", h.dilatancy_window_strain);
    c.finish();
  }
  {
    auto c = r.child("output");
    auto& u = o.output;
    c.get("series_every_strain", u.series_every_strain);
    c.get("preparation_series_every_s", u.preparation_series_every_s);
    c.get("snapshot_every_strain", u.snapshot_every_strain);
    c.get("contacts", u.contacts);
    c.get("checkpoint_every_wall_s", u.checkpoint_every_wall_s);
    c.finish();
  }
  read_contact_law(r.child("contact"), o.contact);
  read_contact_law(r.child("wall_contact"), o.wall_contact);
  read_link_law(r.child("links"), o.links);
  {
    auto c = r.child("particles");
    c.get("density_kg_m3", o.particles.density_kg_m3);
    c.get("density_scale", o.particles.density_scale);
    c.finish();
  }
  r.get("gravity_m_s2", o.gravity_m_s2);
  r.get("threads", o.threads);
  {
    auto c = r.child("neighbor");
    c.get("skin_m", o.neighbor.skin_m);
    c.get("sort_every_rebuilds", o.neighbor.sort_every_rebuilds);
    c.finish();
  }
  {
    auto c = r.child("time");
    c.get("dt_s", o.time.dt_s);
    c.get("dt_safety", o.time.dt_safety);
    c.finish();
  }
  r.finish();
  o.validate();
  return o;
}

void DirectShearOptions::validate() const {
  const double r = sample.radius_m;
  check_range("direct_shear.sample.radius_m", r, 0.0, 0.1, false, true, "the bead radius must be positive");
  const double d = 2 * r;
  check_range("direct_shear.sample.beads_per_chain", sample.beads_per_chain, 1, 100000, true, true,
              "a chain has at least one bead (N = 1: loose beads)");
  check_range("direct_shear.sample.chains", sample.chains, 0, 100000000);
  check_range("direct_shear.sample.expected_packing", sample.expected_packing, 0.0, 0.74, true, true,
              "0 = the built-in estimate for N");
  check_range("direct_shear.sample.growth_packing", sample.growth_packing, 0.0, 0.3, false, true,
              "random-walk growth jams above about 0.22-0.30 (docs/dem.md)");
  const auto wide = [&](const char* key, double v, double min_beads) {
    check_range(std::string("direct_shear.box.") + key, v, min_beads * d, 100.0, true, true,
                "the box must hold at least " + std::to_string(static_cast<int>(min_beads)) +
                    " bead diameters (" + std::to_string(min_beads * d) + " m) across");
  };
  wide("length_m", box.length_m, 2);
  wide("width_m", box.width_m, 2);
  wide("depth_m", box.depth_m, 2);
  if (box.gap_m >= 0)
    check_range("direct_shear.box.gap_m", box.gap_m, 0.0, d, true, false,
                "a gap as wide as a bead lets beads fall through; < 0 = half the bead radius");
  check(box.transparent_wall == "y_min" || box.transparent_wall == "y_max",
        "direct_shear.box.transparent_wall", "\"" + box.transparent_wall + "\"", "\"y_min\" or \"y_max\"");
  const auto& p = preparation;
  check_range("direct_shear.preparation.local_damping", p.local_damping, 0.0, 1.0, true, false);
  check_range("direct_shear.preparation.pour_min_s", p.pour_min_s, 0.0, 1e4);
  check_range("direct_shear.preparation.pour_max_s", p.pour_max_s, p.pour_min_s, 1e4, true, true,
              "at least pour_min_s");
  check_range("direct_shear.preparation.taps", p.taps, 0, 100000);
  check_range("direct_shear.preparation.tap_amplitude_m", p.tap_amplitude_m, 0.0, 1.0);
  if (p.taps > 0)
    check_range("direct_shear.preparation.tap_frequency_hz", p.tap_frequency_hz, 0.0, 1e5, false, true,
                "taps need a positive frequency (or set taps = 0)");
  check_range("direct_shear.preparation.tap_rest_s", p.tap_rest_s, 0.0, 1e4);
  check_range("direct_shear.preparation.consolidation_min_s", p.consolidation_min_s, 0.0, 1e4);
  check_range("direct_shear.preparation.consolidation_max_s", p.consolidation_max_s, p.consolidation_min_s,
              1e4, true, true, "at least consolidation_min_s");
  check_range("direct_shear.preparation.unbalanced_force_ratio", p.unbalanced_force_ratio, 0.0, 1.0, false,
              false);
  check_range("direct_shear.preparation.stress_tolerance", p.stress_tolerance, 0.0, 1.0, false, false);
  check_range("direct_shear.preparation.platen_max_speed_m_s", p.platen_max_speed_m_s, 0.0, 100.0, false,
              true);
  check(p.on_timeout == "error" || p.on_timeout == "continue", "direct_shear.preparation.on_timeout",
        "\"" + p.on_timeout + "\"", "\"error\" or \"continue\"");
  check_range<std::int64_t>("direct_shear.preparation.check_every_steps", p.check_every_steps, 1,
                            std::int64_t(1) << 40);
  const auto& h = shear;
  check_range("direct_shear.shear.normal_stress_Pa", h.normal_stress_Pa, 0.0, 1e9, false, true,
              "the servo needs a positive normal stress (the paper: 30.88e3 to 100.75e3 Pa)");
  check_range("direct_shear.shear.speed_m_s", h.speed_m_s, 0.0, 100.0, false, true,
              "the lower half must move (the paper's simulations: quasi-static, inertial number < 1e-3)");
  check_range("direct_shear.shear.target_strain", h.target_strain, 0.0, 1.0, false, true);
  check_range("direct_shear.shear.target_displacement_m", h.target_displacement_m, 0.0, box.length_m, true,
              false, "0 = use target_strain; must stay below the box length");
  check_range("direct_shear.shear.local_damping", h.local_damping, 0.0, 1.0, true, false);
  check_range("direct_shear.shear.servo_gain_fraction", h.servo_gain_fraction, 0.0, 1.0, false, true);
  check_range("direct_shear.shear.servo_integral_time_s", h.servo_integral_time_s, 0.0, 1e4);
  check_range("direct_shear.shear.region_thickness_diameters", h.region_thickness_diameters, 0.0, 1000.0,
              false, true);
  check_range("direct_shear.shear.dilatancy_window_strain", h.dilatancy_window_strain, 0.0, 1.0, false, true);
  check(target_displacement() < box.length_m, "direct_shear.shear.target_strain", h.target_strain,
        "below 1 (the halves must still overlap at the end)");
  const auto& u = output;
  check_range("direct_shear.output.series_every_strain", u.series_every_strain, 0.0, 1.0, false, true);
  check_range("direct_shear.output.preparation_series_every_s", u.preparation_series_every_s, 0.0, 1e4, false,
              true);
  check_range("direct_shear.output.snapshot_every_strain", u.snapshot_every_strain, 0.0, 1.0);
  check_range("direct_shear.output.checkpoint_every_wall_s", u.checkpoint_every_wall_s, 0.0, 1e9);
  validate_contact_law("direct_shear.contact", contact);
  validate_contact_law("direct_shear.wall_contact", wall_contact);
  validate_same_contact_model("direct_shear", contact, wall_contact);
  validate_link_law("direct_shear.links", links);
  if (sample.beads_per_chain > 1)
    check_range("direct_shear.links.gap_max_m", links.gap_max_m, 0.0, d, true, true,
                "a link longer than a bead diameter beyond touching is not the paper's chain");
  check_range("direct_shear.particles.density_kg_m3", particles.density_kg_m3, 0.0, 1e6, false, true,
              "the density must be positive");
  check_range("direct_shear.particles.density_scale", particles.density_scale, 0.0, 1e12, false, true);
  check_range("direct_shear.threads", threads, 0, 4096);
  check_range("direct_shear.neighbor.skin_m", neighbor.skin_m, 0.0, 1.0, false, true);
  check_range("direct_shear.time.dt_s", time.dt_s, 0.0, 1.0);
  check_range("direct_shear.time.dt_safety", time.dt_safety, 0.0, 1.0, false, true);
}

}  // namespace shearlab::dem
