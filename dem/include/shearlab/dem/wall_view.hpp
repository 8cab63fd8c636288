// The DEM seen through the lab's camera (docs/dem.md, "Wall view"): the
// beads a direct shear run recorded behind its transparent wall (/wall,
// output.wall_every_strain), rendered as the camera's image sequence, and
// the truth those images carry: the beads' displacement between frames as
// the camera sees it, on a PIV grid, in the PIV file's schema so that
// `shearlab strain` reads it as it reads PIV.
//
//   auto view = dem::read_wall_view("run.h5");
//   dem::RenderOptions o;                        // defaults: the whole wall at 7.5 px/mm
//   auto frame = dem::render_wall_frame(view, 0, o.camera);   // image + what each pixel sees
//   auto truth = dem::wall_truth(view, o);       // PivHeader + one PivPair per frame pair
//   dem::render_wall("run.h5", "frames/", o);    // PNGs, truth.h5, beads.csv
//
// Camera: orthographic, looking through the transparent wall into the box.
// Image column c, row r (pixel centres at integers) map to the wall plane
// as x = x_min + (c + 1/2) / s (y_min wall; mirrored for y_max, seen from
// outside), z = z_min + height - (r + 1/2) / s, s = px_per_mm * 1000 px/m:
// image x is the shear direction, image y points down.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/core/fields.hpp"
#include "shearlab/core/piv_file.hpp"

namespace shearlab::dem {

/// One frame of the wall view: the beads within the recorded layer.
struct WallFrame {
  std::int64_t frame = 0, step = 0;
  double time_s = 0, shear_strain = 0, shear_displacement_m = 0;
  double lower_half_x_m = 0, platen_z_m = 0;
  std::vector<std::int64_t> id;                                          ///< bead index (as in snapshots)
  std::vector<double> position_m, velocity_m_s, angular_velocity_rad_s;  ///< 3 per bead, engine frame
  std::size_t size() const { return id.size(); }
};

/// A run's wall view (/wall of a direct shear run file).
struct WallView {
  std::string path;             ///< the run file
  std::string wall = "y_min";   ///< "y_min" or "y_max"
  double wall_y_m = 0;          ///< plane of the wall's inner face
  double depth_m = 0;           ///< recorded layer: centres within this of the wall
  double frame_interval_s = 0;  ///< time between frames
  double radius_m = 0;          ///< bead radius
  double box_length_m = 0, box_width_m = 0, box_depth_m = 0, gap_m = 0;
  double shear_plane_z_m = 0;  ///< middle of the gap between the halves
  double shear_speed_m_s = 0;  ///< full speed of the lower half
  std::vector<WallFrame> frames;
};

/// Reads /wall of a finished direct shear run. InputError naming the file
/// when it is not one, or when it has no wall view (the message says to set
/// output.wall_every_strain > 0 and run it again).
WallView read_wall_view(const std::string& run_h5);

/// The camera (defaults: the lab's view, the whole wall at ~15 px per bead).
struct CameraOptions {
  /// Image scale, px per mm (> 0): 7.5 gives 15 px per 2 mm bead.
  double px_per_mm = 7.5;
  /// Field of view in the wall plane, m, engine frame: x from x_min_m over
  /// width_m, z from z_min_m over height_m; 0 width = the box length, 0
  /// height = up to the sample's top (the highest platen position).
  double x_min_m = 0, width_m = 0, z_min_m = 0, height_m = 0;
  /// Light, fractions of full scale: ambient and diffuse (Lambert) of the
  /// metal beads, and their specular highlight (Blinn-Phong, exponent
  /// shininess): shiny beads are dark but for a bright spot each.
  double ambient = 0.06, diffuse = 0.3, specular = 0.85, shininess = 30;
  /// Direction towards the light in camera axes (right, up, towards the
  /// camera); normalised. The default lights from the upper left.
  std::array<double, 3> light_direction = {-0.35, 0.45, 1.0};
  /// Brightness spread of the beads, +- this fraction (uniform, per bead,
  /// the same in every frame), [0, 0.5].
  double brightness_spread = 0.1;
  /// Light lost with depth behind the wall: factor exp(-depth_falloff *
  /// depth / d) at a depth of the visible surface, d the bead diameter.
  double depth_falloff = 1.0;
  /// Grey level where no bead is seen (the void, deep gaps), fraction of full scale.
  double background = 0.02;
  /// Reflections off the acrylic: a uniform veiling glare added everywhere,
  /// fraction of full scale (0 = none).
  double reflection = 0.0;
  /// Exposure: multiplies the light before clipping at full scale (> 0).
  double exposure = 1.0;
  /// Sensor read noise, standard deviation as a fraction of full scale.
  double noise = 0.005;
  /// Optics blur, Gaussian standard deviation in px (0 = none).
  double blur_px = 0.5;
  /// Sub-samples per pixel along each axis (antialiasing, so an image
  /// changes smoothly with sub-pixel motion), [1, 8].
  int supersample = 3;
  /// Bits per pixel of the written images: 8 or 16.
  int bit_depth = 8;
  /// Seed of the noise (frame k uses seed + k).
  std::uint64_t seed = 1;
};

enum class TruthKernel { Box, Gaussian };

/// The truth field: the displacement between consecutive frames of what
/// each pixel sees (the bead at that pixel: its centre's displacement, in
/// px, image axes), averaged over a kernel around each grid node.
struct TruthOptions {
  /// Grid: nodes at the centres of window_px windows every step_px, as the
  /// PIV places them (x_j = j step + (window - 1) / 2); the defaults are
  /// the PIV defaults' final pass (16 px windows at 50 % overlap).
  int window_px = 16;
  int step_px = 8;
  /// box: the mean over the window_px x window_px window (what one window
  /// of the final PIV pass holds); gaussian: weights exp(-r^2 / (2
  /// sigma^2)), sigma = window_px / 4, out to 3 sigma.
  TruthKernel kernel = TruthKernel::Box;
  /// A node is valid when beads cover at least this fraction of its kernel
  /// weight (the rest: the void above the sample, deep gaps), (0, 1].
  double min_coverage = 0.5;
};

struct RenderOptions {
  CameraOptions camera;
  TruthOptions truth;
  /// Render every this many recorded frames (>= 1): the frame interval is
  /// then that many recorded intervals.
  int every_frames = 1;
  /// Frames with shear strain in [strain_min, strain_max] only (max 0 = to the end).
  double strain_min = 0, strain_max = 0;
};

/// Keys, units, ranges and docs (core/fields.hpp): `shearlab config
/// --defaults render`, --set render.camera.px_per_mm=10.
const core::Fields<RenderOptions>& render_fields();
core::Json to_json(const RenderOptions& o);
RenderOptions render_options_from_json(const core::Json& j);

/// One rendered frame: the image (grey levels at full scale 2^bit_depth -
/// 1, noise and blur applied) and what each sub-sample sees.
struct RenderedFrame {
  core::ImageF image;
  int supersample = 1;
  /// Per sub-sample (width * supersample columns, row-major): the index
  /// into the frame's beads of the bead seen there, -1 for none.
  std::vector<std::int32_t> bead_at;
};

/// Where the camera looks: the field of view resolved against a wall view
/// (0 width = the box length, 0 height = up to the highest platen position)
/// and the map from the engine frame to image pixels.
struct CameraView {
  double x_min_m = 0, width_m = 0, z_min_m = 0, height_m = 0;
  double px_per_m = 0;
  bool mirrored = false;  ///< the y_max wall: seen from outside, x runs right to left
  int width_px = 0, height_px = 0;
  /// Image column (pixel centres at integers) of engine x, and row of engine z.
  double column(double x_m) const {
    return (mirrored ? x_min_m + width_m - x_m : x_m - x_min_m) * px_per_m - 0.5;
  }
  double row(double z_m) const { return (height_m - (z_m - z_min_m)) * px_per_m - 0.5; }
  /// Engine x of an image column (the inverse of column()).
  double x_of_column(double col_px) const {
    const double a = (col_px + 0.5) / px_per_m;
    return mirrored ? x_min_m + width_m - a : x_min_m + a;
  }
  /// Engine z of an image row.
  double z_of_row(double row_px) const { return z_min_m + height_m - (row_px + 0.5) / px_per_m; }
};
CameraView camera_view(const WallView& view, const CameraOptions& o);

/// Renders frame k of view (InputError if k is out of range). shade = false
/// stops after the visibility (bead_at), leaving the image empty: all the
/// truth needs.
RenderedFrame render_wall_frame(const WallView& view, std::size_t k, const CameraOptions& o,
                                bool shade = true);

/// The frames that o selects (every_frames, strain range), in order.
std::vector<std::size_t> selected_frames(const WallView& view, const RenderOptions& o);

/// The truth between consecutive selected frames, as a PIV file holds it:
/// header (grid, frame names "frame_000000.png"..., calibration mm_per_px,
/// frame_interval_s, shear speed) and one pair per consecutive frames.
/// Channel "coverage": the fraction of the kernel weight covered by beads
/// seen in both frames.
struct WallTruth {
  core::PivHeader header;
  std::vector<core::PivPair> pairs;
  /// Per-bead displacements of each pair: bead id, its centre in frame A
  /// (px), displacement (px), pixels where it is seen.
  struct Bead {
    std::int64_t pair = 0, id = 0;
    double x_px = 0, y_px = 0, u_px = 0, v_px = 0;
    double seen_px = 0;  ///< pixels (sub-samples / supersample^2)
  };
  std::vector<Bead> beads;
};
WallTruth wall_truth(const WallView& view, const RenderOptions& o, bool progress = false);

struct RenderSummary {
  std::size_t frames = 0, pairs = 0;
  int width_px = 0, height_px = 0;
  double seconds = 0;
  std::string truth_h5, beads_csv;
  core::Calibration calibration;  ///< of the frames: give it to `shearlab piv`
};

/// `shearlab dem render`: dir/frame_NNNNNN.png (the selected frames),
/// dir/truth.h5 (schema shearlab.piv, source "dem wall view truth"),
/// dir/truth_beads.csv and dir/render.json (the options). Refuses existing
/// outputs without force; every file is written atomically.
RenderSummary render_wall(const std::string& run_h5, const std::string& dir, const RenderOptions& o,
                          bool force, bool progress);

/// Column names of /wall/frames, in order.
const std::vector<std::string>& wall_frame_columns();

}  // namespace shearlab::dem
