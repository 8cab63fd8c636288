// Options of the PIV engine: every choice of the algorithm, with its default,
// unit and range. JSON maps onto these structs key by key (unknown keys are
// errors); `shearlab config --defaults piv` prints to_json(PivOptions{}).
//
// The defaults are the "typical PIV seeding" configuration (particles of
// 2-4 px, 0.01-0.05 particles per pixel): windows 64 -> 32 -> 16 px with
// 50 % overlap, symmetric window deformation with quintic B-spline image
// interpolation, two extra iterations at 16 px with a smoothed predictor,
// 3-point Gaussian sub-pixel fit, normalised median test (eps 0.1 px,
// threshold 2) and median replacement. On ../shared/data/piv_synthetic they
// give rms <= 0.01 px on sub-pixel shifts and 0.032 px across the shear band
// (docs/piv.md). preset_json("beads") gives the configuration for bead images.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "shearlab/core/fields.hpp"

namespace shearlab::piv {

/// Image interpolation used to deform the images between passes.
enum class Interpolation {
  Bilinear,  ///< 2x2 taps: fastest, smooths and biases sub-pixel shifts most
  Bicubic,   ///< 4x4 Keys cubic convolution, a = -0.5 (Keys 1981)
  BSpline3,  ///< cubic B-spline on prefiltered coefficients (Unser 1999); exact on cubics
  BSpline5,  ///< quintic B-spline on prefiltered coefficients (6x6 taps): highest order
};
const char* to_string(Interpolation v);
Interpolation parse_interpolation(const std::string& text, const std::string& where);

/// Sub-pixel estimator of the correlation peak.
enum class SubPixel {
  Gauss3,     ///< 3-point Gaussian fit per axis (Willert & Gharib 1991)
  Parabolic,  ///< 3-point parabola per axis
  Gauss2D,    ///< 9-point 2-D Gaussian least-squares fit with cross term (Nobach & Honkanen 2005)
};
const char* to_string(SubPixel v);
SubPixel parse_subpixel(const std::string& text, const std::string& where);

/// Where the unbiased correlation estimator is used (see PivOptions).
enum class Unbiased {
  Off,              ///< never (OpenPIV's behaviour)
  PredictorPasses,  ///< every pass but the last: full-gain predictors, low-noise final pass
  AllPasses,        ///< every pass: best amplitude fidelity, more noise per vector
};
const char* to_string(Unbiased v);
Unbiased parse_unbiased(const std::string& text, const std::string& where);

/// What replaces a rejected vector (it stays valid = 0, replaced = 1).
enum class Replacement {
  None,     ///< leave it NaN
  Median,   ///< median of the valid/replaced vectors among its 8 neighbours, swept until filled
  Inpaint,  ///< median fill, then Laplace relaxation of the filled nodes (smooth holes)
};
const char* to_string(Replacement v);
Replacement parse_replacement(const std::string& text, const std::string& where);

/// Image preprocessing, applied to both images before correlation, in this
/// order: CLAHE, high-pass, intensity capping.
struct PreprocessOptions {
  /// Contrast-limited adaptive histogram equalisation (OpenCV CLAHE on the
  /// image rescaled to 16 bits): evens out uneven illumination.
  bool clahe = false;
  /// CLAHE clip limit (OpenCV's relative histogram clip), (0, 1000].
  double clahe_clip_limit = 2.0;
  /// CLAHE tile size in px, [8, 4096].
  int clahe_tile_px = 64;
  /// High-pass: subtract a Gaussian blur of this sigma (px); removes
  /// background glow. 0 = off, else [0.5, 100].
  double highpass_sigma_px = 0.0;
  /// Intensity capping (Shavit et al. 2007): grey levels above
  /// mean + cap_sigma * std are clipped, so bright spots do not dominate.
  /// 0 = off, else (0, 100].
  double intensity_cap_sigma = 0.0;
};

/// Vector validation after every pass.
struct ValidationOptions {
  /// Normalised median test (Westerweel & Scarano 2005, Exp. Fluids 39:1096):
  /// for each component c of the vector at a node, with the median c_m of
  /// the valid vectors among its 8 neighbours (3x3 excluding the centre) and
  /// the median r_m of their residuals |c_i - c_m|, the vector is rejected if
  /// |c - c_m| / (r_m + eps) > threshold for u OR for v. Nodes with fewer
  /// than 3 valid neighbours are not tested. Up to two more sweeps re-test
  /// the neighbours of the vectors just rejected, so clustered outliers do
  /// not shield each other.
  bool median_test = true;
  /// eps of the test (px): the expected noise level of the measurement, (0, 10].
  double median_eps_px = 0.1;
  /// threshold of the test (dimensionless), (0, 100].
  double median_threshold = 2.0;
  /// Reject a vector whose correlation peak ratio (highest peak / highest
  /// value outside the 5x5 neighbourhood of it) is below this. [1, 100]; 1 = off.
  double min_peak_ratio = 1.05;
  /// Reject a vector whose normalised correlation peak (the zero-normalised
  /// cross-correlation coefficient at the integer peak, in [-1, 1]) is below
  /// this. Independent noise gives about 3/window_px. [0, 1); 0 = off.
  double min_correlation = 0.25;
  /// Reject vectors longer than this (px). 0 = off, else > 0.
  double max_displacement_px = 0.0;
  /// A window whose grey-level standard deviation is below this (grey
  /// levels) is blank or saturated: no vector. [0, 1e6].
  double min_window_std = 0.5;
  /// Reject an output vector whose own uncertainty (PivOptions::uncertainty,
  /// the root sum of squares of sigma_u and sigma_v) exceeds this (px): its
  /// correlation says it is not known to better than that. Applied after the
  /// output pass, so the vector is left empty (NaN, not replaced). Needs
  /// `uncertainty`. On synth particles with a shear of 0.2, which aliases,
  /// 0.3 px rejects 92 % of the vectors off by more than 0.5 px and 3.5 % of
  /// the others; on ordinary images 0-4.5 % (docs/piv.md, "Uncertainty").
  /// 0 = off, else (0, 100].
  double max_uncertainty_px = 0.3;
};

/// Static mask and region of interest. No vector is computed where the
/// mask excludes the window: a node is masked if its centre pixel is masked
/// or more than max_masked_fraction of its window is; masked nodes hold
/// u = v = NaN, valid = 0, replaced = 0. Masked pixels inside a computed
/// window are set to the window's mean so they do not correlate.
struct MaskOptions {
  /// Region analysed, px: [x0, y0, x1, y1] (column/row of the first and one
  /// past the last pixel). Empty = whole image.
  std::vector<int> roi_px;
  /// Mask image (same size as the frames): pixels with value 0 (black) are
  /// excluded, all others analysed. "" = none. A relative path is taken from
  /// the working directory.
  std::string image;
  /// Excluded polygons in px (image axes): [[[x, y], [x, y], ...], ...];
  /// each at least 3 vertices; a pixel is excluded if its centre is inside.
  std::vector<std::vector<std::array<double, 2>>> polygons;
  /// Largest masked fraction of a window that is still computed, [0, 1].
  double max_masked_fraction = 0.5;
  /// A folder of masks, one per frame, for a mask that moves (a free
  /// surface, a moving wall): for frame "frame_007.png" the file
  /// "frame_007.png" in it, or else "frame_007" with .png, .tif, .tiff or
  /// .bmp. Black (0) pixels are excluded, as in `image`. A pair excludes
  /// the union of its two frames' masks, on top of `image` and `polygons`.
  /// "" = none. Every frame analysed needs its mask (InputError otherwise).
  std::string frame_masks_dir;
  /// Automatic mask, made for every pair from its two images and added to
  /// the static one above, so it follows a moving surface. A pixel is
  /// excluded where, over the auto_box_px box around it, in A or in B:
  ///  - the grey-level std is below auto_min_std, or below auto_noise_factor
  ///    times the image's noise (a void, a blank wall: no texture to match);
  ///  - more than auto_saturated_fraction of the box is at the pair's top
  ///    grey level (saturated glare);
  ///  - the mean lies outside auto_mean_range.
  /// Its windows then get no vector (masked), never a replaced one.
  /// docs/piv.md, "Automatic mask".
  bool auto_mask = false;
  /// Side of the box (px, odd, [3, 255]) of the local statistics; about a
  /// particle or bead image or two.
  int auto_box_px = 15;
  /// Textureless below this local std: grey levels of the 8-bit scale. A
  /// pair with values above 255 scales it by (2^b - 1) / 255 with b the
  /// fewest bits that hold its top value (x 16.06 for a 12-bit camera in a
  /// 16-bit file, x 257 for the full 16 bits). [0, 1e4].
  double auto_min_std = 4.0;
  /// Textureless below this many times the noise sigma of the image
  /// (Immerkaer 1996, from the median of the Laplacian-difference response:
  /// robust to texture), [0, 100]; 0 = off.
  double auto_noise_factor = 2.0;
  /// Saturated where more than this fraction of the box is at the pair's
  /// highest grey level, (0, 1]; 1 = off.
  double auto_saturated_fraction = 0.5;
  /// Local means outside [lo, hi] (grey levels of the 8-bit scale, as
  /// auto_min_std) are excluded; [0, 255] = off.
  std::vector<double> auto_mean_range = {0.0, 255.0};
  /// Static regions of a sequence (a folder of frames, not a single pair):
  /// a pixel is excluded from every pair where no pixel of the auto_box_px
  /// box around it changes across auto_static_frames frames spread evenly
  /// over the sequence: its temporal std is below auto_static_factor times
  /// the frames' noise sigma (median over those frames) and below
  /// auto_static_min_std. For what stays put while the material moves: a
  /// textured wall or frame, screws, marks on the glass, a reflection,
  /// particles stuck to the window. Material at rest is static too (the
  /// fixed half of a shear box, whose zero vectors are data): use it where
  /// everything that matters moves over the sequence, or with a ROI. A
  /// sequence whose motion is smaller than a particle image between its
  /// first and last frames can look static. docs/piv.md, "Automatic mask".
  bool auto_static = false;
  /// Frames sampled for auto_static (all when the sequence has fewer),
  /// [3, 1000].
  int auto_static_frames = 16;
  /// auto_static: changing above this many times the noise sigma, (0, 100].
  double auto_static_factor = 3.0;
  /// auto_static: and above this temporal std, grey levels of the 8-bit
  /// scale (scaled by bit depth as auto_min_std), [0, 1e4]: a floor for
  /// noiseless (rendered) frames.
  double auto_static_min_std = 0.5;
};

struct PivOptions {
  /// Interrogation window sizes of the passes, px, non-increasing, each in
  /// [8, 512]. The first window must hold the largest displacement with
  /// margin: |d| < window/2 (circular correlation), better < window/4.
  std::vector<int> windows_px = {64, 32, 16};
  /// Window overlap of every pass, [0, 1): step = round(window * (1 - overlap)) >= 1 px.
  double overlap = 0.5;
  /// Extra passes at the final window size (window deformation iterated
  /// with the latest field as predictor), [0, 20]. Without predictor
  /// smoothing, iterating amplifies the noise of the predictor (Schrijer &
  /// Scarano 2008, Exp. Fluids 45:927): keep predictor_smoothing > 0.
  int final_iterations = 2;
  /// Stop the extra passes early once the rms change of the field between
  /// two passes is below this (px). 0 = always run all, else [0, 1].
  double convergence_px = 0.002;
  /// Deform the images by the previous pass's field (symmetric, each image
  /// by half of it: A(x - d/2), B(x + d/2); Scarano 2002). false = integer
  /// window offset only (no sub-pixel deformation).
  bool deform = true;
  /// Image interpolation of the deformation. Its sub-pixel phase error is
  /// the main bias left after deformation: bspline5 has about a third of
  /// bspline3's (docs/piv.md table), at 1.5x its cost.
  Interpolation interpolation = Interpolation::BSpline5;
  SubPixel subpixel = SubPixel::Gauss3;
  /// Divide the correlation samples around the peak by the fraction of
  /// window pixels that overlap at that integer shift, (1 - |sx|/n)(1 - |sy|/n),
  /// before the sub-pixel fit. Circular FFT correlation wraps the rest around
  /// (uncorrelated), which narrows the peak and pulls the estimate towards
  /// the integer: without it one 16 px pass measures 0.071 for a 0.1 px shift
  /// of DIC speckle (Sample 5), with it 0.099. In the predictor passes this
  /// makes every pass recover the whole residual (fast convergence, full
  /// amplitude of short waves); in the last pass the plain estimator is less
  /// noisy and its gain acts only on the tiny remaining residual, hence the
  /// default "predictor_passes" (which also corrects the last pass when
  /// deform is false). Values: "off", "predictor_passes", "all_passes".
  Unbiased unbiased_correlation = Unbiased::PredictorPasses;
  Replacement replacement = Replacement::Median;
  /// Gaussian smoothing of the predictor between passes, sigma in grid
  /// spacings of that pass (normalised convolution over non-masked nodes):
  /// damps the predictor noise that iterations would otherwise amplify
  /// (Schrijer & Scarano 2008). The residual of the next pass restores the
  /// detail, so the final field is not smoothed by it. 0 = off, else [0.3, 10].
  double predictor_smoothing = 1.0;
  /// In the passes at the final window size, a field that is a plane plus
  /// white noise (the lag-1 autocorrelation of its deviation from the
  /// least-squares plane, on the nodes of non-overlapping windows, below
  /// 0.25) gets that deviation smoothed with 4 x predictor_smoothing and the
  /// plane kept exactly: it has nothing more to resolve, and iterating would
  /// feed its noise back (with the fixed sigma, 2 extra passes raised the rms
  /// error of a noisy shift by 12 %; now they lower it). Fields with structure
  /// keep predictor_smoothing and the resolution of the iterations.
  /// docs/piv.md, "Iterations that converge".
  bool predictor_smoothing_auto = true;
  /// Gaussian smoothing of the final field, sigma in grid spacings; smoothed
  /// vectors keep their valid flag. 0 = off, else [0.3, 10].
  double final_smoothing = 0.0;
  /// Before pass 0, a probe correlates 3 x 3 windows of twice the first
  /// window (circular, so unambiguous up to the first window's size) on the
  /// undeformed images. If its largest clear displacement (peak ratio >= 1.2,
  /// correlation >= 0.1: low, since a shear smears the peak) exceeds a quarter of the first window (the
  /// one-quarter rule, Keane & Adrian 1990), passes with windows of 2, 4, ...
  /// times the first (up to 512 px and the ROI, same overlap) are put in
  /// front until one holds 4x that displacement. Without it a displacement
  /// beyond half the first window aliases into a wrong vector that can pass
  /// validation. false = the configured windows only.
  bool auto_first_window = true;
  /// Per-vector standard uncertainty of u and v (px), by correlation
  /// statistics (Wieneke 2015, Meas. Sci. Technol. 26:074002) on the output
  /// pass's deformed windows: the channels "uncertainty_u_px",
  /// "uncertainty_v_px" and their root sum of squares "uncertainty_px" (NaN
  /// where no vector was measured: rejected, replaced, masked; where a very
  /// broad peak's shape gives no estimate (the vector is kept); everywhere
  /// when deform is false, since the method needs the windows deformed onto
  /// each other). It describes the
  /// vector before final_smoothing. Its cost and its coverage of the actual
  /// error are in docs/piv.md, "Uncertainty". false = not computed.
  bool uncertainty = true;
  /// Rows of the horizontal strips in which the deformed images and their
  /// interpolation coefficients are made, px: a deformed pass then holds
  /// 16 bytes per pixel of a strip (plus its margins) instead of the whole
  /// image, besides the pair itself (8 bytes per pixel). 0 = automatic: the
  /// whole image up to 16 MP, strips of 4 MP (e.g. 500 rows of an 8000 px
  /// wide image) above. Else [64, 1e6]; at least the image height = whole.
  /// Strips give the whole image's field (measured: no difference above
  /// 1e-6 px; the B-spline coefficients are made with a 32-row margin each
  /// side). The output pass deforms its strips once more for the
  /// uncertainty.
  int tile_rows_px = 0;
  /// OpenMP threads, 0 = as many as OpenMP offers, else [1, 1024].
  int threads = 0;

  PreprocessOptions preprocess;
  ValidationOptions validation;
  MaskOptions mask;

  /// Grid step (px) of pass p.
  int step_px(std::size_t pass) const;
  /// Throws one ConfigError naming every invalid key ("piv.overlap = 1 ...").
  void validate() const;
};

/// The keys of PivOptions (core/fields.hpp): JSON form, reader, ranges, docs.
const core::Fields<PivOptions>& piv_fields();

core::Json to_json(const PivOptions& o);
/// Reads the keys present in j onto o (path names the object in messages,
/// e.g. "piv"); unknown keys and wrong types are one ConfigError. Does not
/// call validate().
void from_json(const core::Json& j, PivOptions& o, const std::string& path = "piv");
/// Defaults, then j, then validate(); one ConfigError for all that is wrong.
PivOptions options_from_json(const core::Json& j, const std::string& path = "piv");

/// Names of the presets ("beads").
std::vector<std::string> preset_names();
/// A JSON patch over the defaults for a named preset; ConfigError if unknown.
/// "beads": images of 2 mm beads at 10-20 px diameter, where a window must
/// span several beads: windows 64 -> 48 -> 32 px at 75 % overlap (an 8 px
/// grid, so the predictor follows a shear band), 3 extra iterations at
/// 32 px, CLAHE against the uneven shading of a bead wall. On synthetic
/// 14 px beads: uniform motion 0.009 px rms against the defaults' 0.015,
/// bands as good (docs/piv.md).
core::Json preset_json(const std::string& name);

}  // namespace shearlab::piv
