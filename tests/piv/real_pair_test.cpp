// A real PIV recording (PIVlab's Karman wake pair, tests/data/pivlab, MIT):
// no ground truth comes with it, so truth is made from its own texture. Frame
// A shifted by a known sub-pixel amount through the Fourier shift theorem
// (exact for a band-limited image, periodic at the borders) gives a pair of
// real particle images with an exactly known displacement.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <opencv2/core.hpp>

#include "piv_test_util.hpp"

using namespace shearlab;
using namespace shearlab::piv;
using namespace shearlab::piv::testing;

namespace {

const std::string kA = "/pivlab/PIVlab_Karman_01.bmp";
const std::string kB = "/pivlab/PIVlab_Karman_02.bmp";

/// The image moved by (dx, dy) px (content at x appears at x + dx).
core::ImageF fourier_shift(const core::ImageF& img, double dx, double dy) {
  cv::Mat src(img.height, img.width, CV_32F, const_cast<float*>(img.data.data()));
  cv::Mat spec;
  cv::dft(src, spec, cv::DFT_COMPLEX_OUTPUT);
  const int w = img.width, h = img.height;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      // Signed frequencies; the Nyquist bin of an even size is kept real so
      // the result stays real.
      const int kr = r <= h / 2 ? r : r - h, kc = c <= w / 2 ? c : c - w;
      double phase = -2.0 * M_PI * (double(kc) * dx / w + double(kr) * dy / h);
      auto& z = spec.at<cv::Vec2f>(r, c);
      std::complex<double> v(z[0], z[1]);
      if ((w % 2 == 0 && c == w / 2) || (h % 2 == 0 && r == h / 2)) {
        v *= std::cos(phase);
      } else {
        v *= std::polar(1.0, phase);
      }
      z = cv::Vec2f(float(v.real()), float(v.imag()));
    }
  cv::Mat out;
  cv::idft(spec, out, cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  core::ImageF res(w, h);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) res.at(r, c) = out.at<float>(r, c);
  return res;
}

}  // namespace

TEST(PivRealPair, KnownSubPixelShiftOfARealRecordingIsRecovered) {
  const auto a = load_image(test::data_dir() + kA);
  ASSERT_EQ(a.width, 1024);
  ASSERT_EQ(a.height, 765);
  for (const auto& [dx, dy] : {std::pair{0.3, -0.7}, std::pair{1.45, 0.25}}) {
    const auto b = fourier_shift(a, dx, dy);
    const auto r = analyze(a, b, PivOptions{});
    // Three vectors from the edge: the periodic shift wraps the border strip.
    const auto e = errors(
        r.field,
        [&](double, double, double& u, double& v) {
          u = dx;
          v = dy;
        },
        3);
    EXPECT_GE(valid_fraction(r.field), 0.95) << dx << "," << dy;
    EXPECT_LE(e.outliers, e.n / 200) << dx << "," << dy;
    EXPECT_LE(e.rms(), 0.03) << dx << "," << dy << " rms_u " << e.rms_u << " rms_v " << e.rms_v;
    // Measured: |bias| 0.011-0.015 px, changing sign with the fractional
    // shift (pulled towards whole pixels: these recorded particles are small,
    // so the images are not fully band-limited). The synthetic set stays
    // within 0.005 px (accuracy_test.cpp); 0.02 px bounds the real case.
    EXPECT_LE(std::abs(e.bias_u), 0.02) << dx << "," << dy << " bias_u " << e.bias_u;
    EXPECT_LE(std::abs(e.bias_v), 0.02) << dx << "," << dy << " bias_v " << e.bias_v;
  }
}

// On the real pair itself: almost every window correlates, and the field
// measured B -> A is the negative of A -> B (the window deformation is
// centred, so both directions see the same mid-point images).
TEST(PivRealPair, RealWakePairIsValidAndAntisymmetricUnderFrameSwap) {
  const auto a = load_image(test::data_dir() + kA), b = load_image(test::data_dir() + kB);
  const auto fwd = analyze(a, b, PivOptions{}).field;
  const auto bwd = analyze(b, a, PivOptions{}).field;
  ASSERT_EQ(fwd.size(), bwd.size());
  EXPECT_GE(valid_fraction(fwd), 0.95);
  int both = 0, far = 0;
  for (std::size_t k = 0; k < fwd.size(); ++k) {
    if (!fwd.valid[k] || !bwd.valid[k]) continue;
    ++both;
    if (std::hypot(fwd.u[k] + bwd.u[k], fwd.v[k] + bwd.v[k]) > 0.05) ++far;
  }
  EXPECT_GT(both, int(0.9 * fwd.size()));
  EXPECT_LE(far, both / 100) << far << " of " << both << " nodes differ by > 0.05 px";
}
