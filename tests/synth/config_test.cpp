// SynthConfig: its one table gives the JSON form `shearlab synth` reads,
// "centre" reference points, and one error for every invalid key.
#include <gtest/gtest.h>

#include <cmath>

#include "shearlab/core/error.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {
namespace {

std::string config_error(const core::Json& j) {
  try {
    synth_config_from_json(j);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(SynthConfig, DefaultsRoundTripThroughJsonWithCentreReferencePoints) {
  const core::Json j = default_synth_config_json();
  EXPECT_EQ(j["field"]["x0_px"], "centre");
  const SynthConfig c = synth_config_from_json(j);
  EXPECT_EQ(c.field.x0_px, 255.5);
  EXPECT_EQ(to_json(c), to_json(SynthConfig{}));
  core::Json small = j;
  small["image"]["width_px"] = 64;
  small["format"] = "tiff";  // read, written as tif
  const SynthConfig s = synth_config_from_json(small);
  EXPECT_EQ(s.field.x0_px, 31.5);
  EXPECT_EQ(to_json(s)["format"], "tif");
}

TEST(SynthConfig, EveryViolationIsReportedNotJustTheFirst) {
  const std::string m =
      config_error({{"image", {{"width_px", 0}, {"intensity_spread", 300.0}, {"bit_depth", 12}}},
                    {"field", {{"w_px", 0}, {"x0_px", true}}},
                    {"n_frames", 0}});
  EXPECT_EQ(m.rfind("6 invalid values in synth: (1) ", 0), 0u) << m;
  for (const char* part :
       {"synth.image.width_px = 0 is out of range: must be in [1, 16384]",
        "synth.image.bit_depth = 12 is invalid: must be 8 or 16",
        "synth.image.intensity_spread = 300 is out of range: must be in [0, 217.5]; the spread "
        "cannot exceed the mean",
        "synth.field.w_px = 0 is out of range: must be in (0, 1e+09]; the band half-width must "
        "be positive",
        "synth.field.x0_px = true has the wrong type: expected a number (px) or \"centre\"",
        "synth.n_frames = 0 is out of range: must be in [1, 100000]"})
    EXPECT_NE(m.find(part), std::string::npos) << part << "\n" << m;
}

TEST(SynthConfig, NegativeSeedIsAWrongTypeNotAWrappedNumber) {
  EXPECT_EQ(config_error({{"image", {{"seed", -3}}}}),
            "synth.image.seed = -3 has the wrong type: expected a non-negative integer");
  EXPECT_EQ(config_error({{"image", {{"seed", 2.5}}}}),
            "synth.image.seed = 2.5 has the wrong type: expected a non-negative integer");
}

TEST(SynthConfig, NonFiniteFieldValuesAreRefused) {
  FieldSpec f;
  f.U_px = std::nan("");
  try {
    f.validate("synth.field");
    FAIL() << "NaN accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "synth.field.U_px = nan is invalid: must be a finite number");
  }
}

}  // namespace
}  // namespace shearlab::synth
