#include "shearlab/core/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"

namespace shearlab::core {
namespace {

// Viridis control points (matplotlib's, sampled at 9 stops).
const double kViridis[9][3] = {{0.267, 0.005, 0.329}, {0.278, 0.175, 0.483}, {0.230, 0.322, 0.546},
                               {0.173, 0.449, 0.558}, {0.128, 0.567, 0.551}, {0.153, 0.680, 0.510},
                               {0.369, 0.789, 0.383}, {0.678, 0.864, 0.190}, {0.993, 0.906, 0.144}};
// Blue - white - red.
const double kDiverging[5][3] = {
    {0.020, 0.188, 0.380}, {0.400, 0.660, 0.810}, {0.970, 0.970, 0.970}, {0.840, 0.380, 0.300}, {0.400, 0.000, 0.050}};

template <std::size_t N>
Rgb interp(const double (&table)[N][3], double t) {
  t = std::clamp(t, 0.0, 1.0) * (N - 1);
  std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(t), N - 2);
  double f = t - static_cast<double>(k);
  auto c = [&](int ch) {
    return static_cast<std::uint8_t>(std::lround(255.0 * ((1 - f) * table[k][ch] + f * table[k + 1][ch])));
  };
  return {c(0), c(1), c(2)};
}

cv::Scalar bgr(Rgb c) { return cv::Scalar(c.b, c.g, c.r); }

std::string fmt(double v) {
  if (v == 0.0) v = 0.0;  // no "-0" tick labels
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

Rgb colormap_rgb(Colormap map, double t) {
  switch (map) {
    case Colormap::Viridis: return interp(kViridis, t);
    case Colormap::Diverging: return interp(kDiverging, t);
    case Colormap::Gray: {
      auto g = static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(t, 0.0, 1.0)));
      return {g, g, g};
    }
  }
  return {};
}

std::pair<double, double> auto_range(const std::vector<double>& values, bool symmetric) {
  double lo = INFINITY, hi = -INFINITY;
  for (double v : values)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!std::isfinite(lo)) return {0.0, 1.0};
  if (symmetric) {
    double m = std::max(std::abs(lo), std::abs(hi));
    lo = -m;
    hi = m;
  }
  if (hi - lo <= 1e-300) {
    double pad = std::max(1e-12, std::abs(hi) * 0.01);
    lo -= pad;
    hi += pad;
  }
  return {lo, hi};
}

struct Figure::Impl {
  double x0, x1, y0, y1;
  bool y_up;
  int left = 80, right = 130, top = 44, bottom = 70;
  int pw, ph;
  cv::Mat canvas;

  cv::Point2d to_px(double x, double y) const {
    double px = left + (x - x0) / (x1 - x0) * pw;
    double t = (y - y0) / (y1 - y0);
    double py = top + (y_up ? (1.0 - t) : t) * ph;
    return {px, py};
  }
  cv::Rect plot_rect() const { return cv::Rect(left, top, pw, ph); }

  // Cell rectangle of grid node k along one axis: half-way to the neighbours.
  static std::pair<double, double> cell(const std::vector<double>& c, std::size_t k) {
    double lo = k > 0 ? 0.5 * (c[k - 1] + c[k]) : (c.size() > 1 ? c[0] - 0.5 * (c[1] - c[0]) : c[0] - 0.5);
    double hi = k + 1 < c.size() ? 0.5 * (c[k] + c[k + 1])
                                 : (c.size() > 1 ? c[k] + 0.5 * (c[k] - c[k - 1]) : c[0] + 0.5);
    return {lo, hi};
  }

  void fill_cell(const std::vector<double>& xs, const std::vector<double>& ys, std::size_t i, std::size_t j,
                 Rgb colour, double alpha) {
    auto [xa, xb] = cell(xs, j);
    auto [ya, yb] = cell(ys, i);
    cv::Point2d a = to_px(xa, ya), b = to_px(xb, yb);
    int c0 = static_cast<int>(std::floor(std::min(a.x, b.x))), c1 = static_cast<int>(std::ceil(std::max(a.x, b.x)));
    int r0 = static_cast<int>(std::floor(std::min(a.y, b.y))), r1 = static_cast<int>(std::ceil(std::max(a.y, b.y)));
    cv::Rect r = cv::Rect(c0, r0, c1 - c0, r1 - r0) & plot_rect();
    if (r.area() <= 0) return;
    cv::Mat roi = canvas(r);
    if (alpha >= 1.0) {
      roi.setTo(bgr(colour));
    } else {
      cv::Mat solid(roi.size(), roi.type(), bgr(colour));
      cv::addWeighted(solid, alpha, roi, 1.0 - alpha, 0.0, roi);
    }
  }

  void text(const std::string& s, cv::Point p, double scale = 0.5, int thickness = 1) {
    cv::putText(canvas, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), thickness, cv::LINE_AA);
  }
};

Figure::Figure(double x0, double x1, double y0, double y1, int plot_width_px, bool y_up, int plot_height_px)
    : impl_(new Impl) {
  auto& m = *impl_;
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  m.x0 = x0;
  m.x1 = x1;
  m.y0 = y0;
  m.y1 = y1;
  m.y_up = y_up;
  m.pw = std::max(100, plot_width_px);
  m.ph = std::max(60, static_cast<int>(std::lround(m.pw * (y1 - y0) / (x1 - x0))));
  m.ph = std::min(m.ph, 4 * m.pw);
  if (plot_height_px > 0) m.ph = std::max(60, plot_height_px);
  m.canvas = cv::Mat(m.top + m.ph + m.bottom, m.left + m.pw + m.right, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::rectangle(m.canvas, m.plot_rect(), cv::Scalar(235, 235, 235), cv::FILLED);
}

Figure::~Figure() = default;

void Figure::title(const std::string& text) { impl_->text(text, cv::Point(impl_->left, 28), 0.6, 1); }

void Figure::axes(const std::string& xlabel, const std::string& ylabel, double tick_divisor) {
  auto& m = *impl_;
  cv::rectangle(m.canvas, m.plot_rect(), cv::Scalar(0, 0, 0), 1);
  auto nice_step = [](double span) {
    double raw = span / 5.0;
    double p = std::pow(10.0, std::floor(std::log10(raw)));
    for (double f : {1.0, 2.0, 5.0, 10.0})
      if (f * p >= raw) return f * p;
    return 10 * p;
  };
  double d = tick_divisor > 0 ? tick_divisor : 1.0;
  double sx = nice_step((m.x1 - m.x0) / d) * d;
  for (double x = std::ceil(m.x0 / sx) * sx; x <= m.x1 + 1e-9 * sx; x += sx) {
    cv::Point2d p = m.to_px(x, m.y_up ? m.y0 : m.y1);
    cv::line(m.canvas, cv::Point(int(p.x), m.top + m.ph), cv::Point(int(p.x), m.top + m.ph + 5), cv::Scalar(0, 0, 0));
    m.text(fmt(x / d), cv::Point(int(p.x) - 12, m.top + m.ph + 20), 0.4);
  }
  double sy = nice_step((m.y1 - m.y0) / d) * d;
  for (double y = std::ceil(m.y0 / sy) * sy; y <= m.y1 + 1e-9 * sy; y += sy) {
    cv::Point2d p = m.to_px(m.x0, y);
    cv::line(m.canvas, cv::Point(m.left - 5, int(p.y)), cv::Point(m.left, int(p.y)), cv::Scalar(0, 0, 0));
    m.text(fmt(y / d), cv::Point(24, int(p.y) + 4), 0.4);
  }
  m.text(xlabel, cv::Point(m.left + m.pw / 2 - 40, m.top + m.ph + 40), 0.5);
  // The y label is drawn rotated along the left edge, clear of the ticks and the title.
  int baseline = 0;
  cv::Size ts = cv::getTextSize(ylabel, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
  if (ts.width > 0) {
    cv::Mat label(ts.height + baseline + 4, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label, ylabel, cv::Point(2, ts.height + 2), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    int y0 = std::max(0, m.top + m.ph / 2 - rotated.rows / 2);
    int h = std::min(rotated.rows, m.canvas.rows - y0);
    int w = std::min(rotated.cols, 22);
    rotated(cv::Rect(0, 0, w, h)).copyTo(m.canvas(cv::Rect(1, y0, w, h)));
  }
}

void Figure::background(const ImageF& image, double data_per_px) {
  auto& m = *impl_;
  if (image.empty()) return;
  auto [lo, hi] = auto_range(std::vector<double>(image.data.begin(), image.data.end()));
  cv::Mat grey(image.height, image.width, CV_8UC1);
  for (int r = 0; r < image.height; ++r)
    for (int c = 0; c < image.width; ++c)
      grey.at<std::uint8_t>(r, c) =
          cv::saturate_cast<std::uint8_t>(255.0 * (image.at(r, c) - lo) / (hi - lo));
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  // Place the image so pixel centres land on their data coordinates.
  cv::Point2d a = m.to_px(-0.5 * data_per_px, -0.5 * data_per_px);
  cv::Point2d b = m.to_px((image.width - 0.5) * data_per_px, (image.height - 0.5) * data_per_px);
  double sx = (b.x - a.x) / image.width, sy = (b.y - a.y) / image.height;
  cv::Mat warp = (cv::Mat_<double>(2, 3) << sx, 0, a.x + 0.5 * sx - 0.5, 0, sy, a.y + 0.5 * sy - 0.5);
  cv::Mat placed = m.canvas.clone();
  cv::warpAffine(colour, placed, warp, m.canvas.size(), cv::INTER_AREA, cv::BORDER_TRANSPARENT);
  placed(m.plot_rect()).copyTo(m.canvas(m.plot_rect()));
}

void Figure::scalar(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<double>& values,
                    Colormap map, double vmin, double vmax, double alpha) {
  if (values.size() != xs.size() * ys.size()) throw Error("internal: Figure::scalar size mismatch");
  for (std::size_t i = 0; i < ys.size(); ++i)
    for (std::size_t j = 0; j < xs.size(); ++j) {
      double v = values[i * xs.size() + j];
      if (!std::isfinite(v)) continue;
      impl_->fill_cell(xs, ys, i, j, colormap_rgb(map, (v - vmin) / (vmax - vmin)), alpha);
    }
}

void Figure::regions(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<int>& labels,
                     const std::vector<Rgb>& colours, double alpha) {
  if (labels.size() != xs.size() * ys.size()) throw Error("internal: Figure::regions size mismatch");
  for (std::size_t i = 0; i < ys.size(); ++i)
    for (std::size_t j = 0; j < xs.size(); ++j) {
      int l = labels[i * xs.size() + j];
      if (l < 0 || static_cast<std::size_t>(l) >= colours.size()) continue;
      impl_->fill_cell(xs, ys, i, j, colours[static_cast<std::size_t>(l)], alpha);
    }
}

void Figure::arrows(const VectorField& f, double scale, Rgb colour, Rgb invalid_colour) {
  auto& m = *impl_;
  cv::Mat clip = m.canvas(m.plot_rect());
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      std::size_t k = f.index(i, j);
      if (!std::isfinite(f.u[k]) || !std::isfinite(f.v[k])) continue;
      cv::Point2d a = m.to_px(f.x[j], f.y[i]);
      cv::Point2d b = m.to_px(f.x[j] + scale * f.u[k], f.y[i] + scale * f.v[k]);
      a -= cv::Point2d(m.left, m.top);
      b -= cv::Point2d(m.left, m.top);
      Rgb c = f.valid.empty() || f.valid[k] ? colour : invalid_colour;
      double len = cv::norm(b - a);
      if (len < 0.5) {
        cv::circle(clip, a, 1, bgr(c), cv::FILLED, cv::LINE_AA);
        continue;
      }
      cv::arrowedLine(clip, a, b, bgr(c), 1, cv::LINE_AA, 0, std::min(0.4, 4.0 / len));
    }
}

void Figure::segments(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& dx,
                      const std::vector<double>& dy, Rgb colour, int thickness_px) {
  auto& m = *impl_;
  cv::Mat clip = m.canvas(m.plot_rect());
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!std::isfinite(dx[k]) || !std::isfinite(dy[k])) continue;
    cv::Point2d a = m.to_px(x[k] - dx[k], y[k] - dy[k]) - cv::Point2d(m.left, m.top);
    cv::Point2d b = m.to_px(x[k] + dx[k], y[k] + dy[k]) - cv::Point2d(m.left, m.top);
    cv::line(clip, a, b, bgr(colour), thickness_px, cv::LINE_AA);
  }
}

void Figure::line(const std::vector<double>& x, const std::vector<double>& y, Rgb colour, int thickness_px) {
  auto& m = *impl_;
  cv::Mat clip = m.canvas(m.plot_rect());
  for (std::size_t k = 1; k < x.size() && k < y.size(); ++k) {
    if (!std::isfinite(x[k - 1] + y[k - 1] + x[k] + y[k])) continue;
    cv::Point2d a = m.to_px(x[k - 1], y[k - 1]) - cv::Point2d(m.left, m.top);
    cv::Point2d b = m.to_px(x[k], y[k]) - cv::Point2d(m.left, m.top);
    cv::line(clip, a, b, bgr(colour), thickness_px, cv::LINE_AA);
  }
}

void Figure::colorbar(Colormap map, double vmin, double vmax, const std::string& label) {
  auto& m = *impl_;
  int x = m.left + m.pw + 20, w = 18, y0 = m.top, h = m.ph;
  for (int r = 0; r < h; ++r) {
    Rgb c = colormap_rgb(map, 1.0 - static_cast<double>(r) / std::max(1, h - 1));
    cv::line(m.canvas, cv::Point(x, y0 + r), cv::Point(x + w, y0 + r), bgr(c));
  }
  cv::rectangle(m.canvas, cv::Rect(x, y0, w, h), cv::Scalar(0, 0, 0));
  for (int k = 0; k <= 4; ++k) {
    double v = vmax - (vmax - vmin) * k / 4.0;
    int yy = y0 + k * (h - 1) / 4;
    cv::line(m.canvas, cv::Point(x + w, yy), cv::Point(x + w + 4, yy), cv::Scalar(0, 0, 0));
    m.text(fmt(v), cv::Point(x + w + 6, yy + 4), 0.4);
  }
  m.text(label, cv::Point(x - 10, y0 - 8), 0.45);
}

void Figure::legend(const std::vector<std::pair<Rgb, std::string>>& entries) {
  auto& m = *impl_;
  int x = m.left + m.pw - 170, y = m.top + 8;
  cv::rectangle(m.canvas, cv::Rect(x - 6, y - 4, 172, 20 * static_cast<int>(entries.size()) + 6),
                cv::Scalar(255, 255, 255), cv::FILLED);
  for (const auto& [c, s] : entries) {
    cv::rectangle(m.canvas, cv::Rect(x, y, 14, 14), bgr(c), cv::FILLED);
    m.text(s, cv::Point(x + 20, y + 12), 0.42);
    y += 20;
  }
}

void Figure::scale_arrow(double length_data, double scale, const std::string& label) {
  auto& m = *impl_;
  double len_px = length_data * scale / (m.x1 - m.x0) * m.pw;
  cv::Point a(m.left + 10, m.top + m.ph + 58);
  cv::arrowedLine(m.canvas, a, a + cv::Point(static_cast<int>(std::lround(len_px)), 0), cv::Scalar(0, 0, 0), 1,
                  cv::LINE_AA, 0, std::min(0.4, 6.0 / std::max(1.0, len_px)));
  m.text(label, a + cv::Point(static_cast<int>(std::lround(len_px)) + 8, 4), 0.42);
}

void Figure::save_png(const std::string& path) const {
  AtomicPath out(path);
  if (!cv::imwrite(out.temp(), impl_->canvas)) throw OutputError("cannot write PNG '" + path + "'");
  out.commit();
}

void tile_pngs(const std::vector<std::string>& inputs, int columns, const std::string& output) {
  if (inputs.empty()) throw ConfigError("tile_pngs: no input images for '" + output + "'");
  if (columns < 1) throw ConfigError("tile_pngs: columns = " + std::to_string(columns) + " must be >= 1");
  std::vector<cv::Mat> images;
  int w = 0, h = 0;
  for (const auto& p : inputs) {
    cv::Mat m = cv::imread(p, cv::IMREAD_COLOR);
    if (m.empty()) throw InputError("cannot read image '" + p + "'");
    w = std::max(w, m.cols);
    h = std::max(h, m.rows);
    images.push_back(m);
  }
  const int n = static_cast<int>(images.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  cv::Mat canvas(rows * h, cols * w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int k = 0; k < n; ++k) {
    const cv::Mat& m = images[static_cast<std::size_t>(k)];
    m.copyTo(canvas(cv::Rect((k % cols) * w, (k / cols) * h, m.cols, m.rows)));
  }
  AtomicPath out(output);
  if (!cv::imwrite(out.temp(), canvas)) throw OutputError("cannot write PNG '" + output + "'");
  out.commit();
}

}  // namespace shearlab::core
