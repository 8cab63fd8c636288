// Placing particles and beads, and moving them by the field.
#include <algorithm>
#include <cmath>
#include <vector>

#include "grid.hpp"
#include "rng.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {

namespace {

using detail::CellGrid;
using detail::Domain;

constexpr double kPi = 3.141592653589793238462643;

// Largest |d| over the rectangle [lo_x, hi_x] x [lo_y, hi_y], sampled on a
// 65 x 65 grid (the fields are smooth on that scale or periodic with a
// positive wavelength; the margin carries a safety factor).
double max_displacement(const FieldSpec& f, double lo_x, double hi_x, double lo_y, double hi_y) {
  constexpr int n = 65;
  double m = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double x = lo_x + (hi_x - lo_x) * j / (n - 1), y = lo_y + (hi_y - lo_y) * i / (n - 1);
      auto [u, v] = displacement(f, x, y);
      m = std::max(m, std::hypot(u, v));
    }
  return m;
}

// Width of the band around the image where objects are placed, so that the
// image stays covered while n_frames - 1 increments carry material in.
double margin_for(const SynthOptions& o, const FieldSpec& f, int n_frames) {
  double size = o.kind == ImageKind::Beads ? o.bead_diameter_px * (1.0 + 2.0 * o.bead_diameter_spread)
                                           : o.particle_diameter_px;
  double base = 3.0 * size + 2.0;
  double cap = 2.0 * std::max(o.width_px, o.height_px) + base;
  double m = base;
  // The field grows away from the image for rotation and shear: iterate.
  for (int it = 0; it < 4; ++it) {
    double d = max_displacement(f, -0.5 - m, o.width_px - 0.5 + m, -0.5 - m, o.height_px - 0.5 + m);
    m = std::min(cap, base + 1.25 * (n_frames - 1) * d);
  }
  return m;
}

Domain domain_for(const SynthOptions& o, double margin) {
  return {-0.5 - margin, o.width_px - 0.5 + margin, -0.5 - margin, o.height_px - 0.5 + margin};
}

double draw_particle_intensity(const SynthOptions& o, detail::Rng& rng) {
  return rng.uniform(o.intensity_mean - o.intensity_spread, o.intensity_mean + o.intensity_spread);
}

void place_particles(const SynthOptions& o, const Domain& d, Scene& s, detail::Rng& rng) {
  auto n = static_cast<std::size_t>(std::llround(o.density_ppp * d.area()));
  s.x.resize(n);
  s.y.resize(n);
  s.diameter.assign(n, o.particle_diameter_px);
  s.intensity.resize(n);
  s.born.assign(n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    s.x[i] = rng.uniform(d.x0, d.x1);
    s.y[i] = rng.uniform(d.y0, d.y1);
    s.intensity[i] = draw_particle_intensity(o, rng);
  }
}

// A random dense packing of non-overlapping discs: diameters drawn until the
// requested area fraction is reached, centres uniform at random, then
// overlaps removed by repeated pairwise projection (each overlapping pair
// pushed apart along its line of centres by the overlap, half each, in
// Gauss-Seidel sweeps, on a periodic domain so that no wall layer thins the
// packing; the domain's seam lies in the margin outside the image). This is gradient descent on
// the harmonic overlap energy, which reaches zero below jamming (random close
// packing, about 0.84 in 2-D, O'Hern et al., PRE 68 (2003) 011306); the
// diameter spread prevents crystallisation.
void place_beads(const SynthOptions& o, const Domain& d, Scene& s, detail::Rng& rng, SynthSummary* sum) {
  const double target_area = o.packing_fraction * d.area();
  const double half_width = std::sqrt(3.0) * o.bead_diameter_spread;  // uniform with this relative std
  double area = 0.0;
  std::vector<double> diam;
  while (area < target_area) {
    double di = o.bead_diameter_px * (1.0 + half_width * (2.0 * rng.uniform() - 1.0));
    double a = 0.25 * kPi * di * di;
    // Stop at the closer of the two totals.
    if (area + a > target_area && (area + a - target_area) > (target_area - area)) break;
    diam.push_back(di);
    area += a;
  }
  const std::size_t n = diam.size();
  s.diameter = diam;
  s.x.resize(n);
  s.y.resize(n);
  s.intensity.resize(n);
  s.born.assign(n, 1);
  for (std::size_t i = 0; i < n; ++i)
    s.intensity[i] = 1.0 + o.bead_brightness_spread * (2.0 * rng.uniform() - 1.0);
  double dmax = 0.0;
  for (double di : diam) dmax = std::max(dmax, di);
  detail::PeriodicGrid grid(d, dmax);
  // Start from random sequential addition (Feder 1980) of the discs shrunk
  // to an area fraction of 0.45 (RSA saturates at 0.547): unlike independent
  // uniform positions, its density is even on the scale of a few beads, so
  // growing the discs afterwards leaves no voids where the start was sparse.
  const double g0 = o.packing_fraction > 0.45 ? std::sqrt(0.45 / o.packing_fraction) : 1.0;
  {
    const double lx = grid.lx(), ly = grid.ly();
    const int nx = std::max(1, static_cast<int>(std::floor(lx / (g0 * dmax))));
    const int ny = std::max(1, static_cast<int>(std::floor(ly / (g0 * dmax))));
    std::vector<std::vector<std::size_t>> cells(static_cast<std::size_t>(nx) * ny);
    auto cell_x = [&](double x) { return std::clamp(static_cast<int>((x - d.x0) / lx * nx), 0, nx - 1); };
    auto cell_y = [&](double y) { return std::clamp(static_cast<int>((y - d.y0) / ly * ny), 0, ny - 1); };
    for (std::size_t i = 0; i < n; ++i) {
      double x = 0, y = 0;
      for (int attempt = 0; attempt < 2000; ++attempt) {
        x = rng.uniform(d.x0, d.x1);
        y = rng.uniform(d.y0, d.y1);
        bool free = true;
        int ix = cell_x(x), iy = cell_y(y);
        for (int a = -1; a <= 1 && free; ++a)
          for (int b = -1; b <= 1 && free; ++b) {
            const auto& c = cells[static_cast<std::size_t>((iy + a + ny) % ny) * nx + (ix + b + nx) % nx];
            for (std::size_t j : c) {
              double dx = s.x[j] - x, dy = s.y[j] - y;
              grid.min_image(dx, dy);
              double rr = 0.5 * g0 * (diam[i] + diam[j]);
              if (dx * dx + dy * dy < rr * rr) {
                free = false;
                break;
              }
            }
          }
        if (free) break;  // after 2000 failures the last try stays; relaxation separates it
      }
      s.x[i] = x;
      s.y[i] = y;
      cells[static_cast<std::size_t>(cell_y(y)) * nx + cell_x(x)].push_back(i);
    }
  }
  // One Gauss-Seidel sweep with the diameters scaled by g; returns the
  // largest overlap met. A small over-push speeds convergence.
  const double push = 1.0 + 1e-3;
  auto sweep_once = [&](double g) {
    grid.build(s.x, s.y);
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      double ri = 0.5 * g * diam[i];
      grid.for_neighbours(s.x[i], s.y[i], [&](std::size_t j) {
        if (j <= i) return;
        double dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i];
        grid.min_image(dx, dy);
        double dist2 = dx * dx + dy * dy, rr = ri + 0.5 * g * diam[j];
        if (dist2 >= rr * rr) return;
        double dist = std::sqrt(dist2);
        double overlap = rr - dist;
        worst = std::max(worst, overlap);
        double ex, ey;
        if (dist > 1e-12) {
          ex = dx / dist;
          ey = dy / dist;
        } else {  // coincident centres: separate along a random direction
          double t = 2.0 * kPi * rng.uniform();
          ex = std::cos(t);
          ey = std::sin(t);
        }
        double h = 0.5 * overlap * push;
        s.x[i] -= h * ex;
        s.y[i] -= h * ey;
        s.x[j] += h * ex;
        s.y[j] += h * ey;
      });
    }
    // Wrap after the sweep: neighbours moved within it stay near their cells.
    for (std::size_t i = 0; i < n; ++i) grid.wrap(s.x[i], s.y[i]);
    return worst;
  };
  int sweeps = 0;
  // Grow the discs from the RSA size to full size in small steps, relaxing
  // at each, so the packing stays homogeneous.
  const int steps = g0 < 1.0 ? 40 : 0;
  for (int k = 0; k < steps; ++k) {
    double g = g0 + (1.0 - g0) * k / steps;
    for (int it = 0; it < 30; ++it, ++sweeps)
      if (sweep_once(g) <= 1e-2 * o.bead_diameter_px) break;
  }
  // Final relaxation with the discs 2e-5 larger, to an overlap of 1e-5
  // diameters: at their true size the discs then have gaps, which converges
  // much sooner than driving the overlap itself to zero.
  const double tol = 1e-5 * o.bead_diameter_px;
  const int max_sweeps = 200000;
  for (int it = 0; it < max_sweeps; ++it, ++sweeps)
    if (sweep_once(1.0 + 2e-5) <= tol) break;
  double worst = 0.0;
  // The overlap left after the last sweep (pushes may create small new ones).
  grid.build(s.x, s.y);
  for (std::size_t i = 0; i < n; ++i)
    grid.for_neighbours(s.x[i], s.y[i], [&](std::size_t j) {
      if (j <= i) return;
      double dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i];
      grid.min_image(dx, dy);
      double dist = std::hypot(dx, dy);
      worst = std::max(worst, 0.5 * (diam[i] + diam[j]) - dist);
    });
  if (sum) {
    sum->max_overlap_px = std::max(0.0, worst);
    sum->relaxation_sweeps = sweeps + 1;
    sum->packing_fraction = area / d.area();
  }
}

}  // namespace

Scene make_initial_scene(const SynthOptions& options, const FieldSpec& field, int n_frames,
                         SynthSummary* summary) {
  options.validate();
  field.validate();
  double margin = margin_for(options, field, std::max(1, n_frames));
  Domain d = domain_for(options, margin);
  detail::Rng rng(options.seed, detail::kPlacement);
  Scene s;
  SynthSummary local;
  if (options.kind == ImageKind::Particles)
    place_particles(options, d, s, rng);
  else
    place_beads(options, d, s, rng, &local);
  s.margin_px = margin;
  if (options.void_depth_px > 0.0) {
    const double slope = std::tan(options.void_slope_deg * M_PI / 180.0), xc = (options.width_px - 1) / 2.0;
    s.surface_y.resize(static_cast<std::size_t>(options.width_px));
    for (int c = 0; c < options.width_px; ++c)
      s.surface_y[std::size_t(c)] = options.void_depth_px + slope * (c - xc);
  }
  local.n_objects = s.size();
  local.margin_px = margin;
  if (summary) *summary = local;
  return s;
}

void advance_scene(const SynthOptions& options, const FieldSpec& field, Scene& scene, int frame_index,
                   SynthSummary* summary) {
  // Same arithmetic as cumulative_on_grid, so the stored truth is exact.
  for (std::size_t i = 0; i < scene.size(); ++i) {
    auto [u, v] = displacement(field, scene.x[i], scene.y[i]);
    scene.x[i] += u;
    scene.y[i] += v;
  }
  // The free surface moves with the material: each column's surface point
  // goes to (x + u, y + v), and the moved line is resampled at the columns
  // (linearly; beyond its ends it keeps its end rows). Sideways motion
  // matters on a sloped surface: it shifts the line by u tan(slope).
  if (!scene.surface_y.empty()) {
    const std::size_t n = scene.surface_y.size();
    std::vector<double> mx(n), my(n);
    for (std::size_t c = 0; c < n; ++c) {
      const auto [u, v] = displacement(field, static_cast<double>(c), scene.surface_y[c]);
      mx[c] = static_cast<double>(c) + u;
      my[c] = scene.surface_y[c] + v;
    }
    std::size_t k = 0;
    for (std::size_t c = 0; c < n; ++c) {
      const double x = static_cast<double>(c);
      while (k + 2 < n && mx[k + 1] < x) ++k;
      if (x <= mx.front())
        scene.surface_y[c] = my.front();
      else if (x >= mx.back())
        scene.surface_y[c] = my.back();
      else {
        const double t = mx[k + 1] > mx[k] ? std::clamp((x - mx[k]) / (mx[k + 1] - mx[k]), 0.0, 1.0) : 0.0;
        scene.surface_y[c] = my[k] + t * (my[k + 1] - my[k]);
      }
    }
  }
  std::fill(scene.born.begin(), scene.born.end(), 0);
  if (options.kind != ImageKind::Particles || options.out_of_plane_loss <= 0.0) return;
  // Out-of-plane loss: a particle leaves the light sheet and a new one enters
  // at a random place, keeping the density (Raffel et al. 2018, sec. 6.1).
  Domain d = domain_for(options, scene.margin_px);
  detail::Rng rng(options.seed, detail::kLossBase + static_cast<std::uint64_t>(frame_index));
  for (std::size_t i = 0; i < scene.size(); ++i) {
    if (rng.uniform() >= options.out_of_plane_loss) continue;
    scene.x[i] = rng.uniform(d.x0, d.x1);
    scene.y[i] = rng.uniform(d.y0, d.y1);
    scene.intensity[i] = draw_particle_intensity(options, rng);
    scene.born[i] = 1;
    if (summary) ++summary->replaced;
  }
}

Sequence make_sequence(const SynthOptions& options, const FieldSpec& field, int n_frames) {
  core::check_range("n_frames", n_frames, 1, 100000);
  Sequence seq;
  Scene s = make_initial_scene(options, field, n_frames, &seq.summary);
  for (int k = 0; k < n_frames; ++k) {
    if (k > 0) advance_scene(options, field, s, k, &seq.summary);
    seq.frames.push_back(render_frame(options, s, k));
    seq.scenes.push_back(s);
  }
  return seq;
}

}  // namespace shearlab::synth
