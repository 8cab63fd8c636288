// Pictures people look at: colour maps of scalar fields, quiver plots, line
// overlays, colour bars, legends and x-y line plots, written as PNG.
//
// A Figure maps a data rectangle onto a plot area with margins for axes,
// title and colour bar. y grows downward on screen by default (image axes);
// pass y_up for physical plots. Drawing order is the call order.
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

enum class Colormap { Viridis, Diverging, Gray };

/// Colour at t in [0, 1] (clamped).
Rgb colormap_rgb(Colormap map, double t);

/// Finite min/max of values; symmetric gives [-m, m] with m = max |v|.
/// Returns {0, 1} if no finite value (and widens a zero-width range).
std::pair<double, double> auto_range(const std::vector<double>& values, bool symmetric = false);

class Figure {
 public:
  /// The plot area is plot_width_px wide and, by default (plot_height_px <=
  /// 0), as high as keeps one data unit the same length on both axes (maps,
  /// fields); pass plot_height_px for graphs whose axes have different units.
  Figure(double x0, double x1, double y0, double y1, int plot_width_px = 800, bool y_up = false,
         int plot_height_px = 0);
  ~Figure();
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;

  void title(const std::string& text);
  /// Axis labels; tick labels show coordinate / tick_divisor (e.g. to draw
  /// mm positions in bead diameters).
  void axes(const std::string& xlabel, const std::string& ylabel, double tick_divisor = 1.0);
  /// Grey image under everything; pixel (row, col) sits at data
  /// (col * data_per_px, row * data_per_px). Contrast is stretched.
  void background(const ImageF& image, double data_per_px = 1.0);
  /// Fills each grid cell of a regular grid with the colour of its value;
  /// NaN cells stay transparent.
  void scalar(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<double>& values,
              Colormap map, double vmin, double vmax, double alpha = 1.0);
  /// Fills cells whose label >= 0 with colours[label] (label -1: nothing).
  void regions(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<int>& labels,
               const std::vector<Rgb>& colours, double alpha = 1.0);
  /// Arrows from (x, y) along scale*(u, v); nodes with valid == 0 use
  /// invalid_colour (skipped when valid is null or the colour is omitted).
  void arrows(const VectorField& field, double scale, Rgb colour, Rgb invalid_colour = {255, 0, 0});
  /// Line segments centred on (x, y) with half-extent (dx, dy); NaN skipped.
  void segments(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& dx,
                const std::vector<double>& dy, Rgb colour, int thickness_px = 1);
  /// Polyline in data coordinates (NaN breaks the line).
  void line(const std::vector<double>& x, const std::vector<double>& y, Rgb colour, int thickness_px = 2);
  /// Colour bar at the right with the range and label.
  void colorbar(Colormap map, double vmin, double vmax, const std::string& label);
  /// Legend entries at the top right of the plot area.
  void legend(const std::vector<std::pair<Rgb, std::string>>& entries);
  /// Reference arrow of a given data length with a label, under the plot.
  void scale_arrow(double length_data, double scale, const std::string& label);
  /// Writes the PNG atomically.
  void save_png(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Tiles PNG images into one, row by row, `columns` per row (the last row
/// padded with white), each cell the size of the largest input; written
/// atomically. For grids of panels drawn one Figure each. Throws InputError
/// if an input cannot be read, ConfigError if inputs is empty or columns < 1.
void tile_pngs(const std::vector<std::string>& inputs, int columns, const std::string& output);

}  // namespace shearlab::core
