// The exports of `shearlab piv` for other tools: XDMF sidecars (ParaView),
// PIVlab .mat files (MATLAB, Octave) and one CSV per pair (OpenPIV style).
#include <gtest/gtest.h>
#include <matio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/piv/pivlab_mat.hpp"
#include "test_util.hpp"

using namespace shearlab;
using shearlab::test::run_cli;
using shearlab::test::TempDir;
namespace fs = std::filesystem;

namespace {
std::string q(const std::string& s) { return "'" + s + "'"; }
const std::string kFast = " --windows 32,16 --set final_iterations=0 -q";

/// Four 160x128 frames of a uniform shift (0.4, -0.2) px, made once.
class PivExport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const auto r = run_cli(
        "synth --field uniform --set field.u0_px=0.4 --set field.v0_px=-0.2 -n 4 --width 160 "
        "--height 128 -q -o " +
        q(frames()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string frames() { return *dir_ / "frames"; }
  /// `shearlab piv frames/ -o out` with 0.1 mm/px and 0.5 s between frames.
  static test::RunResult piv_calibrated(const std::string& out) {
    return run_cli("piv " + q(frames()) + " -o " + q(out) + kFast +
                   " --mm-per-px 0.1 --frame-interval-s 0.5");
  }
  static std::string frame(int k) { return frames() + "/frame_00" + std::to_string(k) + ".png"; }
  static TempDir* dir_;
};
TempDir* PivExport::dir_ = nullptr;
}  // namespace

TEST_F(PivExport, SequenceSidecarReferencesEveryPairWithTheShapesOfTheHdf5File) {
  TempDir t;
  const auto r = piv_calibrated(t / "seq.h5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string xdmf = test::slurp(t / "seq.xdmf");
  ASSERT_FALSE(xdmf.empty()) << "no seq.xdmf beside seq.h5";
  EXPECT_NE(xdmf.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(xdmf.find("TopologyType=\"2DRectMesh\""), std::string::npos);
  EXPECT_NE(xdmf.find("<Time Value=\"1\"/>"), std::string::npos);  // pair 2: frame 2 x 0.5 s
  EXPECT_NE(xdmf.find("Name=\"displacement\" AttributeType=\"Vector\""), std::string::npos);
  EXPECT_NE(xdmf.find("seq.h5:/pairs/000002/valid"), std::string::npos);
  EXPECT_EQ(xdmf.find(t.path()), std::string::npos) << "references must be relative";
  const std::string why = test::h5py_unavailable();
  if (!why.empty()) GTEST_SKIP() << why;
  const auto c = test::check_xdmf({t / "seq.xdmf"});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  EXPECT_NE(c.out.find("3 grids"), std::string::npos) << c.out;
}

TEST_F(PivExport, SidecarIsRewrittenWhenANothingToDoResumeFinalisesTheFile) {
  TempDir t;
  const std::string args = "piv " + q(frames()) + " -o " + q(t / "seq.h5") + kFast;
  ASSERT_EQ(run_cli(args).exit_code, 0);
  fs::remove(t / "seq.xdmf");
  const auto r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(test::exists(t / "seq.xdmf"));
}

TEST_F(PivExport, PairHdf5GetsASidecarAndAStraySidecarIsNotOverwrittenWithoutForce) {
  TempDir t;
  { std::ofstream(t / "f.xdmf") << "mine"; }
  const std::string args = "piv " + q(frame(0)) + " " + q(frame(1)) + " -o " + q(t / "f.h5") + kFast;
  auto r = run_cli(args);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("f.xdmf' exists"), std::string::npos) << r.err;
  EXPECT_FALSE(test::exists(t / "f.h5"));
  EXPECT_EQ(test::slurp(t / "f.xdmf"), "mine");
  r = run_cli(args + " --force");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string why = test::h5py_unavailable();
  if (!why.empty()) GTEST_SKIP() << why;
  const auto c = test::check_xdmf({t / "f.xdmf"});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
}

namespace {
struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFree>;

std::vector<std::size_t> dims_of(const matvar_t* v) {
  return std::vector<std::size_t>(v->dims, v->dims + v->rank);
}

/// Element (i, j) of a MATLAB double matrix (column-major).
double at(const matvar_t* m, std::size_t i, std::size_t j) {
  return static_cast<const double*>(m->data)[j * m->dims[0] + i];
}

double scalar(mat_t* mat, const char* name) {
  MatVar v(Mat_VarRead(mat, name));
  EXPECT_TRUE(v) << name;
  return v ? *static_cast<const double*>(v->data) : NAN;
}
}  // namespace

TEST_F(PivExport, SequenceMatHasPivlabsVariablesAsOneCellPerPairWithCalibratedValues) {
  TempDir t;
  auto r = piv_calibrated(t / "seq.h5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = piv_calibrated(t / "seq.mat");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(test::exists(t / "seq.mat.partial")) << "the partial HDF5 file is removed";
  const auto pairs = core::read_piv_pairs(t / "seq.h5");  // the same analysis, for the values
  ASSERT_EQ(pairs.size(), 3u);
  const auto& f = pairs[1].field;
  MatFile mat(Mat_Open((t / "seq.mat").c_str(), MAT_ACC_RDONLY));
  ASSERT_TRUE(mat);
  const double calxy = 0.1 / 1000.0, calu = calxy / 0.5;  // m/px; (m/s) per (px/frame)
  EXPECT_DOUBLE_EQ(scalar(mat.get(), "calxy"), calxy);
  EXPECT_DOUBLE_EQ(scalar(mat.get(), "calu"), calu);
  EXPECT_DOUBLE_EQ(scalar(mat.get(), "calv"), calu);
  MatVar units(Mat_VarRead(mat.get(), "units"));
  ASSERT_TRUE(units);
  EXPECT_EQ(units->class_type, MAT_C_CHAR);
  EXPECT_EQ(std::string(static_cast<const char*>(units->data), units->nbytes), "[m] respectively [m/s]");
  for (const char* name : {"x", "y", "u_original", "v_original", "typevector_original", "u_filtered",
                           "v_filtered", "typevector_filtered", "u_smoothed", "v_smoothed", "information"}) {
    MatVar v(Mat_VarRead(mat.get(), name));
    ASSERT_TRUE(v) << name;
    EXPECT_EQ(v->class_type, MAT_C_CELL) << name;
    if (std::string(name) == "information") continue;
    EXPECT_EQ(dims_of(v.get()), (std::vector<std::size_t>{3, 1})) << name;
    matvar_t* c = Mat_VarGetCell(v.get(), 1);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(c->class_type, MAT_C_DOUBLE) << name;
    const bool empty = std::string(name).find("smoothed") != std::string::npos;
    EXPECT_EQ(dims_of(c), (empty ? std::vector<std::size_t>{0, 0} : std::vector<std::size_t>{f.ny(), f.nx()}))
        << name;
  }
  MatVar x(Mat_VarRead(mat.get(), "x")), y(Mat_VarRead(mat.get(), "y")),
      u(Mat_VarRead(mat.get(), "u_filtered"));
  MatVar v(Mat_VarRead(mat.get(), "v_filtered")), tv(Mat_VarRead(mat.get(), "typevector_filtered"));
  const std::size_t i = 2, j = 3, k = f.index(i, j);  // not square: catches a transposition
  EXPECT_DOUBLE_EQ(at(Mat_VarGetCell(x.get(), 1), i, j), (f.x[j] + 1) * calxy);
  EXPECT_DOUBLE_EQ(at(Mat_VarGetCell(y.get(), 1), i, j), (f.y[i] + 1) * calxy);
  EXPECT_DOUBLE_EQ(at(Mat_VarGetCell(u.get(), 1), i, j), f.u[k] * calu);
  EXPECT_DOUBLE_EQ(at(Mat_VarGetCell(v.get(), 1), i, j), f.v[k] * calu);
  EXPECT_NEAR(at(Mat_VarGetCell(u.get(), 1), i, j) / calu, 0.4, 0.05);
  EXPECT_EQ(at(Mat_VarGetCell(tv.get(), 1), i, j), f.valid[k] ? 1.0 : 2.0);
}

TEST(PivlabMat, TypevectorIsOneValidTwoRejectedZeroMasked) {
  core::VectorField f;
  f.x = {0, 1, 2, 3};
  f.y = {0};
  f.allocate();
  f.valid = {1, 0, 0, 0};
  f.extra["peak_ratio"] = {3, 2, 0, 2};
  f.extra["correlation"] = {0.9, 0.5, 0, 0.4};
  f.extra["replaced"] = {0, 1, 0, 0};  // node 1 replaced, 2 masked, 3 rejected and left NaN
  EXPECT_EQ(piv::pivlab_typevector(f, true), (std::vector<double>{1, 2, 0, 2}));
  EXPECT_EQ(piv::pivlab_typevector(f, false), (std::vector<double>{1, 1, 0, 1}));
}

TEST(PivlabMat, CalibrationIsInMetresAndPerSecondAsPivlabsPanelComputesIt) {
  core::Calibration c;
  EXPECT_EQ(piv::pivlab_calibration(c, 1).units, "[px] respectively [px/frame]");
  EXPECT_EQ(piv::pivlab_calibration(c, 1).calu, 1.0);
  c.mm_per_px = 0.05;
  EXPECT_DOUBLE_EQ(piv::pivlab_calibration(c, 1).calu, 5e-5);
  EXPECT_EQ(piv::pivlab_calibration(c, 1).units, "[m] respectively [m/frame]");
  c.frame_interval_s = 0.04;
  const auto p = piv::pivlab_calibration(c, 2);  // stride 2: 0.08 s between the images of a pair
  EXPECT_DOUBLE_EQ(p.calxy, 5e-5);
  EXPECT_DOUBLE_EQ(p.calu, 5e-5 / 0.08);
  EXPECT_EQ(p.units, "[m] respectively [m/s]");
}

TEST_F(PivExport, PairMatLoadsInOctaveWithCellsOfTheGridsShape) {
  TempDir t;
  auto r = run_cli("piv " + q(frame(0)) + " " + q(frame(1)) + " -o " + q(t / "p.mat") + kFast);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("piv " + q(frame(0)) + " " + q(frame(1)) + " -o " + q(t / "p.mat") + kFast);
  EXPECT_NE(r.exit_code, 0) << "an existing .mat needs --force";
  if (test::run_shell("command -v octave").exit_code != 0) GTEST_SKIP() << "octave is not installed";
  // 160 x 128 px, 16 px windows at 8 px steps: 19 x 15 nodes.
  const auto o =
      test::run_shell("octave --no-gui --no-window-system -q --eval \"load('" + (t / "p.mat") +
                      "'); assert(iscell(u_filtered)); assert(isequal(size(u_filtered), [1 1])); "
                      "assert(isequal(size(u_filtered{1}), [15 19])); assert(isequal(size(x{1}), [15 19])); "
                      "u = u_filtered{1}; assert(abs(median(u(isfinite(u))) - 0.4) < 0.05); "
                      "assert(strcmp(units, '[px] respectively [px/frame]')); "
                      "assert(calxy == 1); disp('octave ok')\"");
  EXPECT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("octave ok"), std::string::npos) << o.out << o.err;
}

TEST_F(PivExport, FolderOutputWritesOneCsvPerPairAndResumesOnlyTheSameConfiguration) {
  TempDir t;
  const std::string out = t / "csv/";
  const std::string args = "piv " + q(frames()) + " -o " + q(out) + kFast;
  auto r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name :
       {"frame_000__frame_001.csv", "frame_001__frame_002.csv", "frame_002__frame_003.csv"})
    ASSERT_TRUE(test::exists(out + name)) << name;
  EXPECT_TRUE(test::exists(out + "shearlab_piv.json"));
  const std::string text = test::slurp(out + "frame_001__frame_002.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "x,y,u,v,valid,peak_ratio,correlation,replaced,uncertainty_u_px,uncertainty_v_px,uncertainty_px");
  EXPECT_NEAR(core::read_csv(out + "frame_001__frame_002.csv").column("u", "")[40], 0.4, 0.05);
  // Same configuration: only the missing pair is computed.
  fs::remove(out + "frame_001__frame_002.csv");
  const auto before = fs::last_write_time(out + "frame_000__frame_001.csv");
  r = run_cli("piv " + q(frames()) + " -o " + q(out) + " --windows 32,16 --set final_iterations=0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 pair(s)"), std::string::npos) << r.out;
  EXPECT_TRUE(test::exists(out + "frame_001__frame_002.csv"));
  EXPECT_EQ(fs::last_write_time(out + "frame_000__frame_001.csv"), before);
  // Another configuration: refused without --force, nothing rewritten.
  r = run_cli("piv " + q(frames()) + " -o " + q(out) + " --windows 32 -q");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(fs::last_write_time(out + "frame_000__frame_001.csv"), before);
  r = run_cli("piv " + q(frames()) + " -o " + q(out) + " --windows 32 -q --force");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(test::slurp(out + "frame_000__frame_001.csv"), text);
}

TEST_F(PivExport, FolderToOneCsvFileIsAOneLineErrorNamingTheFolderForm) {
  TempDir t;
  const auto r = run_cli("piv " + q(frames()) + " -o " + q(t / "seq.csv") + kFast);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("-o '" + t.path() + "/seq/'"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(test::exists(t / "seq.csv"));
}

TEST_F(PivExport, ForcedRebuildOfACsvFolderRemovesTheOldCsvsFirst) {
  TempDir t;
  const std::string out = t / "csv/";
  ASSERT_EQ(run_cli("piv " + q(frames()) + " -o " + q(out) + kFast).exit_code, 0);
  // A forced rebuild with another configuration that fails on frame 2 (no
  // image) must not leave the old CSVs of the pairs it did not redo under the
  // new manifest, where a resume would take them for its own.
  TempDir bad;
  fs::create_directories(bad / "frames");
  for (int k = 0; k < 4; ++k) fs::copy_file(frame(k), bad / ("frames/frame_00" + std::to_string(k) + ".png"));
  { std::ofstream(bad / "frames/frame_002.png", std::ios::trunc) << "not a png"; }
  const auto r = run_cli("piv " + q(bad / "frames") + " -o " + q(out) + " --windows 32 -q --force");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("frame_002.png"), std::string::npos) << r.err;
  EXPECT_FALSE(test::exists(out + "frame_001__frame_002.csv"));
  EXPECT_FALSE(test::exists(out + "frame_002__frame_003.csv"));
}

TEST_F(PivExport, FolderOutputNeverOverwritesCsvsItDidNotRecord) {
  TempDir t;
  fs::create_directories(t / "csv");
  { std::ofstream(t / "csv/frame_000__frame_001.csv") << "mine"; }
  const auto r = run_cli("piv " + q(frames()) + " -o " + q(t / "csv") + kFast);  // existing folder, no slash
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("frame_000__frame_001.csv' exists"), std::string::npos) << r.err;
  EXPECT_EQ(test::slurp(t / "csv/frame_000__frame_001.csv"), "mine");
  EXPECT_FALSE(test::exists(t / "csv/shearlab_piv.json"));
}
