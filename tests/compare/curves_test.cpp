// Experiment curves (compare/curves.hpp): a sensor log read through the
// column mapping gives the DEM's definitions in closed form; bad logs are
// one-line errors naming the problem.
#include "shearlab/compare/curves.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "../test_util.hpp"
#include "shearlab/compare/report.hpp"
#include "shearlab/core/error.hpp"

using namespace shearlab;

namespace {

/// A log in the lab's own headers and units: time in s, displacement in mm,
/// force in N (the load cell pulls: negative), height in mm rising linearly.
void write_log(const std::string& path, double eta, double dh_per_mm, int rows = 101, double noise = 0) {
  std::ofstream o(path);
  o << "t,disp_mm,load_N,Fn_N,lvdt_mm\n";
  for (int r = 0; r < rows; ++r) {
    const double d = 0.12 * r;  // mm: gamma 0.2 at the end in a 60 mm box
    const double fz = 360.0;    // 100 kPa on 60 x 60 mm
    o << 0.5 * r << "," << d << "," << -(eta + noise * ((r % 2) ? 1 : -1)) * fz << "," << fz << ","
      << 10 + dh_per_mm * d << "\n";
  }
}

compare::ExperimentOptions lab_options() {
  compare::ExperimentOptions e;
  e.columns.time_s = {"t", 1};
  e.columns.shear_displacement_m = {"disp_mm", 1e-3};
  e.columns.shear_force_N = {"load_N", -1};
  e.columns.normal_force_N = {"Fn_N", 1};
  e.columns.vertical_displacement_m = {"lvdt_mm", 1e-3};
  return e;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SensorLog, TheMappedColumnsGiveTheDemDefinitions) {
  test::TempDir d;
  write_log(d / "a.csv", 0.6, 0.05);
  const auto c = compare::read_sensor_log(d / "a.csv", lab_options());
  ASSERT_EQ(c.gamma.size(), 101u);
  EXPECT_NEAR(c.gamma.back(), 0.2, 1e-12);
  for (std::size_t r = 0; r < c.gamma.size(); ++r) {
    EXPECT_NEAR(c.eta[r], 0.6, 1e-12);
    const double A = (0.06 - c.delta_m[r]) * 0.06;
    EXPECT_NEAR(c.tau_Pa[r], 0.6 * 360 / A, 1e-6);
    EXPECT_NEAR(c.sigma_Pa[r], 360 / A, 1e-6);
    EXPECT_NEAR(c.dilatancy[r], 0.05, 1e-9);  // a straight line's slope, also at the ends
  }
}

TEST(SensorLog, AConstantNormalStressReplacesAMissingNormalForce) {
  test::TempDir d;
  write_log(d / "a.csv", 0.5, 0);
  auto e = lab_options();
  e.columns.normal_force_N.name = "";
  EXPECT_THROW(compare::experiment_from_json(compare::to_json(e)), ConfigError);  // needs normal_stress_Pa
  e.normal_stress_Pa = 50e3;  // 180 N on 60 x 60 mm: eta doubles
  const auto c = compare::read_sensor_log(d / "a.csv", e);
  EXPECT_NEAR(c.eta.front(), 0.5 * 360 / 180, 1e-12);
}

TEST(SensorLog, BadLogsAreOneLineErrorsNamingTheProblem) {
  test::TempDir d;
  const auto e = lab_options();
  {
    std::ofstream o(d / "missing.csv");
    o << "t,disp_mm,load_N,lvdt_mm\n0,0,1,0\n1,1,1,0\n2,2,1,0\n";
  }
  std::string m = message_of([&] { compare::read_sensor_log(d / "missing.csv", e); });
  EXPECT_NE(m.find("no column 'Fn_N'"), std::string::npos) << m;
  EXPECT_NE(m.find("columns.normal_force_N.name"), std::string::npos) << m;
  EXPECT_NE(m.find("t, disp_mm, load_N, lvdt_mm"), std::string::npos) << m;
  {
    std::ofstream o(d / "back.csv");
    o << "t,disp_mm,load_N,Fn_N,lvdt_mm\n0,0,-1,10,0\n2,1,-1,10,0\n1,2,-1,10,0\n";
  }
  m = message_of([&] { compare::read_sensor_log(d / "back.csv", e); });
  EXPECT_NE(m.find("time is not increasing at data row 3"), std::string::npos) << m;
  auto mm_as_m = e;
  mm_as_m.columns.shear_displacement_m.scale = 1;  // mm read as m
  write_log(d / "a.csv", 0.6, 0.05);
  m = message_of([&] { compare::read_sensor_log(d / "a.csv", mm_as_m); });
  EXPECT_NE(m.find("is the column in mm?"), std::string::npos) << m;
  {
    std::ofstream o(d / "nan.csv");
    o << "t,disp_mm,load_N,Fn_N,lvdt_mm\n0,0,-1,10,0\n1,1,nan,10,0\n2,2,-1,10,0\n";
  }
  m = message_of([&] { compare::read_sensor_log(d / "nan.csv", e); });
  EXPECT_NE(m.find("'load_N' is not a finite number on data row 2"), std::string::npos) << m;
  auto flipped = e;
  flipped.columns.normal_force_N.scale = -1;
  m = message_of([&] { compare::read_sensor_log(d / "a.csv", flipped); });
  EXPECT_NE(m.find("normal force"), std::string::npos) << m;
  write_log(d / "short.csv", 0.6, 0.05, 2);
  m = message_of([&] { compare::read_sensor_log(d / "short.csv", e); });
  EXPECT_NE(m.find("at least 3"), std::string::npos) << m;
  EXPECT_THROW(compare::experiment_from_json(core::Json::parse(R"({"sensor_logs": ["a.csv"], "colour": 1})")),
               ConfigError);
}

TEST(ShearCurves, RepeatsAverageToTheirMeanAndSampleStd) {
  test::TempDir d;
  write_log(d / "a.csv", 0.5, 0.02);
  write_log(d / "b.csv", 0.7, 0.04);
  const auto e = lab_options();
  const auto band = compare::average_curves(
      {compare::read_sensor_log(d / "a.csv", e), compare::read_sensor_log(d / "b.csv", e)}, "lab");
  ASSERT_EQ(band.members, 2u);
  ASSERT_EQ(band.gamma.size(), 101u);  // every 0.002 up to 0.2
  for (std::size_t k = 0; k < band.gamma.size(); ++k) {
    EXPECT_NEAR(band.eta_mean[k], 0.6, 1e-12);
    EXPECT_NEAR(band.eta_std[k], 0.1 * std::sqrt(2.0), 1e-12);
    EXPECT_NEAR(band.dilatancy_mean[k], 0.03, 1e-9);
  }
}

TEST(ShearCurves, MetricsOfAConstantOffsetAreTheOffset) {
  test::TempDir d;
  write_log(d / "a.csv", 0.5, 0.02);
  write_log(d / "b.csv", 0.56, 0.05);
  const auto e = lab_options();
  const auto a = compare::average_curves({compare::read_sensor_log(d / "a.csv", e)}, "a");
  const auto b = compare::average_curves({compare::read_sensor_log(d / "b.csv", e)}, "b");
  const auto m = compare::compare_curves(a, b, 0.1);
  EXPECT_EQ(m.points, 51u);
  EXPECT_NEAR(m.rmse_eta, 0.06, 1e-12);
  EXPECT_NEAR(m.rmse_dilatancy, 0.03, 1e-9);
  EXPECT_NEAR(m.peak_eta_dem - m.peak_eta_exp, 0.06, 1e-12);
}

TEST(ExperimentFile, PathsAreRelativeToTheFile) {
  test::TempDir d;
  std::filesystem::create_directories(d / "exp");
  {
    std::ofstream o(d / "exp/e.json");
    o << R"({"name": "lab", "sensor_logs": ["logs/a.csv"], "piv": "piv.h5"})";
  }
  const auto e = compare::load_experiment(d / "exp/e.json");
  EXPECT_EQ(e.sensor_logs.front(), d / "exp/logs/a.csv");
  EXPECT_EQ(e.piv, d / "exp/piv.h5");
}

TEST(Provenance, TheChecksumOfAFileIsItsStandardSha256) {
  test::TempDir d;
  std::ofstream(d / "abc.txt") << "abc";
  EXPECT_EQ(compare::sha256_file(d / "abc.txt"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  std::ofstream(d / "empty.txt");
  EXPECT_EQ(compare::sha256_file(d / "empty.txt"),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_THROW(compare::sha256_file(d / "missing"), InputError);
}
