// Options, their validation and their JSON form.
#include <cmath>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fields.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {

namespace {

const std::vector<std::pair<ImageKind, const char*>>& image_names() {
  static const std::vector<std::pair<ImageKind, const char*>> names = {{ImageKind::Particles, "particles"},
                                                                       {ImageKind::Beads, "beads"}};
  return names;
}

const std::vector<std::pair<ImageFormat, const char*>>& format_names() {
  static const std::vector<std::pair<ImageFormat, const char*>> names = {{ImageFormat::Png, "png"},
                                                                         {ImageFormat::Tif, "tif"}};
  return names;
}

}  // namespace

const char* to_string(ImageKind kind) { return core::enum_name(kind, image_names()); }
ImageKind parse_image_kind(const std::string& text, const std::string& where) {
  return core::parse_enum(text, where, image_names());
}
const char* to_string(ImageFormat f) { return core::enum_name(f, format_names()); }
ImageFormat parse_image_format(const std::string& text, const std::string& where) {
  if (text == "tiff") return ImageFormat::Tif;  // read, never written
  return core::parse_enum(text, where, format_names());
}

const core::Fields<SynthOptions>& synth_options_fields() {
  static const core::Fields<SynthOptions> table = [] {
    using O = SynthOptions;
    using core::closed;
    core::Fields<O> f;
    f.add("width_px", &O::width_px, "px", "Image width").range(closed(1, 16384));
    f.add("height_px", &O::height_px, "px", "Image height").range(closed(1, 16384));
    f.add_enum("kind", &O::kind, image_names(), "Image kind: PIV particles or shaded beads");
    f.add("particle_diameter_px", &O::particle_diameter_px, "px", "e^-2 diameter of a particle spot")
        .range(closed(0.5, 50));
    f.add("density_ppp", &O::density_ppp, "1/px", "Particles per pixel").range(closed(0, 1));
    f.add("intensity_mean", &O::intensity_mean, "grey levels", "Mean peak intensity of a spot")
        .range(closed(0, 1000));
    f.add("intensity_spread", &O::intensity_spread, "grey levels",
          "Peak intensities are uniform in mean +- spread (spread <= mean)")
        .range(closed(0, 1000));
    f.add("out_of_plane_loss", &O::out_of_plane_loss, "", "Fraction of particles replaced per frame")
        .range(closed(0, 1));
    f.add("bead_diameter_px", &O::bead_diameter_px, "px", "Mean bead diameter").range(closed(3, 500));
    f.add("bead_diameter_spread", &O::bead_diameter_spread, "", "Relative std of bead diameters")
        .range(closed(0, 0.3));
    f.add("packing_fraction", &O::packing_fraction, "", "Area fraction covered by the beads")
        .range(closed(0.05, 0.84).hint("above random close packing (0.84) discs cannot avoid overlapping"));
    f.add("bead_brightness", &O::bead_brightness, "grey levels", "Peak brightness of a lit bead")
        .range(closed(0, 255));
    f.add("bead_brightness_spread", &O::bead_brightness_spread, "", "Relative spread of bead brightness")
        .range(closed(0, 0.5));
    f.add("supersampling", &O::supersampling, "", "Sub-samples per pixel and axis for beads")
        .range(closed(1, 16));
    f.add("background", &O::background, "grey levels", "Background grey level").range(closed(0, 255));
    f.add("void_depth_px", &O::void_depth_px, "px",
          "Depth of a void above a granular surface that moves with the material; 0 = none")
        .range(closed(0, 16384));
    f.add("void_slope_deg", &O::void_slope_deg, "deg",
          "Slope of the void's surface line (+ = deeper to the right)")
        .range(closed(-60, 60));
    f.add("void_level", &O::void_level, "grey levels", "Grey level of the void").range(closed(0, 255));
    f.add("noise_sigma", &O::noise_sigma, "grey levels", "Std of additive Gaussian noise")
        .range(closed(0, 100));
    f.add("bit_depth", &O::bit_depth, "bits", "Bits per pixel of the written files").one_of({8, 16});
    f.add("quantize", &O::quantize, "", "Round to integer grey levels of bit_depth");
    f.add("seed", &O::seed, "", "Seed of every random choice").expect("a non-negative integer");
    f.cross_check([](const O& o, const std::string& path, core::Violations& v) {
      if (o.intensity_spread <= 1000 && std::isfinite(o.intensity_mean))
        v.check_range(path + ".intensity_spread", o.intensity_spread, 0.0, o.intensity_mean, true, true,
                      "the spread cannot exceed the mean (intensities stay >= 0)");
    });
    return f;
  }();
  return table;
}

void SynthOptions::validate(const std::string& where) const { synth_options_fields().validate(*this, where); }

core::Json to_json(const SynthOptions& o) { return synth_options_fields().to_json(o); }

void from_json(const core::Json& j, SynthOptions& o, const std::string& where) {
  synth_options_fields().read(j, o, where);
}

namespace {

// truth.h5 holds the cumulative field for every frame: keep it in memory.
void check_truth_size(const SynthConfig& c, const std::string& path, core::Violations& v) {
  if (c.truth_step_px < 1 || c.n_frames < 1) return;  // reported by the table
  const double nodes = std::ceil(double(c.image.width_px) / c.truth_step_px) *
                       std::ceil(double(c.image.height_px) / c.truth_step_px);
  const double limit = 32.0 * 1024 * 1024;
  if (nodes * c.n_frames <= limit) return;
  const int step = static_cast<int>(
      std::ceil(std::sqrt(double(c.image.width_px) * c.image.height_px * c.n_frames / limit)));
  v.add(path + ".truth_step_px = " + std::to_string(c.truth_step_px) + " with n_frames = " +
        std::to_string(c.n_frames) + " gives " + std::to_string(static_cast<long long>(nodes * c.n_frames)) +
        " cumulative truth values per component, more than 33554432: set " + path + ".truth_step_px to " +
        std::to_string(step + 1) + " or more");
}

}  // namespace

const core::Fields<SynthConfig>& synth_config_fields() {
  static const core::Fields<SynthConfig> table = [] {
    using C = SynthConfig;
    core::Fields<C> f;
    f.group("image", &C::image, synth_options_fields());
    f.group("field", &C::field, field_spec_fields());
    f.add("n_frames", &C::n_frames, "", "Frames to write (2 = a pair)").range(core::closed(1, 100000));
    f.add_enum("format", &C::format, format_names(), "Image file format", {{ImageFormat::Tif, "tiff"}});
    f.add("truth_step_px", &C::truth_step_px, "px", "Spacing of the truth grid in truth.h5")
        .range(core::closed(1, 1024));
    f.cross_check(check_truth_size);
    return f;
  }();
  return table;
}

// Keys are named as --set accepts them and the reader prints them: synth.<key>.
void SynthConfig::validate() const { synth_config_fields().validate(*this, "synth"); }

core::Json to_json(const SynthConfig& c) { return synth_config_fields().to_json(c); }

SynthConfig synth_config_from_json(const core::Json& j) {
  if (!j.is_object()) throw ConfigError("the synth configuration must be a JSON object");
  // Image first: "centre" in the field refers to the image size.
  SynthConfig c;
  if (j.contains("image") && j["image"].is_object()) {
    core::Violations ignored;  // reported by the full read below
    synth_options_fields().read(j["image"], c.image, "synth.image", ignored);
  }
  core::Json resolved = j;
  if (resolved.contains("field") && resolved["field"].is_object())
    resolved["field"] = resolve_centre(resolved["field"], c.image.width_px, c.image.height_px);
  c.field.x0_px = 0.5 * (c.image.width_px - 1);
  c.field.y0_px = 0.5 * (c.image.height_px - 1);
  core::Violations v;
  synth_config_fields().read(resolved, c, "synth", v);
  synth_config_fields().check(c, "synth", v);
  v.throw_if_any("synth");
  return c;
}

core::Json default_synth_config_json() {
  core::Json j = to_json(SynthConfig{});
  j["field"]["x0_px"] = "centre";
  j["field"]["y0_px"] = "centre";
  return j;
}

}  // namespace shearlab::synth
