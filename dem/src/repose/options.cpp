// Repose options: defaults, JSON and validation from one field table per
// struct (repose.hpp; core/fields.hpp).
#include <cmath>

#include "../protocol_keys.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fields.hpp"
#include "shearlab/dem/repose.hpp"

namespace shearlab::dem {

using core::closed;
using core::closed_open;
using core::Fields;
using core::Json;
using core::open;
using core::open_closed;
using core::Violations;

namespace {
constexpr const char* kP = "repose";
constexpr double kPi = 3.14159265358979323846;

const Fields<ReposeContainer>& container_fields() {
  static const Fields<ReposeContainer> table = [] {
    using C = ReposeContainer;
    Fields<C> f;
    f.add("radius_m", &C::radius_m, "m", "Inner radius of the lifted cylinder (>= 2 bead diameters)")
        .range(open_closed(0, 10));
    f.add("fill_height_m", &C::fill_height_m, "m",
          "Height of the sample in the cylinder the chains are sized for")
        .range(open_closed(0, 10));
    f.add("sides", &C::sides, "", "Plates of the prism that approximates the cylinder").range(closed(6, 256));
    f.add("lift_speed_m_s", &C::lift_speed_m_s, "m/s", "Lift speed of the cylinder")
        .range(open_closed(0, 100).hint("the cylinder must move up"));
    return f;
  }();
  return table;
}

const Fields<ReposeBase>& base_fields() {
  static const Fields<ReposeBase> table = [] {
    using B = ReposeBase;
    Fields<B> f;
    f.add("radius_m", &B::radius_m, "m",
          "Radius of the rough disc of fixed beads; 0 = the larger of the cylinder's radius and a "
          "15-degree cone's of the sample's volume, + 3 bead diameters")
        .range(closed(0, 100));
    f.add("spacing_diameters", &B::spacing_diameters, "bead diameters",
          "Spacing of the fixed beads' hexagonal grid (1: touching; up to 1.5 no bead falls through)")
        .range(closed(1, 1.5));
    return f;
  }();
  return table;
}

const Fields<ReposeSample>& sample_fields() {
  static const Fields<ReposeSample> table = [] {
    using S = ReposeSample;
    Fields<S> f;
    f.add("beads_per_chain", &S::beads_per_chain, "", "Beads per chain N (1 = loose beads)")
        .range(closed(1, 100000).hint("a chain has at least one bead (N = 1: loose beads)"));
    f.add("chains", &S::chains, "",
          "Number of chains; 0 = fill the cylinder to fill_height_m at the expected packing for N")
        .range(closed(0, 1e8));
    f.add("radius_m", &S::radius_m, "m", "Bead radius r (also the base beads')")
        .range(open_closed(0, 0.1).hint("the bead radius must be positive"));
    f.add("growth_packing", &S::growth_packing, "", "Packing fraction at which the chains are grown")
        .range(open_closed(0, 0.3).hint("random-walk growth jams above about 0.22-0.30 (docs/dem.md)"));
    f.add("seed", &S::seed, "", "Seed of the chain growth");
    return f;
  }();
  return table;
}

const Fields<ReposeStages>& stages_fields() {
  static const Fields<ReposeStages> table = [] {
    using T = ReposeStages;
    Fields<T> f;
    f.add("fill_local_damping", &T::fill_local_damping, "",
          "Local damping while the sample settles in the cylinder")
        .range(closed_open(0, 1));
    f.add("heap_local_damping", &T::heap_local_damping, "",
          "Local damping from the lift on (0: only the contact dashpots)")
        .range(closed_open(0, 1));
    f.add("unbalanced_force_ratio", &T::unbalanced_force_ratio, "",
          "Equilibrium: mean unbalanced force on a moving bead over the mean contact force below this")
        .range(open(0, 1));
    f.add("fill_min_s", &T::fill_min_s, "s", "Fill: settle at least this long").range(closed(0, 1e4));
    f.add("fill_max_s", &T::fill_max_s, "s", "Fill: settle at most this long (then on_timeout)")
        .range(closed(0, 1e4));
    f.add("settle_min_s", &T::settle_min_s, "s", "Heap: settle at least this long after the lift")
        .range(closed(0, 1e4));
    f.add("settle_max_s", &T::settle_max_s, "s",
          "Heap: settle at most this long after the lift (then on_timeout)")
        .range(closed(0, 1e4));
    f.add("check_every_steps", &T::check_every_steps, "steps", "Stage criteria checked every so many steps")
        .range(closed(1, 1099511627776.0));
    f.add("on_timeout", &T::on_timeout, "",
          "A stage past its max time: \"error\" stops the run (exit 2), \"continue\" goes on with a warning");
    return f;
  }();
  return table;
}

const Fields<ReposeMeasure>& measure_fields() {
  static const Fields<ReposeMeasure> table = [] {
    using M = ReposeMeasure;
    Fields<M> f;
    f.add("sectors", &M::sectors, "", "Azimuthal sectors of the surface fit").range(closed(1, 360));
    f.add("bin_diameters", &M::bin_diameters, "bead diameters", "Radial bin width of the surface")
        .range(open_closed(0, 10));
    f.add("fit_from", &M::fit_from, "",
          "The fit starts at this fraction of the heap's height (leaves out the toe)")
        .range(closed_open(0, 1));
    f.add("fit_to", &M::fit_to, "", "The fit ends at this fraction of the heap's height (leaves out the cap)")
        .range(open_closed(0, 1));
    return f;
  }();
  return table;
}

const Fields<ReposeOutput>& output_fields() {
  static const Fields<ReposeOutput> table = [] {
    using U = ReposeOutput;
    Fields<U> f;
    f.add("series_every_s", &U::series_every_s, "s", "Stage series rows every this long (simulated)")
        .range(open_closed(0, 1e4));
    f.add("snapshot_every_s", &U::snapshot_every_s, "s",
          "Snapshots every this long besides the filled cylinder and the heap; 0 = those two only")
        .range(closed(0, 1e4));
    f.add("contacts", &U::contacts, "", "Contact and link lists in snapshots");
    f.add("checkpoint_every_wall_s", &U::checkpoint_every_wall_s, "s",
          "Checkpoint every this much wall-clock time; 0 = at stage ends only")
        .range(closed(0, 1e9));
    return f;
  }();
  return table;
}

void cross_checks(const ReposeOptions& o, const std::string& p, Violations& v) {
  const double d = 2 * o.sample.radius_m;
  v.check_range(p + ".container.radius_m", o.container.radius_m, 2 * d, 10.0, true, true,
                "the cylinder must be at least 2 bead diameters (" + std::to_string(2 * d) + " m) in radius");
  v.check_range(p + ".container.fill_height_m", o.container.fill_height_m, 2 * d, 10.0, true, true,
                "the sample must be at least 2 bead diameters high");
  if (o.base.radius_m > 0)
    v.check_range(p + ".base.radius_m", o.base.radius_m, o.container.radius_m + d, 100.0, true, true,
                  "the rough base must reach beyond the cylinder (0 = automatic)");
  v.check(o.measure.fit_from < o.measure.fit_to, p + ".measure.fit_from", o.measure.fit_from,
          "below measure.fit_to");
  const auto& s = o.stages;
  v.check_range(p + ".stages.fill_max_s", s.fill_max_s, s.fill_min_s, 1e4, true, true, "at least fill_min_s");
  v.check_range(p + ".stages.settle_max_s", s.settle_max_s, s.settle_min_s, 1e4, true, true,
                "at least settle_min_s");
  v.check(s.on_timeout == "error" || s.on_timeout == "continue", p + ".stages.on_timeout",
          "\"" + s.on_timeout + "\"", "\"error\" or \"continue\"");
  detail::check_engine_keys(o, p, v);
}

}  // namespace

const Fields<ReposeOptions>& repose_fields() {
  static const Fields<ReposeOptions> table = [] {
    using R = ReposeOptions;
    Fields<R> f;
    f.constant("scene", "repose", "Marks an angle-of-repose scene (a lifted cylinder)");
    f.group("container", &R::container, container_fields());
    f.group("base", &R::base, base_fields());
    f.group("sample", &R::sample, sample_fields());
    f.group("stages", &R::stages, stages_fields());
    f.group("measure", &R::measure, measure_fields());
    f.group("output", &R::output, output_fields());
    detail::add_engine_keys(f);
    f.cross_check(cross_checks);
    return f;
  }();
  return table;
}

ReposeOptions::ReposeOptions() {
  // The direct shear test's materials, so that mu_s and mu_r fitted here
  // carry over key for key (DirectShearOptions()). The bending stop keeps
  // links.k_theta_Nm_rad = 0.35 (the direct shear test's value at 100 kPa;
  // it derives k_theta from its sigma_n): a heap loads its bends by its
  // weight, ~2 kPa, so any of these values holds theta_max, and the fitted
  // friction does not depend on which.
  const DirectShearOptions ds;
  contact = ds.contact;
  wall_contact = ds.wall_contact;
  links = ds.links;
  neighbor = ds.neighbor;
}

int ReposeOptions::chain_count() const {
  if (sample.chains > 0) return sample.chains;
  const double r = sample.radius_m, bead = 4.0 / 3.0 * kPi * r * r * r;
  const double vol = kPi * container.radius_m * container.radius_m * container.fill_height_m;
  const double beads = vol * expected_packing_for(sample.beads_per_chain) / bead;
  return std::max(1, static_cast<int>(std::lround(beads / sample.beads_per_chain)));
}

double ReposeOptions::base_radius() const {
  if (base.radius_m > 0) return base.radius_m;
  // A cone of the sample's volume at 15 degrees (below any angle a frictional
  // heap keeps) reaches R_c = (3 V / (pi tan 15))^(1/3).
  const double r = sample.radius_m, bead = 4.0 / 3.0 * kPi * r * r * r;
  const double vol = chain_count() * sample.beads_per_chain * bead / 0.6;
  const double rc = std::cbrt(3 * vol / (kPi * std::tan(15 * kPi / 180)));
  return std::max(container.radius_m, rc) + 6 * r;
}

Json to_json(const ReposeOptions& o) { return repose_fields().to_json(o); }

bool is_repose(const Json& j) {
  return j.is_object() && j.contains("scene") && j["scene"].is_string() && j["scene"] == "repose";
}

ReposeOptions repose_from_json(const Json& j) {
  if (!is_repose(j))
    throw ConfigError(
        "repose.scene must be \"repose\" (print a template with 'shearlab config --defaults repose')");
  return repose_fields().load(j, kP);
}

void ReposeOptions::validate() const { repose_fields().validate(*this, kP); }

}  // namespace shearlab::dem
