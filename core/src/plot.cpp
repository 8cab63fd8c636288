// Figures drawn by PLplot: the Figure records its layers, lays the page out
// in pixels when saved and replays everything once per output device
// (pngcairo, svgcairo). PLplot keeps global state, so each replay holds one
// lock from the first to the last call.
#include "shearlab/core/plot.hpp"

#include <plstream.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"

namespace shearlab::core {
namespace {

// Viridis control points (matplotlib's, sampled at 9 stops).
const double kViridis[9][3] = {{0.267, 0.005, 0.329}, {0.278, 0.175, 0.483}, {0.230, 0.322, 0.546},
                               {0.173, 0.449, 0.558}, {0.128, 0.567, 0.551}, {0.153, 0.680, 0.510},
                               {0.369, 0.789, 0.383}, {0.678, 0.864, 0.190}, {0.993, 0.906, 0.144}};
// ColorBrewer RdBu reversed (blue for negative), 7 stops.
const double kDiverging[7][3] = {{0.129, 0.400, 0.675}, {0.404, 0.663, 0.812}, {0.820, 0.898, 0.941},
                                 {0.969, 0.969, 0.969}, {0.992, 0.859, 0.780}, {0.937, 0.541, 0.384},
                                 {0.698, 0.094, 0.169}};
// White to dark grey: light enough under translucent colour overlays.
const double kGreys[2][3] = {{1.0, 1.0, 1.0}, {0.35, 0.35, 0.35}};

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

// Text heights (PLplot's character height: the cap height) in pixels.
constexpr double kTickPx = 11.0, kLabelPx = 12.5, kTitlePx = 13.5;
constexpr double kGapPx = 8.0, kTickLenPx = 5.0;
constexpr double kBarWidthPx = 18.0, kSwatchPx = 16.0;
constexpr int kBarLevels = 256;  // colours of a map in PLplot's cmap1
// A legend column is at least this wide, so panels of one grid match.
constexpr double kMinLegendPx = 150.0;

// Width of text of cap height h in DejaVu Sans, slightly generous, for the
// margins (PLplot cannot measure text before drawing it). PLplot escapes
// (#d, #u, ...) take no room; other UTF-8 sequences count as one letter.
double text_width_px(const std::string& s, double h) {
  double w = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const unsigned char c = static_cast<unsigned char>(s[k]);
    if (c == '#' && k + 1 < s.size()) {
      ++k;
      continue;
    }
    if ((c & 0xC0) == 0x80) continue;  // UTF-8 continuation byte
    if (c >= '0' && c <= '9')
      w += 0.88;
    else if (c == ' ' || c == '.' || c == ',' || c == '|' || c == '(' || c == ')' || c == 'i' || c == 'l')
      w += 0.5;
    else if (c == '-' || c == 0xE2)  // hyphen; U+2212 minus starts with 0xE2
      w += c == '-' ? 0.52 : 1.15;
    else if (c >= 'A' && c <= 'Z')
      w += 0.98;
    else
      w += 0.85;
  }
  return w * h;
}

std::string superscript_factor(int exponent) { return "×10#u" + std::to_string(exponent) + "#d"; }

// An axis label with the ticks' common factor appended; a dimensionless
// unit "(1)" becomes the factor itself.
std::string with_factor(const std::string& label, int exponent) {
  if (exponent == 0) return label;
  const std::string one = " (1)";
  if (label.size() > one.size() && label.compare(label.size() - one.size(), one.size(), one) == 0)
    return label.substr(0, label.size() - one.size()) + " (" + superscript_factor(exponent) + ")";
  return label.empty() ? superscript_factor(exponent) : label + "  " + superscript_factor(exponent);
}

// How PLplot's custom label callback prints the values of one axis.
struct TickFormat {
  double divisor = 1.0;  // world value / divisor = shown value
  Ticks ticks;
};

void label_callback(PLINT, PLFLT value, char* label, PLINT length, PLPointer data) {
  const auto& f = *static_cast<const TickFormat*>(data);
  const double shown = value / f.divisor;
  // The label of the nearest tick (PLplot calls back at multiples of step).
  std::size_t best = 0;
  for (std::size_t k = 1; k < f.ticks.values.size(); ++k)
    if (std::abs(f.ticks.values[k] - shown) < std::abs(f.ticks.values[best] - shown)) best = k;
  if (f.ticks.values.empty() || std::abs(f.ticks.values[best] - shown) > 0.01 * f.ticks.step)
    label[0] = '\0';
  else
    std::snprintf(label, static_cast<std::size_t>(length), "%s", f.ticks.labels[best].c_str());
}

double max_label_width(const Ticks& t, double h) {
  double w = 0.0;
  for (const auto& s : t.labels) w = std::max(w, text_width_px(s, h));
  return w;
}

// PLplot reports fatal problems through plexit (which calls exit()) and
// recoverable ones through the abort handler; the handler collects them so
// the save can throw. Both only run under the lock.
std::mutex& plplot_mutex() {
  static std::mutex m;
  return m;
}
std::string& plplot_messages() {
  static std::string s;
  return s;
}
void on_plplot_abort(const char* message) { plplot_messages() += std::string(message) + "; "; }

}  // namespace

Rgb colormap_rgb(Colormap map, double t) {
  switch (map) {
    case Colormap::Viridis:
      return interp(kViridis, t);
    case Colormap::Diverging:
      return interp(kDiverging, t);
    case Colormap::Greys:
      return interp(kGreys, t);
  }
  return {};
}

Rgb invalid_rgb(Colormap map) {
  // Neutral grey is neither in viridis nor in the blue-white-red map; the
  // grey map needs a hue, and ochre is none of the zone colours.
  return map == Colormap::Greys ? Rgb{214, 176, 74} : Rgb{128, 128, 128};
}

Rgb category_rgb(std::size_t k) {
  static const Rgb kTab10[] = {{31, 119, 180},  {255, 127, 14}, {44, 160, 44},   {214, 39, 40},
                               {148, 103, 189}, {140, 86, 75},  {227, 119, 194}, {127, 127, 127},
                               {188, 189, 34},  {23, 190, 207}};
  return kTab10[k % (sizeof kTab10 / sizeof kTab10[0])];
}

std::pair<double, double> padded_range(const std::vector<const std::vector<double>*>& vs, bool from_zero,
                                       double pad_fraction) {
  double lo = from_zero ? 0.0 : std::numeric_limits<double>::infinity(), hi = from_zero ? 0.0 : -lo;
  for (const auto* v : vs)
    for (double x : *v)
      if (std::isfinite(x)) {
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0, 1};
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
    const double half = lo != 0 ? 0.5 * std::abs(lo) : 0.5;
    lo -= half;
    hi += half;
  }
  const double pad = pad_fraction * (hi - lo);
  return {from_zero && lo >= 0 ? 0.0 : lo - pad, hi + pad};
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

ColourScale colour_scale(const std::vector<double>& values, Sign sign) {
  // An all-zero field (a rigid shift's v) gets a unit range, not +-1e-12.
  double m = 0.0;
  for (double v : values)
    if (std::isfinite(v)) m = std::max(m, std::abs(v));
  if (!(m > 0.0)) m = 1.0;
  ColourScale s;
  if (sign == Sign::Signed) {
    s.map = Colormap::Diverging;
    s.vmin = -m;
    s.vmax = m;
  } else {
    s.map = Colormap::Viridis;
    s.vmin = 0.0;
    s.vmax = m;
  }
  return s;
}

Ticks nice_ticks(double lo, double hi, int target) {
  Ticks t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) {
    lo = std::isfinite(lo) ? lo : 0.0;
    hi = lo + 1.0;
  }
  const double m = std::max(std::abs(lo), std::abs(hi));
  if (m < 0.01 || m >= 1e5) t.exponent = 3 * static_cast<int>(std::floor(std::log10(m) / 3.0));
  const double factor = std::pow(10.0, t.exponent);
  const double a = lo / factor, b = hi / factor;
  // Of the steps 1, 2, 5 x 10^k near span / target, the one whose tick count
  // is closest to target (ties: more ticks).
  const double raw = (b - a) / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p, best = INFINITY;
  for (double q : {0.1 * p, p, 10.0 * p})
    for (double f : {1.0, 2.0, 5.0}) {
      const double n = std::floor(b / (f * q) + 1e-9) - std::ceil(a / (f * q) - 1e-9) + 1.0;
      const double miss = std::abs(n - target) - (n > target ? 0.25 : 0.0);
      if (miss < best) {
        best = miss;
        step = f * q;
      }
    }
  t.step = step * factor;
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
  for (double k = std::ceil(a / step - 1e-9); k * step <= b + 1e-9 * step; k += 1.0) {
    const double v = k * step;
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v == 0.0 ? 0.0 : v);
    if (std::string(buf).find_first_not_of("-0.") == std::string::npos)
      std::snprintf(buf, sizeof buf, "%.*f", decimals, 0.0);
    std::string label = buf;
    if (label[0] == '-') label = "−" + label.substr(1);  // a minus sign, not a hyphen
    t.values.push_back(v * factor);
    t.labels.push_back(label);
  }
  return t;
}

// ---------------------------------------------------------------------------

// Pixel geometry of one figure (origin top left of its page).
struct Layout {
  double width = 0, height = 0;    // page
  double left = 0, top = 0;        // plot area origin
  double pw = 0, ph = 0;           // plot area size
  double bar_x = 0, legend_x = 0;  // left edges of the colour bar and legend
};

// What the drawing layers need while replaying.
struct Painter {
  plstream& pls;
  const Layout& layout;
  double x0, x1, y0, y1;
  double px_per_mm;

  double px_per_x() const { return layout.pw / (x1 - x0); }
  double px_per_y() const { return layout.ph / (y1 - y0); }
  double mm(double px) const { return px / px_per_mm; }
  // Colour 15 of cmap0 is the scratch colour every layer sets before use.
  void colour(Rgb c, double alpha = 1.0) {
    pls.scol0a(15, c.r, c.g, c.b, alpha);
    pls.col0(15);
  }
  void pen(double width_px) { pls.width(width_px); }
  // cmap1 = [invalid, map(0) .. map(1)] so one image draws valid and
  // invalid cells without seams between them.
  void colour_table(Colormap map, Rgb invalid, double alpha) {
    PLINT r[kBarLevels + 1], g[kBarLevels + 1], b[kBarLevels + 1];
    PLFLT a[kBarLevels + 1];
    r[0] = invalid.r;
    g[0] = invalid.g;
    b[0] = invalid.b;
    for (int k = 0; k < kBarLevels; ++k) {
      const Rgb c = colormap_rgb(map, k / double(kBarLevels - 1));
      r[k + 1] = c.r;
      g[k + 1] = c.g;
      b[k + 1] = c.b;
    }
    std::fill(a, a + kBarLevels + 1, alpha);
    pls.scmap1a(r, g, b, a, kBarLevels + 1);
  }
  // Draws an image of cmap1 indices (negative: nothing) covering the data
  // rectangle [xa, xb] x [ya, yb]; idx is row-major ny x nx, PLplot wants
  // columns. PLplot's samples are the corners of its cells, each cell
  // coloured by its first corner: one more sample per axis (a copy of the
  // last) gives nx x ny cells.
  void index_image(const std::vector<double>& idx, std::size_t nx, std::size_t ny, double xa, double xb,
                   double ya, double yb, int colours) {
    const std::size_t mx = nx + 1, my = ny + 1;
    std::vector<PLFLT> buf(mx * my);
    std::vector<PLFLT*> cols(mx);
    for (std::size_t i = 0; i < mx; ++i) {
      cols[i] = &buf[i * my];
      for (std::size_t j = 0; j < my; ++j)
        buf[i * my + j] = idx[std::min(j, ny - 1) * nx + std::min(i, nx - 1)];
    }
    // PLplot maps value v to colour round(v / (colours - 1) * (colours - 1)):
    // index k exactly; values below 0 are not drawn.
    pls.imagefr(cols.data(), PLINT(mx), PLINT(my), xa, xb, ya, yb, 0.0, colours - 1.0, 0.0, colours - 1.0,
                nullptr, nullptr);
  }
};

using Layer = std::function<void(Painter&)>;

struct ColourBarSpec {
  ColourScale scale;
  std::string label;
};

struct Figure::Impl {
  double x0, x1, y0, y1;
  bool y_up;
  double pw, ph;
  std::string title;
  bool has_axes = false, grid = false;
  std::string xlabel, ylabel;
  double divisor = 1.0;
  std::vector<Layer> layers;
  std::vector<Colormap> maps_with_invalid;  // maps whose layers had NaN cells
  bool has_bar = false;
  ColourBarSpec bar;
  std::vector<LegendEntry> legend;
  bool has_scale_arrow = false;
  double arrow_px = 0;
  std::string arrow_label;

  // About one tick per 80 px along x, 60 px along y (4 to 8).
  Ticks xticks() const { return nice_ticks(x0 / divisor, x1 / divisor, std::clamp(int(pw / 80), 4, 8)); }
  Ticks yticks() const { return nice_ticks(y0 / divisor, y1 / divisor, std::clamp(int(ph / 60), 4, 8)); }
  Ticks bar_ticks() const {
    return nice_ticks(bar.scale.vmin, bar.scale.vmax, std::clamp(int(ph / 60), 4, 8));
  }
  bool bar_shows_invalid() const {
    return has_bar && std::find(maps_with_invalid.begin(), maps_with_invalid.end(), bar.scale.map) !=
                          maps_with_invalid.end();
  }

  Layout layout() const {
    Layout l;
    l.pw = pw;
    l.ph = ph;
    l.top = title.empty() ? 2 * kGapPx : kTitlePx + 3 * kGapPx;
    double bottom = kGapPx, left = kGapPx;
    if (has_axes) {
      const Ticks yt = yticks();
      left += kLabelPx * 1.6 + kGapPx + max_label_width(yt, kTickPx) + kTickLenPx + kGapPx;
      bottom += kTickLenPx + kGapPx + kTickPx * 1.3 + kGapPx + kLabelPx * 1.5;
    }
    if (has_scale_arrow) bottom += kGapPx + kTickPx * 1.6;
    l.left = left;
    double right = l.left + pw + 2 * kGapPx;
    if (has_bar) {
      l.bar_x = right + kGapPx;
      right = l.bar_x + kBarWidthPx + kTickLenPx + kGapPx * 0.5 + max_label_width(bar_ticks(), kTickPx) +
              kGapPx + kLabelPx * 1.6 + kGapPx;
      if (bar_shows_invalid())
        right = std::max(right, l.bar_x + kSwatchPx + 6 + text_width_px("no data", kTickPx));
    }
    if (!legend.empty()) {
      l.legend_x = right + kGapPx;
      double w = 0;
      for (const auto& e : legend) w = std::max(w, text_width_px(e.text, kTickPx));
      right = l.legend_x + std::max(kMinLegendPx, 3.2 * kTickPx + w + 2 * kGapPx);
    }
    l.width = std::ceil(right);
    double legend_h = legend.empty() ? 0.0 : kGapPx + 2.0 * kTickPx * double(legend.size()) + kGapPx;
    l.height = std::ceil(l.top + std::max(ph, legend_h) + bottom);
    return l;
  }

  void draw(plstream& pls, const Layout& l, double page_w, double page_h) const;
};

void Figure::Impl::draw(plstream& pls, const Layout& l, double page_w, double page_h) const {
  PLFLT sx0, sx1, sy0, sy1;
  pls.gspa(sx0, sx1, sy0, sy1);
  Painter p{pls, l, x0, x1, y0, y1, page_w / (sx1 - sx0)};
  // Normalised subpage coordinates of a pixel rectangle (y down).
  auto viewport = [&](double xa, double ya, double w, double h) {
    pls.vpor(xa / page_w, (xa + w) / page_w, 1.0 - (ya + h) / page_h, 1.0 - ya / page_h);
  };
  auto page_coords = [&] {
    pls.vpor(0, 1, 0, 1);
    pls.wind(0, page_w, page_h, 0);
  };
  auto text_height = [&](double px) { pls.schr(p.mm(px), 1.0); };
  const Rgb black{0, 0, 0};
  pls.smaj(p.mm(kTickLenPx), 1.0);
  pls.smin(p.mm(kTickLenPx * 0.6), 1.0);

  // Data layers, clipped to the plot area.
  viewport(l.left, l.top, l.pw, l.ph);
  pls.wind(x0, x1, y_up ? y0 : y1, y_up ? y1 : y0);
  const Ticks xt = xticks(), yt = yticks();
  if (grid) {
    p.colour({215, 215, 215});
    p.pen(0.8);
    pls.box("g", xt.step * divisor, 0, "g", yt.step * divisor, 0);
  }
  for (const auto& layer : layers) layer(p);

  // Axes: PLplot's box with round ticks (outwards) and our labels.
  TickFormat xf{divisor, xt}, yf{divisor, yt};
  p.colour(black);
  p.pen(1.0);
  text_height(kTickPx);
  pls.wind(x0, x1, y_up ? y0 : y1, y_up ? y1 : y0);
  if (has_axes) {
    // Frame on all sides, outward ticks and labels bottom and left only.
    pls.box("bc", 0, 0, "bc", 0, 0);
    pls.slabelfunc(label_callback, &xf);
    pls.box("binto", xt.step * divisor, 0, "", 0, 0);
    pls.slabelfunc(label_callback, &yf);
    pls.box("", 0, 0, "bintov", yt.step * divisor, 0);
    pls.slabelfunc(nullptr, nullptr);
  } else {
    pls.box("bc", 0, 0, "bc", 0, 0);
  }

  page_coords();
  if (!title.empty()) {
    text_height(kTitlePx);
    pls.ptex(l.left, kGapPx + kTitlePx, 1, 0, 0.0, title.c_str());
  }
  if (has_axes) {
    text_height(kLabelPx);
    const double xl_y = l.top + l.ph + kTickLenPx + kGapPx + kTickPx * 1.3 + kGapPx + kLabelPx * 0.6;
    pls.ptex(l.left + 0.5 * l.pw, xl_y, 1, 0, 0.5, with_factor(xlabel, xt.exponent).c_str());
    // Read bottom to top, left of the widest tick label.
    const double yl_x = l.left - kTickLenPx - kGapPx - max_label_width(yt, kTickPx) - kGapPx - 0.5 * kLabelPx;
    pls.ptex(yl_x, l.top + 0.5 * l.ph, 0, -1, 0.5, with_factor(ylabel, yt.exponent).c_str());
  }
  if (has_scale_arrow) {
    const double ay = l.height - kGapPx - kTickPx * 0.8, ax = l.left;
    p.colour(black);
    p.pen(1.2);
    const double len = std::max(1.0, arrow_px), head = std::min(0.4 * len, 7.0);
    pls.join(ax, ay, ax + len, ay);
    PLFLT hx[3] = {ax + len, ax + len - head, ax + len - head},
          hy[3] = {ay, ay - 0.45 * head, ay + 0.45 * head};
    pls.fill(3, hx, hy);
    text_height(kTickPx);
    pls.ptex(ax + len + kGapPx, ay, 1, 0, 0.0, arrow_label.c_str());
  }

  if (has_bar) {
    const bool swatch = bar_shows_invalid();
    const double bh = swatch ? l.ph - kSwatchPx - 2 * kGapPx : l.ph;
    viewport(l.bar_x, l.top, kBarWidthPx, bh);
    pls.wind(0, 1, bar.scale.vmin, bar.scale.vmax);
    p.colour_table(bar.scale.map, invalid_rgb(bar.scale.map), 1.0);
    std::vector<double> idx(kBarLevels);
    for (int k = 0; k < kBarLevels; ++k) idx[std::size_t(k)] = k + 1;
    p.index_image(idx, 1, kBarLevels, 0, 1, bar.scale.vmin, bar.scale.vmax, kBarLevels + 1);
    const Ticks bt = bar_ticks();
    TickFormat bf{1.0, bt};
    p.colour(black);
    p.pen(1.0);
    text_height(kTickPx);
    pls.box("bc", 0, 0, "bc", 0, 0);
    pls.slabelfunc(label_callback, &bf);
    pls.box("", 0, 0, "cimtvo", bt.step, 0);
    pls.slabelfunc(nullptr, nullptr);
    page_coords();
    text_height(kLabelPx);
    const double lx = l.bar_x + kBarWidthPx + kTickLenPx + kGapPx * 0.5 + max_label_width(bt, kTickPx) +
                      kGapPx + 0.6 * kLabelPx;
    pls.ptex(lx, l.top + 0.5 * bh, 0, -1, 0.5, with_factor(bar.label, bt.exponent).c_str());
    if (swatch) {
      const double sy = l.top + l.ph - kSwatchPx;
      p.colour(invalid_rgb(bar.scale.map));
      PLFLT qx[4] = {l.bar_x, l.bar_x + kSwatchPx, l.bar_x + kSwatchPx, l.bar_x};
      PLFLT qy[4] = {sy, sy, sy + kSwatchPx, sy + kSwatchPx};
      pls.fill(4, qx, qy);
      p.colour(black);
      pls.line(4, qx, qy);
      pls.join(qx[3], qy[3], qx[0], qy[0]);
      text_height(kTickPx);
      pls.ptex(l.bar_x + kSwatchPx + 6, sy + 0.5 * kSwatchPx, 1, 0, 0.0, "no data");
    }
  }

  if (!legend.empty()) {
    // PLplot's legend in a viewport of its own right of everything else.
    const double lw = l.width - l.legend_x - kGapPx;
    viewport(l.legend_x, l.top, lw, l.ph);
    pls.wind(0, 1, 0, 1);
    const PLINT n = PLINT(legend.size());
    std::vector<PLINT> opts(legend.size()), colours(legend.size()), text_colours(legend.size(), 1),
        patterns(legend.size(), 0), styles(legend.size(), 1);
    std::vector<PLFLT> scales(legend.size(), 0.8), widths(legend.size(), 2.5), box_widths(legend.size(), 1.0);
    std::vector<const char*> texts;
    // cmap0 entries 2.. hold the legend colours (15 is the scratch colour).
    for (std::size_t k = 0; k < legend.size(); ++k) {
      const PLINT ci = PLINT(k % 12) + 2;
      const LegendEntry& e = legend[k];
      pls.scol0a(ci, e.colour.r, e.colour.g, e.colour.b, 1.0);
      colours[k] = ci;
      opts[k] = e.kind == LegendKind::Line     ? PL_LEGEND_LINE
                : e.kind == LegendKind::Swatch ? PL_LEGEND_COLOR_BOX
                                               : PL_LEGEND_NONE;
      texts.push_back(e.text.c_str());
    }
    pls.scol0a(1, 0, 0, 0, 1.0);
    text_height(kTickPx);
    PLFLT lwid = 0, lhei = 0;
    pls.legend(&lwid, &lhei, PL_LEGEND_BACKGROUND, PL_POSITION_TOP | PL_POSITION_LEFT | PL_POSITION_INSIDE,
               0.0, 0.0, 2.2 * kTickPx / lw, 0, 1, 1, n, 1, n, opts.data(), 0.8, 1.0, 2.0, 0.0,
               text_colours.data(), texts.data(), colours.data(), patterns.data(), scales.data(),
               box_widths.data(), colours.data(), styles.data(), widths.data(), nullptr, nullptr, nullptr,
               nullptr);
  }
}

namespace {

// A FILE* that collects what PLplot writes into a string: the figure is
// drawn in memory and written to disk in one checked write, so a full disk
// is our one-line error instead of a silent short file (the cairo drivers
// ignore their write errors) or libpng's own message.
struct MemoryFile {
  std::string bytes;
  bool closed = false;
  static ssize_t write(void* cookie, const char* data, std::size_t size) {
    static_cast<MemoryFile*>(cookie)->bytes.append(data, size);
    return static_cast<ssize_t>(size);
  }
  static int close(void* cookie) {
    static_cast<MemoryFile*>(cookie)->closed = true;
    return 0;
  }
};

// One replay of all panels onto a device; the caller holds the lock.
std::string replay(const std::vector<const Figure::Impl*>& panels, int columns, double cell_w, double cell_h,
                   const char* device) {
  MemoryFile mem;
  cookie_io_functions_t io{};
  io.write = &MemoryFile::write;
  io.close = &MemoryFile::close;
  std::FILE* file = fopencookie(&mem, "wb", io);
  if (!file) throw std::bad_alloc();
  const int rows = (int(panels.size()) + columns - 1) / columns;
  plplot_messages().clear();
  plsabort(on_plplot_abort);
  {
    plstream pls;
    pls.sdev(device);
    // A file of our own: PLplot opens none (it would exit() when it cannot).
    pls.sfile(file);
    pls.spage(0, 0, PLINT(cell_w * columns), PLINT(cell_h * rows), 0, 0);
    pls.ssub(columns, rows);
    pls.scolbg(255, 255, 255);
    pls.scol0(1, 0, 0, 0);
    // Images (maps, the background picture) as one raster each: small SVGs,
    // no seams between cells.
    pls.setopt("drvopt", "rasterize_image=1");
    pls.init();
    for (std::size_t k = 0; k < panels.size(); ++k) {
      pls.adv(PLINT(k) + 1);
      panels[k]->draw(pls, panels[k]->layout(), cell_w, cell_h);
    }
  }
  plsabort(nullptr);
  if (!mem.closed) std::fclose(file);  // PLplot closes its output file at the end; in case it did not
  if (!plplot_messages().empty()) throw Error("internal: PLplot: " + plplot_messages());
  if (mem.bytes.empty()) throw Error(std::string("internal: PLplot's ") + device + " driver wrote nothing");
  return std::move(mem.bytes);
}

void save_all(const std::vector<const Figure::Impl*>& panels, int columns, const std::string& png_path) {
  if (png_path.size() < 4 || png_path.compare(png_path.size() - 4, 4, ".png") != 0)
    throw ConfigError("figure path '" + png_path + "' must end in .png");
  double w = 0, h = 0;
  for (const auto* p : panels) {
    const Layout l = p->layout();
    w = std::max(w, l.width);
    h = std::max(h, l.height);
  }
  std::string png_bytes, svg_bytes;
  {
    std::lock_guard<std::mutex> lock(plplot_mutex());
    png_bytes = replay(panels, columns, w, h, "pngcairo");
    svg_bytes = replay(panels, columns, w, h, "svgcairo");
  }
  // Both written before either is published: a failure leaves the pair as it was.
  const std::string svg_path = png_path.substr(0, png_path.size() - 4) + ".svg";
  AtomicPath png(png_path), svg(svg_path);
  write_file_checked(png.temp(), png_bytes);
  write_file_checked(svg.temp(), svg_bytes);
  png.commit();
  svg.commit();
}

}  // namespace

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
  m.ph = std::max(60.0, std::round(m.pw * (y1 - y0) / (x1 - x0)));
  m.ph = std::min(m.ph, 4 * m.pw);
  if (plot_height_px > 0) m.ph = std::max(60, plot_height_px);
}

Figure::~Figure() = default;
Figure::Figure(Figure&&) noexcept = default;
Figure& Figure::operator=(Figure&&) noexcept = default;

void Figure::title(const std::string& text) { impl_->title = text; }

void Figure::axes(const std::string& xlabel, const std::string& ylabel, double tick_divisor, bool grid) {
  impl_->has_axes = true;
  impl_->xlabel = xlabel;
  impl_->ylabel = ylabel;
  impl_->divisor = tick_divisor > 0 ? tick_divisor : 1.0;
  impl_->grid = grid;
}

void Figure::background(const ImageF& image, double data_per_px) {
  if (image.empty()) return;
  // More pixels than the plot area shows only cost time and file size.
  cv::Mat src(image.height, image.width, CV_32F, const_cast<float*>(image.data.data()));
  cv::Mat img;
  const double shrink = std::min(1.0, impl_->pw / ((impl_->x1 - impl_->x0) / data_per_px));
  if (shrink < 1.0)
    cv::resize(src, img, cv::Size(), shrink, shrink, cv::INTER_AREA);
  else
    img = src.clone();
  auto [lo, hi] = auto_range(std::vector<double>(img.begin<float>(), img.end<float>()));
  std::vector<double> idx(img.total());
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c)
      idx[std::size_t(r) * img.cols + c] =
          1.0 + std::round((kBarLevels - 1) * std::clamp((img.at<float>(r, c) - lo) / (hi - lo), 0.0, 1.0));
  const double w = image.width * data_per_px, h = image.height * data_per_px;
  const std::size_t nx = std::size_t(img.cols), ny = std::size_t(img.rows);
  impl_->layers.push_back([idx, nx, ny, w, h, data_per_px](Painter& p) {
    PLINT r[kBarLevels + 1], g[kBarLevels + 1], b[kBarLevels + 1];
    for (int k = 0; k <= kBarLevels; ++k) r[k] = g[k] = b[k] = std::max(0, k - 1);
    p.pls.scmap1(r, g, b, kBarLevels + 1);
    p.index_image(idx, nx, ny, -0.5 * data_per_px, w - 0.5 * data_per_px, -0.5 * data_per_px,
                  h - 0.5 * data_per_px, kBarLevels + 1);
  });
}

namespace {
// Edges of the cells of a regular grid of centres c (half a spacing out).
std::pair<double, double> grid_extent(const std::vector<double>& c) {
  const double h = c.size() > 1 ? (c.back() - c.front()) / double(c.size() - 1) : 1.0;
  return {c.front() - 0.5 * h, c.back() + 0.5 * h};
}
}  // namespace

void Figure::scalar(const std::vector<double>& xs, const std::vector<double>& ys,
                    const std::vector<double>& values, const ColourScale& scale, double alpha) {
  if (values.size() != xs.size() * ys.size() || xs.empty() || ys.empty())
    throw Error("internal: Figure::scalar size mismatch");
  std::vector<double> idx(values.size());
  bool any_invalid = false;
  const double span = scale.vmax - scale.vmin;
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values[k])) {
      idx[k] = 0.0;
      any_invalid = true;
    } else {
      const double t = span > 0 ? (values[k] - scale.vmin) / span : 0.5;
      idx[k] = 1.0 + std::round((kBarLevels - 1) * std::clamp(t, 0.0, 1.0));
    }
  }
  if (any_invalid) impl_->maps_with_invalid.push_back(scale.map);
  const auto [xa, xb] = grid_extent(xs);
  const auto [ya, yb] = grid_extent(ys);
  const std::size_t nx = xs.size(), ny = ys.size();
  impl_->layers.push_back([=](Painter& p) {
    p.colour_table(scale.map, invalid_rgb(scale.map), alpha);
    p.index_image(idx, nx, ny, xa, xb, ya, yb, kBarLevels + 1);
  });
}

void Figure::regions(const std::vector<double>& xs, const std::vector<double>& ys,
                     const std::vector<int>& labels, const std::vector<Rgb>& colours, double alpha) {
  if (labels.size() != xs.size() * ys.size() || xs.empty() || ys.empty())
    throw Error("internal: Figure::regions size mismatch");
  if (colours.empty()) return;
  std::vector<double> idx(labels.size());
  for (std::size_t k = 0; k < labels.size(); ++k)
    idx[k] = labels[k] >= 0 && std::size_t(labels[k]) < colours.size() ? labels[k] : -1.0;
  const auto [xa, xb] = grid_extent(xs);
  const auto [ya, yb] = grid_extent(ys);
  const std::size_t nx = xs.size(), ny = ys.size();
  impl_->layers.push_back([=](Painter& p) {
    // A table of the region colours; PLplot needs two entries at least.
    std::vector<PLINT> r, g, b;
    std::vector<PLFLT> a;
    for (const Rgb& c : colours) {
      r.push_back(c.r);
      g.push_back(c.g);
      b.push_back(c.b);
      a.push_back(alpha);
    }
    if (r.size() < 2) {
      r.push_back(r[0]);
      g.push_back(g[0]);
      b.push_back(b[0]);
      a.push_back(alpha);
    }
    p.pls.scmap1a(r.data(), g.data(), b.data(), a.data(), PLINT(r.size()));
    p.index_image(idx, nx, ny, xa, xb, ya, yb, int(r.size()));
  });
}

void Figure::arrows(const VectorField& f, double scale, Rgb colour, Rgb invalid_colour) {
  struct Arrow {
    double x, y, u, v;
    bool valid;
  };
  std::vector<Arrow> list;
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      if (!std::isfinite(f.u[k]) || !std::isfinite(f.v[k])) continue;
      list.push_back({f.x[j], f.y[i], scale * f.u[k], scale * f.v[k], f.valid.empty() || f.valid[k] != 0});
    }
  impl_->layers.push_back([list, colour, invalid_colour](Painter& p) {
    const double sx = p.px_per_x(), sy = p.px_per_y();
    p.pen(1.0);
    for (int pass = 0; pass < 2; ++pass) {  // invalid ones on top
      p.colour(pass == 0 ? colour : invalid_colour);
      for (const Arrow& a : list) {
        if (a.valid != (pass == 0)) continue;
        // Geometry in pixels, so heads keep their shape at any data scale.
        const double ux = a.u * sx, uy = a.v * sy, len = std::hypot(ux, uy);
        if (len < 1.0) {
          const double r = 1.0;
          PLFLT qx[4] = {a.x - r / sx, a.x + r / sx, a.x + r / sx, a.x - r / sx};
          PLFLT qy[4] = {a.y - r / sy, a.y - r / sy, a.y + r / sy, a.y + r / sy};
          p.pls.fill(4, qx, qy);
          continue;
        }
        const double head = std::min(0.4 * len, 6.0), ex = ux / len, ey = uy / len;
        const double bx = ux - head * ex, by = uy - head * ey;
        p.pls.join(a.x, a.y, a.x + bx / sx, a.y + by / sy);
        PLFLT hx[3] = {a.x + ux / sx, a.x + (bx - 0.4 * head * ey) / sx, a.x + (bx + 0.4 * head * ey) / sx};
        PLFLT hy[3] = {a.y + uy / sy, a.y + (by + 0.4 * head * ex) / sy, a.y + (by - 0.4 * head * ex) / sy};
        p.pls.fill(3, hx, hy);
      }
    }
  });
}

void Figure::segments(const std::vector<double>& x, const std::vector<double>& y,
                      const std::vector<double>& dx, const std::vector<double>& dy, Rgb colour,
                      double width_px) {
  std::vector<double> a = x, b = y, c = dx, d = dy;
  impl_->layers.push_back([a, b, c, d, colour, width_px](Painter& p) {
    p.colour(colour);
    p.pen(width_px);
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (!std::isfinite(c[k]) || !std::isfinite(d[k])) continue;
      p.pls.join(a[k] - c[k], b[k] - d[k], a[k] + c[k], b[k] + d[k]);
    }
  });
}

void Figure::line(const std::vector<double>& x, const std::vector<double>& y, Rgb colour, double width_px) {
  // Runs of finite points, each one polyline (NaN breaks the line).
  std::vector<std::vector<PLFLT>> xs(1), ys(1);
  for (std::size_t k = 0; k < x.size() && k < y.size(); ++k) {
    if (std::isfinite(x[k]) && std::isfinite(y[k])) {
      xs.back().push_back(x[k]);
      ys.back().push_back(y[k]);
    } else if (!xs.back().empty()) {
      xs.emplace_back();
      ys.emplace_back();
    }
  }
  impl_->layers.push_back([xs, ys, colour, width_px](Painter& p) {
    p.colour(colour);
    p.pen(width_px);
    for (std::size_t k = 0; k < xs.size(); ++k)
      if (xs[k].size() >= 2) p.pls.line(PLINT(xs[k].size()), xs[k].data(), ys[k].data());
  });
}

void Figure::band(const std::vector<double>& x, const std::vector<double>& lo, const std::vector<double>& hi,
                  Rgb colour, double alpha) {
  // Each run of finite points is one polygon: along hi, back along lo.
  std::vector<std::vector<PLFLT>> xs(1), ys(1);
  std::vector<std::vector<PLFLT>> los(1);
  const std::size_t n = std::min({x.size(), lo.size(), hi.size()});
  for (std::size_t k = 0; k < n; ++k) {
    if (std::isfinite(x[k]) && std::isfinite(lo[k]) && std::isfinite(hi[k])) {
      xs.back().push_back(x[k]);
      ys.back().push_back(hi[k]);
      los.back().push_back(lo[k]);
    } else if (!xs.back().empty()) {
      xs.emplace_back();
      ys.emplace_back();
      los.emplace_back();
    }
  }
  for (std::size_t r = 0; r < xs.size(); ++r)
    for (std::size_t k = xs[r].size(); k-- > 0;) {
      xs[r].push_back(xs[r][k]);
      ys[r].push_back(los[r][k]);
    }
  impl_->layers.push_back([xs, ys, colour, alpha](Painter& p) {
    p.colour(colour, alpha);
    for (std::size_t r = 0; r < xs.size(); ++r)
      if (xs[r].size() >= 4) p.pls.fill(PLINT(xs[r].size()), xs[r].data(), ys[r].data());
  });
}

void Figure::colorbar(const ColourScale& scale, const std::string& label) {
  impl_->has_bar = true;
  impl_->bar = {scale, label};
}

void Figure::legend(const std::vector<LegendEntry>& entries) { impl_->legend = entries; }

void Figure::scale_arrow(double length_data, double scale, const std::string& label) {
  impl_->has_scale_arrow = true;
  impl_->arrow_px = length_data * scale / (impl_->x1 - impl_->x0) * impl_->pw;
  impl_->arrow_label = label;
}

std::pair<int, int> Figure::size_px() const {
  const Layout l = impl_->layout();
  return {int(l.width), int(l.height)};
}

PixelRect Figure::plot_area_px() const {
  const Layout l = impl_->layout();
  return {int(std::lround(l.left)), int(std::lround(l.top)), int(std::lround(l.pw)), int(std::lround(l.ph))};
}

void Figure::save(const std::string& png_path) const { save_all({impl_.get()}, 1, png_path); }

void save_panels(const std::vector<const Figure*>& panels, int columns, const std::string& png_path) {
  if (panels.empty()) throw ConfigError("save_panels: no panels for '" + png_path + "'");
  if (columns < 1) throw ConfigError("save_panels: columns = " + std::to_string(columns) + " must be >= 1");
  std::vector<const Figure::Impl*> impls;
  for (const Figure* f : panels) impls.push_back(f->impl_.get());
  save_all(impls, std::min(columns, int(panels.size())), png_path);
}

}  // namespace shearlab::core
