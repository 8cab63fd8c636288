// The camera's view of the wall (wall_view.hpp): an orthographic z-buffer
// raster of the recorded beads at sub-sample resolution, shaded as shiny
// metal spheres, then blur and sensor noise.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "shearlab/core/error.hpp"
#include "shearlab/core/image_io.hpp"
#include "shearlab/dem/wall_view.hpp"

namespace shearlab::dem {

namespace {

/// A uniform number in [0, 1) from a bead id and the seed (splitmix64), so a
/// bead keeps its brightness in every frame.
double bead_uniform(std::int64_t id, std::uint64_t seed) {
  std::uint64_t z = static_cast<std::uint64_t>(id) * 0x9E3779B97F4A7C15ull + seed * 0xBF58476D1CE4E5B9ull + 1;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

}  // namespace

CameraView camera_view(const WallView& view, const CameraOptions& o) {
  CameraView c;
  c.x_min_m = o.x_min_m;
  c.width_m = o.width_m > 0 ? o.width_m : view.box_length_m;
  c.z_min_m = o.z_min_m;
  if (o.height_m > 0) {
    c.height_m = o.height_m;
  } else {
    double top = 0;
    for (const auto& f : view.frames) top = std::max(top, f.platen_z_m);
    c.height_m = top - o.z_min_m;
  }
  c.px_per_m = o.px_per_mm * 1000.0;
  c.mirrored = view.wall == "y_max";
  c.width_px = static_cast<int>(std::lround(c.width_m * c.px_per_m));
  c.height_px = static_cast<int>(std::lround(c.height_m * c.px_per_m));
  return c;
}

RenderedFrame render_wall_frame(const WallView& view, std::size_t k, const CameraOptions& o, bool shade) {
  if (k >= view.frames.size())
    throw InputError("wall view frame " + std::to_string(k) + " does not exist: '" + view.path + "' holds " +
                     std::to_string(view.frames.size()));
  const CameraView cam = camera_view(view, o);
  const int W = cam.width_px, H = cam.height_px;
  if (W < 1 || H < 1 || static_cast<double>(W) * H > 4.0e8)
    throw ConfigError("render.camera: the field of view gives a " + std::to_string(W) + " x " +
                      std::to_string(H) +
                      " px image; set px_per_mm, width_m and height_m to give 1 px to 4e8 px");
  const WallFrame& fr = view.frames[k];
  const int ss = o.supersample;
  const int sw = W * ss, sh = H * ss;
  const double s = cam.px_per_m;
  const double R = view.radius_m * s, d = 2 * view.radius_m;

  // Beads in camera pixels: centre column and row, depth of the centre
  // behind the wall's inner face (m).
  const std::size_t n = fr.size();
  std::vector<double> cx(n), cy(n), cdepth(n);
  for (std::size_t b = 0; b < n; ++b) {
    cx[b] = cam.column(fr.position_m[3 * b]);
    cy[b] = cam.row(fr.position_m[3 * b + 2]);
    cdepth[b] = std::abs(fr.position_m[3 * b + 1] - view.wall_y_m);
  }
  // z-buffer over sub-samples: the visible surface is the nearest sphere cap.
  RenderedFrame out;
  out.supersample = ss;
  out.bead_at.assign(static_cast<std::size_t>(sw) * sh, -1);
  std::vector<float> zbuf(out.bead_at.size(), std::numeric_limits<float>::infinity());
  for (std::size_t b = 0; b < n; ++b) {
    // Sub-sample (i, j) sits at pixel coordinates ((j + 1/2) / ss - 1/2, ...).
    const int j0 = std::max(0, static_cast<int>(std::floor((cx[b] - R + 0.5) * ss - 0.5)));
    const int j1 = std::min(sw - 1, static_cast<int>(std::ceil((cx[b] + R + 0.5) * ss - 0.5)));
    const int i0 = std::max(0, static_cast<int>(std::floor((cy[b] - R + 0.5) * ss - 0.5)));
    const int i1 = std::min(sh - 1, static_cast<int>(std::ceil((cy[b] + R + 0.5) * ss - 0.5)));
    for (int i = i0; i <= i1; ++i) {
      const double py = (i + 0.5) / ss - 0.5 - cy[b];
      for (int j = j0; j <= j1; ++j) {
        const double px = (j + 0.5) / ss - 0.5 - cx[b];
        const double rho2 = px * px + py * py;
        if (rho2 >= R * R) continue;
        const auto depth = static_cast<float>(cdepth[b] - std::sqrt(R * R - rho2) / s);
        const std::size_t q = static_cast<std::size_t>(i) * sw + j;
        if (depth < zbuf[q]) {
          zbuf[q] = depth;
          out.bead_at[q] = static_cast<std::int32_t>(b);
        }
      }
    }
  }
  if (!shade) return out;  // what is seen, for the truth: no picture needed
  // Shading in camera axes (right, up, towards the camera); the view
  // direction is +c (orthographic), h the Blinn-Phong half vector.
  const auto& ld = o.light_direction;
  const double ln = std::sqrt(ld[0] * ld[0] + ld[1] * ld[1] + ld[2] * ld[2]);
  const double lx = ld[0] / ln, ly = ld[1] / ln, lz = ld[2] / ln;
  double hx = lx, hy = ly, hz = lz + 1.0;
  const double hn = std::sqrt(hx * hx + hy * hy + hz * hz);
  hx /= hn;
  hy /= hn;
  hz /= hn;
  std::vector<double> bright(n);
  for (std::size_t b = 0; b < n; ++b)
    bright[b] = 1.0 + o.brightness_spread * (2.0 * bead_uniform(fr.id[b], o.seed) - 1.0);
  const double full = o.bit_depth == 16 ? 65535.0 : 255.0;
  out.image = core::ImageF(W, H, 0.0f);
  const double inv_ss2 = 1.0 / (ss * ss);
  for (int i = 0; i < H; ++i)
    for (int j = 0; j < W; ++j) {
      double acc = 0;
      for (int a = 0; a < ss; ++a)
        for (int c = 0; c < ss; ++c) {
          const std::size_t q = static_cast<std::size_t>(i * ss + a) * sw + (j * ss + c);
          const int b = out.bead_at[q];
          if (b < 0) {
            acc += o.background;
            continue;
          }
          const double px = (j * ss + c + 0.5) / ss - 0.5 - cx[b], py = (i * ss + a + 0.5) / ss - 0.5 - cy[b];
          const double nx = px / R, ny = -py / R, nz = std::sqrt(std::max(0.0, 1.0 - nx * nx - ny * ny));
          const double lam = std::max(0.0, nx * lx + ny * ly + nz * lz);
          const double spec = std::pow(std::max(0.0, nx * hx + ny * hy + nz * hz), o.shininess);
          const double fall = std::exp(-o.depth_falloff * std::max(0.0, static_cast<double>(zbuf[q])) / d);
          acc += (bright[b] * (o.ambient + o.diffuse * lam) + o.specular * spec) * fall;
        }
      out.image.at(i, j) = static_cast<float>(full * o.exposure * (acc * inv_ss2 + o.reflection));
    }
  core::gaussian_blur(out.image, o.blur_px);
  if (o.noise > 0) {
    std::mt19937_64 rng(o.seed + static_cast<std::uint64_t>(fr.frame));
    std::normal_distribution<double> g(0.0, o.noise * full);
    for (float& p : out.image.data) p = static_cast<float>(std::clamp(p + g(rng), 0.0, full));
  } else {
    for (float& p : out.image.data) p = std::clamp(p, 0.0f, static_cast<float>(full));
  }
  return out;
}

}  // namespace shearlab::dem
