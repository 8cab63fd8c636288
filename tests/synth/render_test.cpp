// Rendered images: particle spots integrate correctly, sit where they should,
// shift exactly with integer moves; noise, bit depth and seeds behave.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "shearlab/synth/synth.hpp"
#include "test_util.hpp"

namespace shearlab::synth {
namespace {

constexpr double kPi = 3.141592653589793238462643;

SynthOptions exact_options(int w = 64, int h = 64) {
  SynthOptions o;
  o.width_px = w;
  o.height_px = h;
  o.quantize = false;
  return o;
}

Scene one_particle(double x, double y, double d, double i0) {
  Scene s;
  s.x = {x};
  s.y = {y};
  s.diameter = {d};
  s.intensity = {i0};
  s.born = {1};
  return s;
}

double sum(const core::ImageF& im) {
  double s = 0;
  for (float v : im.data) s += v;
  return s;
}

TEST(SynthRender, SpotSumEqualsTheGaussianIntegral) {
  for (double d : {2.0, 3.0, 5.5}) {
    auto o = exact_options();
    core::ImageF im = render_frame(o, one_particle(31.3, 29.8, d, 100.0));
    double sigma = d / 4.0;
    EXPECT_NEAR(sum(im), 100.0 * 2.0 * kPi * sigma * sigma, 1e-4 * 100.0 * 2.0 * kPi * sigma * sigma)
        << "d_p = " << d;
  }
}

TEST(SynthRender, SpotPixelIsTheExactPixelAverage) {
  // Pixel (i, j) holds I0 * Ex(j) * Ey(i) with Ex the erf difference.
  auto o = exact_options();
  const double x = 20.25, y = 40.6, d = 3.0, s = d / 4.0;
  core::ImageF im = render_frame(o, one_particle(x, y, d, 200.0));
  auto e = [&](int k, double c) {
    return s * std::sqrt(kPi / 2) *
           (std::erf((k + 0.5 - c) / (std::sqrt(2.0) * s)) - std::erf((k - 0.5 - c) / (std::sqrt(2.0) * s)));
  };
  for (int i = 38; i <= 43; ++i)
    for (int j = 18; j <= 23; ++j) EXPECT_NEAR(im.at(i, j), 200.0 * e(j, x) * e(i, y), 1e-4);
  // Peak near I0 times the pixel average of a unit Gaussian: below I0.
  EXPECT_LT(im.at(41, 20), 200.0);
}

TEST(SynthRender, SpotCentroidIsTheParticlePositionInImageAxes) {
  auto o = exact_options();
  for (double x : {30.0, 30.2, 30.5, 30.77}) {
    core::ImageF im = render_frame(o, one_particle(x, 25.4, 3.0, 100.0));
    double m = 0, mx = 0, my = 0;
    for (int i = 0; i < im.height; ++i)
      for (int j = 0; j < im.width; ++j) {
        m += im.at(i, j);
        mx += j * im.at(i, j);
        my += i * im.at(i, j);
      }
    EXPECT_NEAR(mx / m, x, 2e-3);
    EXPECT_NEAR(my / m, 25.4, 2e-3);
  }
}

// Renders scene and the scene shifted by (dx, dy) px; B(i + dy, j + dx) must
// equal A(i, j) away from the borders.
double max_shift_mismatch(const SynthOptions& o, const Scene& a, int dx, int dy) {
  Scene b = a;
  for (auto& x : b.x) x += dx;
  for (auto& y : b.y) y += dy;
  core::ImageF ia = render_frame(o, a), ib = render_frame(o, b);
  double worst = 0;
  for (int i = 20; i < o.height_px - 20 - dy; ++i)
    for (int j = 20; j < o.width_px - 20 - dx; ++j)
      worst = std::max(worst, static_cast<double>(std::abs(ib.at(i + dy, j + dx) - ia.at(i, j))));
  return worst;
}

TEST(SynthRender, IntegerShiftOfParticlesIsTheShiftedImage) {
  auto o = exact_options(128, 96);
  FieldSpec f;
  Scene s = make_initial_scene(o, f, 1);
  ASSERT_GT(s.size(), 100u);
  EXPECT_LT(max_shift_mismatch(o, s, 3, 2), 1e-3);
  EXPECT_LT(max_shift_mismatch(o, s, 7, 0), 1e-3);
}

TEST(SynthRender, IntegerShiftOfBeadsIsTheShiftedImage) {
  auto o = exact_options(128, 96);
  o.kind = ImageKind::Beads;
  FieldSpec f;
  Scene s = make_initial_scene(o, f, 1);
  EXPECT_LT(max_shift_mismatch(o, s, 4, 1), 1e-3);
}

TEST(SynthRender, SubPixelBeadMotionChangesTheImageSmoothly) {
  // Supersampling: a 0.1 px move changes the image by much less than a
  // 0.5 px move, and not by zero.
  auto o = exact_options(96, 96);
  o.kind = ImageKind::Beads;
  Scene s = make_initial_scene(o, FieldSpec{}, 1);
  auto moved = [&](double d) {
    Scene b = s;
    for (auto& x : b.x) x += d;
    core::ImageF a = render_frame(o, s), m = render_frame(o, b);
    double e = 0;
    for (std::size_t k = 0; k < a.data.size(); ++k) e += std::abs(a.data[k] - m.data[k]);
    return e / a.data.size();
  };
  double e1 = moved(0.1), e5 = moved(0.5);
  EXPECT_GT(e1, 0.2);
  EXPECT_GT(e5, 3.0 * e1);
}

// Global shift of frame 1 relative to frame 0, estimated independently of
// shearlab's PIV: phase correlation for the integer part, then symmetric
// Lucas-Kanade iterations (Lucas & Kanade 1981) on A at x - d/2 and B at
// x + d/2, both resampled bicubically. Accurate to about 0.01 px here.
cv::Point2d measured_shift(const core::ImageF& a, const core::ImageF& b) {
  cv::Mat ra(a.height, a.width, CV_32F, const_cast<float*>(a.data.data()));
  cv::Mat rb(b.height, b.width, CV_32F, const_cast<float*>(b.data.data()));
  // The same blur on both keeps the shift exactly and makes the images well
  // sampled, so bicubic resampling does not bias the estimate.
  cv::Mat ma, mb;
  cv::GaussianBlur(ra, ma, cv::Size(0, 0), 2.0);
  cv::GaussianBlur(rb, mb, cv::Size(0, 0), 2.0);
  cv::Mat win;
  cv::createHanningWindow(win, ma.size(), CV_32F);
  cv::Point2d d = cv::phaseCorrelate(ma, mb, win);
  d.x = std::round(d.x);
  d.y = std::round(d.y);
  const int m = 16;
  // Own bicubic resampling (Keys 1981, a = -0.5): cv::remap quantises
  // positions to 1/32 px, too coarse for this check.
  auto keys = [](double t) {
    t = std::abs(t);
    if (t < 1) return (1.5 * t - 2.5) * t * t + 1;
    if (t < 2) return ((-0.5 * t + 2.5) * t - 4) * t + 2;
    return 0.0;
  };
  auto warp = [&](const cv::Mat& src, double sx, double sy) {
    cv::Mat out(src.size(), CV_32F, cv::Scalar(0));
    double fx = std::floor(sx), fy = std::floor(sy), tx = sx - fx, ty = sy - fy;
    double wx[4], wy[4];
    for (int k = 0; k < 4; ++k) {
      wx[k] = keys(tx - (k - 1));
      wy[k] = keys(ty - (k - 1));
    }
    for (int i = 2; i < src.rows - 2; ++i)
      for (int j = 2; j < src.cols - 2; ++j) {
        int i0 = i + static_cast<int>(fy) - 1, j0 = j + static_cast<int>(fx) - 1;
        if (i0 < 0 || j0 < 0 || i0 + 3 >= src.rows || j0 + 3 >= src.cols) continue;
        double acc = 0;
        for (int a = 0; a < 4; ++a)
          for (int b = 0; b < 4; ++b) acc += wy[a] * wx[b] * src.at<float>(i0 + a, j0 + b);
        out.at<float>(i, j) = static_cast<float>(acc);
      }
    return out;
  };
  for (int it = 0; it < 20; ++it) {
    // Symmetric: A at x - d/2 and B at x + d/2, so interpolation smooths both alike.
    cv::Mat aw = warp(ma, -0.5 * d.x, -0.5 * d.y), bw = warp(mb, 0.5 * d.x, 0.5 * d.y);
    double gxx = 0, gxy = 0, gyy = 0, bx = 0, by = 0;
    for (int i = m; i < ma.rows - m; ++i)
      for (int j = m; j < ma.cols - m; ++j) {
        double ix = 0.25 * (aw.at<float>(i, j + 1) - aw.at<float>(i, j - 1) + bw.at<float>(i, j + 1) -
                            bw.at<float>(i, j - 1));
        double iy = 0.25 * (aw.at<float>(i + 1, j) - aw.at<float>(i - 1, j) + bw.at<float>(i + 1, j) -
                            bw.at<float>(i - 1, j));
        double e = bw.at<float>(i, j) - aw.at<float>(i, j);
        gxx += ix * ix;
        gxy += ix * iy;
        gyy += iy * iy;
        bx += ix * e;
        by += iy * e;
      }
    double det = gxx * gyy - gxy * gxy;
    d.x -= (gyy * bx - gxy * by) / det;
    d.y -= (gxx * by - gxy * bx) / det;
  }
  return d;
}

TEST(SynthRender, FramesMoveByTheTruthInImageAxes) {
  for (auto kind : {ImageKind::Particles, ImageKind::Beads})
    for (auto [u, v] : {std::pair{0.3, -0.15}, std::pair{1.7, 0.6}}) {
      SynthOptions o;
      o.width_px = 256;
      o.height_px = 256;
      o.kind = kind;
      o.quantize = false;
      FieldSpec f;
      f.u0_px = u;
      f.v0_px = v;
      auto seq = make_sequence(o, f, 2);
      cv::Point2d d = measured_shift(seq.frames[0], seq.frames[1]);
      EXPECT_NEAR(d.x, u, 0.02) << to_string(kind);
      EXPECT_NEAR(d.y, v, 0.02) << to_string(kind);
    }
}

core::ImageF crop_rows(const core::ImageF& im, int r0, int r1) {
  core::ImageF out(im.width, r1 - r0);
  for (int i = r0; i < r1; ++i)
    for (int j = 0; j < im.width; ++j) out.at(i - r0, j) = im.at(i, j);
  return out;
}

TEST(SynthRender, BeadsAboveATanhBandMoveByUAndThoseBelowStay) {
  SynthOptions o;
  o.width_px = 256;
  o.height_px = 256;
  o.kind = ImageKind::Beads;
  o.quantize = false;
  FieldSpec f;
  f.kind = FieldKind::TanhBand;
  f.U_px = 2.5;
  f.w_px = 12.0;
  f.y0_px = 127.5;
  f.dilation_px = 0.3;
  auto seq = make_sequence(o, f, 2);
  cv::Point2d top = measured_shift(crop_rows(seq.frames[0], 0, 72), crop_rows(seq.frames[1], 0, 72));
  cv::Point2d bottom = measured_shift(crop_rows(seq.frames[0], 184, 256), crop_rows(seq.frames[1], 184, 256));
  EXPECT_NEAR(top.x, 2.5, 0.03);
  EXPECT_NEAR(top.y, -0.3, 0.03);
  EXPECT_NEAR(bottom.x, 0.0, 0.03);
  EXPECT_NEAR(bottom.y, 0.0, 0.03);
}

TEST(SynthRender, NoiseHasTheRequestedSigmaAndDiffersBetweenFrames) {
  auto o = exact_options(256, 256);
  o.density_ppp = 0.0;
  o.background = 100.0;
  o.noise_sigma = 5.0;
  Scene empty = make_initial_scene(o, FieldSpec{}, 1);
  ASSERT_EQ(empty.size(), 0u);
  core::ImageF a = render_frame(o, empty, 0), b = render_frame(o, empty, 1);
  double m = 0, q = 0;
  for (float v : a.data) m += v;
  m /= a.data.size();
  for (float v : a.data) q += (v - m) * (v - m);
  double sd = std::sqrt(q / a.data.size());
  EXPECT_NEAR(m, 100.0, 0.1);
  EXPECT_NEAR(sd, 5.0, 0.1);
  EXPECT_NE(a.data, b.data);
}

TEST(SynthRender, SixteenBitIsTheEightBitScaleTimes257AndClipped) {
  auto o = exact_options(64, 64);
  o.density_ppp = 0.05;
  o.intensity_mean = 300.0;  // saturates where spots overlap
  o.intensity_spread = 0.0;
  Scene s = make_initial_scene(o, FieldSpec{}, 1);
  core::ImageF a = render_frame(o, s);
  o.bit_depth = 16;
  core::ImageF b = render_frame(o, s);
  float amax = 0, bmax = 0;
  for (std::size_t k = 0; k < a.data.size(); ++k) {
    EXPECT_NEAR(b.data[k], 257.0 * a.data[k], 1e-3 * 257.0 * (1.0 + a.data[k]));
    amax = std::max(amax, a.data[k]);
    bmax = std::max(bmax, b.data[k]);
  }
  EXPECT_EQ(amax, 255.0f);
  EXPECT_EQ(bmax, 65535.0f);
}

TEST(SynthRender, QuantizedFramesHoldIntegers) {
  SynthOptions o;
  o.width_px = 64;
  o.height_px = 48;
  o.noise_sigma = 2.0;
  Scene s = make_initial_scene(o, FieldSpec{}, 1);
  core::ImageF im = render_frame(o, s);
  for (float v : im.data) ASSERT_EQ(v, std::floor(v));
}

TEST(SynthRender, SameSeedSameImagesOtherSeedOtherImages) {
  SynthOptions o;
  o.width_px = 96;
  o.height_px = 64;
  o.noise_sigma = 3.0;
  o.out_of_plane_loss = 0.1;
  FieldSpec f;
  f.kind = FieldKind::Rotation;
  f.angle_deg = 2.0;
  auto a = make_sequence(o, f, 3), b = make_sequence(o, f, 3);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.frames[k].data, b.frames[k].data);
  o.seed = 2;
  auto c = make_sequence(o, f, 3);
  EXPECT_NE(a.frames[0].data, c.frames[0].data);
  o.seed = 1;
  o.kind = ImageKind::Beads;
  auto d = make_sequence(o, f, 2), e = make_sequence(o, f, 2);
  EXPECT_EQ(d.frames[1].data, e.frames[1].data);
}

TEST(SynthRender, ParticleImagesLookLikeTheAnchorSet) {
  // The anchor set (one image in tests/data/piv_synthetic_anchor) uses the same model:
  // d_p = 3 px, 0.02 ppp, peaks U[180, 255]. Mean grey and the intensity
  // autocorrelation at 1 px lag (which depends on the spot size) must agree.
  std::string path = test::data_dir() + "/piv_synthetic_anchor/uniform_s0.0_A.png";
  cv::Mat ref = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(ref.empty());
  SynthOptions o;
  o.width_px = ref.cols;
  o.height_px = ref.rows;
  core::ImageF ours = render_frame(o, make_initial_scene(o, FieldSpec{}, 1));
  auto stats = [](auto get, int w, int h) {
    double m = 0;
    for (int i = 0; i < h; ++i)
      for (int j = 0; j < w; ++j) m += get(i, j);
    m /= double(w) * h;
    double c0 = 0, c1 = 0;
    for (int i = 0; i < h; ++i)
      for (int j = 0; j + 1 < w; ++j) {
        double a = get(i, j) - m, b = get(i, j + 1) - m;
        c0 += a * a;
        c1 += a * b;
      }
    return std::make_pair(m, c1 / c0);
  };
  auto r = stats([&](int i, int j) { return double(ref.at<std::uint8_t>(i, j)); }, ref.cols, ref.rows);
  auto s = stats([&](int i, int j) { return double(ours.at(i, j)); }, ours.width, ours.height);
  EXPECT_NEAR(s.first, r.first, 0.05 * r.first) << "mean grey ours " << s.first << " anchor " << r.first;
  EXPECT_NEAR(s.second, r.second, 0.03)
      << "lag-1 autocorrelation ours " << s.second << " anchor " << r.second;
}

}  // namespace
}  // namespace shearlab::synth
