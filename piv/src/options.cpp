#include "shearlab/piv/options.hpp"

#include <cmath>
#include <sstream>

#include "shearlab/core/error.hpp"

namespace shearlab::piv {

namespace {
const std::vector<std::pair<Interpolation, const char*>> kInterp = {{Interpolation::Bilinear, "bilinear"},
                                                                    {Interpolation::Bicubic, "bicubic"},
                                                                    {Interpolation::BSpline3, "bspline3"},
                                                                    {Interpolation::BSpline5, "bspline5"}};
const std::vector<std::pair<SubPixel, const char*>> kSub = {
    {SubPixel::Gauss3, "gauss3"}, {SubPixel::Parabolic, "parabolic"}, {SubPixel::Gauss2D, "gauss2d"}};
const std::vector<std::pair<Unbiased, const char*>> kUnbiased = {
    {Unbiased::Off, "off"},
    {Unbiased::PredictorPasses, "predictor_passes"},
    {Unbiased::AllPasses, "all_passes"}};
const std::vector<std::pair<Replacement, const char*>> kRepl = {
    {Replacement::None, "none"}, {Replacement::Median, "median"}, {Replacement::Inpaint, "inpaint"}};

std::string list_text(const std::vector<int>& v) {
  std::ostringstream os;
  os << "[";
  for (std::size_t i = 0; i < v.size(); ++i) os << (i ? "," : "") << v[i];
  os << "]";
  return os.str();
}

void check_off_or_range(const std::string& name, double value, double lo, double hi) {
  if (value == 0.0) return;
  core::check_range(name, value, lo, hi, true, true, "or 0 to switch it off");
}
}  // namespace

const char* to_string(Interpolation v) { return core::enum_name(v, kInterp); }
Interpolation parse_interpolation(const std::string& t, const std::string& w) {
  return core::parse_enum(t, w, kInterp);
}
const char* to_string(SubPixel v) { return core::enum_name(v, kSub); }
SubPixel parse_subpixel(const std::string& t, const std::string& w) { return core::parse_enum(t, w, kSub); }
const char* to_string(Unbiased v) { return core::enum_name(v, kUnbiased); }
Unbiased parse_unbiased(const std::string& t, const std::string& w) {
  return core::parse_enum(t, w, kUnbiased);
}
const char* to_string(Replacement v) { return core::enum_name(v, kRepl); }
Replacement parse_replacement(const std::string& t, const std::string& w) {
  return core::parse_enum(t, w, kRepl);
}

int PivOptions::step_px(std::size_t pass) const {
  int ws = windows_px.at(pass);
  return std::max(1, static_cast<int>(std::lround(ws * (1.0 - overlap))));
}

void PivOptions::validate() const {
  if (windows_px.empty())
    throw ConfigError("piv.windows_px = [] is invalid: must list at least one window size, e.g. [64,32,16]");
  for (std::size_t i = 0; i < windows_px.size(); ++i) {
    core::check_range("piv.windows_px[" + std::to_string(i) + "]", windows_px[i], 8, 512);
    if (i > 0)
      core::check(windows_px[i] <= windows_px[i - 1], "piv.windows_px", list_text(windows_px),
                  "non-increasing (each pass uses a window no larger than the previous one)");
  }
  core::check_range("piv.overlap", overlap, 0.0, 1.0, true, false);
  core::check_range("piv.final_iterations", final_iterations, 0, 20);
  core::check_range("piv.convergence_px", convergence_px, 0.0, 1.0);
  check_off_or_range("piv.predictor_smoothing", predictor_smoothing, 0.3, 10.0);
  check_off_or_range("piv.final_smoothing", final_smoothing, 0.3, 10.0);
  core::check_range("piv.threads", threads, 0, 1024);
  const auto& p = preprocess;
  core::check_range("piv.preprocess.clahe_clip_limit", p.clahe_clip_limit, 0.0, 1000.0, false, true);
  core::check_range("piv.preprocess.clahe_tile_px", p.clahe_tile_px, 8, 4096);
  check_off_or_range("piv.preprocess.highpass_sigma_px", p.highpass_sigma_px, 0.5, 100.0);
  check_off_or_range("piv.preprocess.intensity_cap_sigma", p.intensity_cap_sigma, 1e-3, 100.0);
  const auto& v = validation;
  core::check_range("piv.validation.median_eps_px", v.median_eps_px, 0.0, 10.0, false, true);
  core::check_range("piv.validation.median_threshold", v.median_threshold, 0.0, 100.0, false, true);
  core::check_range("piv.validation.min_peak_ratio", v.min_peak_ratio, 1.0, 100.0);
  core::check_range("piv.validation.min_correlation", v.min_correlation, 0.0, 1.0, true, false);
  core::check_range("piv.validation.max_displacement_px", v.max_displacement_px, 0.0, 1e6);
  core::check_range("piv.validation.min_window_std", v.min_window_std, 0.0, 1e6);
  const auto& m = mask;
  if (!m.roi_px.empty()) {
    core::check(m.roi_px.size() == 4, "piv.mask.roi_px", list_text(m.roi_px),
                "[x0, y0, x1, y1] (4 integers, px) or [] for the whole image");
    core::check(
        m.roi_px[0] >= 0 && m.roi_px[1] >= 0 && m.roi_px[2] > m.roi_px[0] && m.roi_px[3] > m.roi_px[1],
        "piv.mask.roi_px", list_text(m.roi_px), "[x0, y0, x1, y1] with 0 <= x0 < x1 and 0 <= y0 < y1");
  }
  for (std::size_t i = 0; i < m.polygons.size(); ++i)
    core::check(m.polygons[i].size() >= 3, "piv.mask.polygons[" + std::to_string(i) + "]",
                std::to_string(m.polygons[i].size()) + " vertices",
                "a polygon of at least 3 [x, y] vertices");
  core::check_range("piv.mask.max_masked_fraction", m.max_masked_fraction, 0.0, 1.0);
}

core::Json to_json(const PivOptions& o) {
  core::Json j;
  j["windows_px"] = o.windows_px;
  j["overlap"] = o.overlap;
  j["final_iterations"] = o.final_iterations;
  j["convergence_px"] = o.convergence_px;
  j["deform"] = o.deform;
  j["interpolation"] = to_string(o.interpolation);
  j["subpixel"] = to_string(o.subpixel);
  j["unbiased_correlation"] = to_string(o.unbiased_correlation);
  j["replacement"] = to_string(o.replacement);
  j["predictor_smoothing"] = o.predictor_smoothing;
  j["final_smoothing"] = o.final_smoothing;
  j["threads"] = o.threads;
  auto& p = j["preprocess"];
  p["clahe"] = o.preprocess.clahe;
  p["clahe_clip_limit"] = o.preprocess.clahe_clip_limit;
  p["clahe_tile_px"] = o.preprocess.clahe_tile_px;
  p["highpass_sigma_px"] = o.preprocess.highpass_sigma_px;
  p["intensity_cap_sigma"] = o.preprocess.intensity_cap_sigma;
  auto& v = j["validation"];
  v["median_test"] = o.validation.median_test;
  v["median_eps_px"] = o.validation.median_eps_px;
  v["median_threshold"] = o.validation.median_threshold;
  v["min_peak_ratio"] = o.validation.min_peak_ratio;
  v["min_correlation"] = o.validation.min_correlation;
  v["max_displacement_px"] = o.validation.max_displacement_px;
  v["min_window_std"] = o.validation.min_window_std;
  auto& m = j["mask"];
  m["roi_px"] = o.mask.roi_px;
  m["image"] = o.mask.image;
  m["polygons"] = core::Json::array();
  for (const auto& poly : o.mask.polygons) {
    core::Json pj = core::Json::array();
    for (const auto& pt : poly) pj.push_back({pt[0], pt[1]});
    m["polygons"].push_back(pj);
  }
  m["max_masked_fraction"] = o.mask.max_masked_fraction;
  return j;
}

void from_json(const core::Json& j, PivOptions& o, const std::string& path) {
  if (!j.is_object()) throw ConfigError(path + " must be a JSON object");
  core::JsonReader r(j, path);
  r.get("windows_px", o.windows_px);
  r.get("overlap", o.overlap);
  r.get("final_iterations", o.final_iterations);
  r.get("convergence_px", o.convergence_px);
  r.get("deform", o.deform);
  r.get_enum("interpolation", o.interpolation, parse_interpolation);
  r.get_enum("subpixel", o.subpixel, parse_subpixel);
  r.get_enum("unbiased_correlation", o.unbiased_correlation, parse_unbiased);
  r.get_enum("replacement", o.replacement, parse_replacement);
  r.get("predictor_smoothing", o.predictor_smoothing);
  r.get("final_smoothing", o.final_smoothing);
  r.get("threads", o.threads);
  {
    auto p = r.child("preprocess");
    p.get("clahe", o.preprocess.clahe);
    p.get("clahe_clip_limit", o.preprocess.clahe_clip_limit);
    p.get("clahe_tile_px", o.preprocess.clahe_tile_px);
    p.get("highpass_sigma_px", o.preprocess.highpass_sigma_px);
    p.get("intensity_cap_sigma", o.preprocess.intensity_cap_sigma);
    p.finish();
  }
  {
    auto v = r.child("validation");
    v.get("median_test", o.validation.median_test);
    v.get("median_eps_px", o.validation.median_eps_px);
    v.get("median_threshold", o.validation.median_threshold);
    v.get("min_peak_ratio", o.validation.min_peak_ratio);
    v.get("min_correlation", o.validation.min_correlation);
    v.get("max_displacement_px", o.validation.max_displacement_px);
    v.get("min_window_std", o.validation.min_window_std);
    v.finish();
  }
  {
    auto m = r.child("mask");
    m.get("roi_px", o.mask.roi_px);
    m.get("image", o.mask.image);
    m.get("polygons", o.mask.polygons);
    m.get("max_masked_fraction", o.mask.max_masked_fraction);
    m.finish();
  }
  r.finish();
}

PivOptions options_from_json(const core::Json& j, const std::string& path) {
  PivOptions o;
  from_json(j, o, path);
  o.validate();
  return o;
}

std::vector<std::string> preset_names() { return {"beads"}; }

core::Json preset_json(const std::string& name) {
  if (name == "beads") {
    core::Json j;
    j["windows_px"] = {64, 48, 32};
    j["overlap"] = 0.75;
    j["final_iterations"] = 3;
    j["preprocess"]["clahe"] = true;
    return j;
  }
  throw ConfigError("--preset '" + name + "' is not known: use one of beads");
}

}  // namespace shearlab::piv
