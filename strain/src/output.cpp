// CSV, HDF5 ("shearlab.strain", docs/hdf5_schema.md) and PNG outputs.
#include "shearlab/strain/output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/plot.hpp"

namespace shearlab::strain {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Largest level (in %) whose region holds node k; 0 if none.
std::vector<double> zone_percent(const ShearZones& z, std::size_t n) {
  std::vector<double> out(n, 0.0);
  for (const auto& L : z.levels)
    for (std::size_t k = 0; k < n && k < L.mask.size(); ++k)
      if (L.mask[k]) out[k] = std::max(out[k], std::round(L.level * 1000.0) / 10.0);
  return out;
}

std::string level_group(double level) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "/shear_zone/p%02d", int(std::lround(level * 100.0)));
  return buf;
}

struct MapSpec {
  const char* name;
  const std::vector<double> StrainField::*member;
  const char* unit;
};
const MapSpec kMaps[] = {
    {"exx", &StrainField::exx, "1"},
    {"eyy", &StrainField::eyy, "1"},
    {"exy", &StrainField::exy, "1"},
    {"e1", &StrainField::e1, "1"},
    {"e2", &StrainField::e2, "1"},
    {"theta1_deg", &StrainField::theta1_deg, "deg"},
    {"zel1_deg", &StrainField::zel1_deg, "deg"},
    {"zel2_deg", &StrainField::zel2_deg, "deg"},
    {"dominant_zel_deg", &StrainField::dominant_zel_deg, "deg"},
    {"dominant_zel_shear", &StrainField::dominant_zel_shear, "1"},
    {"dudx", &StrainField::dudx, "1"},
    {"dudy", &StrainField::dudy, "1"},
    {"dvdx", &StrainField::dvdx, "1"},
    {"dvdy", &StrainField::dvdy, "1"},
    {"volumetric", &StrainField::volumetric, "1"},
    {"max_shear", &StrainField::max_shear, "1"},
    {"rotation_deg", &StrainField::rotation_deg, "deg"},
};
}  // namespace

std::vector<std::string> csv_columns() {
  return {"x",
          "y",
          "exx",
          "eyy",
          "exy",
          "e1",
          "e2",
          "theta1_deg",
          "zel1_deg",
          "zel2_deg",
          "dudy",
          "dudx",
          "dvdx",
          "dvdy",
          "volumetric",
          "max_shear",
          "rotation_deg",
          "dominant_zel_deg",
          "dominant_zel_shear",
          "zone_level",
          "valid"};
}

void write_strain_csv(const std::string& path, const StrainField& s, const ShearZones& zones) {
  core::CsvTable t;
  t.header = csv_columns();
  t.columns.assign(t.header.size(), {});
  const auto zp = zone_percent(zones, s.size());
  const std::vector<double>* cols[] = {&s.exx,
                                       &s.eyy,
                                       &s.exy,
                                       &s.e1,
                                       &s.e2,
                                       &s.theta1_deg,
                                       &s.zel1_deg,
                                       &s.zel2_deg,
                                       &s.dudy,
                                       &s.dudx,
                                       &s.dvdx,
                                       &s.dvdy,
                                       &s.volumetric,
                                       &s.max_shear,
                                       &s.rotation_deg,
                                       &s.dominant_zel_deg,
                                       &s.dominant_zel_shear};
  for (auto& c : t.columns) c.reserve(s.size());
  for (std::size_t i = 0; i < s.ny(); ++i)
    for (std::size_t j = 0; j < s.nx(); ++j) {
      const std::size_t k = i * s.nx() + j;
      t.columns[0].push_back(s.x[j]);
      t.columns[1].push_back(s.y[i]);
      for (std::size_t c = 0; c < 17; ++c) t.columns[2 + c].push_back((*cols[c])[k]);
      t.columns[19].push_back(zp[k]);
      t.columns[20].push_back(s.valid[k]);
    }
  core::write_csv(path, t);
}

std::vector<WidthReport> width_report(const ShearZones& z, double mm_per_unit, double bd_mm) {
  std::vector<WidthReport> out;
  for (const auto& L : z.levels) {
    WidthReport w;
    w.level = L.level;
    w.mean_width = L.mean_width;
    w.mean_width_normal = L.mean_width_normal;
    w.truncated = L.truncated;
    if (mm_per_unit > 0) {
      w.mean_width_mm = L.mean_width * mm_per_unit;
      w.mean_width_bd = w.mean_width_mm / bd_mm;
      w.mean_width_normal_mm = L.mean_width_normal * mm_per_unit;
      w.mean_width_normal_bd = w.mean_width_normal_mm / bd_mm;
    }
    out.push_back(w);
  }
  return out;
}

struct StrainFileWriter::Impl {
  core::AtomicPath atomic;
  core::H5File file;
  StrainFileInfo info;
  std::vector<std::size_t> dims;
  std::vector<std::int64_t> pair_index;
  Impl(const std::string& path) : atomic(path), file(core::H5File::create(atomic.temp())) {}
};

StrainFileWriter::StrainFileWriter(const std::string& path, const std::string& config_json,
                                   const StrainOptions& options, const StrainFileInfo& info,
                                   const std::vector<double>& x, const std::vector<double>& y)
    : impl_(std::make_unique<Impl>(path)) {
  auto& f = impl_->file;
  impl_->info = info;
  impl_->dims = {y.size(), x.size()};
  f.stamp_root(kStrainSchema, kStrainSchemaVersion, config_json);
  f.set_attr("/", "source_file", info.source_file);
  f.set_attr("/", "source_kind", info.source_kind);
  f.set_attr("/", "length_unit", info.length_unit);
  f.set_attr("/", "mm_per_px", info.mm_per_unit);
  f.set_attr("/", "bead_diameter_mm", info.bead_diameter_mm);
  f.set_attr("/", "frame_interval_s", info.frame_interval_s);
  f.set_attr("/", "gradient_method", to_string(options.gradient.method));
  f.set_attr("/", "angle_convention", "degrees from +x towards +y (y downward), modulo 180");
  f.write("/grid/x", x);
  f.set_attr("/grid/x", "units", info.length_unit);
  f.write("/grid/y", y);
  f.set_attr("/grid/y", "units", info.length_unit);
  if (info.mm_per_unit > 0) {
    std::vector<double> xm(x), ym(y);
    for (auto& a : xm) a *= info.mm_per_unit;
    for (auto& a : ym) a *= info.mm_per_unit;
    f.write("/grid/x_mm", xm);
    f.set_attr("/grid/x_mm", "units", "mm");
    f.write("/grid/y_mm", ym);
    f.set_attr("/grid/y_mm", "units", "mm");
  }
  f.create_group("/pairs");
}

StrainFileWriter::~StrainFileWriter() = default;

void StrainFileWriter::write_pair(std::size_t index, std::int64_t frame_a, std::int64_t frame_b,
                                  const StrainField& s) {
  auto& f = impl_->file;
  const std::string g = core::piv_pair_group(std::int64_t(index));
  f.create_group(g);
  for (const auto& m : kMaps) {
    const auto& src = s.*(m.member);
    std::vector<float> v(src.begin(), src.end());
    f.write(g + "/" + m.name, v, impl_->dims);
    f.set_attr(g + "/" + m.name, "units", m.unit);
  }
  f.write(g + "/valid", s.valid, impl_->dims);
  f.set_attr(g, "frame_a", frame_a);
  f.set_attr(g, "frame_b", frame_b);
}

void StrainFileWriter::write_result(const StrainField& mean, const std::vector<double>& dvxdy,
                                    const std::string& dvxdy_unit, const ShearZones& zones,
                                    const SequenceResult* seq) {
  auto& f = impl_->file;
  const auto& dims = impl_->dims;
  if (seq) {
    f.write("/series/frame_a", seq->frame_a);
    f.write("/series/frame_b", seq->frame_b);
    f.write("/series/time_mid_s", seq->time_mid_s);
    f.set_attr("/series/time_mid_s", "units", "s");
    f.write("/series/gamma_mid", seq->gamma_mid);
    f.set_attr("/series/gamma_mid", "units", "1");
    f.write("/series/gamma_increment", seq->gamma_increment);
    f.set_attr("/series/gamma_increment", "units", "1");
    f.write("/series/in_window", seq->in_window);
    f.set_attr("/series", "pairs_in_window", std::int64_t(seq->pairs_in_window));
  }
  f.create_group("/mean");
  for (const auto& m : kMaps) {
    f.write(std::string("/mean/") + m.name, mean.*(m.member), dims);
    f.set_attr(std::string("/mean/") + m.name, "units", m.unit);
  }
  f.write("/mean/valid", mean.valid, dims);
  f.write("/mean/dvxdy", dvxdy, dims);
  f.set_attr("/mean/dvxdy", "units", dvxdy_unit);
  f.create_group("/shear_zone");
  f.write("/shear_zone/abs_dvxdy", zones.abs_gradient, dims);
  f.set_attr("/shear_zone/abs_dvxdy", "units", dvxdy_unit);
  f.set_attr("/shear_zone", "max_abs_dvxdy", zones.max_gradient);
  f.set_attr("/shear_zone", "dvxdy_units", dvxdy_unit);
  std::vector<double> levels;
  for (const auto& L : zones.levels) levels.push_back(L.level);
  f.set_attr("/shear_zone", "levels", levels);
  f.set_attr("/shear_zone", "band_angle_deg", zones.band_angle_deg);
  const double mm = impl_->info.mm_per_unit, bd = impl_->info.bead_diameter_mm;
  for (const auto& L : zones.levels) {
    const std::string g = level_group(L.level);
    f.create_group(g);
    f.set_attr(g, "level", L.level);
    f.set_attr(g, "threshold", L.threshold);
    f.set_attr(g, "mean_width", L.mean_width);
    f.set_attr(g, "mean_width_normal", L.mean_width_normal);
    f.set_attr(g, "truncated_columns", std::int64_t(L.truncated));
    f.write(g + "/mask", L.mask, dims);
    f.write(g + "/width", L.width);
    f.set_attr(g + "/width", "units", impl_->info.length_unit);
    f.write(g + "/centre_y", L.centre);
    f.set_attr(g + "/centre_y", "units", impl_->info.length_unit);
    if (mm > 0) {
      std::vector<double> wmm(L.width), wbd(L.width);
      for (auto& a : wmm) a *= mm;
      for (auto& a : wbd) a *= mm / bd;
      f.write(g + "/width_mm", wmm);
      f.set_attr(g + "/width_mm", "units", "mm");
      f.write(g + "/width_bd", wbd);
      f.set_attr(g + "/width_bd", "units", "bead diameters");
      f.set_attr(g, "mean_width_mm", L.mean_width * mm);
      f.set_attr(g, "mean_width_bd", L.mean_width * mm / bd);
      f.set_attr(g, "mean_width_normal_mm", L.mean_width_normal * mm);
      f.set_attr(g, "mean_width_normal_bd", L.mean_width_normal * mm / bd);
    }
  }
}

void StrainFileWriter::commit(const StrainSummary& s) {
  auto& f = impl_->file;
  f.set_attr("/", "fit_radius_x_nodes", std::int64_t(s.fit_radius_x));
  f.set_attr("/", "fit_radius_y_nodes", std::int64_t(s.fit_radius_y));
  f.set_attr("/", "zel_radius_x_nodes", std::int64_t(s.zel_radius_x));
  f.set_attr("/", "zel_radius_y_nodes", std::int64_t(s.zel_radius_y));
  f.close();
  // The sidecar first, from the temporary: a failure publishes neither.
  write_strain_xdmf(impl_->atomic.temp(), impl_->atomic.final_path());
  impl_->atomic.commit();
}

std::vector<std::string> write_maps(const std::string& dir, const StrainField& s,
                                    const std::string& dvxdy_unit, const ShearZones& zones,
                                    const StrainOptions& o, double mm_per_unit, int zel_rx, int zel_ry,
                                    const std::string& title_suffix) {
  core::ensure_dir(dir);
  std::vector<std::string> written;
  const bool cal = mm_per_unit > 0;
  const double scale = cal ? mm_per_unit : 1.0;  // data coordinates: mm, else grid unit
  std::vector<double> xs(s.x), ys(s.y);
  for (auto& a : xs) a *= scale;
  for (auto& a : ys) a *= scale;
  const double hx = xs.size() > 1 ? (xs.back() - xs.front()) / double(xs.size() - 1) : 1.0;
  const double hy = ys.size() > 1 ? (ys.back() - ys.front()) / double(ys.size() - 1) : 1.0;
  const double x0 = xs.front() - 0.5 * hx, x1 = xs.back() + 0.5 * hx;
  const double y0 = ys.front() - 0.5 * hy, y1 = ys.back() + 0.5 * hy;
  const double divisor = cal ? o.calibration.bead_diameter_mm : 1.0;
  const std::string xl = cal ? "L / b#dd#u" : "x (" + s.length_unit + ")";
  const std::string yl = cal ? "y / b#dd#u (down)" : "y (" + s.length_unit + ", down)";
  const int width_px = 900;
  auto save = [&](const core::Figure& fig, const std::string& name) {
    const std::string path = dir + "/" + name + ".png";
    fig.save(path);
    written.push_back(path);
    written.push_back(dir + "/" + name + ".svg");
  };

  // Shear zones with the dominant ZELs, over |dVx/dy| in light greys so the
  // zone colours stay readable; nodes without a gradient in the map's
  // invalid colour (named under the colour bar).
  {
    core::Figure fig(x0, x1, y0, y1, width_px);
    fig.title("Shear zones |∂V#dx#u/∂y| ≥ p·max and dominant ZELs" + title_suffix);
    const core::ColourScale grey{core::Colormap::Greys, 0.0,
                                 zones.max_gradient > 0 ? zones.max_gradient : 1.0};
    fig.scalar(xs, ys, zones.abs_gradient, grey);
    const std::vector<core::Rgb> palette = {{230, 30, 30}, {40, 170, 50}, {120, 200, 255}, {25, 60, 220}};
    std::vector<int> labels(s.size(), -1);
    std::vector<double> best(s.size(), -1.0);
    std::vector<core::Rgb> colours;
    std::vector<core::Figure::LegendEntry> legend;
    for (std::size_t l = 0; l < zones.levels.size(); ++l) {
      const auto& L = zones.levels[l];
      const core::Rgb c = l < palette.size() ? palette[l] : core::Rgb{160, 160, 160};
      colours.push_back(c);
      char txt[64];
      std::snprintf(txt, sizeof txt, "%s %g %%",
                    o.shear_zone.threshold == ZoneThreshold::FractionOfMax ? "≥" : "within", L.level * 100.0);
      legend.push_back({c, txt, core::Figure::LegendKind::Swatch});
      // The narrowest region holding a node decides its colour.
      for (std::size_t k = 0; k < s.size(); ++k)
        if (L.mask[k] && L.threshold > best[k]) {
          best[k] = L.threshold;
          labels[k] = int(l);
        }
    }
    fig.regions(xs, ys, labels, colours, 0.55);
    // Dominant ZELs sampled every half window.
    const std::size_t sx = std::size_t(std::max(1, zel_rx + 1)), sy = std::size_t(std::max(1, zel_ry + 1));
    std::vector<double> px, py, pd, pg;
    for (std::size_t i = sy / 2; i < s.ny(); i += sy)
      for (std::size_t j = sx / 2; j < s.nx(); j += sx) {
        const std::size_t k = i * s.nx() + j;
        if (!std::isfinite(s.dominant_zel_deg[k]) || !std::isfinite(s.dominant_zel_shear[k])) continue;
        px.push_back(xs[j]);
        py.push_back(ys[i]);
        pd.push_back(s.dominant_zel_deg[k]);
        pg.push_back(std::abs(s.dominant_zel_shear[k]));
      }
    double gmax = 0;
    for (double g : pg) gmax = std::max(gmax, g);
    const double window = double(2 * zel_rx + 1) * hx;
    const double step = std::min(double(sx) * hx, double(sy) * hy);
    std::vector<double> dx(pd.size()), dy(pd.size());
    for (std::size_t q = 0; q < pd.size(); ++q) {
      const double len = o.zel.draw_scale > 0 ? o.zel.draw_scale * pg[q] * window
                                              : (gmax > 0 ? 0.9 * step * pg[q] / gmax : 0.0);
      dx[q] = 0.5 * len * std::cos(pd[q] * kPi / 180.0);
      dy[q] = 0.5 * len * std::sin(pd[q] * kPi / 180.0);
    }
    fig.segments(px, py, dx, dy, {0, 0, 0}, 2.0);
    fig.axes(xl, yl, divisor);
    fig.colorbar(grey, "|∂V#dx#u/∂y| (" + dvxdy_unit + ")");
    legend.push_back({{0, 0, 0}, "dominant ZEL", core::Figure::LegendKind::Line});
    fig.legend(legend);
    save(fig, "shear_zone");
  }
  // Signed strains on a diverging map about 0; the maximum shear strain
  // (>= 0) on a sequential one from 0.
  auto map = [&](const std::vector<double>& values, const std::string& name, const std::string& what,
                 const std::string& label, core::Sign sign) {
    core::Figure fig(x0, x1, y0, y1, width_px);
    fig.title(what + title_suffix);
    const core::ColourScale cs = core::colour_scale(values, sign);
    fig.scalar(xs, ys, values, cs);
    fig.axes(xl, yl, divisor);
    fig.colorbar(cs, label);
    save(fig, name);
  };
  map(s.e1, "e1", "Major principal Green–Lagrange strain", "e#d1#u (1)", core::Sign::Signed);
  map(s.e2, "e2", "Minor principal Green–Lagrange strain", "e#d2#u (1)", core::Sign::Signed);
  map(s.volumetric, "volumetric", "Volumetric strain det F − 1 (> 0: dilation)", "det F − 1 (1)",
      core::Sign::Signed);
  map(s.max_shear, "max_shear", "Maximum shear strain", "e#d1#u − e#d2#u (1)", core::Sign::NonNegative);
  return written;
}

}  // namespace shearlab::strain
