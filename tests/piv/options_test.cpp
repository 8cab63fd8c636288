// PivOptions: JSON round trip, unknown keys, ranges, presets.
#include "shearlab/piv/options.hpp"

#include <gtest/gtest.h>

#include "shearlab/core/error.hpp"

using namespace shearlab;
using namespace shearlab::piv;

TEST(PivOptions, DefaultsRoundTripThroughJson) {
  PivOptions o;
  o.windows_px = {48, 24};
  o.interpolation = Interpolation::Bicubic;
  o.subpixel = SubPixel::Gauss2D;
  o.mask.polygons = {{{1, 2}, {3, 4}, {5, 7}}};
  const core::Json j = to_json(o);
  const PivOptions back = options_from_json(j);
  EXPECT_EQ(to_json(back), j);
  EXPECT_EQ(back.windows_px, (std::vector<int>{48, 24}));
  EXPECT_EQ(back.subpixel, SubPixel::Gauss2D);
}

TEST(PivOptions, UnknownKeyIsAnErrorNamingIt) {
  core::Json j = {{"validation", {{"median_treshold", 2.0}}}};
  try {
    options_from_json(j);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("median_treshold"), std::string::npos) << e.what();
  }
}

TEST(PivOptions, OutOfRangeValuesNameKeyValueAndRange) {
  try {
    options_from_json({{"overlap", 1.0}});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("piv.overlap = 1"), std::string::npos) << m;
    EXPECT_NE(m.find("[0, 1)"), std::string::npos) << m;
  }
  EXPECT_THROW(options_from_json({{"windows_px", {16, 32}}}), ConfigError);
  EXPECT_THROW(options_from_json({{"windows_px", {4}}}), ConfigError);
  EXPECT_THROW(options_from_json({{"interpolation", "sinc"}}), ConfigError);
  EXPECT_THROW(options_from_json({{"mask", {{"polygons", {{{0, 0}, {1, 1}}}}}}}), ConfigError);
}

TEST(PivOptions, BeadsPresetUsesWindowsSpanningSeveralBeads) {
  core::Json j = to_json(PivOptions{});
  j.merge_patch(preset_json("beads"));
  const PivOptions o = options_from_json(j);
  EXPECT_GE(o.windows_px.back(), 32);  // 2-3 beads of 10-20 px
  EXPECT_THROW(preset_json("nope"), ConfigError);
}
