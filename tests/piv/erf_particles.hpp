// A synthetic PIV pair generator independent of synth, for the tests that
// must not share the project's own image model: Gaussian particles
// integrated over each pixel with erf, random diameters (3 +- 0.6 px) and
// peak intensities (120-250), 0.02 particles per pixel, rounded to whole
// grey levels, with optional sensor noise, out-of-plane loss and a reduced
// dynamic range.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "shearlab/core/field.hpp"

namespace shearlab::piv::testing {

/// Displacement u(x, y), v(x, y) in px.
using DisplacementField = std::function<void(double x, double y, double& u, double& v)>;

struct ErfPairOptions {
  int size_px = 320;          ///< square images
  double noise_grey = 0.0;    ///< sensor noise sigma, grey levels of the 0-255 scale
  double loss = 0.0;          ///< share of A's particles absent from B (out of plane), replaced by new ones
  double full_scale = 255.0;  ///< grey value of the 0-255 scale's top: 15 renders a 4-bit range
  unsigned seed = 11;
};

/// Renders A with particles at x - u/2 and B at x + u/2 (u at the particle).
inline void render_erf_pair(const DisplacementField& f, const ErfPairOptions& o, core::ImageF& A,
                            core::ImageF& B) {
  const int S = o.size_px;
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> pos(-10.0, S + 10.0), inten(120.0, 250.0), unit(0.0, 1.0);
  std::normal_distribution<double> diam(3.0, 0.6), noise(0.0, o.noise_grey);
  std::vector<double> a(std::size_t(S) * S, 0.0), b(a.size(), 0.0);
  auto draw = [&](std::vector<double>& img, double cx, double cy, double s, double I) {
    const int x0 = std::max(0, int(std::floor(cx - 4 * s))), x1 = std::min(S - 1, int(std::ceil(cx + 4 * s)));
    const int y0 = std::max(0, int(std::floor(cy - 4 * s))), y1 = std::min(S - 1, int(std::ceil(cy + 4 * s)));
    const double k = 1.0 / (std::sqrt(2.0) * s);
    for (int r = y0; r <= y1; ++r) {
      const double fy = std::erf((r + 0.5 - cy) * k) - std::erf((r - 0.5 - cy) * k);
      for (int c = x0; c <= x1; ++c) {
        const double fx = std::erf((c + 0.5 - cx) * k) - std::erf((c - 0.5 - cx) * k);
        img[std::size_t(r) * S + c] += I * (M_PI / 2) * s * s * fx * fy;
      }
    }
  };
  const int n = static_cast<int>(0.02 * S * S);
  for (int p = 0; p < n; ++p) {
    const double x = pos(rng), y = pos(rng);
    const double s = std::clamp(diam(rng), 1.5, 6.0) / 4.0, I = inten(rng);
    double u, v;
    f(x, y, u, v);
    draw(a, x - 0.5 * u, y - 0.5 * v, s, I);
    if (unit(rng) < o.loss)
      draw(b, pos(rng), pos(rng), s, I);  // left the sheet; another one came in
    else
      draw(b, x + 0.5 * u, y + 0.5 * v, s, I);
  }
  const double scale = o.full_scale / 255.0;
  for (auto* im : {&A, &B}) {
    im->width = im->height = S;
    im->data.assign(a.size(), 0.0f);
  }
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double na = o.noise_grey > 0 ? noise(rng) : 0.0, nb = o.noise_grey > 0 ? noise(rng) : 0.0;
    A.data[k] = static_cast<float>(std::clamp(std::round((a[k] + na) * scale), 0.0, o.full_scale));
    B.data[k] = static_cast<float>(std::clamp(std::round((b[k] + nb) * scale), 0.0, o.full_scale));
  }
}

}  // namespace shearlab::piv::testing
