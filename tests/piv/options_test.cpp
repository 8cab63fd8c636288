// PivOptions: JSON round trip, unknown keys, ranges, presets.
#include "shearlab/piv/options.hpp"

#include <gtest/gtest.h>

#include <cmath>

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

namespace {
std::string options_error(const core::Json& j) {
  try {
    options_from_json(j);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}
}  // namespace

TEST(PivOptions, EveryViolationIsReportedNotJustTheFirst) {
  const std::string m = options_error({{"overlap", 1.0},
                                       {"threads", -5},
                                       {"windows_px", {16, 32}},
                                       {"validation", {{"median_threshold", 0}, {"min_peak_ratio", 0.5}}}});
  EXPECT_EQ(m.rfind("5 invalid values in piv: (1) ", 0), 0u) << m;
  for (const char* part : {"piv.overlap = 1 is out of range: must be in [0, 1)",
                           "piv.threads = -5 is out of range: must be in [0, 1024]",
                           "piv.validation.median_threshold = 0 is out of range: must be in (0, 100]",
                           "piv.validation.min_peak_ratio = 0.5 is out of range: must be in [1, 100]",
                           "piv.windows_px = [16,32] is invalid: must be non-increasing"})
    EXPECT_NE(m.find(part), std::string::npos) << part << "\n" << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << "one line";
  // Wrong types and unknown keys join the same list.
  const std::string t = options_error({{"overlap", "half"}, {"final_iterations", 99}, {"overlpa", 1}});
  EXPECT_EQ(t.rfind("3 invalid values in piv: ", 0), 0u) << t;
}

// nlohmann would turn 32.5 into 32 and true into 1 without a word.
TEST(PivOptions, FractionsAndBooleansGivenForIntegersAreErrorsNotTruncated) {
  EXPECT_EQ(options_error({{"windows_px", {64, 32.5}}}),
            "piv.windows_px = [64,32.5] has the wrong type: expected a list of integers such as [64,32,16]");
  EXPECT_EQ(options_error({{"final_iterations", true}}),
            "piv.final_iterations = true has the wrong type: expected an integer such as 2");
  EXPECT_EQ(options_error({{"threads", 3.7}}),
            "piv.threads = 3.7 has the wrong type: expected an integer such as 0");
  EXPECT_EQ(options_error({{"overlap", true}}),
            "piv.overlap = true has the wrong type: expected a number such as 0.5");
  EXPECT_EQ(
      options_error({{"mask", {{"roi_px", {0, 0, 10}}}}}),
      "piv.mask.roi_px = [0,0,10] is invalid: must be [x0, y0, x1, y1] (4 integers, px) or [] for the whole "
      "image");
}

TEST(PivOptions, NonFiniteValuesSetInCodeAreOutOfRange) {
  PivOptions o;
  o.overlap = std::nan("");
  try {
    o.validate();
    FAIL() << "NaN accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "piv.overlap = nan is out of range: must be in [0, 1)");
  }
}
