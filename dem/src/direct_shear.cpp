// The direct shear protocol: options, the split-box scene, and the staged
// run (pour -> taps -> servo consolidation -> shearing) with its series,
// snapshots, checkpoints and CSV.
#include "shearlab/dem/direct_shear.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "run_io.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/progress.hpp"
#include "shearlab/dem/chain_growth.hpp"

namespace shearlab::dem {

namespace fs = std::filesystem;
using core::check;
using core::check_range;
using core::Json;
using core::JsonReader;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr const char* kP = "direct_shear";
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

const std::vector<std::string>& direct_shear_columns() {
  static const std::vector<std::string> c{"step",
                                          "time_s",
                                          "shear_strain",
                                          "shear_displacement_m",
                                          "shear_stress_Pa",
                                          "normal_stress_Pa",
                                          "stress_ratio",
                                          "dilatancy",
                                          "volumetric_strain",
                                          "packing_fraction",
                                          "platen_height_m",
                                          "z",
                                          "z_nc",
                                          "inertial_number",
                                          "kinetic_energy_ratio",
                                          "contact_area_m2",
                                          "upper_fx_N",
                                          "lower_fx_N",
                                          "platen_fx_N",
                                          "platen_fz_N",
                                          "normal_stress_min_Pa",
                                          "normal_stress_max_Pa",
                                          "escaped"};
  return c;
}

namespace {

enum Col : int {
  cStep,
  cTime,
  cGamma,
  cDelta,
  cTau,
  cSigma,
  cEta,
  cDil,
  cEv,
  cPhi,
  cH,
  cZ,
  cZnc,
  cI,
  cKe,
  cArea,
  cFu,
  cFl,
  cFpx,
  cFpz,
  cSmin,
  cSmax,
  cEsc,
  cCount
};

const std::vector<std::string>& prep_columns() {
  static const std::vector<std::string> c{"step",
                                          "time_s",
                                          "stage",
                                          "kinetic_J",
                                          "unbalanced_ratio",
                                          "sample_top_m",
                                          "platen_height_m",
                                          "normal_stress_Pa",
                                          "packing_fraction",
                                          "z_nc"};
  return c;
}

/// Unit of a series column, from the unit suffix of its name ("1": a
/// dimensionless ratio or count per bead).
std::string column_unit(const std::string& name) {
  static const std::pair<const char*, const char*> suffixes[] = {{"_m2", "m^2"}, {"_Pa", "Pa"}, {"_N", "N"},
                                                                 {"_J", "J"},    {"_m", "m"},   {"_s", "s"}};
  for (const auto& [suffix, unit] : suffixes) {
    const std::string sfx = suffix;
    if (name.size() > sfx.size() && name.compare(name.size() - sfx.size(), sfx.size(), sfx) == 0) return unit;
  }
  if (name == "step") return "steps";
  if (name == "escaped") return "beads";
  if (name == "stage") return "0 pour, 1 tap, 2 consolidate";
  return "1";
}

/// Stores a row-major [rows, columns.size()] matrix as a table readable by
/// column name (core::H5File::write_table).
void write_named_table(core::H5File& f, const std::string& path, const std::vector<std::string>& columns,
                       const std::vector<double>& row_major) {
  const std::size_t nc = columns.size(), rows = row_major.size() / nc;
  std::vector<std::vector<double>> cols(nc, std::vector<double>(rows));
  std::vector<std::string> units;
  for (std::size_t c = 0; c < nc; ++c) {
    for (std::size_t i = 0; i < rows; ++i) cols[c][i] = row_major[i * nc + c];
    units.push_back(column_unit(columns[c]));
  }
  f.write_table(path, columns, cols, units);
}

Json box_json(const DirectShearBox& b) {
  return Json{{"length_m", b.length_m},
              {"width_m", b.width_m},
              {"depth_m", b.depth_m},
              {"gap_m", b.gap_m},
              {"transparent_wall", b.transparent_wall}};
}

}  // namespace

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
                          {"check_every_steps", p.check_every_steps}};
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
  j["density_kg_m3"] = o.density_kg_m3;
  j["density_scale"] = o.density_scale;
  j["gravity_m_s2"] = o.gravity_m_s2;
  j["threads"] = o.threads;
  j["neighbor"] =
      Json{{"skin_m", o.neighbor.skin_m}, {"sort_every_rebuilds", o.neighbor.sort_every_rebuilds}};
  j["time"] = Json{{"dt_s", o.dt_s}, {"dt_safety", o.dt_safety}};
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
  r.get("density_kg_m3", o.density_kg_m3);
  r.get("density_scale", o.density_scale);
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
    c.get("dt_s", o.dt_s);
    c.get("dt_safety", o.dt_safety);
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
  check_range("direct_shear.density_kg_m3", density_kg_m3, 0.0, 1e6, false, true,
              "the density must be positive");
  check_range("direct_shear.density_scale", density_scale, 0.0, 1e12, false, true);
  check_range("direct_shear.threads", threads, 0, 4096);
  check_range("direct_shear.neighbor.skin_m", neighbor.skin_m, 0.0, 1.0, false, true);
  check_range("direct_shear.time.dt_s", dt_s, 0.0, 1.0);
  check_range("direct_shear.time.dt_safety", dt_safety, 0.0, 1.0, false, true);
}

namespace {

/// Geometry derived from the options (all m, box frame).
struct Geometry {
  double L = 0, W = 0, H = 0, g = 0, r = 0;
  double z_gap_lo = 0, z_gap_hi = 0;  ///< top of the lower half, bottom of the upper half
  double z_top = 0;                   ///< top of the upper side walls, start of the platen
  double flange = 0;                  ///< flange length (max shear displacement + a bead)
  double growth_top = 0;
  int n_chains = 0, n_per_chain = 1;
  double bead_volume = 0;
};

Geometry geometry(const DirectShearOptions& o) {
  Geometry G;
  G.L = o.box.length_m;
  G.W = o.box.width_m;
  G.H = o.box.depth_m;
  G.g = o.gap();
  G.r = o.sample.radius_m;
  G.z_gap_lo = 0.5 * G.H;
  G.z_gap_hi = 0.5 * G.H + G.g;
  G.n_per_chain = o.sample.beads_per_chain;
  G.bead_volume = 4.0 / 3.0 * kPi * G.r * G.r * G.r;
  if (o.sample.chains > 0) {
    G.n_chains = o.sample.chains;
  } else {
    const double phi =
        o.sample.expected_packing > 0 ? o.sample.expected_packing : expected_packing_for(G.n_per_chain);
    const double beads = phi * G.L * G.W * (G.H + G.g) / G.bead_volume;
    G.n_chains = std::max(1, static_cast<int>(std::ceil(beads / G.n_per_chain)));
  }
  const double nb = static_cast<double>(G.n_chains) * G.n_per_chain;
  G.growth_top = std::max(G.H, nb * G.bead_volume / (o.sample.growth_packing * G.L * G.W));
  G.z_top = G.growth_top + 2 * G.r;
  G.flange = o.target_displacement() + 2 * G.r;
  return G;
}

Wall rect(const Vec3& c, const Vec3& hu, const Vec3& hv, const std::string& group) {
  Wall w;
  w.type = WallType::Rect;
  w.point_m = c;
  w.half_u_m = hu;
  w.half_v_m = hv;
  w.group = group;
  return w;
}

/// Walls of one half's four sides between z0 and z1.
void side_walls(std::vector<Wall>& w, const Geometry& G, double z0, double z1, const std::string& group) {
  const double zc = 0.5 * (z0 + z1), hz = 0.5 * (z1 - z0);
  w.push_back(rect({0, G.W / 2, zc}, {0, G.W / 2, 0}, {0, 0, hz}, group));    // x_min
  w.push_back(rect({G.L, G.W / 2, zc}, {0, G.W / 2, 0}, {0, 0, hz}, group));  // x_max
  w.push_back(rect({G.L / 2, 0, zc}, {G.L / 2, 0, 0}, {0, 0, hz}, group));    // y_min
  w.push_back(rect({G.L / 2, G.W, zc}, {G.L / 2, 0, 0}, {0, 0, hz}, group));  // y_max
}

}  // namespace

Scene direct_shear_scene(const DirectShearOptions& o) {
  o.validate();
  const Geometry G = geometry(o);
  ChainGrowthOptions cg;
  cg.n_chains = G.n_chains;
  cg.beads_per_chain = G.n_per_chain;
  cg.radius_m = G.r;
  cg.gap_max_m = std::min(o.links.gap_max_m, 2 * G.r);
  cg.theta_max_deg = o.links.theta_max_deg;
  cg.box_min_m = {0, 0, 0};
  cg.box_max_m = {G.L, G.W, G.growth_top};
  cg.seed = o.sample.seed;
  const ChainSample sample = grow_chains(cg);

  Scene s;
  s.gravity_m_s2 = o.gravity_m_s2;
  s.local_damping = o.preparation.local_damping;
  s.threads = o.threads;
  s.contact = o.contact;
  s.wall_contact = o.wall_contact;
  s.links = o.links;
  s.particles.positions_m = sample.positions();
  s.particles.radius_m = {G.r};
  s.particles.density_kg_m3 = o.density_kg_m3;
  s.particles.density_scale = o.density_scale;
  s.chains.chain_length = G.n_per_chain > 1 ? G.n_per_chain : 0;
  s.neighbor = o.neighbor;
  s.time.dt_s = o.dt_s;
  s.time.dt_safety = o.dt_safety;
  s.time.steps = 0;
  s.output.series_every = 0;

  auto& w = s.walls;
  // Lower half (moves along +x): bottom, four sides, and the flange that
  // closes the opening left behind it as it moves.
  w.push_back(rect({G.L / 2, G.W / 2, 0}, {G.L / 2, 0, 0}, {0, G.W / 2, 0}, "lower"));
  side_walls(w, G, 0, G.z_gap_lo, "lower");
  w.push_back(rect({-G.flange / 2, G.W / 2, G.z_gap_lo}, {G.flange / 2, 0, 0}, {0, G.W / 2, 0}, "lower"));
  // Upper half (held): four sides up to the top, and the flange over the
  // opening ahead of the lower half.
  side_walls(w, G, G.z_gap_hi, G.z_top, "upper");
  w.push_back(
      rect({G.L + G.flange / 2, G.W / 2, G.z_gap_hi}, {G.flange / 2, 0, 0}, {0, G.W / 2, 0}, "upper"));
  // Platen, parked at the top until consolidation.
  w.push_back(rect({G.L / 2, G.W / 2, G.z_top}, {G.L / 2, 0, 0}, {0, G.W / 2, 0}, "platen"));
  for (const char* name : {"lower", "upper", "platen"}) {
    WallGroup g;
    g.name = name;
    g.mode = GroupMode::Velocity;
    s.groups.push_back(g);
  }
  const double m = 2 * G.r + s.neighbor.skin_m;
  s.domain.min_m = {-G.flange - m, -m, -m};
  s.domain.max_m = {G.L + G.flange + m, G.W + m, G.z_top + m};
  s.validate();
  return s;
}

namespace {

enum Stage : int { kPour = 0, kTap = 1, kConsolidate = 2, kShear = 3, kDone = 4 };
const char* stage_name(int s) {
  static const char* n[] = {"pour", "tap", "consolidate", "shear", "done"};
  return n[std::clamp(s, 0, 4)];
}

/// Sums of the wall-group forces over the steps between two series rows, so
/// a row reports the interval mean a load cell would (the instantaneous
/// forces ring at the contact frequency).
struct ForceMeans {
  double fu = 0, fl = 0, fpx = 0, fpz = 0, smin = 0, smax = 0;
  std::int64_t n = 0;
  void reset() { *this = ForceMeans{}; }
};

/// Everything the protocol decides on besides the engine state; saved in
/// checkpoints so a resumed run takes the same decisions.
struct Protocol {
  int stage = kPour;
  std::int64_t stage_start_step = 0;
  int tap = 0, tap_phase = 0;  ///< phase 0 shaking, 1 resting
  std::int64_t phase_end_step = 0;
  double next_prep_row_s = 0;
  // set at the end of consolidation
  double h0 = 0, x0 = 0, phi0 = 0, sigma0 = 0;
  std::int64_t shear_start_step = 0, shear_end_step = 0;
  std::int64_t rows = 0;       ///< shear rows written
  std::int64_t snapshots = 0;  ///< shear snapshots written
  double max_stress_error = 0, max_inertial = 0;
  int pour_timeout = 0, consolidation_timeout = 0;
  double prep_time_s[3] = {0, 0, 0};
  ForceMeans means;  ///< force sums since the last shear row
};

/// The protocol state by name in checkpoints (/checkpoint/protocol/<name>):
/// a field added to Protocol is added here once, and a checkpoint that lacks
/// one is an error naming it, never a shifted restart.
struct ProtocolField {
  const char* name;
  double (*get)(const Protocol&);
  void (*set)(Protocol&, double);
};

template <auto M>
ProtocolField protocol_field(const char* name) {
  return {name, [](const Protocol& p) { return static_cast<double>(p.*M); },
          [](Protocol& p, double v) { p.*M = static_cast<std::remove_reference_t<decltype(p.*M)>>(v); }};
}
template <auto M>
ProtocolField means_field(const char* name) {
  return {name, [](const Protocol& p) { return static_cast<double>(p.means.*M); },
          [](Protocol& p, double v) {
            p.means.*M = static_cast<std::remove_reference_t<decltype(p.means.*M)>>(v);
          }};
}

const std::vector<ProtocolField>& protocol_fields() {
  static const std::vector<ProtocolField> f = {
      protocol_field<&Protocol::stage>("stage"),
      protocol_field<&Protocol::stage_start_step>("stage_start_step"),
      protocol_field<&Protocol::tap>("tap"),
      protocol_field<&Protocol::tap_phase>("tap_phase"),
      protocol_field<&Protocol::phase_end_step>("phase_end_step"),
      protocol_field<&Protocol::next_prep_row_s>("next_preparation_row_s"),
      protocol_field<&Protocol::h0>("consolidated_height_m"),
      protocol_field<&Protocol::x0>("lower_half_x_at_shear_start_m"),
      protocol_field<&Protocol::phi0>("consolidated_packing"),
      protocol_field<&Protocol::sigma0>("consolidated_normal_stress_Pa"),
      protocol_field<&Protocol::shear_start_step>("shear_start_step"),
      protocol_field<&Protocol::shear_end_step>("shear_end_step"),
      protocol_field<&Protocol::rows>("rows"),
      protocol_field<&Protocol::snapshots>("snapshots"),
      protocol_field<&Protocol::max_stress_error>("max_stress_error"),
      protocol_field<&Protocol::max_inertial>("max_inertial_number"),
      protocol_field<&Protocol::pour_timeout>("pour_timeout"),
      protocol_field<&Protocol::consolidation_timeout>("consolidation_timeout"),
      {"pour_time_s", [](const Protocol& p) { return p.prep_time_s[0]; },
       [](Protocol& p, double v) { p.prep_time_s[0] = v; }},
      {"tap_time_s", [](const Protocol& p) { return p.prep_time_s[1]; },
       [](Protocol& p, double v) { p.prep_time_s[1] = v; }},
      {"consolidation_time_s", [](const Protocol& p) { return p.prep_time_s[2]; },
       [](Protocol& p, double v) { p.prep_time_s[2] = v; }},
      means_field<&ForceMeans::fu>("interval_upper_force_x_N"),
      means_field<&ForceMeans::fl>("interval_lower_force_x_N"),
      means_field<&ForceMeans::fpx>("interval_platen_force_x_N"),
      means_field<&ForceMeans::fpz>("interval_platen_force_z_N"),
      means_field<&ForceMeans::smin>("interval_sigma_min_Pa"),
      means_field<&ForceMeans::smax>("interval_sigma_max_Pa"),
      means_field<&ForceMeans::n>("interval_steps"),
  };
  return f;
}

void save_protocol(core::H5File& f, const Protocol& p) {
  for (const auto& field : protocol_fields())
    f.write(std::string("/checkpoint/protocol/") + field.name, std::vector<double>{field.get(p)});
}

void load_protocol(const core::H5File& f, Protocol& p) {
  for (const auto& field : protocol_fields()) {
    const std::string path = std::string("/checkpoint/protocol/") + field.name;
    if (!f.exists(path))
      throw InputError("checkpoint '" + f.path() + "': field '" + path +
                       "' is missing: it was written by another version of shearlab; start the run again "
                       "without --resume");
    const auto v = f.read_double(path);
    if (v.size() != 1)
      throw InputError("checkpoint '" + f.path() + "': field '" + path + "' must hold one value");
    field.set(p, v[0]);
  }
}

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
  }

  const Geometry& geo() const { return G_; }
  double dt() const { return dt_; }
  double bottom_z() const { return e_.group_state(lower_).displacement_m[2]; }
  double platen_z() const { return G_.z_top + e_.group_state(platen_).displacement_m[2]; }
  double height() const { return platen_z() - bottom_z(); }
  double shear_disp(const Protocol& p) const { return e_.group_state(lower_).displacement_m[0] - p.x0; }
  double contact_area(double delta) const { return (G_.L - std::abs(delta)) * G_.W; }
  double platen_stress() const { return e_.group_state(platen_).force_N[2] / area_; }

  double sample_top() const {
    double top = -std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < e_.size(); ++i) top = std::max(top, e_.position(i)[2] + G_.r);
    return top;
  }

  /// Mean |net force| on a bead over the mean contact force magnitude (the
  /// PFC "unbalanced force ratio"); 1 when nothing touches.
  double unbalanced_ratio() const {
    double fsum = 0;
    for (std::size_t i = 0; i < e_.size(); ++i) {
      const auto f = e_.force(i);
      fsum += std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    }
    double csum = 0;
    std::size_t nc = 0;
    for (const auto& c : e_.contacts()) {
      if (c.kind == ContactKind::Link) continue;
      const auto& f = c.normal_force_N;
      csum += std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
      ++nc;
    }
    if (nc == 0 || csum <= 0) return 1.0;
    return (fsum / static_cast<double>(e_.size())) / (csum / static_cast<double>(nc));
  }

  double z_nc() const { return 2.0 * static_cast<double>(e_.frictional_contact_count()) / e_.size(); }
  double z_total() const { return z_nc() + 2.0 * static_cast<double>(links_) / e_.size(); }
  double packing(double h) const { return h > 0 ? beads_volume_ / (area_ * h) : 0; }

  /// Beads whose centre is outside the container: over a side wall, under
  /// the bottom, above the platen, or through the gap into the region the
  /// lower half has left.
  std::size_t escaped() const {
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

  void sample_forces(ForceMeans& m) const {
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

  std::vector<double> shear_row(const Protocol& p, const ForceMeans& m) const {
    std::vector<double> row(cCount, 0.0);
    const double n = std::max<std::int64_t>(1, m.n);
    const double delta = shear_disp(p), h = height(), A = contact_area(delta);
    const double fu = m.fu / n, fl = m.fl / n, fpx = m.fpx / n, fpz = m.fpz / n;
    const double sigma = fpz / area_;
    const double tau = 0.5 * (fu + fpx - fl) / A;
    const auto en = e_.energies();
    const double ke = en.kinetic_translational_J + en.kinetic_rotational_J;
    row[cStep] = static_cast<double>(e_.step_count());
    row[cTime] = e_.time_s();
    row[cGamma] = delta / G_.L;
    row[cDelta] = delta;
    row[cTau] = tau;
    row[cSigma] = sigma;
    row[cEta] = sigma > 0 ? tau / sigma : std::numeric_limits<double>::quiet_NaN();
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
    row[cSmin] = m.smin;
    row[cSmax] = m.smax;
    row[cEsc] = static_cast<double>(escaped());
    return row;
  }

  /// I = (v / h_r) d sqrt(rho_s / sigma), h_r the deformation-region
  /// thickness; infinite without a normal stress.
  double inertial_number(double sigma) const {
    if (!(sigma > 0)) return std::numeric_limits<double>::infinity();
    const double rho = o_.density_kg_m3 * o_.density_scale;
    const double hr = o_.shear.region_thickness_diameters * d_;
    return (o_.shear.speed_m_s / hr) * d_ * std::sqrt(rho / sigma);
  }

  /// Servo gain: servo_gain_fraction of the explicit bound 1/(k_n n_c dt)
  /// with n_c the beads of one close-packed layer under the platen.
  double servo_gain() const {
    const double nc = std::max(1.0, area_ / (2 * std::sqrt(3.0) * G_.r * G_.r));
    return o_.shear.servo_gain_fraction / (o_.wall_contact.kn_N_m * nc * dt_);
  }

  void start_tap_phase(Protocol& p) {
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

  void start_consolidation(Protocol& p) {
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

  void start_shear(Protocol& p) {
    p.h0 = height();
    p.phi0 = packing(p.h0);
    p.sigma0 = platen_stress();
    p.x0 = e_.group_state(lower_).displacement_m[0];
    p.shear_start_step = e_.step_count();
    const double steps = o_.target_displacement() / (o_.shear.speed_m_s * dt_);
    p.shear_end_step = p.shear_start_step + std::max<std::int64_t>(1, std::llround(steps));
    e_.set_local_damping(o_.shear.local_damping);
    e_.set_group_motion(lower_, {o_.shear.speed_m_s, 0, 0});
    p.stage = kShear;
    p.stage_start_step = e_.step_count();
  }

  /// Step at which shear row k (k = 0 at the start) is due.
  std::int64_t row_step(const Protocol& p, std::int64_t k) const {
    const double per = std::max(1.0, o_.output.series_every_strain * G_.L / (o_.shear.speed_m_s * dt_));
    return std::min<std::int64_t>(p.shear_end_step,
                                  p.shear_start_step + std::llround(static_cast<double>(k) * per));
  }
  std::int64_t snapshot_step(const Protocol& p, std::int64_t k) const {
    if (o_.output.snapshot_every_strain <= 0) return k == 0 ? p.shear_start_step : p.shear_end_step;
    const double per = std::max(1.0, o_.output.snapshot_every_strain * G_.L / (o_.shear.speed_m_s * dt_));
    return std::min<std::int64_t>(p.shear_end_step,
                                  p.shear_start_step + std::llround(static_cast<double>(k) * per));
  }

  /// The deformation region for the current state: a band
  /// region_thickness_diameters bead diameters thick centred on the gap,
  /// over the length where the halves overlap.
  std::vector<std::uint8_t> region_mask(double delta) const {
    const double zc = bottom_z() + 0.5 * (G_.z_gap_lo + G_.z_gap_hi);
    const double hh = 0.5 * o_.shear.region_thickness_diameters * d_;
    const double x0 = std::max(0.0, delta), x1 = G_.L + std::min(0.0, delta);
    std::vector<std::uint8_t> m(e_.size());
    for (std::size_t i = 0; i < e_.size(); ++i) {
      const auto q = e_.position(i);
      m[i] = std::abs(q[2] - zc) <= hh && q[0] >= x0 && q[0] <= x1;
    }
    return m;
  }

 private:
  const DirectShearOptions& o_;
  Engine& e_;
  Geometry G_;
  int lower_, upper_, platen_;
  double beads_volume_ = 0, area_ = 0, dt_ = 0, d_ = 0;
  std::size_t links_ = 0;
};

void write_prep_row(core::H5File& f, const ShearRig& P, const Engine& e, int stage, double unbalanced_ratio) {
  const auto en = e.energies();
  const double top = P.sample_top() - P.bottom_z();
  std::vector<double> row{static_cast<double>(e.step_count()),
                          e.time_s(),
                          static_cast<double>(stage),
                          en.kinetic_translational_J + en.kinetic_rotational_J,
                          unbalanced_ratio,
                          top,
                          P.height(),
                          P.platen_stress(),
                          stage == kConsolidate ? P.packing(P.height()) : P.packing(top),
                          P.z_nc()};
  f.append_rows("/direct_shear/preparation", row, row.size());
}

void write_static_attrs(core::H5File& f, const DirectShearOptions& o, const Geometry& G, const Engine& e) {
  const std::string g = "/direct_shear";
  f.set_attr(g, "beads", static_cast<std::int64_t>(e.size()));
  f.set_attr(g, "chains", static_cast<std::int64_t>(G.n_chains));
  f.set_attr(g, "beads_per_chain", G.n_per_chain);
  f.set_attr(g, "box_length_m", G.L);
  f.set_attr(g, "box_width_m", G.W);
  f.set_attr(g, "box_depth_m", G.H);
  f.set_attr(g, "gap_m", G.g);
  f.set_attr(g, "shear_plane_z_m", 0.5 * (G.z_gap_lo + G.z_gap_hi));
  f.set_attr(g, "transparent_wall", o.box.transparent_wall);
  f.set_attr(g, "normal_stress_target_Pa", o.shear.normal_stress_Pa);
  f.set_attr(g, "shear_speed_m_s", o.shear.speed_m_s);
  f.set_attr(g, "target_displacement_m", o.target_displacement());
  f.set_attr(g, "shear_strain_definition", "shear displacement of the lower half / box_length_m");
  f.set_attr(
      g, "shear_stress_definition",
      "(F_upper_x + F_platen_x - F_lower_x) / 2 / ((L - delta) W), forces the beads exert on the walls, "
      "means over each output interval");
  f.set_attr(g, "dilatancy_definition",
             "d(platen_height)/d(shear_displacement), least-squares slope over a centred window");
  f.set_attr(g, "dilatancy_window_strain", o.shear.dilatancy_window_strain);
  f.set_attr(g, "inertial_number_definition",
             "(speed / region thickness) * bead diameter * sqrt(density * density_scale / normal stress)");
  const double hr = o.shear.region_thickness_diameters * 2 * G.r;
  f.set_attr(g, "region_thickness_m", hr);
  f.set_attr(g, "region_z_min_m", 0.5 * (G.z_gap_lo + G.z_gap_hi) - 0.5 * hr);
  f.set_attr(g, "region_z_max_m", 0.5 * (G.z_gap_lo + G.z_gap_hi) + 0.5 * hr);
  f.set_attr(g, "region_length_m", G.L);
  f.set_attr(g, "wall_names",
             "0 bottom, 1-4 lower x_min x_max y_min y_max, 5 lower flange, 6-9 upper x_min x_max y_min "
             "y_max, 10 upper flange, 11 platen");
  f.set_attr(g, "transparent_wall_index", o.box.transparent_wall == "y_min" ? 3 : 4);
  f.set_attr(g, "transparent_wall_upper_index", o.box.transparent_wall == "y_min" ? 8 : 9);
}

}  // namespace

std::vector<double> windowed_slope(const std::vector<double>& x, const std::vector<double>& y,
                                   double half_window) {
  // A window of the same number of rows on both sides (rows are nearly
  // evenly spaced in delta), so the slope is centred and exact for a
  // parabola; near the ends it is cut to the rows that exist.
  const std::size_t n = x.size();
  std::vector<double> s(n, std::numeric_limits<double>::quiet_NaN());
  if (n < 2) return s;
  const double spacing = (x.back() - x.front()) / static_cast<double>(n - 1);
  const std::size_t m =
      spacing > 0
          ? std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(half_window / spacing + 1e-6)))
          : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= m ? i - m : 0, hi = std::min(n - 1, i + m);
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double c = static_cast<double>(hi - lo + 1);
    for (std::size_t k = lo; k <= hi; ++k) {
      sx += x[k];
      sy += y[k];
      sxx += x[k] * x[k];
      sxy += x[k] * y[k];
    }
    const double den = c * sxx - sx * sx;
    if (den > 0) s[i] = (c * sxy - sx * sy) / den;
  }
  return s;
}

DirectShearSummary run_direct_shear(const DirectShearOptions& o, const Json& config, const RunOptions& opt,
                                    const std::string& csv_path) {
  if (opt.output_path.empty()) throw ConfigError("no output file given: pass -o run.h5");
  core::guard_output(opt.output_path, opt.force);
  if (!csv_path.empty()) core::guard_output(csv_path, opt.force);
  const std::string partial = opt.output_path + ".partial";
  const std::string ckpt = opt.output_path + ".ckpt";
  const std::string xmf = fs::path(opt.output_path).replace_extension(".xmf").string();
  const std::string cfg = config.dump();

  const Scene scene = direct_shear_scene(o);
  Engine e(scene);
  ShearRig P(o, e);
  Protocol p;
  DirectShearSummary sum;
  sum.run.info = e.info();
  sum.beads = e.size();

  core::H5File f = [&] {
    if (opt.resume && core::file_exists(ckpt)) {
      auto h = detail::reopen_checkpoint(ckpt, partial, cfg);
      e.load_state(h, "/checkpoint");
      load_protocol(h, p);
      sum.run.resumed = true;
      sum.run.resumed_from_step = e.step_count();
      return h;
    }
    auto h = core::H5File::create(partial);
    h.stamp_root(kDemSchema, kDemSchemaVersion, cfg);
    detail::write_info(h, e.info());
    h.create_group("/direct_shear");
    write_static_attrs(h, o, P.geo(), e);
    h.write("/direct_shear/preparation_columns", prep_columns());
    h.write("/direct_shear/columns", direct_shear_columns());
    return h;
  }();

  const auto& pr = o.preparation;
  const double dt = P.dt();
  auto t_stage = [&] { return static_cast<double>(e.step_count() - p.stage_start_step) * dt; };
  auto checkpoint = [&] {
    if (f.exists("/checkpoint")) f.remove("/checkpoint");
    e.save_state(f, "/checkpoint");
    save_protocol(f, p);
    detail::publish_checkpoint(f, partial, ckpt);
  };
  // A preparation row when one is due (every preparation_series_every_s).
  auto prep_row = [&](double unbalanced_ratio) {
    if (e.time_s() < p.next_prep_row_s) return;
    write_prep_row(f, P, e, p.stage, unbalanced_ratio);
    p.next_prep_row_s += o.output.preparation_series_every_s;
  };
  auto write_shear_snapshot = [&](double delta) {
    const std::string g = detail::write_snapshot(f, e, o.output.contacts);
    f.set_attr(g, "shear_strain", delta / P.geo().L);
    f.set_attr(g, "shear_displacement_m", delta);
    if (!f.exists(g + "/in_deformation_region")) {
      f.write(g + "/in_deformation_region", P.region_mask(delta));
      f.set_attr(g + "/in_deformation_region", "meaning",
                 "1: centre inside the deformation region (see /direct_shear region_* attributes)");
    }
  };
  auto warn = [&](const std::string& w) {
    sum.warnings.push_back(w);
    if (opt.progress) std::fprintf(stderr, "[dem] warning: %s\n", w.c_str());
  };

  const double I_nominal = P.inertial_number(o.shear.normal_stress_Pa);
  if (!sum.run.resumed && I_nominal > 1e-3)
    warn("inertial number " + std::to_string(I_nominal) +
         " > 1e-3 at the target normal stress: the shear is not quasi-static; lower shear.speed_m_s");

  const auto t0 = std::chrono::steady_clock::now();
  auto last_ckpt = t0;
  const std::int64_t first = e.step_count();
  std::unique_ptr<core::Progress> prog;
  int prog_stage = -1;
  ForceMeans& means = p.means;

  auto stage_clock = t0;
  while (p.stage != kDone) {
    const int stage_before = p.stage;
    if (opt.progress && prog_stage != p.stage) {
      prog.reset();
      prog_stage = p.stage;
      if (p.stage == kShear)
        prog = std::make_unique<core::Progress>("dem shear", o.target_displacement() / P.geo().L, "strain");
      else
        prog =
            std::make_unique<core::Progress>(std::string("dem ") + stage_name(p.stage), 0.0, "s simulated");
    }
    const std::int64_t s = e.step_count();
    if (p.stage == kPour) {
      e.step(pr.check_every_steps);
      if (prog) prog->set(t_stage());
      const double ratio = P.unbalanced_ratio();
      const bool settled = ratio < pr.unbalanced_force_ratio;
      prep_row(ratio);
      if ((t_stage() >= pr.pour_min_s && settled) || t_stage() >= pr.pour_max_s) {
        if (!settled) p.pour_timeout = 1;
        p.prep_time_s[0] = t_stage();
        p.stage_start_step = e.step_count();
        if (pr.taps > 0) {
          p.stage = kTap;
          p.tap = 0;
          p.tap_phase = 0;
          P.start_tap_phase(p);
        } else {
          P.start_consolidation(p);
        }
        checkpoint();
      }
    } else if (p.stage == kTap) {
      e.step(std::min(pr.check_every_steps, std::max<std::int64_t>(0, p.phase_end_step - s)));
      if (prog) prog->set(t_stage());
      if (e.time_s() >= p.next_prep_row_s) prep_row(P.unbalanced_ratio());
      if (e.step_count() >= p.phase_end_step) {
        if (p.tap_phase == 0) {
          p.tap_phase = 1;
          P.start_tap_phase(p);
        } else if (++p.tap < pr.taps) {
          p.tap_phase = 0;
          P.start_tap_phase(p);
        } else {
          p.prep_time_s[1] = t_stage();
          P.start_consolidation(p);
          checkpoint();
        }
      }
    } else if (p.stage == kConsolidate) {
      e.step(pr.check_every_steps);
      if (prog) prog->set(t_stage());
      const double ratio = P.unbalanced_ratio();
      prep_row(ratio);
      const double err = std::abs(P.platen_stress() - o.shear.normal_stress_Pa) / o.shear.normal_stress_Pa;
      const bool eq = err < pr.stress_tolerance && ratio < pr.unbalanced_force_ratio;
      if ((t_stage() >= pr.consolidation_min_s && eq) || t_stage() >= pr.consolidation_max_s) {
        if (!eq) p.consolidation_timeout = 1;
        p.prep_time_s[2] = t_stage();
        P.start_shear(p);
        write_shear_snapshot(0.0);
        p.snapshots = 1;
        means.reset();
        P.sample_forces(means);
        f.append_rows("/direct_shear/raw", P.shear_row(p, means), cCount);
        p.rows = 1;
        means.reset();
        checkpoint();
      }
    } else {  // shear
      const std::int64_t next_row = P.row_step(p, p.rows);
      const std::int64_t next_snap = P.snapshot_step(p, p.snapshots);
      const std::int64_t target = std::min({next_row, next_snap, p.shear_end_step, s + pr.check_every_steps});
      for (std::int64_t k = s; k < target; ++k) {
        e.step(1);
        P.sample_forces(means);
      }
      const std::int64_t now = e.step_count();
      const double delta = P.shear_disp(p);
      if (now == next_row) {
        const auto row = P.shear_row(p, means);
        means.reset();
        f.append_rows("/direct_shear/raw", row, cCount);
        ++p.rows;
        const double err = std::abs(row[cSigma] - o.shear.normal_stress_Pa) / o.shear.normal_stress_Pa;
        if (row[cGamma] >= o.output.series_every_strain * 0.999)
          p.max_stress_error = std::max(p.max_stress_error, err);
        p.max_inertial = std::max(p.max_inertial, row[cI]);
      }
      if (now == next_snap) {
        write_shear_snapshot(delta);
        ++p.snapshots;
      }
      if (prog) prog->set(delta / P.geo().L);
      if (now >= p.shear_end_step && now >= next_row) p.stage = kDone;
    }
    const auto tnow = std::chrono::steady_clock::now();
    sum.stage_wall_s[stage_before] += std::chrono::duration<double>(tnow - stage_clock).count();
    stage_clock = tnow;
    if (p.stage != kDone && o.output.checkpoint_every_wall_s > 0 &&
        std::chrono::duration<double>(tnow - last_ckpt).count() >= o.output.checkpoint_every_wall_s) {
      checkpoint();
      last_ckpt = tnow;
    }
    if (opt.stop_after_step >= 0 && e.step_count() >= opt.stop_after_step && p.stage != kDone) {
      // Test hook: as a kill right after a checkpoint would leave things.
      checkpoint();
      sum.run.stopped_early = true;
      break;
    }
  }
  if (prog) prog->finish();
  sum.run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sum.run.steps = e.step_count() - first;
  sum.run.final_step = e.step_count();
  sum.run.simulated_s = e.time_s();
  sum.run.particle_steps_per_s =
      sum.run.wall_s > 0 ? sum.run.steps * static_cast<double>(e.size()) / sum.run.wall_s : 0;
  sum.run.times = e.stage_times();
  sum.packing_fraction = p.phi0;
  sum.height_m = p.h0;
  sum.normal_stress_Pa = p.sigma0;
  sum.max_stress_error = p.max_stress_error;
  sum.max_inertial_number = p.max_inertial;
  if (p.pour_timeout) warn("the pour did not settle within preparation.pour_max_s; went on regardless");
  if (p.consolidation_timeout)
    warn(
        "consolidation did not reach equilibrium within preparation.consolidation_max_s; went on regardless");
  if (p.max_inertial > 1e-3)
    warn("largest inertial number while shearing " + std::to_string(p.max_inertial) +
         " > 1e-3 (not quasi-static)");
  if (sum.run.stopped_early) {
    f.close();
    return sum;
  }

  // Finalise: dilatancy over a centred window, the full series, CSV.
  std::vector<std::size_t> dims;
  const auto raw = f.read_double("/direct_shear/raw", &dims);
  const std::size_t rows = dims.at(0), nc = dims.at(1);
  std::vector<double> delta(rows), h(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    delta[i] = raw[i * nc + cDelta];
    h[i] = raw[i * nc + cH];
  }
  const auto dil = windowed_slope(delta, h, 0.5 * o.shear.dilatancy_window_strain * P.geo().L);
  std::vector<double> table = raw;
  for (std::size_t i = 0; i < rows; ++i) table[i * nc + cDil] = dil[i];
  // The tables by column name: h5py f["direct_shear/series"]["stress_ratio"],
  // pandas pd.DataFrame(f["direct_shear/series"][()]).
  write_named_table(f, "/direct_shear/series", direct_shear_columns(), table);
  f.remove("/direct_shear/raw");
  f.remove("/direct_shear/columns");
  if (f.exists("/direct_shear/preparation")) {
    const auto prep = f.read_double("/direct_shear/preparation");
    f.remove("/direct_shear/preparation");
    write_named_table(f, "/direct_shear/preparation", prep_columns(), prep);
  }
  f.remove("/direct_shear/preparation_columns");
  if (f.exists("/checkpoint")) f.remove("/checkpoint");
  double peak = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rows; ++i) peak = std::max(peak, table[i * nc + cEta]);
  sum.peak_stress_ratio = peak;
  sum.final_stress_ratio = table[(rows - 1) * nc + cEta];
  sum.final_strain = table[(rows - 1) * nc + cGamma];
  sum.escaped = static_cast<std::size_t>(table[(rows - 1) * nc + cEsc]);
  const std::string g = "/direct_shear";
  f.set_attr(g, "packing_fraction_after_consolidation", p.phi0);
  f.set_attr(g, "height_after_consolidation_m", p.h0);
  f.set_attr(g, "normal_stress_after_consolidation_Pa", p.sigma0);
  f.set_attr(g, "pour_s", p.prep_time_s[0]);
  f.set_attr(g, "tap_s", p.prep_time_s[1]);
  f.set_attr(g, "consolidation_s", p.prep_time_s[2]);
  f.set_attr(g, "max_normal_stress_error", p.max_stress_error);
  f.set_attr(g, "max_inertial_number", p.max_inertial);
  f.set_attr(g, "escaped_beads", static_cast<std::int64_t>(sum.escaped));
  f.set_attr(g, "wall_s_this_invocation", sum.run.wall_s);
  f.set_attr(g, "wall_s_by_stage_this_invocation",
             std::vector<double>(sum.stage_wall_s, sum.stage_wall_s + 4));
  std::string wtext;
  for (const auto& w : sum.warnings) wtext += (wtext.empty() ? "" : "; ") + w;
  f.set_attr(g, "warnings", wtext);
  f.close();
  std::error_code ec;
  fs::rename(partial, opt.output_path, ec);
  if (ec) throw OutputError("cannot move '" + partial + "' to '" + opt.output_path + "': " + ec.message());
  fs::remove(ckpt, ec);
  detail::write_xdmf(opt.output_path, xmf);
  if (!csv_path.empty()) {
    core::CsvTable t;
    t.header = direct_shear_columns();
    t.columns.assign(nc, std::vector<double>(rows));
    for (std::size_t i = 0; i < rows; ++i)
      for (std::size_t c = 0; c < nc; ++c) t.columns[c][i] = table[i * nc + c];
    core::write_csv(csv_path, t);
  }
  return sum;
}

}  // namespace shearlab::dem
