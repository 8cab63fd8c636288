// CSV and PNG outputs of one pair.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/plot.hpp"
#include "shearlab/piv/piv.hpp"

namespace shearlab::piv {

void write_piv_csv(const std::string& path, const core::VectorField& f) {
  core::CsvTable t;
  t.header = {"x", "y", "u", "v", "valid", "peak_ratio", "correlation", "replaced"};
  // The uncertainty columns come when the analysis made them.
  const char* kUnc[] = {"uncertainty_u_px", "uncertainty_v_px", "uncertainty_px"};
  const bool unc = f.extra.count(kUnc[0]) > 0;
  if (unc) t.header.insert(t.header.end(), std::begin(kUnc), std::end(kUnc));
  t.columns.assign(t.header.size(), {});
  const std::size_t n = f.size();
  for (auto& c : t.columns) c.reserve(n);
  auto extra = [&](const char* name, std::size_t k) {
    auto it = f.extra.find(name);
    return it == f.extra.end() ? 0.0 : it->second[k];
  };
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      t.columns[0].push_back(f.x[j]);
      t.columns[1].push_back(f.y[i]);
      t.columns[2].push_back(f.u[k]);
      t.columns[3].push_back(f.v[k]);
      t.columns[4].push_back(f.valid[k]);
      t.columns[5].push_back(extra("peak_ratio", k));
      t.columns[6].push_back(extra("correlation", k));
      t.columns[7].push_back(extra("replaced", k));
      if (unc)
        for (int c = 0; c < 3; ++c) {
          auto it = f.extra.find(kUnc[c]);
          t.columns[8 + c].push_back(it == f.extra.end() ? NAN : it->second[k]);
        }
    }
  core::write_csv(path, t);
}

namespace {
// The pictures' names after the stem: the quiver, then the maps in the order
// write_piv_pngs draws them.
constexpr const char* kPictures[] = {"quiver", "magnitude", "u", "v", "uncertainty"};
}  // namespace

std::vector<std::string> piv_picture_files(const std::string& stem) {
  std::vector<std::string> files;
  for (const char* kind : kPictures)
    for (const char* ext : {".png", ".svg"}) files.push_back(stem + "_" + kind + ext);
  return files;
}

namespace {
// Arrows over the grey picture: bright where valid, red where not.
constexpr core::Rgb kValidArrow{255, 220, 0}, kInvalidArrow{230, 20, 20};

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}
}  // namespace

void write_piv_pngs(const std::string& dir, const std::string& stem, const core::ImageF& image_a,
                    const core::VectorField& f) {
  core::ensure_dir(dir);
  const double x0 = -0.5, x1 = image_a.width - 0.5, y0 = -0.5, y1 = image_a.height - 0.5;
  std::vector<double> mag(f.size());
  for (std::size_t k = 0; k < f.size(); ++k) mag[k] = std::hypot(f.u[k], f.v[k]);
  // Arrow scale: the 95th percentile of |V| drawn as 1.5 grid spacings.
  std::vector<double> fin;
  for (double m : mag)
    if (std::isfinite(m)) fin.push_back(m);
  double p95 = 0.0;
  if (!fin.empty()) {
    std::nth_element(fin.begin(), fin.begin() + fin.size() * 95 / 100, fin.end());
    p95 = fin[fin.size() * 95 / 100];
  }
  // At most ~48 arrows across: a denser quiver is unreadable.
  const std::size_t every = std::max<std::size_t>(1, (std::max(f.nx(), f.ny()) + 47) / 48);
  core::VectorField q;
  for (std::size_t j = 0; j < f.nx(); j += every) q.x.push_back(f.x[j]);
  for (std::size_t i = 0; i < f.ny(); i += every) q.y.push_back(f.y[i]);
  q.allocate();
  for (std::size_t i = 0, qi = 0; i < f.ny(); i += every, ++qi)
    for (std::size_t j = 0, qj = 0; j < f.nx(); j += every, ++qj) {
      q.u[q.index(qi, qj)] = f.u[f.index(i, j)];
      q.v[q.index(qi, qj)] = f.v[f.index(i, j)];
      q.valid[q.index(qi, qj)] = f.valid[f.index(i, j)];
    }
  const double spacing = q.nx() > 1 ? q.x[1] - q.x[0] : 16.0;
  const double scale = p95 > 0 ? 1.2 * spacing / p95 : 1.0;
  // A round reference length near p95.
  double ref = p95 > 0 ? std::pow(10.0, std::floor(std::log10(p95))) : 1.0;
  if (p95 >= 5 * ref)
    ref *= 5;
  else if (p95 >= 2 * ref)
    ref *= 2;
  const int width_px = std::clamp(image_a.width, 500, 1200);
  const std::string base = dir + "/" + stem;
  const std::string subtitle =
      " (" + std::to_string(f.count_valid()) + "/" + std::to_string(f.size()) + " valid)";
  {
    core::Figure fig(x0, x1, y0, y1, width_px);
    fig.title(stem + ": displacement A → B" + subtitle);
    fig.axes("x (px)", "y (px, down)");
    fig.background(image_a);
    fig.arrows(q, scale, kValidArrow, kInvalidArrow);
    fig.scale_arrow(ref, scale, fmt(ref) + " px");
    fig.legend({{kValidArrow, "valid", core::Figure::LegendKind::Line},
                {kInvalidArrow, "not valid", core::Figure::LegendKind::Line}});
    fig.save(base + "_" + kPictures[0] + ".png");
  }
  // |V| >= 0 gets a sequential map from 0, the signed components a
  // diverging one about 0.
  struct Map {
    const char* name;
    const char* label;
    const std::vector<double>* values;
    core::Sign sign;
  };
  // Names from kPictures, in its order, which piv_picture_files also lists.
  std::vector<Map> maps = {{kPictures[1], "|V| (px)", &mag, core::Sign::NonNegative},
                           {kPictures[2], "u (px, +x right)", &f.u, core::Sign::Signed},
                           {kPictures[3], "v (px, +y down)", &f.v, core::Sign::Signed}};
  auto unc = f.extra.find("uncertainty_px");
  if (unc != f.extra.end())
    maps.push_back({kPictures[4], "uncertainty (px, rss of u and v)", &unc->second, core::Sign::NonNegative});
  for (const auto& m : maps) {
    const core::ColourScale cs = core::colour_scale(*m.values, m.sign);
    core::Figure fig(x0, x1, y0, y1, width_px);
    fig.title(stem + ": " + m.label + subtitle);
    fig.axes("x (px)", "y (px, down)");
    fig.scalar(f.x, f.y, *m.values, cs);
    fig.arrows(q, scale, {0, 0, 0}, kInvalidArrow);
    fig.colorbar(cs, m.label);
    fig.scale_arrow(ref, scale, fmt(ref) + " px");
    fig.save(base + "_" + m.name + ".png");
  }
}

}  // namespace shearlab::piv
