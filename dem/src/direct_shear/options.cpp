// Direct shear options: defaults, JSON and validation from one field table
// per struct (direct_shear.hpp; core/fields.hpp).
#include <algorithm>
#include <cmath>

#include "../protocol_keys.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fields.hpp"
#include "shearlab/dem/direct_shear.hpp"

namespace shearlab::dem {

using core::above;
using core::at_least;
using core::closed;
using core::closed_open;
using core::Fields;
using core::Json;
using core::open;
using core::open_closed;
using core::Violations;

namespace {
constexpr const char* kP = "direct_shear";

const Fields<DirectShearBox>& box_fields() {
  static const Fields<DirectShearBox> table = [] {
    using B = DirectShearBox;
    Fields<B> f;
    f.add("length_m", &B::length_m, "m", "Inner length L along the shear direction x (>= 2 bead diameters)")
        .range(open_closed(0, 100));
    f.add("width_m", &B::width_m, "m", "Inner width W across (>= 2 bead diameters)")
        .range(open_closed(0, 100));
    f.add("depth_m", &B::depth_m, "m", "Inner depth H of both halves; the shear plane is at H/2")
        .range(open_closed(0, 100));
    f.add("gap_m", &B::gap_m, "m", "Gap between the halves, [0, 2r); < 0 = half the bead radius")
        .range(closed(-1e3, 1e3));
    f.add("transparent_wall", &B::transparent_wall, "", "The filmed side wall: \"y_min\" or \"y_max\"");
    return f;
  }();
  return table;
}

const Fields<DirectShearSample>& sample_fields() {
  static const Fields<DirectShearSample> table = [] {
    using S = DirectShearSample;
    Fields<S> f;
    f.add("beads_per_chain", &S::beads_per_chain, "", "Beads per chain N (1 = loose beads)")
        .range(closed(1, 100000).hint("a chain has at least one bead (N = 1: loose beads)"));
    f.add("chains", &S::chains, "", "Number of chains; 0 = fill the box to depth_m at expected_packing")
        .range(closed(0, 1e8));
    f.add("expected_packing", &S::expected_packing, "",
          "Packing after consolidation used to size the sample; 0 = the built-in estimate for N")
        .range(closed(0, 0.74).hint("0 = the built-in estimate for N"));
    f.add("radius_m", &S::radius_m, "m", "Bead radius r")
        .range(open_closed(0, 0.1).hint("the bead radius must be positive"));
    f.add("growth_packing", &S::growth_packing, "", "Packing fraction at which the chains are grown")
        .range(open_closed(0, 0.3).hint("random-walk growth jams above about 0.22-0.30 (docs/dem.md)"));
    f.add("seed", &S::seed, "", "Seed of the chain growth");
    f.add("k_theta_per_sigma_d3", &S::k_theta_per_sigma_d3, "",
          "Bending stop against the load, k_theta / (sigma_n d^3), d = 2 radius_m: > 0 sets "
          "links.k_theta_Nm_rad to this times shear.normal_stress_Pa d^3 (437.5: 0.35 N m/rad at 100 kPa "
          "for 2 mm beads), the same overshoot past theta_max at every sigma_n; 0 = links.k_theta_Nm_rad "
          "as given; below 400 bends pass theta_max by more than 2 deg")
        .range(closed(0, 1e7));
    return f;
  }();
  return table;
}

const Fields<DirectShearPreparation>& preparation_fields() {
  static const Fields<DirectShearPreparation> table = [] {
    using P = DirectShearPreparation;
    Fields<P> f;
    f.add("local_damping", &P::local_damping, "", "Local damping while pouring, tapping, consolidating")
        .range(closed_open(0, 1));
    f.add("pour_min_s", &P::pour_min_s, "s", "Pour at least this long").range(closed(0, 1e4));
    f.add("pour_max_s", &P::pour_max_s, "s", "Pour at most this long (then on_timeout)")
        .range(closed(0, 1e4));
    f.add("taps", &P::taps, "", "Taps: vertical oscillations of the box, one period each; 0 = none")
        .range(closed(0, 100000));
    f.add("tap_amplitude_m", &P::tap_amplitude_m, "m", "Tap amplitude A").range(closed(0, 1));
    f.add("tap_frequency_hz", &P::tap_frequency_hz, "Hz", "Tap frequency f (> 0 when taps > 0)")
        .range(closed(0, 1e5));
    f.add("tap_rest_s", &P::tap_rest_s, "s", "Rest after each tap").range(closed(0, 1e4));
    f.add("friction_scale", &P::friction_scale, "",
          "Bead-bead mu_s and mu_r times this while pouring and tapping (< 1 packs denser); "
          "consolidation and shearing use contact.mu_s, mu_r")
        .range(closed(0, 1));
    f.add("consolidation_min_s", &P::consolidation_min_s, "s", "Consolidate at least this long")
        .range(closed(0, 1e4));
    f.add("consolidation_max_s", &P::consolidation_max_s, "s",
          "Consolidate at most this long (then on_timeout)")
        .range(closed(0, 1e4));
    f.add("unbalanced_force_ratio", &P::unbalanced_force_ratio, "",
          "Equilibrium: mean unbalanced force over mean contact force below this")
        .range(open(0, 1));
    f.add("stress_tolerance", &P::stress_tolerance, "",
          "Platen stress within this of sigma_n to end consolidation")
        .range(open(0, 1));
    f.add("platen_max_speed_m_s", &P::platen_max_speed_m_s, "m/s", "Platen approach and servo speed limit")
        .range(open_closed(0, 100));
    f.add("check_every_steps", &P::check_every_steps, "steps", "Stage criteria checked every so many steps")
        .range(closed(1, 1099511627776.0));
    f.add("on_timeout", &P::on_timeout, "",
          "A stage past its max time: \"error\" stops the run (exit 2), \"continue\" goes on with a warning");
    return f;
  }();
  return table;
}

const Fields<DirectShearShear>& shear_fields() {
  static const Fields<DirectShearShear> table = [] {
    using H = DirectShearShear;
    Fields<H> f;
    f.add("normal_stress_Pa", &H::normal_stress_Pa, "Pa", "Normal stress sigma_n held by the platen servo")
        .range(open_closed(0, 1e9).hint(
            "the servo needs a positive normal stress (the paper: 30.88e3 to 100.75e3 Pa)"));
    f.add("speed_m_s", &H::speed_m_s, "m/s", "Speed of the lower half along +x")
        .range(open_closed(0, 100).hint(
            "the lower half must move (the paper's simulations: quasi-static, inertial number < 1e-3)"));
    f.add("target_strain", &H::target_strain, "", "Stop at this shear strain gamma = delta / L")
        .range(open_closed(0, 1));
    f.add("target_displacement_m", &H::target_displacement_m, "m",
          "Stop at this shear displacement when > 0 (then target_strain is ignored)")
        .range(closed(0, 100));
    f.add("ramp_strain", &H::ramp_strain, "",
          "Shear strain over which the lower half's speed ramps linearly from 0 (0: full speed at once)")
        .range(closed_open(0, 1));
    f.add("local_damping", &H::local_damping, "", "Local damping while shearing").range(closed_open(0, 1));
    f.add("servo_gain_fraction", &H::servo_gain_fraction, "",
          "Servo gain as a fraction of 1/(n_c (k dt + c)), k and c the wall contact's at the target")
        .range(open_closed(0, 1));
    f.add("servo_integral_time_s", &H::servo_integral_time_s, "s",
          "Servo integral time T_i; 0 = proportional")
        .range(closed(0, 1e4));
    f.add("platen", &H::platen, "",
          "What holds sigma_n while shearing: \"servo\" or \"dead_load\" (a platen mass under a "
          "constant force)");
    f.add("platen_mass_kg", &H::platen_mass_kg, "kg",
          "dead_load: platen mass, scaled by density_scale (0 = the lightest the time step resolves)")
        .range(closed(0, 1e9));
    f.add("region_thickness_diameters", &H::region_thickness_diameters, "bead diameters",
          "Thickness of the deformation region centred on the shear plane")
        .range(open_closed(0, 1000));
    f.add("dilatancy_window_strain", &H::dilatancy_window_strain, "",
          "Dilatancy: least-squares slope over a centred window of this shear strain")
        .range(open_closed(0, 1));
    return f;
  }();
  return table;
}

const Fields<DirectShearOutput>& output_fields() {
  static const Fields<DirectShearOutput> table = [] {
    using U = DirectShearOutput;
    Fields<U> f;
    f.add("series_every_strain", &U::series_every_strain, "", "One shear series row every this much strain")
        .range(open_closed(0, 1));
    f.add("preparation_series_every_s", &U::preparation_series_every_s, "s",
          "Preparation rows every this long (simulated)")
        .range(open_closed(0, 1e4));
    f.add("snapshot_every_strain", &U::snapshot_every_strain, "",
          "A snapshot every this much strain; 0 = start and end of shearing only")
        .range(closed(0, 1));
    f.add("contacts", &U::contacts, "", "Contact and link lists in snapshots");
    f.add("checkpoint_every_wall_s", &U::checkpoint_every_wall_s, "s",
          "Checkpoint every this much wall-clock time; 0 = at stage ends only")
        .range(closed(0, 1e9));
    f.add("wall_every_strain", &U::wall_every_strain, "",
          "Record the beads behind the transparent wall (the wall view) every this much shear strain; "
          "0 = off")
        .range(closed(0, 1));
    f.add("wall_depth_diameters", &U::wall_depth_diameters, "bead diameters",
          "Wall view: beads whose centre lies within this depth of the transparent wall")
        .range(open_closed(0, 1e3));
    return f;
  }();
  return table;
}

/// What one key cannot say: the box against the bead size, the stage
/// bounds against each other, the target against the box.
void cross_checks(const DirectShearOptions& o, const std::string& p, Violations& v) {
  const double d = 2 * o.sample.radius_m;
  const auto wide = [&](const char* key, double value) {
    v.check_range(p + ".box." + key, value, 2 * d, 100.0, true, true,
                  "the box must hold at least 2 bead diameters (" + std::to_string(2 * d) + " m) across");
  };
  wide("length_m", o.box.length_m);
  wide("width_m", o.box.width_m);
  wide("depth_m", o.box.depth_m);
  if (o.box.gap_m >= 0)
    v.check_range(p + ".box.gap_m", o.box.gap_m, 0.0, d, true, false,
                  "a gap as wide as a bead lets beads fall through; < 0 = half the bead radius");
  v.check(o.box.transparent_wall == "y_min" || o.box.transparent_wall == "y_max", p + ".box.transparent_wall",
          "\"" + o.box.transparent_wall + "\"", "\"y_min\" or \"y_max\"");
  // One source for k_theta: a value given beside the scaling would be
  // silently replaced.
  if (o.sample.k_theta_per_sigma_d3 > 0)
    v.check(o.links.k_theta_Nm_rad == LinkLaw{}.k_theta_Nm_rad, p + ".links.k_theta_Nm_rad",
            o.links.k_theta_Nm_rad,
            "left at its default " + core::to_message(LinkLaw{}.k_theta_Nm_rad) +
                " while sample.k_theta_per_sigma_d3 = " + core::to_message(o.sample.k_theta_per_sigma_d3) +
                " sets k_theta from sigma_n; set sample.k_theta_per_sigma_d3 = 0 to give k_theta yourself");
  const auto& pr = o.preparation;
  v.check_range(p + ".preparation.pour_max_s", pr.pour_max_s, pr.pour_min_s, 1e4, true, true,
                "at least pour_min_s");
  if (pr.taps > 0)
    v.check_range(p + ".preparation.tap_frequency_hz", pr.tap_frequency_hz, 0.0, 1e5, false, true,
                  "taps need a positive frequency (or set taps = 0)");
  v.check_range(p + ".preparation.consolidation_max_s", pr.consolidation_max_s, pr.consolidation_min_s, 1e4,
                true, true, "at least consolidation_min_s");
  v.check(pr.on_timeout == "error" || pr.on_timeout == "continue", p + ".preparation.on_timeout",
          "\"" + pr.on_timeout + "\"", "\"error\" or \"continue\"");
  v.check_range(p + ".shear.target_displacement_m", o.shear.target_displacement_m, 0.0, o.box.length_m, true,
                false, "0 = use target_strain; must stay below the box length");
  v.check(o.target_displacement() < o.box.length_m, p + ".shear.target_strain", o.shear.target_strain,
          "below 1 (the halves must still overlap at the end)");
  v.check(o.shear.ramp_strain * o.box.length_m < o.target_displacement(), p + ".shear.ramp_strain",
          o.shear.ramp_strain, "below the target strain (the ramp must end before shearing does)");
  v.check(o.shear.platen == "servo" || o.shear.platen == "dead_load", p + ".shear.platen",
          "\"" + o.shear.platen + "\"", "\"servo\" or \"dead_load\"");
  detail::check_engine_keys(o, p, v);
}

}  // namespace

const Fields<DirectShearParticles>& direct_shear_particles_fields() {
  static const Fields<DirectShearParticles> table = [] {
    using Q = DirectShearParticles;
    Fields<Q> f;
    f.add("density_kg_m3", &Q::density_kg_m3, "kg/m^3", "Bead density (nickel-coated brass)")
        .range(open_closed(0, 1e6).hint("the density must be positive"));
    f.add("density_scale", &Q::density_scale, "",
          "Density scaling: multiplies the inertia (mass and moment of inertia), not the weight")
        .range(open_closed(0, 1e12));
    return f;
  }();
  return table;
}

const Fields<DirectShearTime>& direct_shear_time_fields() {
  static const Fields<DirectShearTime> table = [] {
    using T = DirectShearTime;
    Fields<T> f;
    f.add("dt_s", &T::dt_s, "s", "Time step; 0 = dt_safety x the stability limit").range(closed(0, 1));
    // The limit is one spring's; a bead of a dense packing touches up to ~6
    // neighbours, whose highest mode is ~sqrt(6) faster: above ~0.4 the
    // packing itself is unstable (at 0.9 the consolidation never settles).
    // A chain's bead adds its two links (~sqrt(8)), and the dashpots lower
    // the bound by ~0.8 more: chains whose contact sets the step (k_theta
    // scaled to 30 kPa) rattle at 0.3 and never settle; at 0.25 the quick
    // box's servo strays 11 %; 0.2 holds.
    f.add("dt_safety", &T::dt_safety, "", "Fraction of the stability limit used when dt_s = 0")
        .range(open_closed(0, 0.2).hint(
            "the limit is one contact's; a bead of the dense sample touches up to 6 beads and 2 links, so "
            "steps above 0.2 of it are unstable"));
    return f;
  }();
  return table;
}

const Fields<DirectShearOptions>& direct_shear_fields() {
  static const Fields<DirectShearOptions> table = [] {
    using D = DirectShearOptions;
    Fields<D> f;
    f.constant("scene", "direct_shear", "Marks a direct shear scene");
    f.group("box", &D::box, box_fields());
    f.group("sample", &D::sample, sample_fields());
    f.group("preparation", &D::preparation, preparation_fields());
    f.group("shear", &D::shear, shear_fields());
    f.group("output", &D::output, output_fields());
    // The engine's keys, with the engine's tables.
    detail::add_engine_keys(f);
    f.cross_check(cross_checks);
    return f;
  }();
  return table;
}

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

Json to_json(const DirectShearOptions& o) { return direct_shear_fields().to_json(o); }

bool is_direct_shear(const Json& j) {
  return j.is_object() && j.contains("scene") && j["scene"].is_string() && j["scene"] == "direct_shear";
}

DirectShearOptions direct_shear_from_json(const Json& j) {
  if (!is_direct_shear(j))
    throw ConfigError(
        "direct_shear.scene must be \"direct_shear\" (print a template with 'shearlab config "
        "--defaults direct_shear')");
  return direct_shear_fields().load(j, kP);
}

void DirectShearOptions::validate() const { direct_shear_fields().validate(*this, kP); }

}  // namespace shearlab::dem
