// Pictures people look at: colour maps of scalar fields, quiver plots, line
// overlays, colour bars, legends and x-y line plots, drawn by PLplot (cairo
// drivers) and written as PNG and SVG (docs/plots.md).
//
// A Figure records what is drawn and lays it out when saved: the plot area
// gets margins sized for the title, the tick labels, the axis labels, the
// colour bar and the legend, which all sit outside the data. y grows downward
// on screen by default (image axes); pass y_up for physical plots. Drawing
// order is the call order. Ticks are round (1, 2 or 5 x 10^k) with the
// decimals their step needs; very small or large values get a common factor
// (x10^k) in the label instead of exponents on every tick.
//
// Colour maps follow the data's sign: a quantity >= 0 uses a sequential map
// (Viridis) from 0, a signed one a diverging map symmetric about 0
// (colour_scale() picks them). Nodes without a value (NaN) are drawn in a
// colour outside the map (invalid_rgb()), and the colour bar says so.
//
// PLplot is not thread-safe: saving is serialised by a lock, so figures may
// be saved from any thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "shearlab/core/field.hpp"

namespace shearlab::core {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// Viridis: sequential, perceptually uniform, for quantities >= 0.
/// Diverging: blue - white - red, for signed quantities (white at the middle
/// of the range, so the range should be symmetric about 0).
/// Greys: light sequential (white to dark grey), a quiet under-layer for
/// coloured overlays (the shear-zone map).
enum class Colormap { Viridis, Diverging, Greys };

/// Colour at t in [0, 1] (clamped).
Rgb colormap_rgb(Colormap map, double t);

/// Colour of nodes without a value, chosen outside the map: a neutral grey
/// for Viridis and Diverging, ochre for Greys.
Rgb invalid_rgb(Colormap map);

/// Line colours for cases told apart by colour (the sweep's normal stresses,
/// chain lengths): ten distinct hues (matplotlib's "tab10"), repeating
/// after the tenth.
Rgb category_rgb(std::size_t k);

/// Finite min/max of values; symmetric gives [-m, m] with m = max |v|.
/// Returns {0, 1} if no finite value (and widens a zero-width range).
std::pair<double, double> auto_range(const std::vector<double>& values, bool symmetric = false);

/// Axis range over the finite values of several series, padded by
/// pad_fraction of its span on both sides (from_zero: the range includes 0
/// and does not pad below it); a constant is widened by half its size (0.5
/// for 0), no finite value gives {0, 1}. For x-y graphs of several lines.
std::pair<double, double> padded_range(const std::vector<const std::vector<double>*>& series, bool from_zero,
                                       double pad_fraction);

/// What a quantity's sign means for its colours.
enum class Sign {
  NonNegative,  ///< magnitudes, |V|, max shear: sequential map from 0
  Signed,       ///< components, principal strains: diverging map about 0
};

struct ColourScale {
  Colormap map = Colormap::Viridis;
  double vmin = 0.0, vmax = 1.0;
};

/// The map and range for values of a quantity of that sign: NonNegative gives
/// Viridis on [0, finite max], Signed gives Diverging on [-m, m].
ColourScale colour_scale(const std::vector<double>& values, Sign sign);

/// Round tick marks for an axis or colour bar spanning [lo, hi].
struct Ticks {
  double step = 1.0;                ///< 1, 2 or 5 x 10^k, in the axis' units
  std::vector<double> values;       ///< multiples of step inside [lo, hi]
  std::vector<std::string> labels;  ///< values / 10^exponent, fixed decimals
  int exponent = 0;                 ///< common factor 10^exponent (0: none)
};

/// About `target` ticks (4 to 8) over [lo, hi]. The factor 10^exponent (a
/// multiple of 3) is used when max(|lo|, |hi|) < 0.01 or >= 1e5.
Ticks nice_ticks(double lo, double hi, int target = 5);

/// A rectangle in PNG pixels (origin top left).
struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
};

class Figure {
 public:
  /// The plot area is plot_width_px wide and, by default (plot_height_px <=
  /// 0), as high as keeps one data unit the same length on both axes (maps,
  /// fields); pass plot_height_px for graphs whose axes have different units.
  Figure(double x0, double x1, double y0, double y1, int plot_width_px = 800, bool y_up = false,
         int plot_height_px = 0);
  ~Figure();
  Figure(Figure&&) noexcept;
  Figure& operator=(Figure&&) noexcept;
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;

  void title(const std::string& text);
  /// Axis labels (with units, e.g. "x (px)"; PLplot text escapes such as
  /// "#dn#u" for a subscript work); tick labels show coordinate / tick_divisor
  /// (e.g. to draw mm positions in bead diameters). grid draws light lines at
  /// the major ticks.
  void axes(const std::string& xlabel, const std::string& ylabel, double tick_divisor = 1.0,
            bool grid = false);
  /// Grey image under everything; pixel (row, col) sits at data
  /// (col * data_per_px, row * data_per_px). Contrast is stretched.
  void background(const ImageF& image, double data_per_px = 1.0);
  /// Fills each cell of a regular grid with the colour of its value; NaN
  /// cells get invalid_rgb(scale.map).
  void scalar(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<double>& values,
              const ColourScale& scale, double alpha = 1.0);
  /// Fills cells whose label >= 0 with colours[label] (label -1: nothing).
  void regions(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<int>& labels,
               const std::vector<Rgb>& colours, double alpha = 1.0);
  /// Arrows from (x, y) along scale*(u, v); nodes with valid == 0 use
  /// invalid_colour.
  void arrows(const VectorField& field, double scale, Rgb colour, Rgb invalid_colour = {255, 0, 0});
  /// Line segments centred on (x, y) with half-extent (dx, dy); NaN skipped.
  void segments(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& dx,
                const std::vector<double>& dy, Rgb colour, double width_px = 1.0);
  /// Polyline in data coordinates (NaN breaks the line).
  void line(const std::vector<double>& x, const std::vector<double>& y, Rgb colour, double width_px = 2.0);
  /// Filled band between lo(x) and hi(x) (an uncertainty band), translucent
  /// with this opacity; a point with a NaN breaks the band.
  void band(const std::vector<double>& x, const std::vector<double>& lo, const std::vector<double>& hi,
            Rgb colour, double alpha = 0.25);
  /// Colour bar right of the plot with round ticks and the label (with
  /// units) along it; a "no data" swatch under it when a scalar layer of
  /// this map had NaN cells.
  void colorbar(const ColourScale& scale, const std::string& label);
  /// Swatch: a filled box; Line: a line sample; Text: text alone (a heading
  /// such as the symbol the entries below give values of).
  enum class LegendKind { Swatch, Line, Text };
  struct LegendEntry {
    Rgb colour;
    std::string text;
    LegendKind kind = LegendKind::Swatch;
  };
  /// Legend right of the plot area (and of the colour bar), never over data.
  void legend(const std::vector<LegendEntry>& entries);
  /// Reference arrow of a given data length with a label, under the plot.
  void scale_arrow(double length_data, double scale, const std::string& label);

  /// Size of the saved PNG and where the plot area lies in it.
  std::pair<int, int> size_px() const;
  PixelRect plot_area_px() const;

  /// Writes png_path and, beside it, the same name with .svg (vector), each
  /// atomically. png_path must end in .png.
  void save(const std::string& png_path) const;

  struct Impl;  // the recorded figure (plot.cpp)

 private:
  friend void save_panels(const std::vector<const Figure*>&, int, const std::string&);
  std::unique_ptr<Impl> impl_;
};

/// One figure of panels in a grid, row by row, `columns` per row (the last
/// row left blank where short), each cell the size of the largest panel;
/// written like Figure::save (PNG and SVG). Throws ConfigError if panels is
/// empty or columns < 1.
void save_panels(const std::vector<const Figure*>& panels, int columns, const std::string& png_path);

}  // namespace shearlab::core
