// StrainOptions: JSON round trip, unknown keys, range checks with the key named.
#include "shearlab/strain/options.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "shearlab/core/error.hpp"

using namespace shearlab;

namespace {
std::string config_error(const core::Json& j) {
  try {
    strain::strain_options_from_json(j).validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(StrainOptions, DefaultsRoundTripThroughJson) {
  strain::StrainOptions o;
  o.gradient.method = strain::GradientMethod::CentralDifference;
  o.window.mode = strain::WindowMode::TimeS;
  o.window.range = {780, 1560};
  const auto back = strain::strain_options_from_json(strain::to_json(o));
  EXPECT_EQ(back.gradient.method, strain::GradientMethod::CentralDifference);
  EXPECT_EQ(back.window.mode, strain::WindowMode::TimeS);
  EXPECT_EQ(back.window.range, (std::vector<double>{780, 1560}));
  EXPECT_EQ(strain::to_json(back), strain::to_json(o));
  EXPECT_NO_THROW(strain::StrainOptions{}.validate());
}

TEST(StrainOptions, UnknownKeysAndBadValuesNameTheKey) {
  EXPECT_NE(config_error({{"gradient", {{"fit_radius", 3}}}}).find("strain.gradient.fit_radius"),
            std::string::npos);
  EXPECT_NE(
      config_error({{"gradient", {{"fit_radius_nodes", 0}}}}).find("strain.gradient.fit_radius_nodes = 0"),
      std::string::npos);
  EXPECT_NE(config_error({{"gradient", {{"method", "sobel"}}}}).find("plane_fit, central_difference"),
            std::string::npos);
  EXPECT_NE(config_error({{"shear_zone", {{"levels", {0.5, 0.3}}}}}).find("strain.shear_zone.levels[1]"),
            std::string::npos);
  EXPECT_NE(config_error({{"shear_zone", {{"levels", {0.3, 1.0}}}}}).find("must be in (0, 1)"),
            std::string::npos);
  EXPECT_NE(config_error({{"window", {{"mode", "frames"}}}}).find("strain.window.range"), std::string::npos);
  EXPECT_NE(config_error({{"window", {{"mode", "frames"}, {"range", {5, 2}}}}}).find("lo < hi"),
            std::string::npos);
  EXPECT_NE(config_error({{"calibration", {{"bead_diameter_mm", -2}}}}).find("bead_diameter_mm"),
            std::string::npos);
}

TEST(StrainOptions, EveryViolationIsReportedNotJustTheFirst) {
  const std::string m = config_error(
      {{"gradient", {{"fit_radius_nodes", 0}, {"fill_invalid", true}, {"method", "central_difference"}}},
       {"zel", {{"window_bd", 0}}},
       {"window", {{"mode", "frames"}}}});
  EXPECT_EQ(m.rfind("4 invalid values in strain: (1) ", 0), 0u) << m;
  for (const char* part :
       {"strain.gradient.fit_radius_nodes = 0 is out of range: must be in [1, 50]",
        "strain.gradient.fill_invalid = true is invalid: must be false with method \"central_difference\"",
        "strain.zel.window_bd = 0 is out of range: must be in (0, 1000]",
        "strain.window.range = [] is invalid: must be [lo, hi] with lo < hi for window.mode \"frames\""})
    EXPECT_NE(m.find(part), std::string::npos) << part << "\n" << m;
}

TEST(StrainOptions, NonFiniteCalibrationIsOutOfRange) {
  strain::StrainOptions o;
  o.calibration.mm_per_px = std::numeric_limits<double>::infinity();
  try {
    o.validate();
    FAIL() << "inf accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "strain.calibration.mm_per_px = inf is out of range: must be in [0, 1e+06]");
  }
}
