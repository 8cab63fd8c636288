// The direct shear test at the extremes of its parameters (issue 11): the
// quick scene, shrunk (no taps, sheared to gamma = 0.01), at sigma_n = 5 and
// 500 kPa (at 5 kPa sheared 3x slower, as the inertial-number warning asks),
// N = 1 and 96, mu_s = 0 and 1, mu_r = 0, a time step at 0.2, 0.25 and 0.9 of
// the stability limit and one above it. Each either runs stably with sane output
// or is refused before it runs with a one-line error that says why.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../test_util.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/dem/direct_shear.hpp"

using namespace shearlab;

namespace {

struct Extreme {
  const char* name;
  const char* patch;    ///< JSON merged over the shrunk quick scene
  const char* refusal;  ///< nullptr: must run; else a fragment of the one-line error
};

std::ostream& operator<<(std::ostream& os, const Extreme& e) { return os << e.name; }

class DirectShearExtremes : public ::testing::TestWithParam<Extreme> {};

TEST_P(DirectShearExtremes, RunsStablyWithSaneOutputOrIsRefusedInOneLine) {
  const Extreme& x = GetParam();
  test::TempDir tmp;
  core::Json config = dem::to_json(dem::DirectShearOptions{});
  config.merge_patch(core::load_json_file(test::source_dir() + "/data_samples/dem/quick.json"));
  config.merge_patch(core::Json::parse(R"({"threads": 1, "preparation": {"taps": 0},
      "shear": {"target_strain": 0.01, "ramp_strain": 0.002},
      "output": {"snapshot_every_strain": 0, "contacts": false, "checkpoint_every_wall_s": 0}})"));
  config.merge_patch(core::Json::parse(x.patch));
  dem::RunOptions r;
  r.progress = false;
  r.output_path = tmp / "x.h5";
  const std::string csv = tmp / "x.csv";
  if (x.refusal) {
    try {
      const auto o = dem::direct_shear_from_json(config);
      (void)dem::run_direct_shear(o, config, r, csv);
      FAIL() << x.name << " ran; expected a refusal mentioning '" << x.refusal << "'";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(x.refusal), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << "not one line: " << m;
    }
    EXPECT_FALSE(test::exists(tmp / "x.h5"));
    return;
  }
  const auto o = dem::direct_shear_from_json(config);
  const dem::DirectShearSummary s = dem::run_direct_shear(o, config, r, csv);
  EXPECT_EQ(s.escaped, 0u);
  EXPECT_NEAR(s.final_strain, 0.01, 1e-4);
  EXPECT_GT(s.packing_fraction, 0.3);
  EXPECT_LT(s.packing_fraction, 0.75);
  const core::CsvTable t = core::read_csv(csv);
  const auto& eta = t.column("stress_ratio", "x.csv");
  const auto& nominal = t.column("nominal_normal_stress_Pa", "x.csv");
  const auto& h = t.column("platen_height_m", "x.csv");
  const auto& bend = t.column("bend_max_deg", "x.csv");
  const double sigma = o.shear.normal_stress_Pa;
  ASSERT_GE(eta.size(), 5u);
  for (std::size_t i = 0; i < eta.size(); ++i) {
    EXPECT_TRUE(std::isfinite(eta[i]) && std::isfinite(h[i])) << "row " << i;
    EXPECT_GT(eta[i], -0.5) << "row " << i;
    EXPECT_LT(eta[i], 2.0) << "row " << i;
    EXPECT_NEAR(nominal[i] / sigma, 1.0, 0.1) << "row " << i;
    EXPECT_GT(h[i], 0.005) << "row " << i;
    EXPECT_LT(h[i], 0.02) << "row " << i;
    // The bending stop scales with sigma_n (sample.k_theta_per_sigma_d3):
    // theta_max + 5 deg holds at every sigma_n.
    if (o.sample.beads_per_chain > 2) {
      EXPECT_LT(bend[i], 45.0) << "row " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Quick, DirectShearExtremes,
    ::testing::Values(
        Extreme{"sigma_5kPa", R"({"shear": {"normal_stress_Pa": 5000, "speed_m_s": 0.003}})", nullptr},
        Extreme{"sigma_500kPa", R"({"shear": {"normal_stress_Pa": 500000}})", nullptr},
        Extreme{"N1", R"({"sample": {"beads_per_chain": 1}})", nullptr},
        Extreme{"N96", R"({"sample": {"beads_per_chain": 96}})", nullptr},
        Extreme{"mu_s_0", R"({"contact": {"mu_s": 0}, "wall_contact": {"mu_s": 0}})", nullptr},
        Extreme{"mu_s_1", R"({"contact": {"mu_s": 1}})", nullptr},
        Extreme{"mu_r_0", R"({"contact": {"mu_r": 0}})", nullptr},
        Extreme{"dt_0_2_of_limit", R"({"time": {"dt_safety": 0.2}})", nullptr},
        Extreme{"dt_0_25_of_limit", R"({"time": {"dt_safety": 0.25}})",
                "direct_shear.time.dt_safety = 0.25 is out of range"},
        Extreme{"dt_0_9_of_limit", R"({"time": {"dt_safety": 0.9}})",
                "direct_shear.time.dt_safety = 0.9 is out of range"},
        Extreme{"dt_above_limit", R"({"time": {"dt_s": 1e-3}})", "exceeds the stability limit"}),
    [](const ::testing::TestParamInfo<Extreme>& i) { return std::string(i.param.name); });

}  // namespace
