// StrainOptions: JSON round trip, unknown keys, range checks with the key named.
#include "shearlab/strain/options.hpp"

#include <gtest/gtest.h>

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
