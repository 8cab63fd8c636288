// PIV: image pairs -> displacement fields.
//
//   auto a = piv::load_image("A.tif"), b = piv::load_image("B.tif");
//   piv::PivOptions opt;                      // defaults: 64 -> 32 -> 16 px
//   piv::Analyzer analyzer(opt, a.width, a.height);   // validates, builds mask
//   piv::PivResult r = analyzer.analyze(a, b);
//   // r.field: window centres in frame A (px, image axes), u, v (px, A -> B),
//   // valid, extra channels "peak_ratio", "correlation", "replaced" and
//   // the uncertainty "uncertainty_u_px", "uncertainty_v_px", "uncertainty_px".
//
// The engine (Scarano 2002 "iterative image deformation", in the symmetric
// form of Wereley & Meinhart 2001):
//  1. pass 0 correlates windows of the undeformed images at the same place;
//  2. every later pass interpolates the previous field to every pixel
//     (bilinear between nodes, linear up to one step beyond the outer
//     nodes, constant further), deforms
//     both images by half of it, A'(x) = A(x - d/2), B'(x) = B(x + d/2),
//     correlates A' and B' windows on its own grid and adds the residual to
//     the predictor at the node;
//  3. every pass validates (blank-window, correlation, peak-ratio and
//     magnitude limits, normalised median test) and replaces rejects.
// Correlation is FFT-based (FFTW, single precision), circular, of
// zero-mean windows normalised by their energies, so the peak is the
// zero-normalised cross-correlation coefficient.
//
// Node positions follow the image axes: x = column, y = row, origin at the
// centre of the top-left pixel; a window of ws px whose first column is c0
// has its centre at x = c0 + (ws - 1) / 2 (OpenPIV writes c0 + ws / 2).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/piv/options.hpp"

namespace shearlab::piv {

/// Reads an image as grey levels in float, keeping the file's scale (8-bit:
/// 0-255, 16-bit: 0-65535). Colour is converted to grey (ITU-R BT.601
/// weights, OpenCV's COLOR_BGR2GRAY). A floating-point image must hold values
/// in [0, 1] (0 black, 1 white) and is read on the 8-bit scale (x 255), so
/// grey-level thresholds keep their meaning; other floats (NaN, < 0, > 1) are
/// refused. TIFF, PNG, BMP, JPEG. Throws InputError if the file is missing or
/// cannot be decoded (unreadable, truncated). format, if given, receives how
/// the file stores its pixels ("8-bit grey", "16-bit RGB", "32-bit float
/// grey"): the frames of one sequence must agree (check_same_format).
core::ImageF load_image(const std::string& path, std::string* format = nullptr);

/// Throws InputError unless the frame at path has the format of the first
/// frame ref_path: one bit depth and type per sequence.
void check_same_format(const std::string& ref_format, const std::string& ref_path, const std::string& format,
                       const std::string& path);

/// Excluded pixels (1 = excluded), built from MaskOptions for one image size.
struct Mask {
  int width = 0, height = 0;
  int roi_x0 = 0, roi_y0 = 0, roi_x1 = 0, roi_y1 = 0;  ///< analysed rectangle [x0, x1) x [y0, y1)
  std::vector<std::uint8_t> excluded;                  ///< empty = nothing excluded in the ROI
  bool any_excluded() const { return !excluded.empty(); }
};

/// Builds the mask; throws InputError if the mask image is missing,
/// unreadable or of another size, ConfigError if the ROI does not fit the
/// image or a polygon has fewer than 3 vertices.
Mask build_mask(const MaskOptions& options, int width, int height);

/// Adds the automatic mask of the pair a, b (MaskOptions::auto_mask and its
/// thresholds) to m inside its ROI, allocating m.excluded if it is empty;
/// returns the number of pixels it excluded (including those already
/// excluded).
std::size_t add_auto_mask(const MaskOptions& options, const core::ImageF& a, const core::ImageF& b, Mask& m);

/// InputError unless frames >= 3, the least mask.auto_static can work with.
void require_static_frames(int frames);

/// The static-region mask of a sequence (MaskOptions::auto_static and its
/// thresholds): 1 where excluded, width x height. frame(i) reads frame i of
/// frames (the batch's checked loader); auto_static_frames of them, evenly
/// spaced from the first to the last, are read once each. InputError with
/// fewer than 3 frames.
std::vector<std::uint8_t> static_mask(const MaskOptions& options, int frames,
                                      const std::function<core::ImageF(int)>& frame, int width, int height);

/// The file of frame_path's own mask in dir (MaskOptions::frame_masks_dir);
/// InputError naming the file to add if there is none.
std::string frame_mask_path(const std::string& dir, const std::string& frame_path);

/// The excluded pixels (1) of frame_path's own mask in MaskOptions::
/// frame_masks_dir (see there for the name), of size width x height.
/// Throws InputError if it is missing, unreadable or of another size.
std::vector<std::uint8_t> load_frame_mask(const std::string& dir, const std::string& frame_path, int width,
                                          int height);

/// Noise sigma of an image (grey levels of its scale) by Immerkaer's
/// Laplacian-difference operator (CVIU 64:300, 1996), with the median of the
/// absolute response instead of its mean so that texture does not count.
double noise_sigma(const core::ImageF& image);

/// The regular grid of one pass: window top-left corners at x0 + k*step.
struct Grid {
  int window = 0, step = 0;
  int nx = 0, ny = 0;
  int x0 = 0, y0 = 0;  ///< first window's top-left pixel
  double cx(int j) const { return x0 + j * step + (window - 1) * 0.5; }
  double cy(int i) const { return y0 + i * step + (window - 1) * 0.5; }
  std::size_t size() const { return static_cast<std::size_t>(nx) * ny; }
};

/// Grid of windows of size `window` with `step` fitting inside the ROI.
Grid make_grid(int window, int step, const Mask& mask);

/// What one pass did.
struct PassReport {
  int window_px = 0;
  int vectors = 0;                   ///< nodes of the pass grid
  int masked = 0;                    ///< not computed because of the mask
  int rejected = 0;                  ///< failed a limit or the median test
  int replaced = 0;                  ///< of the rejected, filled by replacement
  int uncertain = 0;                 ///< output pass: rejected by validation.max_uncertainty_px
  double rms_change_px = 0.0;        ///< rms residual correction of this pass (0 for pass 0)
  int beyond_quarter = 0;            ///< valid vectors longer than a quarter of the window
  double predictor_smoothing = 0.0;  ///< sigma (grid spacings) of the predictor this pass made for the next
  double seconds = 0.0;
};

/// What an analysis did (not errors: rejected vectors are normal).
struct PivSummary {
  std::vector<PassReport> passes;
  int vectors = 0, valid = 0, replaced = 0, masked = 0;
  /// auto_first_window: the largest displacement its probe found (px); the
  /// passes then start with a larger window where passes.front().window_px
  /// exceeds the configured first window.
  double probe_displacement_px = 0.0;
  /// mask.auto_mask: pixels this pair's mask excludes (static and automatic).
  std::size_t auto_masked_px = 0;
  double seconds = 0.0;
  /// "2790 vectors (17 replaced, 0 masked) in 4 passes, 0.021 s".
  std::string brief() const;
};

struct PivResult {
  /// Final pass grid; u, v in px (A -> B); valid; extra: "peak_ratio",
  /// "correlation", "replaced" (1 = filled by replacement) and, with
  /// PivOptions::uncertainty, "uncertainty_u_px", "uncertainty_v_px",
  /// "uncertainty_px".
  core::VectorField field;
  PivSummary summary;
};

/// The engine for one image size and configuration: validates the options
/// and builds the mask once, then analyses any number of pairs. analyze() is
/// const and thread-safe (several pairs may be analysed concurrently).
class Analyzer {
 public:
  /// Throws ConfigError for invalid options, InputError if a window does not
  /// fit the image/ROI or the mask leaves no window to compute.
  Analyzer(const PivOptions& options, int width, int height);
  ~Analyzer();
  Analyzer(Analyzer&&) noexcept;
  Analyzer& operator=(Analyzer&&) noexcept;

  /// Analyses one pair. Throws InputError if a or b has another size than
  /// the analyzer's. parallel=false runs on the calling thread only (used
  /// when pairs are spread over threads).
  /// pair_excluded (width x height, 1 = excluded), if given: pixels this pair
  /// excludes on top of the analyzer's mask (the frames' own masks).
  PivResult analyze(const core::ImageF& a, const core::ImageF& b, bool parallel = true,
                    const std::vector<std::uint8_t>* pair_excluded = nullptr) const;

  /// Grid of the final pass (the output grid).
  const Grid& output_grid() const;
  const PivOptions& options() const;
  const Mask& mask() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-call front door: Analyzer(options, a.width, a.height).analyze(a, b).
PivResult analyze(const core::ImageF& a, const core::ImageF& b, const PivOptions& options);

/// Writes the pair CSV: header x,y,u,v,valid,peak_ratio,correlation,replaced,
/// rows y outer, x inner, px. Atomic.
void write_piv_csv(const std::string& path, const core::VectorField& field);

/// Pictures of one pair into dir: <stem>_quiver.png (arrows over image A),
/// <stem>_magnitude.png, <stem>_u.png, <stem>_v.png and, when the field has
/// it, <stem>_uncertainty.png (colour maps with colour bar and reference
/// arrow), each also as .svg. Rejected-and-replaced
/// vectors are red.
/// Every file write_piv_pngs may write for stem (PNG and SVG of each picture,
/// the uncertainty map included), for the no-overwrite check.
std::vector<std::string> piv_picture_files(const std::string& stem);

void write_piv_pngs(const std::string& dir, const std::string& stem, const core::ImageF& image_a,
                    const core::VectorField& field);

namespace detail {
/// Applies the preprocessing options to an image (exposed for tests).
core::ImageF preprocess(const core::ImageF& image, const PreprocessOptions& options);
/// Deforms `image` by `scale` times the dense field (du, dv), i.e. samples
/// image(x + scale*du(x), y + scale*dv(x)) with the given interpolation
/// (exposed for tests and the benchmark).
core::ImageF warp(const core::ImageF& image, const std::vector<float>& du, const std::vector<float>& dv,
                  float scale, Interpolation interpolation);
}  // namespace detail

}  // namespace shearlab::piv
