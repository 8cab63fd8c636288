#include "shearlab/strain/options.hpp"

#include <utility>

namespace shearlab::strain {

namespace {
const std::vector<std::pair<GradientMethod, const char*>> kMethods = {
    {GradientMethod::PlaneFit, "plane_fit"}, {GradientMethod::CentralDifference, "central_difference"}};
const std::vector<std::pair<ZoneThreshold, const char*>> kThresholds = {
    {ZoneThreshold::FractionOfMax, "fraction_of_max"}, {ZoneThreshold::WithinOfMax, "within_of_max"}};
const std::vector<std::pair<WindowMode, const char*>> kModes = {{WindowMode::All, "all"},
                                                                {WindowMode::Frames, "frames"},
                                                                {WindowMode::TimeS, "time_s"},
                                                                {WindowMode::ShearStrain, "shear_strain"}};
}  // namespace

const char* to_string(GradientMethod m) { return core::enum_name(m, kMethods); }
const char* to_string(ZoneThreshold t) { return core::enum_name(t, kThresholds); }
const char* to_string(WindowMode m) { return core::enum_name(m, kModes); }
GradientMethod parse_gradient_method(const std::string& text, const std::string& where) {
  return core::parse_enum(text, where, kMethods);
}
ZoneThreshold parse_zone_threshold(const std::string& text, const std::string& where) {
  return core::parse_enum(text, where, kThresholds);
}
WindowMode parse_window_mode(const std::string& text, const std::string& where) {
  return core::parse_enum(text, where, kModes);
}

namespace {

using core::closed;
using core::open;
using core::open_closed;

const core::Fields<GradientOptions>& gradient_fields() {
  static const core::Fields<GradientOptions> table = [] {
    using G = GradientOptions;
    core::Fields<G> f;
    f.add_enum("method", &G::method, kMethods, "Gradient estimate: plane fit or central differences");
    f.add("fit_radius_nodes", &G::fit_radius_nodes, "nodes", "Half-size of the plane-fit window (1 = 3 x 3)")
        .range(closed(1, 50));
    f.add("fit_window_bd", &G::fit_window_bd, "b_d", "Side of the plane-fit window; 0 = use fit_radius_nodes")
        .range(closed(0, 100));
    f.add("min_valid_fraction", &G::min_valid_fraction, "",
          "Fraction of the fit window that must be valid, else NaN")
        .range(open_closed(0, 1));
    f.add("fill_invalid", &G::fill_invalid, "", "Give invalid nodes the plane fit of their neighbours");
    f.cross_check([](const G& g, const std::string& path, core::Violations& v) {
      v.check(!(g.fill_invalid && g.method == GradientMethod::CentralDifference), path + ".fill_invalid",
              "true", "false with method \"central_difference\" (use plane_fit)");
    });
    return f;
  }();
  return table;
}

const core::Fields<CalibrationOptions>& calibration_fields() {
  static const core::Fields<CalibrationOptions> table = [] {
    using C = CalibrationOptions;
    core::Fields<C> f;
    f.add("mm_per_px", &C::mm_per_px, "mm/px", "Scale of the input positions; 0 = from the PIV file")
        .range(closed(0, 1e6));
    f.add("bead_diameter_mm", &C::bead_diameter_mm, "mm", "Bead diameter b_d").range(open_closed(0, 1e6));
    f.add("frame_interval_s", &C::frame_interval_s, "s", "Time between frames; 0 = from the PIV file")
        .range(closed(0, 1e9));
    return f;
  }();
  return table;
}

const core::Fields<ZelOptions>& zel_fields() {
  static const core::Fields<ZelOptions> table = [] {
    using Z = ZelOptions;
    core::Fields<Z> f;
    f.add("noise_floor", &Z::noise_floor, "", "ZELs only where e1 > this and e2 < -this").range(closed(0, 1));
    f.add("window_bd", &Z::window_bd, "b_d", "Side of the dominant-ZEL neighbourhood (paper: 5)")
        .range(open_closed(0, 1000));
    f.add("radius_nodes", &Z::radius_nodes, "nodes", "Dominant-ZEL half-size without a calibration")
        .range(closed(0, 500));
    f.add("draw_scale", &Z::draw_scale, "", "Drawn ZEL length per |gamma_zel| * window side; 0 = automatic")
        .range(closed(0, 1e9));
    return f;
  }();
  return table;
}

const core::Fields<ShearZoneOptions>& shear_zone_fields() {
  static const core::Fields<ShearZoneOptions> table = [] {
    using Z = ShearZoneOptions;
    core::Fields<Z> f;
    f.add("levels", &Z::levels, "", "Fractions of the maximum |dVx/dy| delimiting the zones, increasing")
        .range(open(0, 1))
        .min_size(1, "be a non-empty list of fractions in (0, 1)");
    f.add_enum("threshold", &Z::threshold, kThresholds, "How a level is read: p * max or (1 - p) * max");
    f.cross_check([](const Z& z, const std::string& path, core::Violations& v) {
      for (std::size_t k = 1; k < z.levels.size(); ++k)
        v.check(z.levels[k] > z.levels[k - 1], path + ".levels[" + std::to_string(k) + "]", z.levels[k],
                "greater than the previous level (levels strictly increasing)");
    });
    return f;
  }();
  return table;
}

const core::Fields<WindowOptions>& window_fields() {
  static const core::Fields<WindowOptions> table = [] {
    using W = WindowOptions;
    core::Fields<W> f;
    f.add_enum("mode", &W::mode, kModes, "Which pairs are averaged: all, or a range of frames, s or strain");
    f.add("range", &W::range, "", "[lo, hi] in the unit of the mode; [] for mode all")
        .range(core::any_finite());
    f.add("shear_strain_per_frame", &W::shear_strain_per_frame, "",
          "Nominal shear strain per frame for mode shear_strain; 0 = measure it")
        .range(closed(0, 1));
    f.cross_check([](const W& w, const std::string& path, core::Violations& v) {
      if (w.mode == WindowMode::All) {
        v.check(w.range.empty(), path + ".range", core::to_message(core::Json(w.range)),
                "empty with window.mode \"all\" (set window.mode to frames, time_s or shear_strain)");
      } else {
        v.check(w.range.size() == 2 && w.range[0] < w.range[1], path + ".range",
                core::to_message(core::Json(w.range)),
                "[lo, hi] with lo < hi for window.mode \"" + std::string(to_string(w.mode)) + "\"");
      }
    });
    return f;
  }();
  return table;
}

const core::Fields<OutputOptions>& output_fields() {
  static const core::Fields<OutputOptions> table = [] {
    using O = OutputOptions;
    core::Fields<O> f;
    f.add("write_pairs", &O::write_pairs, "", "Write every pair's strain maps, not only the average");
    f.add("threads", &O::threads, "", "OpenMP threads; 0 = the OpenMP default").range(closed(0, 1024));
    return f;
  }();
  return table;
}

}  // namespace

const core::Fields<StrainOptions>& strain_fields() {
  static const core::Fields<StrainOptions> table = [] {
    using S = StrainOptions;
    core::Fields<S> f;
    f.group("gradient", &S::gradient, gradient_fields());
    f.group("calibration", &S::calibration, calibration_fields());
    f.group("zel", &S::zel, zel_fields());
    f.group("shear_zone", &S::shear_zone, shear_zone_fields());
    f.group("window", &S::window, window_fields());
    f.group("output", &S::output, output_fields());
    return f;
  }();
  return table;
}

void StrainOptions::validate() const { strain_fields().validate(*this, "strain"); }

core::Json to_json(const StrainOptions& o) { return strain_fields().to_json(o); }

StrainOptions strain_options_from_json(const core::Json& j) {
  StrainOptions o;
  strain_fields().read(j, o, "strain");
  return o;
}

}  // namespace shearlab::strain
