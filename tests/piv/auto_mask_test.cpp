// The automatic mask (mask.auto_mask): on sand below a black void whose
// surface moves (synth's void_depth_px), the void gets no valid and no
// replaced vector, the textured sand stays >= 90 % valid; saturated glare and
// out-of-range means are excluded; the noise estimate is right
// (docs/piv.md, "Automatic mask").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "shearlab/core/error.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/piv/piv.hpp"
#include "shearlab/synth/synth.hpp"
#include "test_util.hpp"

using namespace shearlab;
using namespace shearlab::piv;

namespace {

struct VoidScore {
  long void_nodes = 0, void_valid = 0, void_replaced = 0, sand_nodes = 0, sand_valid = 0;
};

VoidScore score_void(bool beads, double noise, bool auto_mask) {
  synth::SynthOptions so;
  so.width_px = 384;
  so.height_px = 320;
  so.noise_sigma = noise;
  so.void_depth_px = 110;
  so.void_slope_deg = 10;
  so.seed = 9;
  if (beads) {
    so.kind = synth::ImageKind::Beads;
    so.bead_diameter_px = 14;
  }
  synth::FieldSpec fs;
  fs.kind = synth::FieldKind::TanhBand;
  fs.U_px = 2.0;
  fs.w_px = 20;
  fs.y0_px = 220;
  fs.dilation_px = 0.8;  // the surface rises 0.8 px a frame
  const auto seq = synth::make_sequence(so, fs, 3);
  core::Json j = to_json(PivOptions{});
  if (beads) j.merge_patch(preset_json("beads"));
  j["mask"]["auto_mask"] = auto_mask;
  const PivOptions o = options_from_json(j);
  const Analyzer an(o, so.width_px, so.height_px);
  VoidScore s;
  for (int k = 0; k < 2; ++k) {
    const auto r = an.analyze(seq.frames[k], seq.frames[k + 1]);
    const auto& f = r.field;
    const auto& rep = f.extra.at("replaced");
    const double half = (o.windows_px.back() - 1) / 2.0;
    const auto& surf = seq.scenes[k + 1].surface_y;  // the higher of the pair's two surfaces
    for (std::size_t i = 0; i < f.ny(); ++i)
      for (std::size_t jx = 0; jx < f.nx(); ++jx) {
        double top = 1e30, bottom = -1e30;
        for (int c = int(f.x[jx] - half); c <= int(f.x[jx] + half); ++c) {
          top = std::min(top, surf[std::size_t(c)]);
          bottom = std::max(bottom, surf[std::size_t(c)]);
        }
        const std::size_t n = f.index(i, jx);
        if (f.y[i] + half < top) {
          ++s.void_nodes;
          s.void_valid += f.valid[n];
          s.void_replaced += rep[n] > 0;
        } else if (f.y[i] - half > bottom + 2) {
          ++s.sand_nodes;
          s.sand_valid += f.valid[n];
        }
      }
  }
  return s;
}

}  // namespace

TEST(PivAutoMask, SandBelowAMovingVoidSurfaceGetsNoVoidVectorsAndKeepsTheSand) {
  for (bool beads : {true, false})
    for (double noise : {2.0, 8.0}) {
      SCOPED_TRACE(std::string(beads ? "beads" : "particles") + ", noise " + std::to_string(noise));
      const VoidScore s = score_void(beads, noise, true);
      ASSERT_GT(s.void_nodes, 50);
      ASSERT_GT(s.sand_nodes, 200);
      EXPECT_EQ(s.void_valid, 0);
      EXPECT_EQ(s.void_replaced, 0);
      EXPECT_GE(double(s.sand_valid) / s.sand_nodes, 0.9);
    }
}

TEST(PivAutoMask, NoiseSigmaIsEstimatedOnTexturedImages) {
  synth::SynthOptions so;
  so.width_px = so.height_px = 256;
  so.quantize = false;
  for (double noise : {2.0, 6.0}) {
    so.noise_sigma = noise;
    synth::FieldSpec fs;
    const auto seq = synth::make_sequence(so, fs, 1);
    EXPECT_NEAR(noise_sigma(seq.frames[0]), noise, 0.25 * noise);
  }
}

TEST(PivAutoMask, SaturatedGlareAndOutOfRangeMeansAreExcluded) {
  synth::SynthOptions so;
  so.width_px = so.height_px = 128;
  so.noise_sigma = 2;
  synth::FieldSpec fs;
  auto img = synth::make_sequence(so, fs, 1).frames[0];
  // Glare: a saturated disc of radius 20 px; a grey plateau with its own
  // texture at mean ~ 180 in the top-left corner.
  std::mt19937 rng(1);
  std::normal_distribution<float> n(0.f, 10.f);
  for (int r = 0; r < 128; ++r)
    for (int c = 0; c < 128; ++c) {
      if (std::hypot(r - 90, c - 90) < 20) img.at(r, c) = 255;
      if (r < 30 && c < 30) img.at(r, c) = 180 + n(rng);
    }
  MaskOptions mo;
  Mask m;
  m.width = m.height = m.roi_x1 = m.roi_y1 = 128;
  add_auto_mask(mo, img, img, m);
  EXPECT_TRUE(m.excluded[90 * 128 + 90]);   // the glare's centre
  EXPECT_FALSE(m.excluded[15 * 128 + 15]);  // textured plateau: kept by default
  EXPECT_FALSE(m.excluded[50 * 128 + 20]);  // particles
  mo.auto_mean_range = {0, 150};
  Mask m2;
  m2.width = m2.height = m2.roi_x1 = m2.roi_y1 = 128;
  add_auto_mask(mo, img, img, m2);
  EXPECT_TRUE(m2.excluded[15 * 128 + 15]);
  EXPECT_FALSE(m2.excluded[50 * 128 + 20]);
}

// A 12-bit camera in 16-bit files (values up to 4095): the thresholds scale
// by 4095 / 255, not 65535 / 255, so the texture stays and the void goes.
TEST(PivAutoMask, TwelveBitImagesKeepTheirTextureAndLoseTheirVoid) {
  synth::SynthOptions so;
  so.width_px = so.height_px = 128;
  so.noise_sigma = 2;
  so.void_depth_px = 40;
  synth::FieldSpec fs;
  auto img = synth::make_sequence(so, fs, 1).frames[0];
  for (float& v : img.data) v *= 4095.0f / 255.0f;
  MaskOptions mo;
  Mask m;
  m.width = m.height = m.roi_x1 = m.roi_y1 = 128;
  add_auto_mask(mo, img, img, m);
  std::size_t sand = 0, sand_masked = 0, void_masked = 0;
  for (int r = 0; r < 128; ++r)
    for (int c = 0; c < 128; ++c) {
      const bool ex = m.excluded[std::size_t(r) * 128 + c];
      if (r < 30) void_masked += ex;
      if (r > 50) {
        ++sand;
        sand_masked += ex;
      }
    }
  EXPECT_EQ(void_masked, 30u * 128u);
  EXPECT_LT(double(sand_masked) / sand, 0.05);
}

namespace {
// A sequence of particles moving (1.5, 0.5) px a frame with a static
// textured band (x < 80: particles frozen in frame 0, as a marked wall
// would be) and the image's noise redrawn in every frame.
std::vector<core::ImageF> moving_with_static_band(int frames) {
  synth::SynthOptions so;
  so.width_px = 256;
  so.height_px = 192;
  so.noise_sigma = 2.0;
  so.seed = 5;
  synth::FieldSpec fs;
  fs.u0_px = 1.5;
  fs.v0_px = 0.5;
  auto seq = synth::make_sequence(so, fs, frames);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 2.0f);
  for (int k = 1; k < frames; ++k)
    for (int r = 0; r < so.height_px; ++r)
      for (int c = 0; c < 80; ++c) {
        const std::size_t q = std::size_t(r) * so.width_px + c;
        seq.frames[k].data[q] = std::clamp(seq.frames[0].data[q] + noise(rng), 0.0f, 255.0f);
      }
  return seq.frames;
}
}  // namespace

TEST(PivAutoMask, StaticTexturedRegionsOfASequenceAreMaskedAndMovingOnesKept) {
  const auto frames = moving_with_static_band(8);
  MaskOptions mo;
  mo.auto_static = true;
  const auto ex = static_mask(
      mo, 8, [&](int i) { return frames[std::size_t(i)]; }, 256, 192);
  long band = 0, band_ex = 0, moving = 0, moving_ex = 0;
  for (int r = 0; r < 192; ++r)
    for (int c = 0; c < 256; ++c) {
      const bool e = ex[std::size_t(r) * 256 + c];
      if (c < 80 - 8) band += 1, band_ex += e;  // the box reaches 7 px into the band
      if (c >= 80) moving += 1, moving_ex += e;
    }
  EXPECT_GT(band_ex, band * 99 / 100) << band_ex << " of " << band;  // measured: all
  EXPECT_EQ(moving_ex, 0);
  // Three frames are the least; a pair cannot tell rest from a wall.
  EXPECT_THROW(static_mask(
                   mo, 2, [&](int i) { return frames[std::size_t(i)]; }, 256, 192),
               InputError);
}

// Through the command line: the folder's static band gets no vector with
// --set mask.auto_static=true (and a note saying how much it masked), the
// moving particles keep theirs; without it the band gets valid zeros. A
// single pair is refused in one line.
TEST(PivAutoMask, AutoStaticThroughTheCliMasksTheStaticBandOfAFolder) {
  test::TempDir d;
  const auto frames = moving_with_static_band(6);
  std::filesystem::create_directories(d / "frames");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    cv::Mat m(192, 256, CV_32F, const_cast<float*>(frames[k].data.data())), m8;
    m.convertTo(m8, CV_8U);
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%03zu.png", k);
    ASSERT_TRUE(cv::imwrite(d / "frames" + name, m8));
  }
  for (const bool on : {false, true}) {
    const std::string out = d / (on ? "on.h5" : "off.h5");
    const auto r = test::run_cli("piv " + d / "frames" + " -o " + out + " -q" +
                                 (on ? " --set mask.auto_static=true" : ""));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err.find("auto_static") != std::string::npos, on) << r.err;
    const auto pairs = core::read_piv_pairs(out);
    ASSERT_EQ(pairs.size(), 5u);
    long band = 0, band_valid = 0, moving = 0, moving_valid = 0;
    for (const auto& p : pairs) {
      const auto& f = p.field;
      for (std::size_t i = 0; i < f.ny(); ++i)
        for (std::size_t j = 0; j < f.nx(); ++j) {
          const std::size_t k = f.index(i, j);
          if (f.x[j] + 8 < 80) {
            ++band;
            band_valid += f.valid[k];
            // Zero away from the band's edge (the coarse passes' predictor
            // mixes the moving neighbours in there).
            if (!on && f.valid[k] && f.x[j] + 8 + 32 < 80) {
              EXPECT_LT(std::hypot(f.u[k], f.v[k]), 0.05) << f.x[j] << " " << f.y[i];
            }
          } else if (f.x[j] - 8 > 80 + 16) {
            ++moving;
            moving_valid += f.valid[k];
          }
        }
    }
    if (on) {
      EXPECT_EQ(band_valid, 0) << band;
    } else {
      EXPECT_GT(band_valid, band * 9 / 10) << band;
    }
    EXPECT_GT(moving_valid, moving * 9 / 10) << moving;
  }
  const auto r = test::run_cli("piv " + d / "frames/frame_000.png " + d / "frames/frame_001.png -o " +
                               d / "pair.h5 --set mask.auto_static=true");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("at least 3 frames"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(test::exists(d / "pair.h5"));
}
