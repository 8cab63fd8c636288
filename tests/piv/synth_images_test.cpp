// Bead images and shear bands from shearlab::synth (known exact fields).
#include <gtest/gtest.h>

#include "piv_test_util.hpp"
#include "shearlab/synth/synth.hpp"

using namespace shearlab;
using namespace shearlab::piv;
using namespace shearlab::piv::testing;

namespace {
PivOptions beads_options() {
  core::Json j = to_json(PivOptions{});
  j.merge_patch(preset_json("beads"));
  return options_from_json(j);
}

synth::SynthOptions bead_images(int w, int h, std::uint64_t seed) {
  synth::SynthOptions s;
  s.kind = synth::ImageKind::Beads;
  s.width_px = w;
  s.height_px = h;
  s.bead_diameter_px = 14.0;  // 2 mm beads at 7 px/mm
  s.noise_sigma = 2.0;
  s.seed = seed;
  return s;
}

Errors run_case(const synth::SynthOptions& so, const synth::FieldSpec& fs, const PivOptions& o,
                PivResult* out = nullptr) {
  const auto seq = synth::make_sequence(so, fs, 2);
  auto r = analyze(seq.frames[0], seq.frames[1], o);
  const Errors e = errors(r.field, [&](double x, double y, double& u, double& v) {
    const auto d = synth::displacement(fs, x, y);
    u = d.first;
    v = d.second;
  });
  if (out) *out = std::move(r);
  return e;
}
}  // namespace

TEST(PivSynthImages, BeadImagesUniformSubPixelShiftWithBeadsPreset) {
  synth::FieldSpec fs;
  fs.kind = synth::FieldKind::Uniform;
  fs.u0_px = 0.35;
  fs.v0_px = -0.2;
  PivResult r;
  const auto e = run_case(bead_images(384, 384, 11), fs, beads_options(), &r);
  EXPECT_GE(valid_fraction(r.field), 0.95) << r.summary.brief();
  EXPECT_EQ(e.outliers, 0);
  EXPECT_LE(e.rms(), 0.02) << "rms_u " << e.rms_u << " rms_v " << e.rms_v;
  EXPECT_LE(std::abs(e.bias_u), 0.01);
  EXPECT_LE(std::abs(e.bias_v), 0.01);
}

TEST(PivSynthImages, BeadImagesTanhShearBandWithBeadsPreset) {
  synth::FieldSpec fs;
  fs.kind = synth::FieldKind::TanhBand;
  fs.U_px = 3.0;
  fs.w_px = 40.0;  // a band a few beads wide, as in a shear box
  fs.y0_px = 191.5;
  PivResult r;
  const auto e = run_case(bead_images(384, 384, 12), fs, beads_options(), &r);
  EXPECT_GE(valid_fraction(r.field), 0.95) << r.summary.brief();
  EXPECT_LE(e.outliers, 2);
  EXPECT_LE(e.rms(), 0.08) << "rms_u " << e.rms_u << " rms_v " << e.rms_v;
}

TEST(PivSynthImages, ParticleTanhBandWithDilationMeetsTheShearBandGoal) {
  synth::SynthOptions so;  // 512x512 particles, d_p 3 px, 0.02 ppp
  so.seed = 21;
  synth::FieldSpec fs;
  fs.kind = synth::FieldKind::TanhBand;
  fs.U_px = 4.0;
  fs.w_px = 12.0;
  fs.dilation_px = 0.5;
  fs.y0_px = 255.5;
  const auto e = run_case(so, fs, PivOptions{});
  EXPECT_LE(e.outliers, 2);
  EXPECT_LE(e.rms(), 0.04) << "rms_u " << e.rms_u << " rms_v " << e.rms_v;
}
