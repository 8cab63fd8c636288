// Figures of `shearlab dem analyze` (analyze_figures.hpp), drawn with
// core::Figure (PLplot): what the paper's Figs. 6-7 show, for one run.
#include <algorithm>
#include <cmath>
#include <map>

#include "analyze_figures.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/plot.hpp"

namespace shearlab::dem {

namespace {

constexpr int kW = 560, kH = 360;
const core::Rgb kInitial{90, 90, 200}, kTerminal{200, 60, 40}, kGrey{120, 120, 120}, kGreen{40, 140, 60},
    kBlack{0, 0, 0};

std::pair<double, double> range_of(const std::vector<const std::vector<double>*>& vs, bool from_zero) {
  return core::padded_range(vs, from_zero, 0.06);
}

/// Colour of the state at fraction t in [0, 1] of the run's states, blue
/// (early) to red (late).
core::Rgb state_rgb(double t) {
  return {static_cast<std::uint8_t>(90 + 110 * t), static_cast<std::uint8_t>(90 - 30 * t),
          static_cast<std::uint8_t>(200 - 160 * t)};
}

/// The initial and the terminal state's curves with their legend.
void initial_and_terminal(core::Figure& f, const std::vector<double>& x0, const std::vector<double>& y0,
                          const std::vector<double>& x1, const std::vector<double>& y1, const std::string& g0,
                          const std::string& g1) {
  f.line(x0, y0, kInitial);
  f.line(x1, y1, kTerminal);
  f.legend({{kInitial, g0, core::Figure::LegendKind::Line}, {kTerminal, g1, core::Figure::LegendKind::Line}});
}

std::vector<double> mids(const AlongProfile& p) {
  std::vector<double> m;
  for (std::size_t k = 0; k < p.along_lo.size(); ++k) m.push_back(0.5 * (p.along_lo[k] + p.along_hi[k]));
  return m;
}

std::string strain_label(double g) {
  char b[48];
  std::snprintf(b, sizeof b, "γ = %.3g", g);
  return b;
}

std::vector<double> scaled(const std::vector<double>& v, double f) {
  std::vector<double> o(v);
  for (auto& x : o) x *= f;
  return o;
}

void draw_network(const Network& n, const Region& r, double L, double H, double radius_per_N, double strain,
                  double slab_m, const std::string& path) {
  const double yc = 0.5 * (r.y_min_m + r.y_max_m);
  double x0 = std::min(0.0, r.x_min_m), x1 = std::max(L, r.x_max_m), z1 = H;
  for (const auto& p : n.a) {
    x0 = std::min(x0, p[0]);
    x1 = std::max(x1, p[0]);
    z1 = std::max(z1, p[2]);
  }
  const int width_px = 1100;
  core::Figure fig(x0, x1, 0.0, z1, width_px, true);
  char scale[160];
  if (slab_m > 0)
    std::snprintf(scale, sizeof scale, " (|y - %.3g mm| < %.3g mm; line width 2 x %.2g m/N x |F|)", yc * 1e3,
                  0.5 * slab_m * 1e3, radius_per_N);
  else
    std::snprintf(scale, sizeof scale, " (all y; line width 2 x %.2g m/N x |F|)", radius_per_N);
  fig.title("force network, " + strain_label(strain) + scale);
  fig.axes("x (mm)", "z (mm)", 1e-3);
  const double px_per_m = width_px / (x1 - x0);
  // Lines grouped by colour and width (0.5 px steps): a Figure segment call
  // has one width.
  struct Key {
    int colour, width2;
    bool operator<(const Key& o) const { return colour != o.colour ? colour < o.colour : width2 < o.width2; }
  };
  struct Lines {
    std::vector<double> x, y, dx, dy;
  };
  std::map<Key, Lines> groups;
  for (std::size_t k = 0; k < n.force_N.size(); ++k) {
    const double F = n.force_N[k];
    const int colour = n.kind[k] == 0 ? 0 : (F < 0 ? 2 : 1);  // frictional, link compressive, link tensile
    const double w = 2 * radius_per_N * std::abs(F) * px_per_m;
    if (w < 0.25) continue;  // below a quarter pixel: not drawn
    const Vec3& a = n.a[k];
    const Vec3& b = n.b[k];
    if (slab_m > 0 && std::abs(0.5 * (a[1] + b[1]) - yc) > 0.5 * slab_m) continue;
    auto& g = groups[{colour, std::max(1, static_cast<int>(std::lround(2 * w)))}];
    g.x.push_back(0.5 * (a[0] + b[0]));
    g.y.push_back(0.5 * (a[2] + b[2]));
    g.dx.push_back(0.5 * (a[0] - b[0]));
    g.dy.push_back(0.5 * (a[2] - b[2]));
  }
  const core::Rgb colours[3] = {{110, 110, 110}, {40, 90, 220}, {220, 40, 30}};
  for (const auto& [key, g] : groups)
    fig.segments(g.x, g.y, g.dx, g.dy, colours[key.colour], 0.5 * key.width2);
  // the region's outline and its initiation
  fig.line({r.x_min_m, r.x_max_m, r.x_max_m, r.x_min_m, r.x_min_m},
           {r.z_min_m, r.z_min_m, r.z_max_m, r.z_max_m, r.z_min_m}, kBlack, 1.5);
  const double xi = r.initiation_at_x_min ? r.x_min_m : r.x_max_m;
  const double zc = 0.5 * (r.z_min_m + r.z_max_m), e = 0.01 * (x1 - x0);
  fig.line({xi - e, xi + e, xi + e, xi - e, xi - e}, {zc - e, zc - e, zc + e, zc + e, zc - e}, kBlack, 4.0);
  fig.legend({{colours[0], "frictional contact", core::Figure::LegendKind::Line},
              {colours[1], "link, compressive", core::Figure::LegendKind::Line},
              {colours[2], "link, tensile", core::Figure::LegendKind::Line},
              {kBlack, "deformation region; square: L/L#d0#u = 0", core::Figure::LegendKind::Line}});
  fig.save(path);
}

}  // namespace

std::vector<std::string> draw_figures(const FigureInputs& in, const std::string& dir, bool force) {
  std::vector<std::string> out;
  const std::vector<std::string> names = {
      "links_along.png",      "rotation_along.png",   "znc.png",
      "rev_stress.png",       "rev_convergence.png",  "network_initial.png",
      "network_terminal.png", "velocity_profile.png", "link_force_distribution.png"};
  for (const auto& n : names) core::guard_output(dir + "/" + n, force);
  const std::size_t last = in.profiles.size() - 1;
  const auto& p0 = in.profiles.front();
  const auto& p1 = in.profiles[last];
  const auto x = mids(p0);
  const std::string g0 = strain_label(in.strain.front()), g1 = strain_label(in.strain[last]);

  {  // link tension and tensile fraction along the region
    const auto yr = range_of({&p0.link_mean_tensile_N, &p1.link_mean_tensile_N}, true);
    core::Figure a(0, 1, yr.first, yr.second, kW, true, kH);
    a.title("mean tension of the tensile links along the region");
    a.axes("L/L#d0#u", "mean |F| of tensile links (N)", 1.0, true);
    initial_and_terminal(a, x, p0.link_mean_tensile_N, x, p1.link_mean_tensile_N, g0 + " (initial)",
                         g1 + " (terminal)");
    core::Figure b(0, 1, 0, 1, kW, true, kH);
    b.title("share of links in tension");
    b.axes("L/L#d0#u", "tensile fraction", 1.0, true);
    initial_and_terminal(b, x, p0.tensile_fraction, x, p1.tensile_fraction, g0, g1);
    core::save_panels({&a, &b}, 2, dir + "/" + names[0]);
  }
  {  // cumulative rotation since gamma = 0
    std::vector<const std::vector<double>*> vs;
    for (const auto& p : in.profiles) vs.push_back(&p.rotation_rad);
    const auto yr = range_of(vs, true);
    core::Figure a(0, 1, yr.first, yr.second, kW, true, kH);
    a.title("cumulative rotation since the start of shearing");
    a.axes("L/L#d0#u", "mean |θ| (rad)", 1.0, true);
    std::vector<core::Figure::LegendEntry> legend;
    for (std::size_t s = 1; s < in.profiles.size(); ++s) {
      const double t = static_cast<double>(s) / static_cast<double>(std::max<std::size_t>(1, last));
      const core::Rgb c = state_rgb(t);
      a.line(x, in.profiles[s].rotation_rad, c);
      legend.push_back({c, strain_label(in.strain[s]), core::Figure::LegendKind::Line});
    }
    if (!legend.empty()) a.legend(legend);
    a.save(dir + "/" + names[1]);
  }
  {  // adjacent link force against Z_nc
    const auto& z0 = in.znc.front();
    const auto& z1 = in.znc[last];
    auto xs = [](const ZncRelation& z) { return std::vector<double>(z.z_nc.begin(), z.z_nc.end()); };
    const auto x0 = xs(z0), x1 = xs(z1);
    const auto xr = range_of({&x0, &x1}, true);
    const auto yr = range_of({&z0.mean_N, &z1.mean_N}, false);
    core::Figure a(xr.first, std::max(xr.second, 1.0), std::min(yr.first, 0.0), std::max(yr.second, 0.0), kW,
                   true, kH);
    a.title("adjacent link force against Z#dnc#u (chain beads in the region)");
    a.axes("non-covalent coordination Z#dnc#u", "mean adjacent link force (N; < 0 tensile)", 1.0, true);
    a.line({xr.first, std::max(xr.second, 1.0)}, {0, 0}, kGrey, 1.0);
    initial_and_terminal(a, x0, z0.mean_N, x1, z1.mean_N, g0, g1);
    a.save(dir + "/" + names[2]);
  }
  {  // REV stress split along the region, terminal state
    const auto& revs = in.revs[last];
    std::vector<double> xa, fr, lk, bd, tot;
    for (const auto& r : revs) {
      xa.push_back(r.along);
      fr.push_back(r.part[0][8] * 1e-3);
      lk.push_back(r.part[1][8] * 1e-3);
      bd.push_back(r.part[2][8] * 1e-3);
      tot.push_back(r.total[8] * 1e-3);
    }
    const double sp = in.platen_stress_Pa[last] * 1e-3;
    const std::vector<double> spv = {sp};
    const auto yr = range_of({&fr, &lk, &bd, &tot, &spv}, true);
    core::Figure a(0, 1, std::min(yr.first, 0.0), yr.second, kW, true, kH);
    a.title("vertical stress σ#dzz#u in REVs along the region, " + g1);
    a.axes("L/L#d0#u", "σ#dzz#u (kPa; compression > 0)", 1.0, true);
    a.line({0, 1}, {sp, sp}, kGrey, 1.5);
    a.line(xa, fr, kInitial);
    a.line(xa, lk, kTerminal);
    a.line(xa, bd, kGreen);
    a.line(xa, tot, kBlack);
    a.legend({{kInitial, "frictional", core::Figure::LegendKind::Line},
              {kTerminal, "links", core::Figure::LegendKind::Line},
              {kGreen, "bending", core::Figure::LegendKind::Line},
              {kBlack, "sum (with walls)", core::Figure::LegendKind::Line},
              {kGrey, "platen stress", core::Figure::LegendKind::Line}});
    a.save(dir + "/" + names[3]);
  }
  {  // REV size convergence
    const auto& c = *in.conv;
    const auto& len = c.column("rev_length_d", "rev_convergence");
    const auto sd = scaled(c.column("std_total_zz_Pa", "rev_convergence"), 1e-3);
    const auto mn = scaled(c.column("mean_total_zz_Pa", "rev_convergence"), 1e-3);
    const auto xr = range_of({&len}, true);
    const auto yr = range_of({&sd, &mn}, true);
    core::Figure a(0, xr.second, 0, yr.second, kW, true, kH);
    a.title("REV size: σ#dzz#u along the terminal region");
    a.axes("REV length (bead diameters)", "kPa", 1.0, true);
    a.line(len, mn, kBlack);
    a.line(len, sd, kTerminal);
    a.legend({{kBlack, "mean over the REVs", core::Figure::LegendKind::Line},
              {kTerminal, "std over the REVs", core::Figure::LegendKind::Line}});
    a.save(dir + "/" + names[4]);
  }
  draw_network(in.initial_network, in.initial_region, in.box_length_m, in.box_depth_m,
               in.network_radius_m_per_N, in.strain.front(), in.network_slab_m, dir + "/" + names[5]);
  draw_network(in.terminal_network, in.terminal_region, in.box_length_m, in.box_depth_m,
               in.network_radius_m_per_N, in.strain[last], in.network_slab_m, dir + "/" + names[6]);
  {  // the bulk velocity profile and its gradient, state by state
    std::vector<const std::vector<double>*> zs, gs;
    for (const auto& v : in.velocity)
      if (!v.z_m.empty()) {
        zs.push_back(&v.z_m);
        gs.push_back(&v.gradient_1_m);
      }
    std::vector<std::vector<double>> zmm_all;
    for (const auto* z : zs) zmm_all.push_back(scaled(*z, 1e3));
    std::vector<const std::vector<double>*> zp;
    for (const auto& z : zmm_all) zp.push_back(&z);
    const auto zr = range_of(zp, true);
    std::vector<std::vector<double>> gmm;
    for (const auto* g : gs) gmm.push_back(scaled(*g, 1e-3));
    std::vector<const std::vector<double>*> gp;
    for (const auto& g : gmm) gp.push_back(&g);
    const auto gr = range_of(gp, true);
    core::Figure a(-0.1, 1.1, zr.first, zr.second, kW / 2 + 120, true, kH);
    a.title("v#dx#u / v#dshear#u, middle third");
    a.axes("v#dx#u / v#dshear#u", "z (mm)", 1.0, true);
    core::Figure b(0, gr.second, zr.first, zr.second, kW / 2 + 120, true, kH);
    b.title("-dv/dz (1/mm)");
    b.axes("-d(v#dx#u/v#dshear#u)/dz (1/mm)", "z (mm)", 1.0, true);
    std::vector<core::Figure::LegendEntry> legend;
    std::size_t drawn = 0;
    for (std::size_t s = 0; s < in.velocity.size(); ++s) {
      const auto& v = in.velocity[s];
      if (v.z_m.empty()) continue;
      const double t =
          in.velocity.size() > 1 ? static_cast<double>(s) / static_cast<double>(in.velocity.size() - 1) : 1;
      const core::Rgb c = state_rgb(t);
      a.line(v.v, zmm_all[drawn], c);
      b.line(gmm[drawn], zmm_all[drawn], c);
      ++drawn;
      legend.push_back({c, strain_label(in.strain[s]), core::Figure::LegendKind::Line});
    }
    if (!legend.empty()) b.legend(legend);
    core::save_panels({&a, &b}, 2, dir + "/" + names[7]);
  }
  {  // link force distribution, initial and terminal
    auto centres = [](const Histogram& h) {
      std::vector<double> c;
      for (std::size_t k = 0; k < h.lo.size(); ++k) c.push_back(0.5 * (h.lo[k] + h.hi[k]));
      return c;
    };
    const auto& h0 = in.hist.front();
    const auto& h1 = in.hist[last];
    const auto c0 = centres(h0), c1 = centres(h1);
    const auto xr = range_of({&c0, &c1}, false);
    const auto yr = range_of({&h0.pdf, &h1.pdf}, true);
    core::Figure a(xr.first, xr.second, 0, yr.second, kW, true, kH);
    a.title("link forces in the region");
    a.axes("link force (N; > 0 compressive, < 0 tensile)", "probability density (1/N)", 1.0, true);
    initial_and_terminal(a, c0, h0.pdf, c1, h1.pdf, g0, g1);
    a.save(dir + "/" + names[8]);
  }
  for (const auto& n : names) out.push_back(dir + "/" + n);
  return out;
}

}  // namespace shearlab::dem
