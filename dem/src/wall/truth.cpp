// The truth of the wall view and `shearlab dem render`'s outputs
// (wall_view.hpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/image_io.hpp"
#include "shearlab/core/progress.hpp"
#include "shearlab/dem/wall_view.hpp"

namespace shearlab::dem {

namespace {

std::string frame_file(std::size_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06zu.png", k);
  return buf;
}

/// Per-pixel sums of one pair: weight (covered fraction of the pixel's
/// sub-samples by beads found in both frames) and weighted displacement.
struct PixelSums {
  int w = 0, h = 0;
  std::vector<double> weight, u, v;
};

}  // namespace

std::vector<std::size_t> selected_frames(const WallView& view, const RenderOptions& o) {
  std::vector<std::size_t> out;
  std::size_t seen = 0;
  for (std::size_t k = 0; k < view.frames.size(); ++k) {
    const double g = view.frames[k].shear_strain;
    if (g < o.strain_min - 1e-12 || (o.strain_max > 0 && g > o.strain_max + 1e-12)) continue;
    if (seen++ % static_cast<std::size_t>(o.every_frames) == 0) out.push_back(k);
  }
  return out;
}

namespace {

/// The displacement data of pair (a -> b) seen through frame a's render.
PixelSums pixel_sums(const WallView& view, std::size_t a, std::size_t b, const RenderedFrame& ra,
                     const CameraOptions& cam, std::vector<WallTruth::Bead>* beads, std::int64_t pair) {
  const WallFrame &fa = view.frames[a], &fb = view.frames[b];
  std::unordered_map<std::int64_t, std::size_t> in_b;
  in_b.reserve(fb.size());
  for (std::size_t q = 0; q < fb.size(); ++q) in_b.emplace(fb.id[q], q);
  const CameraView cv = camera_view(view, cam);
  const double s = cv.px_per_m, sx = cv.mirrored ? -s : s;
  const std::size_t n = fa.size();
  std::vector<double> du(n, std::numeric_limits<double>::quiet_NaN()), dv = du;
  for (std::size_t p = 0; p < n; ++p) {
    const auto it = in_b.find(fa.id[p]);
    if (it == in_b.end()) continue;
    du[p] = sx * (fb.position_m[3 * it->second] - fa.position_m[3 * p]);
    dv[p] = -s * (fb.position_m[3 * it->second + 2] - fa.position_m[3 * p + 2]);
  }
  PixelSums S;
  S.w = cv.width_px;  // the frame's image may not be drawn (render_wall_frame's shade)
  S.h = cv.height_px;
  const int ss = ra.supersample, sw = S.w * ss;
  const std::size_t np = static_cast<std::size_t>(S.w) * S.h;
  S.weight.assign(np, 0.0);
  S.u.assign(np, 0.0);
  S.v.assign(np, 0.0);
  std::vector<double> seen(n, 0.0);
  const double unit = 1.0 / (ss * ss);
  for (int i = 0; i < S.h; ++i)
    for (int j = 0; j < S.w; ++j) {
      const std::size_t pix = static_cast<std::size_t>(i) * S.w + j;
      for (int r = 0; r < ss; ++r)
        for (int c = 0; c < ss; ++c) {
          const int p = ra.bead_at[static_cast<std::size_t>(i * ss + r) * sw + (j * ss + c)];
          if (p < 0 || std::isnan(du[static_cast<std::size_t>(p)])) continue;
          S.weight[pix] += unit;
          S.u[pix] += unit * du[static_cast<std::size_t>(p)];
          S.v[pix] += unit * dv[static_cast<std::size_t>(p)];
          seen[static_cast<std::size_t>(p)] += unit;
        }
    }
  if (beads) {
    for (std::size_t p = 0; p < n; ++p) {
      if (seen[p] <= 0) continue;
      beads->push_back({pair, fa.id[p], cv.column(fa.position_m[3 * p]), cv.row(fa.position_m[3 * p + 2]),
                        du[p], dv[p], seen[p]});
    }
  }
  return S;
}

/// Summed-area table of a w x h image, (w + 1) x (h + 1).
std::vector<double> integral(const std::vector<double>& a, int w, int h) {
  std::vector<double> t(static_cast<std::size_t>(w + 1) * (h + 1), 0.0);
  for (int i = 0; i < h; ++i) {
    double row = 0;
    for (int j = 0; j < w; ++j) {
      row += a[static_cast<std::size_t>(i) * w + j];
      t[static_cast<std::size_t>(i + 1) * (w + 1) + j + 1] =
          t[static_cast<std::size_t>(i) * (w + 1) + j + 1] + row;
    }
  }
  return t;
}

/// The field on the grid: kernel sums of the pixel sums.
core::VectorField kernel_field(const PixelSums& S, const std::vector<double>& xs,
                               const std::vector<double>& ys, const TruthOptions& t) {
  core::VectorField f;
  f.x = xs;
  f.y = ys;
  f.allocate();
  f.length_unit = "px";
  f.time_unit = "pair";
  std::vector<double> coverage(f.size());
  const int win = t.window_px;
  if (t.kernel == TruthKernel::Box) {
    const auto Iw = integral(S.weight, S.w, S.h), Iu = integral(S.u, S.w, S.h), Iv = integral(S.v, S.w, S.h);
    auto box = [&](const std::vector<double>& I, int x0, int y0) {
      const int x1 = x0 + win, y1 = y0 + win, W1 = S.w + 1;
      return I[static_cast<std::size_t>(y1) * W1 + x1] - I[static_cast<std::size_t>(y0) * W1 + x1] -
             I[static_cast<std::size_t>(y1) * W1 + x0] + I[static_cast<std::size_t>(y0) * W1 + x0];
    };
    for (std::size_t r = 0; r < ys.size(); ++r)
      for (std::size_t c = 0; c < xs.size(); ++c) {
        const int x0 = static_cast<int>(std::lround(xs[c] - 0.5 * (win - 1)));
        const int y0 = static_cast<int>(std::lround(ys[r] - 0.5 * (win - 1)));
        const std::size_t k = f.index(r, c);
        const double wsum = box(Iw, x0, y0);
        coverage[k] = wsum / (static_cast<double>(win) * win);
        f.u[k] = wsum > 0 ? box(Iu, x0, y0) / wsum : std::numeric_limits<double>::quiet_NaN();
        f.v[k] = wsum > 0 ? box(Iv, x0, y0) / wsum : std::numeric_limits<double>::quiet_NaN();
      }
  } else {
    const double sigma = 0.25 * win;
    const int reach = static_cast<int>(std::ceil(3 * sigma));
    std::vector<double> kx(2 * reach + 1), ky(2 * reach + 1);
    for (std::size_t r = 0; r < ys.size(); ++r)
      for (std::size_t c = 0; c < xs.size(); ++c) {
        double wk = 0, ws = 0, us = 0, vs = 0;
        const int jc = static_cast<int>(std::lround(xs[c])), ic = static_cast<int>(std::lround(ys[r]));
        // The Gaussian separates: one factor per column and per row.
        for (int q = -reach; q <= reach; ++q) {
          const double dx = jc + q - xs[c], dy = ic + q - ys[r];
          kx[q + reach] = std::exp(-dx * dx / (2 * sigma * sigma));
          ky[q + reach] = std::exp(-dy * dy / (2 * sigma * sigma));
        }
        for (int i = ic - reach; i <= ic + reach; ++i)
          for (int j = jc - reach; j <= jc + reach; ++j) {
            const double k = ky[i - ic + reach] * kx[j - jc + reach];
            wk += k;
            if (i < 0 || j < 0 || i >= S.h || j >= S.w) continue;
            const std::size_t p = static_cast<std::size_t>(i) * S.w + j;
            ws += k * S.weight[p];
            us += k * S.u[p];
            vs += k * S.v[p];
          }
        const std::size_t k = f.index(r, c);
        coverage[k] = wk > 0 ? ws / wk : 0;
        f.u[k] = ws > 0 ? us / ws : std::numeric_limits<double>::quiet_NaN();
        f.v[k] = ws > 0 ? vs / ws : std::numeric_limits<double>::quiet_NaN();
      }
  }
  for (std::size_t k = 0; k < f.size(); ++k) {
    const bool ok = coverage[k] >= t.min_coverage && std::isfinite(f.u[k]) && std::isfinite(f.v[k]);
    f.valid[k] = ok ? 1 : 0;
    if (!ok) f.u[k] = f.v[k] = std::numeric_limits<double>::quiet_NaN();
  }
  f.extra["coverage"] = coverage;
  return f;
}

std::vector<double> grid_axis(int n_px, int window, int step) {
  std::vector<double> a;
  if (n_px < window) return a;
  for (int k = 0; k <= (n_px - window) / step; ++k) a.push_back(k * step + 0.5 * (window - 1));
  return a;
}

void validate(const RenderOptions& o) { render_fields().validate(o, "render"); }

}  // namespace

namespace {

std::vector<std::size_t> checked_selection(const WallView& view, const RenderOptions& o) {
  validate(o);
  auto sel = selected_frames(view, o);
  if (sel.size() < 2)
    throw ConfigError("render: " + std::to_string(sel.size()) + " frame(s) of '" + view.path +
                      "' fall in render.strain_min .. strain_max every render.every_frames; 2 or more are "
                      "needed: widen the range or lower every_frames");
  return sel;
}

core::PivHeader truth_header(const WallView& view, const std::vector<std::size_t>& sel,
                             const RenderOptions& o) {
  const CameraView cv = camera_view(view, o.camera);
  const int W = cv.width_px, H = cv.height_px;
  core::PivHeader h;
  h.x_px = grid_axis(W, o.truth.window_px, o.truth.step_px);
  h.y_px = grid_axis(H, o.truth.window_px, o.truth.step_px);
  if (h.x_px.empty() || h.y_px.empty())
    throw ConfigError("render.truth.window_px = " + std::to_string(o.truth.window_px) + " does not fit the " +
                      std::to_string(W) + " x " + std::to_string(H) + " px image: lower it");
  for (std::size_t k = 0; k < sel.size(); ++k) h.frame_files.push_back(frame_file(k));
  h.image_width_px = W;
  h.image_height_px = H;
  h.calibration.mm_per_px = 1.0 / o.camera.px_per_mm;
  h.calibration.frame_interval_s = view.frame_interval_s * o.every_frames;
  h.calibration.shear_speed_mm_per_s = view.shear_speed_m_s * 1000.0;
  h.config_json = to_json(o).dump();
  return h;
}

/// Pair k of the selection (frame sel[k] -> sel[k + 1]) from frame sel[k]'s render.
core::PivPair truth_pair(const WallView& view, const std::vector<std::size_t>& sel, std::size_t k,
                         const RenderedFrame& ra, const RenderOptions& o, const core::PivHeader& h,
                         std::vector<WallTruth::Bead>* beads) {
  const PixelSums S = pixel_sums(view, sel[k], sel[k + 1], ra, o.camera, beads, static_cast<std::int64_t>(k));
  core::PivPair p;
  p.frame_a = static_cast<std::int64_t>(k);
  p.frame_b = static_cast<std::int64_t>(k + 1);
  p.file_a = h.frame_files[k];
  p.file_b = h.frame_files[k + 1];
  p.field = kernel_field(S, h.x_px, h.y_px, o.truth);
  return p;
}

}  // namespace

WallTruth wall_truth(const WallView& view, const RenderOptions& o, bool progress) {
  const auto sel = checked_selection(view, o);
  WallTruth T;
  T.header = truth_header(view, sel, o);
  core::Progress prog("dem truth", static_cast<double>(sel.size() - 1), "pairs", progress);
  for (std::size_t k = 0; k + 1 < sel.size(); ++k) {
    T.pairs.push_back(
        truth_pair(view, sel, k, render_wall_frame(view, sel[k], o.camera, false), o, T.header, &T.beads));
    prog.advance();
  }
  prog.finish();
  return T;
}

RenderSummary render_wall(const std::string& run_h5, const std::string& dir, const RenderOptions& o,
                          bool force, bool progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const WallView view = read_wall_view(run_h5);
  const auto sel = checked_selection(view, o);
  const core::PivHeader header = truth_header(view, sel, o);
  const std::string truth_h5 = dir + "/truth.h5", beads_csv = dir + "/truth_beads.csv",
                    json = dir + "/render.json";
  // Every output is refused before any is written.
  core::check_outputs({{dir, core::OutputKind::Folder, "-o"}});
  for (const auto& p : {truth_h5, beads_csv, json}) core::guard_not_input(p, {run_h5});
  for (const auto& p : {truth_h5, beads_csv, json}) core::guard_output(p, force);
  for (std::size_t k = 0; k < sel.size(); ++k) core::guard_output(dir + "/" + frame_file(k), force);

  // One render per frame serves its image and the truth of the pair it starts.
  RenderSummary sum;
  std::vector<WallTruth::Bead> beads;
  core::AtomicPath tmp(truth_h5);
  {
    auto w = core::PivFileWriter::create(tmp.temp(), header);
    core::Progress prog("dem render", static_cast<double>(sel.size()), "frames", progress);
    for (std::size_t k = 0; k < sel.size(); ++k) {
      const RenderedFrame r = render_wall_frame(view, sel[k], o.camera);
      core::write_image(dir + "/" + frame_file(k), r.image, o.camera.bit_depth);
      sum.width_px = r.image.width;
      sum.height_px = r.image.height;
      if (k + 1 < sel.size())
        w.write_pair(static_cast<std::int64_t>(k), truth_pair(view, sel, k, r, o, header, &beads));
      prog.advance();
    }
    prog.finish();
    w.close();
  }
  {
    auto f = core::H5File::open(tmp.temp(), true);
    f.set_attr("/", "source", "dem wall view truth");
    f.set_attr("/", "source_run", core::file_name(run_h5));
    f.set_attr("/", "truth_definition",
               "per grid node: the mean over the truth kernel of the displacement, between consecutive "
               "frames, of the bead each pixel sees (its centre's displacement, px, image axes), weighted by "
               "the pixel area it covers; valid where beads seen in both frames cover >= min_coverage");
    std::vector<double> strains;
    for (std::size_t k : sel) strains.push_back(view.frames[k].shear_strain);
    f.write("/frames/shear_strain", strains);
    f.close();
  }
  tmp.commit();
  core::CsvTable t;
  t.header = {"pair", "id", "x_px", "y_px", "u_px", "v_px", "seen_px"};
  t.columns.assign(t.header.size(), {});
  for (const auto& b : beads) {
    const double row[] = {
        static_cast<double>(b.pair), static_cast<double>(b.id), b.x_px, b.y_px, b.u_px, b.v_px, b.seen_px};
    for (std::size_t c = 0; c < t.header.size(); ++c) t.columns[c].push_back(row[c]);
  }
  core::write_csv(beads_csv, t);
  core::write_text_atomic(json, to_json(o).dump(2) + "\n");
  sum.frames = sel.size();
  sum.pairs = sel.size() - 1;
  sum.truth_h5 = truth_h5;
  sum.calibration = header.calibration;
  sum.beads_csv = beads_csv;
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace shearlab::dem
