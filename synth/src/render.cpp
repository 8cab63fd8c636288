// Rendering a scene: pixel-integrated Gaussian particles or shaded beads.
#include <algorithm>
#include <cmath>

#include "grid.hpp"
#include "rng.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {

namespace {

// Adds the particle spots. Each spot I0 exp(-((x-xp)^2 + (y-yp)^2) / (2 s^2)),
// s = d_p / 4, is averaged exactly over every pixel [j-1/2, j+1/2] x
// [i-1/2, i+1/2]: the integral separates into a product of erf differences
// (the standard PIV image model, Raffel et al. 2018, sec. 6.1), so a spot's
// sum over all pixels is I0 2 pi s^2 and an integer shift of the particle is
// exactly an integer shift of the image.
void add_particles(const SynthOptions& o, const Scene& s, core::ImageF& img, double scale) {
  std::vector<double> ex, ey;
  for (std::size_t p = 0; p < s.size(); ++p) {
    double sigma = 0.25 * s.diameter[p];
    double k = 1.0 / (std::sqrt(2.0) * sigma);
    double norm = sigma * std::sqrt(0.5 * 3.141592653589793238462643);  // integral of exp over a half-erf
    // 5 sigma truncation: the tail left out is below 6e-7 of the spot.
    double reach = 5.0 * sigma + 0.5;
    int j0 = std::max(0, static_cast<int>(std::ceil(s.x[p] - reach)));
    int j1 = std::min(o.width_px - 1, static_cast<int>(std::floor(s.x[p] + reach)));
    int i0 = std::max(0, static_cast<int>(std::ceil(s.y[p] - reach)));
    int i1 = std::min(o.height_px - 1, static_cast<int>(std::floor(s.y[p] + reach)));
    if (j0 > j1 || i0 > i1) continue;
    ex.resize(j1 - j0 + 1);
    ey.resize(i1 - i0 + 1);
    for (int j = j0; j <= j1; ++j)
      ex[j - j0] = norm * (std::erf((j + 0.5 - s.x[p]) * k) - std::erf((j - 0.5 - s.x[p]) * k));
    for (int i = i0; i <= i1; ++i)
      ey[i - i0] = norm * (std::erf((i + 0.5 - s.y[p]) * k) - std::erf((i - 0.5 - s.y[p]) * k));
    double amp = s.intensity[p] * scale;
    for (int i = i0; i <= i1; ++i) {
      double a = amp * ey[i - i0];
      float* row = &img.data[static_cast<std::size_t>(i) * o.width_px];
      for (int j = j0; j <= j1; ++j) row[j] += static_cast<float>(a * ex[j - j0]);
    }
  }
}

// Shading of a sphere seen from above under one distant light: ambient plus
// Lambert diffuse plus a Blinn-Phong highlight (Blinn 1977). Image y points
// down, so the light from the upper left has a negative y component.
struct Shading {
  double lx, ly, lz;  // unit vector towards the light
  double hx, hy, hz;  // unit half vector between light and viewer (0, 0, 1)
  double ambient = 0.12, diffuse = 0.88, specular = 0.9, shininess = 40.0;
  Shading() {
    double x = -0.45, y = -0.55, z = 1.0, n = std::sqrt(x * x + y * y + z * z);
    lx = x / n;
    ly = y / n;
    lz = z / n;
    double a = lx, b = ly, c = lz + 1.0, m = std::sqrt(a * a + b * b + c * c);
    hx = a / m;
    hy = b / m;
    hz = c / m;
  }
};

// Beads: at each sub-sample the visible surface is the highest sphere cap
// (overlapping beads, possible after they moved, intersect naturally); the
// gaps between discs show the background. Supersampling s x s per pixel makes
// the image vary smoothly with sub-pixel motion.
void draw_beads(const SynthOptions& o, const Scene& s, core::ImageF& img, double scale) {
  // Beads touching the image only.
  std::vector<double> bx, by, br, bb;
  double rmax = 0.0;
  for (std::size_t p = 0; p < s.size(); ++p) {
    double r = 0.5 * s.diameter[p];
    if (s.x[p] + r < -0.5 || s.x[p] - r > o.width_px - 0.5 || s.y[p] + r < -0.5 ||
        s.y[p] - r > o.height_px - 0.5)
      continue;
    bx.push_back(s.x[p]);
    by.push_back(s.y[p]);
    br.push_back(r);
    bb.push_back(s.intensity[p]);
    rmax = std::max(rmax, r);
  }
  const Shading sh;
  const int ss = o.supersampling;
  const double bg = o.background;
  const float fbg = static_cast<float>(bg * scale);
  std::fill(img.data.begin(), img.data.end(), fbg);
  if (bx.empty()) return;
  detail::Domain dom{-0.5 - rmax, o.width_px - 0.5 + rmax, -0.5 - rmax, o.height_px - 0.5 + rmax};
  detail::CellGrid grid(dom, 2.0 * rmax + 1.0);
  grid.build(bx, by);
  std::vector<std::size_t> cand;
  const double reach = 0.75;  // a pixel's sub-samples lie within 0.71 px of its centre
  for (int i = 0; i < o.height_px; ++i)
    for (int j = 0; j < o.width_px; ++j) {
      cand.clear();
      grid.for_neighbours(j, i, [&](std::size_t q) {
        double dx = j - bx[q], dy = i - by[q], rr = br[q] + reach;
        if (dx * dx + dy * dy < rr * rr) cand.push_back(q);
      });
      if (cand.empty()) continue;
      double acc = 0.0;
      for (int a = 0; a < ss; ++a) {
        double y = i - 0.5 + (a + 0.5) / ss;
        for (int b = 0; b < ss; ++b) {
          double x = j - 0.5 + (b + 0.5) / ss;
          double best_z = -1.0, value = bg;
          for (std::size_t q : cand) {
            double dx = x - bx[q], dy = y - by[q], r2 = br[q] * br[q];
            double rho2 = dx * dx + dy * dy;
            if (rho2 >= r2) continue;
            double z = std::sqrt(r2 - rho2);
            if (z <= best_z) continue;
            best_z = z;
            double inv = 1.0 / br[q];
            double nx = dx * inv, ny = dy * inv, nz = z * inv;
            double lam = std::max(0.0, nx * sh.lx + ny * sh.ly + nz * sh.lz);
            double spec = std::pow(std::max(0.0, nx * sh.hx + ny * sh.hy + nz * sh.hz), sh.shininess);
            value =
                bg + o.bead_brightness * bb[q] * (sh.ambient + sh.diffuse * lam) + 255.0 * sh.specular * spec;
          }
          acc += value;
        }
      }
      img.at(i, j) = static_cast<float>(acc / (ss * ss) * scale);
    }
}

}  // namespace

core::ImageF render_frame(const SynthOptions& o, const Scene& scene, int frame_index) {
  o.validate();
  const double scale = o.full_scale() / 255.0;
  core::ImageF img(o.width_px, o.height_px, static_cast<float>(o.background * scale));
  if (o.kind == ImageKind::Particles)
    add_particles(o, scene, img, scale);
  else
    draw_beads(o, scene, img, scale);
  if (!scene.surface_y.empty()) {
    // Above the surface: the void; the row the line cuts is blended by the
    // share of the pixel (rows span [r - 0.5, r + 0.5]) it covers.
    const float level = static_cast<float>(o.void_level * scale);
    for (int c = 0; c < o.width_px; ++c) {
      const double ys = scene.surface_y[std::size_t(c)];
      for (int r = 0; r < o.height_px && r - 0.5 < ys; ++r) {
        const float f = static_cast<float>(std::clamp(ys - (r - 0.5), 0.0, 1.0));
        img.at(r, c) = (1.0f - f) * img.at(r, c) + f * level;
      }
    }
  }
  const double top = o.full_scale();
  const bool noisy = o.noise_sigma > 0.0;
  detail::Rng rng(o.seed, detail::kNoiseBase + static_cast<std::uint64_t>(std::max(0, frame_index)));
  const double sigma = o.noise_sigma * scale;
  for (float& p : img.data) {
    double v = p;
    if (noisy) v += sigma * rng.normal();
    v = std::clamp(v, 0.0, top);
    if (o.quantize) v = std::floor(v + 0.5);
    p = static_cast<float>(v);
  }
  return img;
}

}  // namespace shearlab::synth
