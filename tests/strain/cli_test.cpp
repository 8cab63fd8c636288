// `shearlab strain` end to end through the CLI: CSV in/out, PIV HDF5 in,
// PNG maps, and one-line errors for bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "field_util.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/core/piv_file.hpp"
#include "test_util.hpp"

using namespace shearlab;
using test::run_cli;

namespace {
void expect_one_line_error(const test::RunResult& r, const std::string& needle) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("shearlab: error: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

std::string write_text(const test::TempDir& tmp, const std::string& name, const std::string& text) {
  std::ofstream(tmp / name) << text;
  return tmp / name;
}

// A PIV file of 6 pairs carrying a tanh band of width w = 8 px (grid 4 px).
std::string write_piv(const test::TempDir& tmp, double mm_per_px, double frame_interval_s) {
  core::PivHeader h;
  auto band = test::make_field(
      16, 81, 4.0,
      [](double, double y) { return std::make_pair(1.5 * (1 + std::tanh((y - 160.0) / 8.0)), 0.0); }, 8.0,
      0.0);
  h.x_px = band.x;
  h.y_px = band.y;
  for (int k = 0; k < 7; ++k) h.frame_files.push_back("img" + std::to_string(k) + ".png");
  h.image_width_px = 80;
  h.image_height_px = 330;
  h.calibration.mm_per_px = mm_per_px;
  h.calibration.frame_interval_s = frame_interval_s;
  h.config_json = "{}";
  auto w = core::PivFileWriter::create(tmp / "piv.h5", h);
  for (int k = 0; k < 6; ++k) {
    core::PivPair p;
    p.frame_a = k;
    p.frame_b = k + 1;
    p.file_a = h.frame_files[std::size_t(k)];
    p.file_b = h.frame_files[std::size_t(k + 1)];
    p.field = band;
    w.write_pair(k, p);
  }
  w.close();
  return tmp / "piv.h5";
}
}  // namespace

TEST(StrainCli, CsvFieldGivesPerNodeStrainColumns) {
  test::TempDir tmp;
  auto f = test::affine_field(0, 0.2, 0, 0, 10, 8, 4.0);  // simple shear gamma = 0.2
  core::write_field_csv(tmp / "field.csv", f);
  auto r = run_cli("strain " + (tmp / "field.csv") + " -o " + (tmp / "out.csv") + " --png " + (tmp / "maps"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("shear zones"), std::string::npos) << r.out;
  const auto t = core::read_csv(tmp / "out.csv");
  for (const char* c : {"x", "y", "exx", "eyy", "exy", "e1", "e2", "theta1_deg", "zel1_deg", "zel2_deg",
                        "dudy", "volumetric", "max_shear", "rotation_deg", "valid"})
    ASSERT_GE(t.find(c), 0) << c;
  ASSERT_EQ(t.rows(), 80u);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    EXPECT_NEAR(t.column("eyy", "")[k], 0.02, 1e-8);
    EXPECT_NEAR(t.column("exy", "")[k], 0.1, 1e-8);
    EXPECT_NEAR(t.column("dudy", "")[k], 0.2, 1e-8);
    EXPECT_EQ(t.column("valid", "")[k], 1.0);
  }
  for (const char* png : {"shear_zone.png", "e1.png", "e2.png", "volumetric.png"})
    EXPECT_TRUE(test::exists(tmp / "maps" + std::string("/") + png)) << png;
  // Existing output without --force.
  auto again = run_cli("strain " + (tmp / "field.csv") + " -o " + (tmp / "out.csv"));
  expect_one_line_error(again, "--force");
  EXPECT_EQ(run_cli("strain " + (tmp / "field.csv") + " -o " + (tmp / "out.csv") + " --force").exit_code, 0);
}

TEST(StrainCli, PivSequenceWritesTheStrainFileWithZoneWidthsInMmAndBeadDiameters) {
  test::TempDir tmp;
  const std::string piv = write_piv(tmp, 0.05, 2.0);
  auto r = run_cli("strain " + piv + " -o " + (tmp / "strain.h5") + " --png " + (tmp / "maps") +
                   " --window frames:1:4 --quiet --set gradient.method=central_difference");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("b_d"), std::string::npos) << r.out;
  core::H5File f = core::H5File::open(tmp / "strain.h5");
  f.require_schema("shearlab.strain", 1);
  EXPECT_EQ(f.attr_int("/series", "pairs_in_window"), 3);  // midpoints 1.5, 2.5, 3.5
  const double truth_px = 2 * 8.0 * std::acosh(1 / std::sqrt(0.3));
  const double width_px = f.attr_double("/shear_zone/p30", "mean_width");
  EXPECT_NEAR(width_px, truth_px, 2 * 16.0 / 8.0);  // differencing bias < 2 h^2 / w
  EXPECT_NEAR(f.attr_double("/shear_zone/p30", "mean_width_mm"), width_px * 0.05, 1e-12);
  EXPECT_NEAR(f.attr_double("/shear_zone/p30", "mean_width_bd"), width_px * 0.05 / 2.0, 1e-12);
  EXPECT_EQ(f.attr_string("/mean/dvxdy", "units"), "1/s");
  EXPECT_TRUE(f.exists("/pairs/000005/exx"));
  EXPECT_EQ(f.dims("/pairs/000000/exy"), (std::vector<std::size_t>{81, 16}));
  EXPECT_TRUE(test::exists(tmp / "maps/shear_zone.png"));
  // Sizes in bead diameters from the file's calibration: 3 b_d = 120 px on a
  // 4 px grid -> radius 15 nodes; the dominant-ZEL window 5 b_d -> radius 25.
  auto b = run_cli("strain " + piv + " -o " + (tmp / "bd.h5") +
                   " --quiet --set gradient.fit_window_bd=3 --set output.write_pairs=false");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(b.out.find("plane fit 31 x 31 nodes"), std::string::npos) << b.out;
  core::H5File g = core::H5File::open(tmp / "bd.h5");
  EXPECT_EQ(g.attr_int("/", "fit_radius_y_nodes"), 15);
  EXPECT_EQ(g.attr_int("/", "zel_radius_x_nodes"), 25);
  EXPECT_FALSE(g.exists("/pairs/000000"));
}

TEST(StrainCli, BadInputsAreOneLineErrors) {
  test::TempDir tmp;
  // Non-regular grid: a node missing.
  write_text(tmp, "holey.csv", "x,y,u,v\n0,0,0,0\n1,0,0,0\n0,1,0,0\n");
  expect_one_line_error(run_cli("strain " + (tmp / "holey.csv") + " -o " + (tmp / "o1.csv")), "regular grid");
  // Mismatched columns.
  write_text(tmp, "short.csv", "x,y,u,v\n0,0,0,0\n1,0,0\n0,1,0,0\n1,1,0,0\n");
  expect_one_line_error(run_cli("strain " + (tmp / "short.csv") + " -o " + (tmp / "o2.csv")), "line 3");
  write_text(tmp, "nov.csv", "x,y,u\n0,0,0\n1,0,0\n0,1,0\n1,1,0\n");
  expect_one_line_error(run_cli("strain " + (tmp / "nov.csv") + " -o " + (tmp / "o3.csv")), "'v'");
  // All invalid.
  write_text(tmp, "dead.csv", "x,y,u,v,valid\n0,0,0,0,0\n1,0,0,0,0\n0,1,0,0,0\n1,1,0,0,0\n");
  expect_one_line_error(run_cli("strain " + (tmp / "dead.csv") + " -o " + (tmp / "o4.csv")), "invalid");
  EXPECT_FALSE(test::exists(tmp / "o4.csv"));
  // A window on a single field.
  expect_one_line_error(
      run_cli("strain " + (tmp / "holey.csv") + " -o " + (tmp / "o5.csv") + " --window frames:1:2"),
      "one field");
  // Time window outside the sequence / without a frame interval.
  const std::string piv = write_piv(tmp, 0.0, 0.5);
  expect_one_line_error(
      run_cli("strain " + piv + " -o " + (tmp / "s.h5") + " --quiet --window time_s:100:200"),
      "selects no pair");
  EXPECT_FALSE(test::exists(tmp / "s.h5"));
  expect_one_line_error(run_cli("strain " + piv + " -o " + (tmp / "s.h5") + " --quiet --window frames:9"),
                        "MODE:LO:HI");
  // Unknown key and out-of-range value.
  expect_one_line_error(run_cli("strain " + piv + " -o " + (tmp / "s.h5") + " --set gradient.radius=3"),
                        "gradient.radius");
  expect_one_line_error(
      run_cli("strain " + piv + " -o " + (tmp / "s.h5") + " --set gradient.fit_radius_nodes=0"),
      "strain.gradient.fit_radius_nodes = 0");
  // Wrong output kind.
  expect_one_line_error(run_cli("strain " + piv + " -o " + (tmp / "s.csv")), ".h5");
}

// A PIV file with an infinite scale (written before piv checked
// --mm-per-px) made strain print "-nan mm" and exit 0.
TEST(StrainCli, PivFileWithANonFiniteCalibrationIsAOneLineInputError) {
  test::TempDir tmp;
  for (double scale : {std::numeric_limits<double>::infinity(), std::nan("")}) {
    const std::string piv = write_piv(tmp, scale, 0.5);
    const auto r = run_cli("strain " + piv + " -o " + (tmp / "s.h5") + " --quiet --force");
    expect_one_line_error(r, "holds an invalid calibration (calibration.mm_per_px = ");
    EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  }
  EXPECT_FALSE(test::exists(tmp / "s.h5"));
}

TEST(StrainCli, ConfigDefaultsPrintTheStrainOptions) {
  auto r = run_cli("config --defaults strain");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = core::Json::parse(r.out);
  EXPECT_EQ(j["gradient"]["method"], "plane_fit");
  EXPECT_EQ(j["zel"]["window_bd"], 5.0);
  EXPECT_EQ(j["shear_zone"]["levels"].size(), 4u);
}

TEST(StrainCli, StrainFileGetsAnXdmfSidecarWhoseDatasetsExistWithTheirShapes) {
  test::TempDir tmp;
  const std::string piv = write_piv(tmp, 0.05, 2.0);
  auto r = run_cli("strain " + piv + " -o " + (tmp / "strain.h5") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string xdmf = test::slurp(tmp / "strain.xdmf");
  ASSERT_FALSE(xdmf.empty()) << "no strain.xdmf beside strain.h5";
  EXPECT_NE(xdmf.find("<Time Value=\"5\"/>"), std::string::npos);  // pair 2: midpoint 2.5 frames x 2 s
  EXPECT_NE(xdmf.find("strain.h5:/pairs/000005/exy"), std::string::npos);
  EXPECT_NE(xdmf.find("Name=\"p30_mask\""), std::string::npos);
  EXPECT_NE(xdmf.find("strain.h5:/mean/dvxdy"), std::string::npos);
  // A stray sidecar without its .h5 is not overwritten.
  { std::ofstream(tmp / "other.xdmf") << "mine"; }
  auto stray = run_cli("strain " + piv + " -o " + (tmp / "other.h5") + " --quiet");
  expect_one_line_error(stray, "other.xdmf' exists");
  const std::string why = test::h5py_unavailable();
  if (!why.empty()) GTEST_SKIP() << why;
  const auto c = test::check_xdmf({tmp / "strain.xdmf"});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  EXPECT_NE(c.out.find("7 grids"), std::string::npos) << c.out;  // 6 pairs + mean
}
