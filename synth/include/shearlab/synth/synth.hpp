// Synthetic images with a known displacement field.
//
// Two kinds of images, both moving by an exactly known field:
//  - Particles: PIV-like Gaussian spots, each integrated exactly over the
//    pixel area (products of erf differences), as in the anchor set
//    ../shared/data/piv_synthetic (d_p = 3 px, 0.02 particles per pixel).
//  - Beads: shaded spheres of a given pixel diameter in a random dense 2-D
//    packing (non-overlapping discs), with a specular highlight and dark
//    gaps between beads, like a shear-box wall view of glass beads. Each bead
//    moves rigidly by the field evaluated at its centre.
//
// Fields (FieldKind): uniform, linear shear, tanh shear band with dilation,
// solid rotation, sinusoid. displacement() is the exact field in image axes
// (x = column to the right, y = row downward, origin at the centre of the
// top-left pixel), in px per frame increment.
//
// Motion between frames is INCREMENTAL (Eulerian): every particle at x_k in
// frame k is at x_{k+1} = x_k + d(x_k) in frame k+1. So for every consecutive
// pair (k, k+1) the exact displacement of any point of frame k is d(x) — the
// same field for every increment, which is what a PIV pair measures at window
// centres in frame A. The displacement from frame 0 to frame k of the material
// point starting at X is the k-fold composition, given by cumulative_on_grid()
// (equal to k d(X) for uniform and linear shear, not for a band with dilation
// or a rotation). Bead images are piecewise rigid: the pattern inside a bead
// moves by d(bead centre), the continuum field is the truth between beads.
//
// Everything is deterministic for a seed: random numbers come from
// std::mt19937_64 through distributions implemented here (std distributions
// differ between standard libraries).
//
//   synth::SynthOptions opt;            // 512x512 particles, d_p 3 px, 0.02 ppp
//   synth::FieldSpec f;                 // uniform
//   f.u0_px = 0.3; f.v0_px = -0.15;
//   synth::Sequence s = synth::make_sequence(opt, f, 2);
//   // s.frames[0], s.frames[1]: core::ImageF; truth: synth::displacement(f, x, y)
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/core/fields.hpp"

namespace shearlab::synth {

// ---------------------------------------------------------------------------
// Displacement fields
// ---------------------------------------------------------------------------

enum class FieldKind {
  Uniform,      ///< d = (u0, v0)
  LinearShear,  ///< u = u0 + shear_rate (y - y0), v = v0
  TanhBand,     ///< u = u0 + U s(y), v = v0 - dilation s(y), s = (1 - tanh((y - y0)/w)) / 2
  Rotation,     ///< solid rotation by angle_deg about (x0, y0), plus (u0, v0)
  Sinusoid,     ///< d = (u0, v0) + A e_p sin(2 pi (e_k . (x - x0)) / lambda)
};
const char* to_string(FieldKind kind);
/// "uniform", "linear_shear", "tanh_band", "rotation", "sinusoid"; ConfigError otherwise.
FieldKind parse_field_kind(const std::string& text, const std::string& where = "field.kind");

/// A displacement field per frame increment, in px. Every kind adds the
/// uniform part (u0_px, v0_px). Keys in JSON are the field names below.
struct FieldSpec {
  FieldKind kind = FieldKind::Uniform;

  /// Uniform displacement added to every kind (px per frame), any value.
  double u0_px = 0.0;
  double v0_px = 0.0;

  /// Reference point (px, image axes): the band centre row / shear zero row
  /// (y0_px), the rotation centre and sinusoid phase origin (x0_px, y0_px).
  /// In JSON either a number or the string "centre" (the image centre,
  /// ((width-1)/2, (height-1)/2)), resolved by SynthConfig::from_json.
  double x0_px = 255.5;
  double y0_px = 255.5;

  /// linear_shear: du/dy (px per px per frame, i.e. 1/frame); any value.
  double shear_rate = 0.01;

  /// tanh_band: total horizontal offset across the band (px per frame): the
  /// part above the band (small y, top of the image) moves by U_px relative
  /// to the part below. Any value.
  double U_px = 2.0;
  /// tanh_band: half-width w (px, > 0): 76 % of U is taken within y0 +- w
  /// (tanh(1) = 0.76).
  double w_px = 12.0;
  /// tanh_band: dilation, the vertical displacement of the upper part (px per
  /// frame, positive = the upper part rises, i.e. v = -dilation_px s(y) < 0,
  /// the band thickens). Any value.
  double dilation_px = 0.0;

  /// rotation: angle per frame (deg), positive from +x towards +y (clockwise
  /// on screen since y points down). |angle| <= 45.
  double angle_deg = 1.0;

  /// sinusoid: amplitude A (px), wavelength lambda (px, > 0), direction of
  /// the wave vector e_k (deg from +x towards +y; 0: varies along x) and of
  /// the displacement e_p (deg; 0: along x; 90: along y).
  double amplitude_px = 0.5;
  double wavelength_px = 64.0;
  double wave_angle_deg = 0.0;
  double polarisation_deg = 0.0;

  /// Throws one ConfigError naming every invalid key (prefix where, e.g. "field").
  void validate(const std::string& where = "field") const;
  /// A one-line formula with the numbers filled in, for truth.json and logs.
  std::string formula() const;
};

/// The keys of FieldSpec (core/fields.hpp): JSON form, reader, ranges, docs.
const core::Fields<FieldSpec>& field_spec_fields();
/// A copy of j (a field's keys) with x0_px/y0_px "centre" replaced by the
/// image centre ((width-1)/2, (height-1)/2).
core::Json resolve_centre(const core::Json& j, int image_width, int image_height);
core::Json to_json(const FieldSpec& f);
/// Reads keys present in j onto f (others keep their values); unknown keys
/// are errors. x0_px/y0_px may be "centre": then image_width/height set them.
void from_json(const core::Json& j, FieldSpec& f, const std::string& where = "field", int image_width = 512,
               int image_height = 512);

/// The exact displacement (u, v) in px per frame at (x_px, y_px).
std::pair<double, double> displacement(const FieldSpec& field, double x_px, double y_px);

/// d(x, y) on the grid xs x ys (strictly increasing, px): the exact
/// displacement of every point of frame k to frame k+1, for any k.
/// length_unit "px", time_unit "frame", all valid.
core::VectorField truth_on_grid(const FieldSpec& field, const std::vector<double>& xs,
                                const std::vector<double>& ys);

/// Displacement from frame 0 to frame k of the material point that starts at
/// each grid node, for k = 0 .. n_frames-1 (element k), by the same
/// incremental rule the particles follow (x_{k+1} = x_k + d(x_k)).
std::vector<core::VectorField> cumulative_on_grid(const FieldSpec& field, const std::vector<double>& xs,
                                                  const std::vector<double>& ys, int n_frames);

// ---------------------------------------------------------------------------
// Images
// ---------------------------------------------------------------------------

enum class ImageKind {
  Particles,  ///< Gaussian PIV particles integrated over pixels
  Beads,      ///< shaded spheres in a dense 2-D packing
};
const char* to_string(ImageKind kind);
/// "particles", "beads"; ConfigError otherwise.
ImageKind parse_image_kind(const std::string& text, const std::string& where = "image.kind");

/// How the images look. Grey levels are on the 8-bit scale (0-255) whatever
/// the bit depth; 16-bit images are scaled by 257 (65535 / 255).
struct SynthOptions {
  int width_px = 512;   ///< image width, [1, 16384]
  int height_px = 512;  ///< image height, [1, 16384]
  ImageKind kind = ImageKind::Particles;

  // Particles.
  /// e^-2 diameter of the Gaussian spot, d_p = 4 sigma (Raffel et al., PIV,
  /// 2018, eq. 6.5): I(r) = I0 exp(-8 r^2 / d_p^2). px, [0.5, 50].
  double particle_diameter_px = 3.0;
  /// Particles per pixel, [0, 1]. 0.02 is typical PIV seeding.
  double density_ppp = 0.02;
  /// Peak intensity I0 of a spot drawn uniformly in [mean - spread, mean +
  /// spread] (grey levels, 8-bit scale). The defaults give U[180, 255], the
  /// anchor set's range. mean in [0, 1000], spread in [0, mean].
  double intensity_mean = 217.5;
  double intensity_spread = 37.5;
  /// Fraction of particles replaced by new random ones at each frame
  /// increment (out-of-plane loss), [0, 1].
  double out_of_plane_loss = 0.0;

  // Beads.
  /// Mean bead diameter (px), [3, 500]. 14 px: 2 mm beads at 7 px/mm.
  double bead_diameter_px = 14.0;
  /// Relative standard deviation of bead diameters (uniform distribution of
  /// that std), [0, 0.3]. Some spread keeps a dense packing from crystallising.
  double bead_diameter_spread = 0.05;
  /// Area fraction covered by the discs, [0.05, 0.84]. Random sequential
  /// addition saturates at 0.547; denser packings are reached by relaxing
  /// overlaps (see docs/synth.md), up to about random close packing (0.84).
  double packing_fraction = 0.80;
  /// Relative spread of bead brightness (uniform, +- this fraction), [0, 0.5].
  double bead_brightness_spread = 0.1;
  /// Peak brightness of a lit bead (grey levels, 8-bit scale), [0, 255].
  double bead_brightness = 200.0;
  /// Sub-samples per pixel along each axis for bead rendering (antialiasing
  /// so sub-pixel motion shows), [1, 16].
  int supersampling = 4;

  // Both.
  /// Background grey level (between particles, in the gaps between beads).
  /// [0, 255].
  double background = 0.0;
  /// A void above a granular surface (a sand box's free surface): rows above
  /// the surface line y = void_depth_px + tan(void_slope_deg) (x - xc) (xc
  /// the image's centre column) hold void_level grey and noise only. The
  /// surface moves with the material: each frame every column's surface
  /// point moves by the field there, and the moved line is resampled at the
  /// columns (so a sloped line also shifts sideways). Pixels cut by
  /// the line are blended by the covered fraction. px, [0, height]; 0 = none.
  double void_depth_px = 0.0;
  /// Slope of the surface line (deg, + = deeper to the right), [-60, 60].
  double void_slope_deg = 0.0;
  /// Grey level of the void (8-bit scale), [0, 255].
  double void_level = 0.0;
  /// Standard deviation of additive Gaussian noise (grey levels, 8-bit
  /// scale), [0, 100]; independent for each frame.
  double noise_sigma = 0.0;
  /// 8 or 16 bits per pixel in written files and in render_frame()'s scale.
  int bit_depth = 8;
  /// Round to integer grey levels of bit_depth (what the file holds). If
  /// false, render_frame() returns unrounded values (still clipped).
  bool quantize = true;
  /// Seed of every random choice (positions, intensities, loss, noise).
  std::uint64_t seed = 1;

  /// Throws one ConfigError naming every invalid key (prefix where, e.g. "image").
  void validate(const std::string& where = "image") const;
  /// Full scale of render_frame() values: 255 or 65535.
  double full_scale() const { return bit_depth == 16 ? 65535.0 : 255.0; }
};

/// The keys of SynthOptions (core/fields.hpp).
const core::Fields<SynthOptions>& synth_options_fields();
core::Json to_json(const SynthOptions& o);
void from_json(const core::Json& j, SynthOptions& o, const std::string& where = "image");

/// The objects in one frame: particle spots or beads (structure of arrays).
/// x, y: centre (px, image axes); diameter (px); intensity: peak grey level
/// (particles, 8-bit scale) or brightness factor (beads, ~1); born: 1 if the
/// object was (re)placed at this frame (frame 0: all 1).
struct Scene {
  std::vector<double> x, y, diameter, intensity;
  std::vector<std::uint8_t> born;
  /// Objects live in the image plus this margin (px); set by
  /// make_initial_scene, used to re-place particles lost out of plane.
  double margin_px = 0.0;
  /// void_depth_px > 0: the surface's row (px) in every column; empty = no void.
  std::vector<double> surface_y;
  std::size_t size() const { return x.size(); }
};

/// What generation did (numbers, not errors).
struct SynthSummary {
  std::size_t n_objects = 0;      ///< particles or beads placed (extended domain)
  double margin_px = 0.0;         ///< objects are placed this far outside the image
  double packing_fraction = 0.0;  ///< beads: achieved area fraction
  double max_overlap_px = 0.0;    ///< beads: largest overlap after relaxation (frame 0)
  int relaxation_sweeps = 0;      ///< beads: sweeps used
  std::size_t replaced = 0;       ///< particles replaced by out-of-plane loss, all frames
};

/// Places frame 0's objects over the image plus a margin wide enough that
/// (n_frames - 1) increments of the field never uncover the image. Beads are
/// non-overlapping (summary->max_overlap_px, measured after relaxation, is
/// below 1e-5 bead diameters, 0 in practice). Validates options (ConfigError).
Scene make_initial_scene(const SynthOptions& options, const FieldSpec& field, int n_frames,
                         SynthSummary* summary = nullptr);

/// Moves every object by the field at its centre (x += d(x)), then applies
/// out-of-plane loss for particles. frame_index is the index of the NEW
/// frame (seeds the loss stream).
void advance_scene(const SynthOptions& options, const FieldSpec& field, Scene& scene, int frame_index,
                   SynthSummary* summary = nullptr);

/// Renders one frame in the scale of options.bit_depth (0..full_scale()),
/// with noise (stream seeded by options.seed and frame_index), clipped and,
/// if options.quantize, rounded.
core::ImageF render_frame(const SynthOptions& options, const Scene& scene, int frame_index = 0);

struct Sequence {
  std::vector<core::ImageF> frames;  ///< n_frames images
  std::vector<Scene> scenes;         ///< the objects in each frame
  SynthSummary summary;
};

/// Validates, places, moves and renders n_frames >= 1 frames (2: a pair).
/// Throws ConfigError on invalid options.
Sequence make_sequence(const SynthOptions& options, const FieldSpec& field, int n_frames);

// ---------------------------------------------------------------------------
// The `shearlab synth` configuration and its outputs
// ---------------------------------------------------------------------------

enum class ImageFormat { Png, Tif };
const char* to_string(ImageFormat f);
ImageFormat parse_image_format(const std::string& text, const std::string& where = "format");

/// Everything `shearlab synth` reads from JSON:
///   {"image": SynthOptions, "field": FieldSpec, "n_frames": 2, "format": "png",
///    "truth_step_px": 1}
struct SynthConfig {
  SynthOptions image;
  FieldSpec field;
  int n_frames = 2;                       ///< frames to write, [1, 100000]; 2 = a pair
  ImageFormat format = ImageFormat::Png;  ///< png or tif
  /// Spacing of the truth grid in truth.h5 (px, [1, 1024]); nodes at pixel
  /// centres 0, step, 2 step, ... (1: every pixel).
  int truth_step_px = 1;

  /// Throws one ConfigError naming every invalid key ("synth.image.width_px").
  void validate() const;
};

/// The keys of SynthConfig (core/fields.hpp): what `shearlab synth` reads.
const core::Fields<SynthConfig>& synth_config_fields();
core::Json to_json(const SynthConfig& c);
/// Defaults then the keys of j; "centre" reference points become numbers.
SynthConfig synth_config_from_json(const core::Json& j);
/// The defaults as JSON, with x0_px/y0_px = "centre" (what `shearlab config
/// --defaults synth` prints).
core::Json default_synth_config_json();

/// Writes frame_000.<ext> ... frame_<n-1>.<ext>, truth.json and truth.h5
/// (schema shearlab.synth, see docs/hdf5_schema.md) into folder dir. Refuses
/// (OutputError, nothing written) if any of these files exists and !force.
/// config_json is stored as the root attribute config_json.
SynthSummary write_sequence(const SynthConfig& config, const std::string& dir, bool force,
                            bool show_progress = true);

/// Schema name and version of truth.h5.
inline constexpr const char* kSchema = "shearlab.synth";
inline constexpr int kSchemaVersion = 1;

}  // namespace shearlab::synth
