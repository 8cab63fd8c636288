#include "shearlab/piv/options.hpp"

#include <cmath>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fields.hpp"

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

using core::closed;
using core::closed_open;
using core::open_closed;

const core::Fields<PreprocessOptions>& preprocess_fields() {
  static const core::Fields<PreprocessOptions> table = [] {
    using P = PreprocessOptions;
    core::Fields<P> f;
    f.add("clahe", &P::clahe, "", "Contrast-limited adaptive histogram equalisation (uneven illumination)");
    f.add("clahe_clip_limit", &P::clahe_clip_limit, "", "CLAHE clip limit (OpenCV's relative histogram clip)")
        .range(open_closed(0, 1000));
    f.add("clahe_tile_px", &P::clahe_tile_px, "px", "CLAHE tile size").range(closed(8, 4096));
    f.add("highpass_sigma_px", &P::highpass_sigma_px, "px",
          "High-pass: subtract a Gaussian blur of this sigma (background glow); 0 = off")
        .range(closed(0.5, 100).or_off(0));
    f.add("intensity_cap_sigma", &P::intensity_cap_sigma, "",
          "Clip grey levels above mean + this * std (Shavit et al. 2007); 0 = off")
        .range(closed(1e-3, 100).or_off(0));
    return f;
  }();
  return table;
}

const core::Fields<ValidationOptions>& validation_fields() {
  static const core::Fields<ValidationOptions> table = [] {
    using V = ValidationOptions;
    core::Fields<V> f;
    f.add("median_test", &V::median_test, "", "Normalised median test (Westerweel & Scarano 2005)");
    f.add("median_eps_px", &V::median_eps_px, "px", "eps of the median test: the expected noise level")
        .range(open_closed(0, 10));
    f.add("median_threshold", &V::median_threshold, "", "Threshold of the median test")
        .range(open_closed(0, 100));
    f.add("min_peak_ratio", &V::min_peak_ratio, "",
          "Reject vectors whose correlation peak ratio is lower; 1 = off")
        .range(closed(1, 100));
    f.add("min_correlation", &V::min_correlation, "",
          "Reject vectors whose normalised correlation peak is lower; 0 = off")
        .range(closed_open(0, 1));
    f.add("max_displacement_px", &V::max_displacement_px, "px", "Reject longer vectors; 0 = off")
        .range(closed(0, 1e6));
    f.add("max_uncertainty_px", &V::max_uncertainty_px, "px",
          "Reject output vectors whose own uncertainty (rss of sigma_u, sigma_v) is larger; 0 = off")
        .range(open_closed(0, 100).or_off(0));
    f.add("min_window_std", &V::min_window_std, "grey levels",
          "Windows with a lower grey-level std are blank or saturated: no vector")
        .range(closed(0, 1e6));
    return f;
  }();
  return table;
}

const core::Fields<MaskOptions>& mask_fields() {
  static const core::Fields<MaskOptions> table = [] {
    using M = MaskOptions;
    core::Fields<M> f;
    f.add("roi_px", &M::roi_px, "px", "Region analysed [x0, y0, x1, y1] (x1, y1 one past the end); [] = all")
        .sizes({0, 4}, "be [x0, y0, x1, y1] (4 integers, px) or [] for the whole image")
        .range(closed(0, 1e6));
    f.add("image", &M::image, "", "Mask image: black (0) pixels are excluded; \"\" = none");
    f.add("polygons", &M::polygons, "px", "Excluded polygons [[[x, y], ...], ...], each of >= 3 vertices")
        .range(closed(-1e6, 1e6));
    f.add("max_masked_fraction", &M::max_masked_fraction, "",
          "Largest masked fraction of a window that is still computed")
        .range(closed(0, 1));
    f.add("frame_masks_dir", &M::frame_masks_dir, "",
          "Folder of one mask image per frame (same name; black = excluded); a pair excludes both; \"\" = "
          "none");
    f.add("auto_mask", &M::auto_mask, "",
          "Automatic mask per pair: textureless (void, blank wall), saturated or out-of-range regions");
    f.add("auto_box_px", &M::auto_box_px, "px", "Box side of the automatic mask's local statistics (odd)")
        .range(closed(3, 255));
    f.add("auto_min_std", &M::auto_min_std, "grey levels (8-bit scale)",
          "Automatic mask: textureless below this local std")
        .range(closed(0, 1e4));
    f.add("auto_noise_factor", &M::auto_noise_factor, "",
          "Automatic mask: textureless below this many times the image noise sigma; 0 = off")
        .range(closed(0, 100));
    f.add("auto_saturated_fraction", &M::auto_saturated_fraction, "",
          "Automatic mask: saturated where more than this fraction of the box is at the top grey level; 1 = "
          "off")
        .range(open_closed(0, 1));
    f.add("auto_mean_range", &M::auto_mean_range, "grey levels (8-bit scale)",
          "Automatic mask: local means outside [lo, hi] are excluded; [0, 255] = off")
        .sizes({2}, "be [lo, hi] (grey levels of the 8-bit scale)")
        .range(closed(0, 1e4));
    f.add("auto_static", &M::auto_static, "",
          "Sequences: mask what does not change across the frames (static walls, marks, reflections; also "
          "material at rest)");
    f.add("auto_static_frames", &M::auto_static_frames, "",
          "auto_static: frames sampled evenly over the sequence")
        .range(closed(3, 1000));
    f.add("auto_static_factor", &M::auto_static_factor, "",
          "auto_static: a pixel changes above this many times the frames' noise sigma (temporal std)")
        .range(open_closed(0, 100));
    f.add("auto_static_min_std", &M::auto_static_min_std, "grey levels (8-bit scale)",
          "auto_static: and above this temporal std (a floor for noiseless frames)")
        .range(closed(0, 1e4));
    f.cross_check([](const M& m, const std::string& path, core::Violations& v) {
      v.check(m.auto_box_px % 2 == 1, path + ".auto_box_px", std::to_string(m.auto_box_px), "an odd number");
      if (m.auto_mean_range.size() == 2)
        v.check(m.auto_mean_range[0] < m.auto_mean_range[1], path + ".auto_mean_range", "[lo, hi]",
                "lo < hi");
      if (m.roi_px.size() == 4)
        v.check(m.roi_px[2] > m.roi_px[0] && m.roi_px[3] > m.roi_px[1], path + ".roi_px", list_text(m.roi_px),
                "[x0, y0, x1, y1] with 0 <= x0 < x1 and 0 <= y0 < y1");
      for (std::size_t i = 0; i < m.polygons.size(); ++i)
        v.check(m.polygons[i].size() >= 3, path + ".polygons[" + std::to_string(i) + "]",
                std::to_string(m.polygons[i].size()) + " vertices",
                "a polygon of at least 3 [x, y] vertices");
    });
    return f;
  }();
  return table;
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

const core::Fields<PivOptions>& piv_fields() {
  static const core::Fields<PivOptions> table = [] {
    using O = PivOptions;
    core::Fields<O> f;
    f.add("windows_px", &O::windows_px, "px", "Interrogation window sizes of the passes, non-increasing")
        .range(closed(8, 512))
        .min_size(1, "list at least one window size, e.g. [64,32,16]");
    f.add("overlap", &O::overlap, "", "Window overlap of every pass").range(closed_open(0, 1));
    f.add("final_iterations", &O::final_iterations, "", "Extra passes at the final window size")
        .range(closed(0, 20));
    f.add("convergence_px", &O::convergence_px, "px",
          "Stop the extra passes once the rms change is below this; 0 = run all")
        .range(closed(0, 1));
    f.add("deform", &O::deform, "",
          "Deform the images by the previous pass (symmetric); false = integer offset");
    f.add_enum("interpolation", &O::interpolation, kInterp, "Image interpolation of the deformation");
    f.add_enum("subpixel", &O::subpixel, kSub, "Sub-pixel estimator of the correlation peak");
    f.add_enum("unbiased_correlation", &O::unbiased_correlation, kUnbiased,
               "Passes that divide the correlation by the overlapping fraction");
    f.add_enum("replacement", &O::replacement, kRepl, "What replaces a rejected vector");
    f.add("predictor_smoothing", &O::predictor_smoothing, "grid spacings",
          "Gaussian smoothing sigma of the predictor between passes; 0 = off")
        .range(closed(0.3, 10).or_off(0));
    f.add("predictor_smoothing_auto", &O::predictor_smoothing_auto, "",
          "At the final window size, smooth a field that is a plane plus white noise 4x harder about "
          "its plane; false = predictor_smoothing always");
    f.add("final_smoothing", &O::final_smoothing, "grid spacings",
          "Gaussian smoothing sigma of the final field; 0 = off")
        .range(closed(0.3, 10).or_off(0));
    f.add("auto_first_window", &O::auto_first_window, "",
          "Probe the displacement first and put larger windows in front when it exceeds a quarter of the "
          "first window; false = the configured windows only");
    f.add("uncertainty", &O::uncertainty, "",
          "Per-vector standard uncertainty (px) by correlation statistics (Wieneke 2015); false = none");
    f.add("tile_rows_px", &O::tile_rows_px, "px",
          "Rows of the strips in which the deformed images are made (bounded memory for large images); 0 = "
          "automatic: whole image up to 16 MP, 4 MP strips above")
        .range(closed(64, 1000000).or_off(0, "for automatic"));
    f.add("threads", &O::threads, "", "OpenMP threads; 0 = as many as OpenMP offers").range(closed(0, 1024));
    f.group("preprocess", &O::preprocess, preprocess_fields());
    f.group("validation", &O::validation, validation_fields());
    f.group("mask", &O::mask, mask_fields());
    f.cross_check([](const O& o, const std::string& path, core::Violations& v) {
      for (std::size_t i = 1; i < o.windows_px.size(); ++i)
        if (o.windows_px[i] > o.windows_px[i - 1]) {
          v.check(false, path + ".windows_px", list_text(o.windows_px),
                  "non-increasing (each pass uses a window no larger than the previous one)");
          break;
        }
    });
    return f;
  }();
  return table;
}

void PivOptions::validate() const { piv_fields().validate(*this, "piv"); }

core::Json to_json(const PivOptions& o) { return piv_fields().to_json(o); }

void from_json(const core::Json& j, PivOptions& o, const std::string& path) { piv_fields().read(j, o, path); }

PivOptions options_from_json(const core::Json& j, const std::string& path) {
  return piv_fields().load(j, path);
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
