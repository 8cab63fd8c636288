// Options, their validation and their JSON form.
#include <cmath>

#include "shearlab/core/error.hpp"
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
  if (text == "tiff") return ImageFormat::Tif;
  return core::parse_enum(text, where, format_names());
}

void SynthOptions::validate(const std::string& where) const {
  const std::string p = where + ".";
  core::check_range(p + "width_px", width_px, 1, 16384);
  core::check_range(p + "height_px", height_px, 1, 16384);
  core::check_range(p + "particle_diameter_px", particle_diameter_px, 0.5, 50.0);
  core::check_range(p + "density_ppp", density_ppp, 0.0, 1.0);
  core::check_range(p + "intensity_mean", intensity_mean, 0.0, 1000.0);
  core::check_range(p + "intensity_spread", intensity_spread, 0.0, intensity_mean, true, true,
                    "the spread cannot exceed the mean (intensities stay >= 0)");
  core::check_range(p + "out_of_plane_loss", out_of_plane_loss, 0.0, 1.0);
  core::check_range(p + "bead_diameter_px", bead_diameter_px, 3.0, 500.0);
  core::check_range(p + "bead_diameter_spread", bead_diameter_spread, 0.0, 0.3);
  core::check_range(p + "packing_fraction", packing_fraction, 0.05, 0.84, true, true,
                    "above random close packing (0.84) discs cannot avoid overlapping");
  core::check_range(p + "bead_brightness_spread", bead_brightness_spread, 0.0, 0.5);
  core::check_range(p + "bead_brightness", bead_brightness, 0.0, 255.0);
  core::check_range(p + "supersampling", supersampling, 1, 16);
  core::check_range(p + "background", background, 0.0, 255.0);
  core::check_range(p + "noise_sigma", noise_sigma, 0.0, 100.0);
  core::check(bit_depth == 8 || bit_depth == 16, p + "bit_depth", bit_depth, "8 or 16");
}

core::Json to_json(const SynthOptions& o) {
  core::Json j;
  j["width_px"] = o.width_px;
  j["height_px"] = o.height_px;
  j["kind"] = to_string(o.kind);
  j["particle_diameter_px"] = o.particle_diameter_px;
  j["density_ppp"] = o.density_ppp;
  j["intensity_mean"] = o.intensity_mean;
  j["intensity_spread"] = o.intensity_spread;
  j["out_of_plane_loss"] = o.out_of_plane_loss;
  j["bead_diameter_px"] = o.bead_diameter_px;
  j["bead_diameter_spread"] = o.bead_diameter_spread;
  j["packing_fraction"] = o.packing_fraction;
  j["bead_brightness"] = o.bead_brightness;
  j["bead_brightness_spread"] = o.bead_brightness_spread;
  j["supersampling"] = o.supersampling;
  j["background"] = o.background;
  j["noise_sigma"] = o.noise_sigma;
  j["bit_depth"] = o.bit_depth;
  j["quantize"] = o.quantize;
  j["seed"] = o.seed;
  return j;
}

void from_json(const core::Json& j, SynthOptions& o, const std::string& where) {
  if (!j.is_object()) throw ConfigError(where + " must be a JSON object, got " + core::to_message(j));
  core::JsonReader r(j, where);
  r.get("width_px", o.width_px);
  r.get("height_px", o.height_px);
  r.get_enum("kind", o.kind,
             [](const std::string& t, const std::string& w) { return parse_image_kind(t, w); });
  r.get("particle_diameter_px", o.particle_diameter_px);
  r.get("density_ppp", o.density_ppp);
  r.get("intensity_mean", o.intensity_mean);
  r.get("intensity_spread", o.intensity_spread);
  r.get("out_of_plane_loss", o.out_of_plane_loss);
  r.get("bead_diameter_px", o.bead_diameter_px);
  r.get("bead_diameter_spread", o.bead_diameter_spread);
  r.get("packing_fraction", o.packing_fraction);
  r.get("bead_brightness", o.bead_brightness);
  r.get("bead_brightness_spread", o.bead_brightness_spread);
  r.get("supersampling", o.supersampling);
  r.get("background", o.background);
  r.get("noise_sigma", o.noise_sigma);
  r.get("bit_depth", o.bit_depth);
  r.get("quantize", o.quantize);
  if (r.has("seed")) {
    // A negative or fractional seed would wrap silently through get<uint64_t>.
    const core::Json& s = j.at("seed");
    if (!s.is_number_integer() ||
        (s.is_number_integer() && !s.is_number_unsigned() && s.get<long long>() < 0))
      throw ConfigError(r.qualified("seed") + " = " + core::to_message(s) +
                        " is invalid: must be a non-negative integer");
  }
  r.get("seed", o.seed);
  r.finish();
}

void SynthConfig::validate() const {
  // Keys are named as --set accepts them and the reader prints them: synth.<key>.
  image.validate("synth.image");
  field.validate("synth.field");
  core::check_range("synth.n_frames", n_frames, 1, 100000);
  core::check_range("synth.truth_step_px", truth_step_px, 1, 1024);
  // truth.h5 holds the cumulative field for every frame: keep it in memory.
  const double nodes =
      std::ceil(double(image.width_px) / truth_step_px) * std::ceil(double(image.height_px) / truth_step_px);
  const double limit = 32.0 * 1024 * 1024;
  if (nodes * n_frames > limit) {
    int step =
        static_cast<int>(std::ceil(std::sqrt(double(image.width_px) * image.height_px * n_frames / limit)));
    throw ConfigError(
        "synth.truth_step_px = " + std::to_string(truth_step_px) + " with n_frames = " +
        std::to_string(n_frames) + " gives " + std::to_string(static_cast<long long>(nodes * n_frames)) +
        " cumulative truth values per component, more than 33554432: set synth.truth_step_px to " +
        std::to_string(step + 1) + " or more");
  }
}

core::Json to_json(const SynthConfig& c) {
  core::Json j;
  j["image"] = to_json(c.image);
  j["field"] = to_json(c.field);
  j["n_frames"] = c.n_frames;
  j["format"] = to_string(c.format);
  j["truth_step_px"] = c.truth_step_px;
  return j;
}

SynthConfig synth_config_from_json(const core::Json& j) {
  if (!j.is_object()) throw ConfigError("the synth configuration must be a JSON object");
  SynthConfig c;
  core::JsonReader r(j, "synth");
  // Image first: "centre" in the field refers to the image size.
  if (r.has("image")) from_json(j.at("image"), c.image, "synth.image");
  core::Json dummy;
  r.get("image", dummy);
  c.field.x0_px = 0.5 * (c.image.width_px - 1);
  c.field.y0_px = 0.5 * (c.image.height_px - 1);
  if (r.has("field")) from_json(j.at("field"), c.field, "synth.field", c.image.width_px, c.image.height_px);
  r.get("field", dummy);
  r.get("n_frames", c.n_frames);
  r.get_enum("format", c.format,
             [](const std::string& t, const std::string& w) { return parse_image_format(t, w); });
  r.get("truth_step_px", c.truth_step_px);
  r.finish();
  c.validate();
  return c;
}

core::Json default_synth_config_json() {
  core::Json j = to_json(SynthConfig{});
  j["field"]["x0_px"] = "centre";
  j["field"]["y0_px"] = "centre";
  return j;
}

}  // namespace shearlab::synth
