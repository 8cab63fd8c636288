#include "shearlab/strain/options.hpp"

#include <cmath>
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

void StrainOptions::validate() const {
  using core::check;
  using core::check_range;
  check_range("strain.gradient.fit_radius_nodes", gradient.fit_radius_nodes, 1, 50);
  check_range("strain.gradient.fit_window_bd", gradient.fit_window_bd, 0.0, 100.0);
  check_range("strain.gradient.min_valid_fraction", gradient.min_valid_fraction, 0.0, 1.0, false, true);
  check(!(gradient.fill_invalid && gradient.method == GradientMethod::CentralDifference),
        "strain.gradient.fill_invalid", "true", "false with method \"central_difference\" (use plane_fit)");
  check_range("strain.calibration.mm_per_px", calibration.mm_per_px, 0.0, 1e6);
  check_range("strain.calibration.bead_diameter_mm", calibration.bead_diameter_mm, 0.0, 1e6, false, true);
  check_range("strain.calibration.frame_interval_s", calibration.frame_interval_s, 0.0, 1e9);
  check_range("strain.zel.noise_floor", zel.noise_floor, 0.0, 1.0);
  check_range("strain.zel.window_bd", zel.window_bd, 0.0, 1000.0, false, true);
  check_range("strain.zel.radius_nodes", zel.radius_nodes, 0, 500);
  check_range("strain.zel.draw_scale", zel.draw_scale, 0.0, 1e9);
  check(!shear_zone.levels.empty(), "strain.shear_zone.levels", "[]",
        "a non-empty list of fractions in (0, 1)");
  for (std::size_t k = 0; k < shear_zone.levels.size(); ++k) {
    const std::string name = "strain.shear_zone.levels[" + std::to_string(k) + "]";
    check_range(name, shear_zone.levels[k], 0.0, 1.0, false, false);
    if (k > 0)
      check(shear_zone.levels[k] > shear_zone.levels[k - 1], name, shear_zone.levels[k],
            "greater than the previous level (levels strictly increasing)");
  }
  if (window.mode == WindowMode::All) {
    check(window.range.empty(), "strain.window.range", core::to_message(core::Json(window.range)),
          "empty with window.mode \"all\" (set window.mode to frames, time_s or shear_strain)");
  } else {
    check(window.range.size() == 2 && std::isfinite(window.range[0]) && std::isfinite(window.range[1]) &&
              window.range[0] < window.range[1],
          "strain.window.range", core::to_message(core::Json(window.range)),
          "[lo, hi] with lo < hi for window.mode \"" + std::string(to_string(window.mode)) + "\"");
  }
  check_range("strain.window.shear_strain_per_frame", window.shear_strain_per_frame, 0.0, 1.0);
  check_range("strain.output.threads", output.threads, 0, 1024);
}

core::Json to_json(const StrainOptions& o) {
  core::Json j;
  j["gradient"] = {{"method", to_string(o.gradient.method)},
                   {"fit_radius_nodes", o.gradient.fit_radius_nodes},
                   {"fit_window_bd", o.gradient.fit_window_bd},
                   {"min_valid_fraction", o.gradient.min_valid_fraction},
                   {"fill_invalid", o.gradient.fill_invalid}};
  j["calibration"] = {{"mm_per_px", o.calibration.mm_per_px},
                      {"bead_diameter_mm", o.calibration.bead_diameter_mm},
                      {"frame_interval_s", o.calibration.frame_interval_s}};
  j["zel"] = {{"noise_floor", o.zel.noise_floor},
              {"window_bd", o.zel.window_bd},
              {"radius_nodes", o.zel.radius_nodes},
              {"draw_scale", o.zel.draw_scale}};
  j["shear_zone"] = {{"levels", o.shear_zone.levels}, {"threshold", to_string(o.shear_zone.threshold)}};
  j["window"] = {{"mode", to_string(o.window.mode)},
                 {"range", o.window.range},
                 {"shear_strain_per_frame", o.window.shear_strain_per_frame}};
  j["output"] = {{"write_pairs", o.output.write_pairs}, {"threads", o.output.threads}};
  return j;
}

StrainOptions strain_options_from_json(const core::Json& j) {
  if (!j.is_object()) throw ConfigError("strain configuration must be a JSON object");
  StrainOptions o;
  core::JsonReader r(j, "strain");
  {
    auto g = r.child("gradient");
    g.get_enum("method", o.gradient.method, parse_gradient_method);
    g.get("fit_radius_nodes", o.gradient.fit_radius_nodes);
    g.get("fit_window_bd", o.gradient.fit_window_bd);
    g.get("min_valid_fraction", o.gradient.min_valid_fraction);
    g.get("fill_invalid", o.gradient.fill_invalid);
    g.finish();
  }
  {
    auto c = r.child("calibration");
    c.get("mm_per_px", o.calibration.mm_per_px);
    c.get("bead_diameter_mm", o.calibration.bead_diameter_mm);
    c.get("frame_interval_s", o.calibration.frame_interval_s);
    c.finish();
  }
  {
    auto z = r.child("zel");
    z.get("noise_floor", o.zel.noise_floor);
    z.get("window_bd", o.zel.window_bd);
    z.get("radius_nodes", o.zel.radius_nodes);
    z.get("draw_scale", o.zel.draw_scale);
    z.finish();
  }
  {
    auto s = r.child("shear_zone");
    s.get("levels", o.shear_zone.levels);
    s.get_enum("threshold", o.shear_zone.threshold, parse_zone_threshold);
    s.finish();
  }
  {
    auto w = r.child("window");
    w.get_enum("mode", o.window.mode, parse_window_mode);
    w.get("range", o.window.range);
    w.get("shear_strain_per_frame", o.window.shear_strain_per_frame);
    w.finish();
  }
  {
    auto out = r.child("output");
    out.get("write_pairs", o.output.write_pairs);
    out.get("threads", o.output.threads);
    out.finish();
  }
  r.finish();
  return o;
}

}  // namespace shearlab::strain
