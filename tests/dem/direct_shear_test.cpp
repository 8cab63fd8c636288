// The direct shear protocol (issue 5): servo, containment, restart, bad
// configurations, the series and its definitions.
#include "shearlab/dem/direct_shear.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "../test_util.hpp"
#include "golden.hpp"
#include "shearlab/compare/profile.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/dem/analyze.hpp"
#include "shearlab/dem/engine.hpp"
#include "shearlab/dem/run.hpp"
#include "shearlab/dem/wall_view.hpp"
#include "shearlab/piv/options.hpp"
#include "shearlab/piv/piv.hpp"

using namespace shearlab;

namespace {

std::string quick_scene() { return test::source_dir() + "/data_samples/dem/quick.json"; }

core::Json quick_json() { return core::load_json_file(quick_scene()); }

/// The quick scene with defaults filled in, as the CLI merges it.
dem::DirectShearOptions quick_options(core::Json& config) {
  config = dem::to_json(dem::DirectShearOptions{});
  config.merge_patch(quick_json());
  config["threads"] = 1;  // ctest runs binaries side by side: no OpenMP spinning
  return dem::direct_shear_from_json(config);
}

/// The quick scene with two taps, sheared to target_strain: the protocol
/// whole, in a few seconds.
dem::DirectShearOptions short_quick_options(core::Json& config, double target_strain) {
  quick_options(config);
  config["shear"]["target_strain"] = target_strain;
  config["preparation"]["taps"] = 2;
  return dem::direct_shear_from_json(config);
}

/// One quick-scene run shared by the tests that only read its results
/// (test::shared_results: once per test binary, across CTest's processes).
class QuickShear : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test::shared_results("quickshear", [](const std::string& d) {
      for (const char* f : {"quick.h5", "quick.csv", "quick.h5.partial", "quick.h5.ckpt"})
        std::filesystem::remove(d + "/" + f);
      core::Json config;
      const auto o = quick_options(config);
      dem::RunOptions r;
      r.output_path = d + "/quick.h5";
      r.progress = false;
      const auto s = dem::run_direct_shear(o, config, r, d + "/quick.csv");
      std::ofstream(d + "/summary.txt")
          << s.beads << " " << s.max_stress_error << " " << s.escaped << " " << s.packing_fraction << "\n";
    });
    std::ifstream in(dir_ + "/summary.txt");
    in >> beads_ >> max_stress_error_ >> escaped_ >> packing_;
    table_ = new core::CsvTable(core::read_csv(dir_ + "/quick.csv"));
  }
  static void TearDownTestSuite() { delete table_; }
  static const std::vector<double>& col(const std::string& name) { return table_->column(name, "quick.csv"); }
  static std::string file(const std::string& name) { return dir_ + "/" + name; }
  static std::string dir_;
  static std::size_t beads_, escaped_;
  static double max_stress_error_, packing_;
  static core::CsvTable* table_;
};
std::string QuickShear::dir_;
std::size_t QuickShear::beads_ = 0, QuickShear::escaped_ = 0;
double QuickShear::max_stress_error_ = 0, QuickShear::packing_ = 0;
core::CsvTable* QuickShear::table_ = nullptr;

}  // namespace

// The golden of the whole protocol (growth, pour, taps, consolidation,
// shearing) on one thread: the shear series of the quick scene, every column
// of every row, bit for bit (tests/dem/golden/quick_direct_shear_series.json;
// regenerate with SHEARLAB_GOLDEN_UPDATE=1, see golden.hpp).
TEST_F(QuickShear, SeriesReproducesTheGoldenBitForBit) {
  core::H5File f = core::H5File::open(file("quick.h5"));
  const auto columns = dem::direct_shear_columns();
  const std::string path = dem::golden::path("quick_direct_shear_series");
  if (dem::golden::updating()) {
    core::Json g = {{"description",
                     "Shear series of data_samples/dem/quick.json on one thread (dem::run_direct_shear), one "
                     "array per column"}};
    for (const auto& c : columns) {
      const auto col = f.read_table_column("/direct_shear/series", c);
      g["rows"] = col.size();
      g["series"][c] = dem::golden::numbers(col);
    }
    core::write_text_atomic(path, g.dump(1) + "\n");
    return;
  }
  const core::Json g = core::load_json_file(path);
  for (const auto& c : columns) {
    const auto col = f.read_table_column("/direct_shear/series", c);
    ASSERT_EQ(g["rows"].get<std::size_t>(), col.size()) << "row count differs from the golden";
    dem::golden::expect_identical(g["series"][c], col, "series column " + c);
  }
}

TEST_F(QuickShear, ServoHoldsTheNormalStressWithinTwoPercentWhileShearing) {
  // Within 2 % on every row where the sample deforms quasi-statically, and
  // within 5 % through a collapse (this 428-bead box has some: at gamma =
  // 0.07 eta fell from 0.65 to 0.47 and the platen 50 um within one row,
  // kinetic / elastic energy 0.036; the servo catches up within two rows).
  const auto& sigma = col("nominal_normal_stress_Pa");
  const auto& gamma = col("shear_strain");
  const auto& ke = col("kinetic_energy_ratio");
  ASSERT_GT(sigma.size(), 20u);
  std::size_t quiet = 0;
  for (std::size_t i = 1; i < sigma.size(); ++i) {
    const bool collapse = ke[i] > 0.01 || ke[i - 1] > 0.01 || (i >= 2 && ke[i - 2] > 0.01);
    EXPECT_NEAR(sigma[i] / 30000.0, 1.0, collapse ? 0.05 : 0.02) << "at shear strain " << gamma[i];
    quiet += !collapse;
  }
  // Collapses are the exception: two thirds of the rows are quiet (the
  // quick sample of 2026-12-24 has 37 quiet rows of 50; how many depends on
  // the sample's round-off history, the bound on the servo does not).
  EXPECT_GT(quiet, sigma.size() * 2 / 3);
  EXPECT_LT(max_stress_error_, 0.05);
}

TEST_F(QuickShear, NoBeadEscapesThroughTheGapOrOverAWall) {
  for (double e : col("escaped")) EXPECT_EQ(e, 0.0);
  EXPECT_EQ(escaped_, 0u);
  // Every bead is still in the final snapshot (the engine never drops one).
  auto f = core::H5File::open(file("quick.h5"));
  const auto snaps = f.list("/snapshots");
  ASSERT_FALSE(snaps.empty());
  EXPECT_EQ(f.dims("/snapshots/" + snaps.back() + "/radius").at(0), beads_);
  EXPECT_EQ(static_cast<std::size_t>(f.attr_int("/direct_shear", "beads")), beads_);
}

TEST_F(QuickShear, SeriesHasTheDocumentedColumnsAndReachesTheTargetStrain) {
  for (const char* c :
       {"shear_strain", "shear_displacement_m", "shear_stress_Pa", "normal_stress_Pa", "stress_ratio",
        "dilatancy", "volumetric_strain", "packing_fraction", "z", "z_nc", "inertial_number"})
    EXPECT_GE(table_->find(c), 0) << c;
  const auto& gamma = col("shear_strain");
  EXPECT_NEAR(gamma.front(), 0.0, 1e-12);
  EXPECT_NEAR(gamma.back(), 0.1, 1e-4);
  // gamma = delta / L, eta = tau / sigma, Z counts the links on top of Z_nc
  // (the CSV keeps 9 significant digits).
  const auto &delta = col("shear_displacement_m"), &tau = col("shear_stress_Pa"),
             &sigma = col("normal_stress_Pa"), &eta = col("stress_ratio"), &z = col("z"), &znc = col("z_nc");
  for (std::size_t i = 0; i < gamma.size(); ++i) {
    EXPECT_NEAR(gamma[i], delta[i] / 0.016, 1e-8);
    EXPECT_NEAR(eta[i], tau[i] / sigma[i], 1e-8 * std::abs(eta[i]) + 1e-12);
    EXPECT_NEAR(z[i] - znc[i], 2.0 * 3.0 / 4.0, 1e-7);  // N = 4: 3 links per 4 beads
  }
  // Shear rows at the requested strains, also during the speed ramp (the
  // first 0.005).
  for (std::size_t i = 0; i < gamma.size(); ++i)
    EXPECT_NEAR(gamma[i], 0.002 * static_cast<double>(i), 2e-6) << "row " << i;
  EXPECT_LT(col("inertial_number").back(), 1e-3);
}

TEST_F(QuickShear, StressRatioIsTheRatioOfTheRecordedForcesOnEveryRow) {
  // eta = F_x / F_z: shear and normal stress over the same area, the current
  // (L - delta) W; the servo's stress is F_z over the full L W.
  const auto &eta = col("stress_ratio"), &fu = col("upper_fx_N"), &fl = col("lower_fx_N"),
             &fpx = col("platen_fx_N"), &fpz = col("platen_fz_N"), &area = col("contact_area_m2"),
             &delta = col("shear_displacement_m"), &tau = col("shear_stress_Pa"),
             &sigma = col("normal_stress_Pa"), &nominal = col("nominal_normal_stress_Pa");
  ASSERT_GT(eta.size(), 20u);
  for (std::size_t i = 0; i < eta.size(); ++i) {
    const double fx = 0.5 * (fu[i] + fpx[i] - fl[i]);
    EXPECT_NEAR(eta[i], fx / fpz[i], 1e-7 * std::abs(eta[i]) + 1e-9) << "row " << i;
    EXPECT_NEAR(area[i], (0.016 - delta[i]) * 0.016, 1e-12);
    EXPECT_NEAR(tau[i], fx / area[i], 1e-7 * std::abs(tau[i]) + 1e-9);
    EXPECT_NEAR(sigma[i], fpz[i] / area[i], 1e-7 * sigma[i]);
    EXPECT_NEAR(nominal[i], fpz[i] / (0.016 * 0.016), 1e-7 * nominal[i]);
  }
  EXPECT_GT(sigma.back(), nominal.back());  // the same force on a smaller area
}

TEST_F(QuickShear, BendingStopHoldsThetaMaxOnEveryRow) {
  // The rows' bend statistics: the 40-degree limit holds as a stiff stop.
  const auto &over = col("bends_beyond_max_fraction"), &over2 = col("bends_beyond_max_2deg_fraction"),
             &mx = col("bend_max_deg");
  for (std::size_t i = 0; i < over.size(); ++i) {
    EXPECT_GE(over[i], over2[i]);
    EXPECT_LT(over2[i], 0.01) << "row " << i;
    EXPECT_LT(mx[i], 45.0) << "row " << i;
    EXPECT_GT(mx[i], 30.0) << "row " << i;  // the chains do bend up to the limit
  }
  auto f = core::H5File::open(file("quick.h5"));
  EXPECT_FALSE(f.attr_string("/direct_shear", "bend_statistics_definition").empty());
}

TEST_F(QuickShear, SeriesAndPreparationAreTablesReadableByColumnNameWithUnits) {
  auto f = core::H5File::open(file("quick.h5"));
  EXPECT_EQ(f.table_columns("/direct_shear/series"), dem::direct_shear_columns());
  EXPECT_FALSE(f.exists("/direct_shear/columns"));
  const auto eta = f.read_table_column("/direct_shear/series", "stress_ratio");
  ASSERT_EQ(eta.size(), col("stress_ratio").size());
  for (std::size_t i = 0; i < eta.size(); ++i)
    EXPECT_NEAR(eta[i], col("stress_ratio")[i], 1e-8 * std::abs(eta[i]));
  const auto stage = f.read_table_column("/direct_shear/preparation", "stage");
  ASSERT_FALSE(stage.empty());
  EXPECT_EQ(stage.front(), 0.0);  // pour first
  EXPECT_EQ(stage.back(), 2.0);   // consolidation last
  const std::string why = test::h5py_unavailable();
  if (!why.empty()) GTEST_SKIP() << why;
  // What a Python user types (h5py; pandas takes the same structured array).
  const auto r = test::run_shell(
      test::system_python() + " -c \"import h5py, numpy as np; f = h5py.File('" + file("quick.h5") +
      "', 'r'); s = f['direct_shear/series']; "
      "u = dict(zip(s.attrs['columns'], s.attrs['units'])); "
      "assert u['shear_stress_Pa'] == 'Pa' and u['shear_displacement_m'] == 'm' and u['stress_ratio'] == "
      "'1', u; "
      "assert np.allclose(s['stress_ratio'], s['shear_stress_Pa'] / s['normal_stress_Pa']); "
      "p = f['direct_shear/preparation']; assert 'unbalanced_ratio' in p.dtype.names; "
      "print(len(s['stress_ratio']))\"");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out, std::to_string(eta.size()) + "\n") << r.err;
}

TEST_F(QuickShear, SidecarShowsTheBoxWallsMovingWithTheLowerHalf) {
  auto f = core::H5File::open(file("quick.h5"));
  std::vector<std::string> shear;  // snapshots of the shearing stage
  for (const auto& s : f.list("/snapshots"))
    if (f.has_attr("/snapshots/" + s, "shear_displacement_m")) shear.push_back("/snapshots/" + s);
  ASSERT_GE(shear.size(), 2u);
  const auto p0 = f.read_double(shear.front() + "/walls/points");
  const auto p1 = f.read_double(shear.back() + "/walls/points");
  EXPECT_EQ(f.dims(shear.back() + "/walls/quads"), (std::vector<std::size_t>{12, 4}));  // the 12 box walls
  double max_dx = 0;
  for (std::size_t k = 0; k < p0.size(); k += 3) max_dx = std::max(max_dx, p1[k] - p0[k]);
  EXPECT_NEAR(max_dx,
              f.attr_double(shear.back(), "shear_displacement_m") -
                  f.attr_double(shear.front(), "shear_displacement_m"),
              1e-9);
  const std::string why = test::h5py_unavailable();
  if (!why.empty()) GTEST_SKIP() << why;
  const auto c = test::check_xdmf({file("quick.xmf")});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  // The wall view is there too, one hyperslab grid per frame.
  const std::string xmf = test::slurp(file("quick.xmf"));
  EXPECT_NE(xmf.find("<Grid Name=\"wall_view\" GridType=\"Collection\""), std::string::npos);
  EXPECT_NE(xmf.find("<Grid Name=\"wall_104\""), std::string::npos);
}

TEST_F(QuickShear, StressRatioAndPackingHaveThePhysicalMagnitudes) {
  // Loose frictional chains under 30 kPa: the shear stress builds up from
  // about 0 to the order of the normal stress; the packing is that of a
  // random loose packing in a small box with walls.
  // The first row is one sample of the forces right after consolidation:
  // the shear force locked in by the consolidation of a few hundred beads
  // (0.05 with k_theta = 0.35 N m/rad, 0.23 with 0.105, the scaled stop).
  const auto& eta = col("stress_ratio");
  EXPECT_LT(std::abs(eta.front()), 0.3);
  double peak = 0;
  for (double v : eta) peak = std::max(peak, v);
  EXPECT_GT(peak, 0.3);
  EXPECT_LT(peak, 1.5);
  EXPECT_GT(packing_, 0.40);
  EXPECT_LT(packing_, 0.66);
}

TEST_F(QuickShear, RecordsTheBendingStopAsUsed) {
  // The quick scene at 30 kPa: 437.5 sigma_n d^3 with d = 2 mm.
  auto f = core::H5File::open(file("quick.h5"));
  EXPECT_NEAR(f.attr_double("/direct_shear", "bending_stop_k_theta_Nm_rad"), 0.105, 1e-12);
}

TEST_F(QuickShear, SnapshotsMarkTheDeformationRegion) {
  auto f = core::H5File::open(file("quick.h5"));
  const auto snaps = f.list("/snapshots");
  ASSERT_GE(snaps.size(), 3u);  // gamma = 0, 0.05, 0.1
  const double zc = f.attr_double("/direct_shear", "shear_plane_z_m");
  const double hr = f.attr_double("/direct_shear", "region_thickness_m");
  EXPECT_NEAR(hr, 6 * 0.002, 1e-12);
  const std::string g = "/snapshots/" + snaps.back();
  const auto mask = f.read_uint8(g + "/in_deformation_region");
  const auto pos = f.read_double(g + "/position");
  std::size_t inside = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) {
      ++inside;
      EXPECT_LE(std::abs(pos[3 * i + 2] - zc), 0.5 * hr + 1e-9);
    }
  }
  EXPECT_GT(inside, mask.size() / 5);
  EXPECT_LT(inside, mask.size());
  // L/L0 of each bead inside, from the fixed half's far wall (delta > 0: x_max)
  const auto along = f.read_double(g + "/region_along");
  const auto rb = f.attr_doubles(g, "region_bounds_m");
  ASSERT_EQ(rb.size(), 4u);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) {
      EXPECT_TRUE(std::isnan(along[i]));
      continue;
    }
    EXPECT_NEAR(along[i], (rb[1] - pos[3 * i]) / (rb[1] - rb[0]), 1e-12);
    EXPECT_GE(along[i], 0.0);
    EXPECT_LE(along[i], 1.0);
  }
}

TEST_F(QuickShear, SnapshotsRecordTheActingBendsWithForcesThatSumToZero) {
  auto f = core::H5File::open(file("quick.h5"));
  const std::string g = "/snapshots/" + f.list("/snapshots").back();
  ASSERT_TRUE(f.exists(g + "/bends/force"));
  const auto force = f.read_double(g + "/bends/force");
  const auto angle = f.read_double(g + "/bends/angle");
  const auto tri = f.read_int64(g + "/bends/triple");
  const auto cidx = f.read_int32(g + "/chain_index");
  const auto cid = f.read_int32(g + "/chain_id");
  ASSERT_GT(angle.size(), 0u);
  ASSERT_EQ(force.size(), 9 * angle.size());
  for (std::size_t k = 0; k < angle.size(); ++k) {
    EXPECT_GT(angle[k], 40.0);  // beyond theta_max, where the stop acts
    for (int d = 0; d < 3; ++d)
      EXPECT_NEAR(force[9 * k + d] + force[9 * k + 3 + d] + force[9 * k + 6 + d], 0.0, 1e-12);
    const auto a = tri[3 * k], b = tri[3 * k + 1], c = tri[3 * k + 2];
    EXPECT_EQ(cid[a], cid[b]);
    EXPECT_EQ(cid[c], cid[b]);
    EXPECT_EQ(std::abs(cidx[a] - cidx[b]), 1);
    EXPECT_EQ(std::abs(cidx[c] - cidx[b]), 1);
  }
}

TEST_F(QuickShear, AnalyzeWritesEveryShearSnapshotAndItsRegionStressIsNearThePlaten) {
  test::TempDir tmp;
  dem::AnalyzeOptions o;
  o.quiet = true;
  o.png = true;
  const auto out = dem::analyze_run(file("quick.h5"), tmp.path(), o);
  EXPECT_EQ(out.states, 3u);  // gamma = 0, 0.05, 0.1
  EXPECT_EQ(out.pngs.size(), 9u);
  for (const auto& p : out.pngs) EXPECT_TRUE(test::exists(p)) << p;
  const auto t = core::read_csv(out.summary_csv);
  ASSERT_EQ(t.rows(), 3u);
  const auto& ratio = t.column("total_zz_over_platen", "summary.csv");
  const auto& links = t.column("links", "summary.csv");
  const auto& rot = t.column("rotation_mean_rad", "summary.csv");
  EXPECT_EQ(rot[0], 0.0);  // rotations count from gamma = 0
  for (std::size_t r = 0; r < 3; ++r) {
    // The region (12 of the sample's 14.6 mm, its side walls' friction
    // included) carries the platen's stress: measured 0.95-1.20.
    EXPECT_GT(ratio[r], 0.8) << r;
    EXPECT_LT(ratio[r], 1.4) << r;
    EXPECT_GT(links[r], 0);
  }
  EXPECT_GT(rot[2], rot[1]);
  // the parts add up to the total
  const auto& total = t.column("total_zz_Pa", "summary.csv");
  for (std::size_t r = 0; r < 3; ++r) {
    // The CSV holds 9 significant digits: each value is within 5e-9 of
    // itself, relatively.
    double sum = 0, magnitude = std::abs(total[r]);
    for (const char* c : {"frictional_zz_Pa", "link_zz_Pa", "bending_zz_Pa", "wall_zz_Pa"}) {
      sum += t.column(c, "summary.csv")[r];
      magnitude += std::abs(t.column(c, "summary.csv")[r]);
    }
    EXPECT_NEAR(sum, total[r], 5e-9 * magnitude);
  }
  auto h = core::H5File::open(out.h5);
  h.require_schema("shearlab.dem.analysis", 1);
  EXPECT_EQ(h.list("/states").size(), 3u);
  EXPECT_EQ(h.table_columns("/summary"), t.header);
  if (test::h5py_unavailable().empty()) {  // every reference of the sidecar (beads and network lines)
    const auto x = test::check_xdmf({out.xmf});
    EXPECT_EQ(x.exit_code, 0) << x.out << x.err;
  }
  // nothing is overwritten without force
  EXPECT_THROW(dem::analyze_run(file("quick.h5"), tmp.path(), o), OutputError);
  o.force = true;
  EXPECT_NO_THROW(dem::analyze_run(file("quick.h5"), tmp.path(), o));
}

TEST_F(QuickShear, SweepAnalysisNormalisesByTwelveAndSkipsAnalysedRuns) {
  test::TempDir tmp;
  // the quick run plays two cases of a sweep folder
  for (const char* stem : {"N4_30kPa", "N12_30kPa"}) {
    std::filesystem::copy_file(file("quick.h5"), tmp / (std::string(stem) + ".h5"));
    std::filesystem::copy_file(file("quick.csv"), tmp / (std::string(stem) + ".csv"));
  }
  dem::AnalyzeOptions o;
  o.quiet = true;
  o.png = true;
  auto out = dem::analyze_sweep(dem::find_sweep_cases(tmp.path()), tmp.path(), o);
  EXPECT_EQ(out.cases, 2u);
  EXPECT_EQ(out.analyzed, 2u);
  for (const auto& p : out.pngs) EXPECT_TRUE(test::exists(p)) << p;
  const auto t = core::read_csv(out.csv);
  ASSERT_EQ(t.rows(), 2u);
  const auto& n = t.column("N", "micromechanics.csv");
  const auto& norm = t.column("link_force_normalised_terminal", "micromechanics.csv");
  const auto& ratio = t.column("tension_start_over_end_terminal", "micromechanics.csv");
  for (std::size_t r = 0; r < 2; ++r) {
    // the same run under both names: |normalised| = 1 for both
    EXPECT_NEAR(std::abs(norm[r]), 1.0, 1e-12) << n[r];
    EXPECT_TRUE(std::isfinite(ratio[r]));
  }
  EXPECT_TRUE(test::exists(tmp / "analysis/N4_30kPa/analysis.h5"));
  out = dem::analyze_sweep(dem::find_sweep_cases(tmp.path()), tmp.path(), o);
  EXPECT_EQ(out.analyzed, 0u);  // done before: only aggregated again
}

TEST(DemAnalyzeInput, APlainEngineRunIsRefusedInOneLine) {
  test::TempDir tmp;
  dem::Scene sc;
  sc.threads = 1;
  sc.particles.positions_m = {{0, 0, 1e-3}};
  sc.particles.radius_m = {1e-3};
  sc.time.steps = 10;
  dem::RunOptions r;
  r.output_path = tmp / "plain.h5";
  r.progress = false;
  dem::run_scene(sc, core::Json::object(), r);
  try {
    dem::analyze_run(tmp / "plain.h5", tmp / "an", dem::AnalyzeOptions{});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a direct shear run"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  EXPECT_FALSE(test::exists(tmp / "an/analysis.h5"));
}

TEST(DirectShear, RestartMidShearReproducesTheUninterruptedCurve) {
  test::TempDir tmp;
  core::Json config;
  const auto o = short_quick_options(config, 0.03);
  dem::RunOptions r;
  r.progress = false;
  r.output_path = tmp / "a.h5";
  const auto a = dem::run_direct_shear(o, config, r, tmp / "a.csv");
  const auto ta = core::read_csv(tmp / "a.csv");
  const auto& steps = ta.column("step", "a.csv");
  const auto stop = static_cast<std::int64_t>(steps[steps.size() / 2]) + 37;  // mid-shear, between rows

  r.output_path = tmp / "b.h5";
  r.stop_after_step = stop;
  const auto b1 = dem::run_direct_shear(o, config, r, tmp / "b.csv");
  EXPECT_TRUE(b1.run.stopped_early);
  EXPECT_FALSE(test::exists(tmp / "b.h5"));
  EXPECT_TRUE(test::exists(tmp / "b.h5.ckpt"));
  r.stop_after_step = -1;
  r.resume = true;
  {
    // The protocol state is read by name: a checkpoint lacking a field is a
    // one-line error naming it, not a restart from shifted values.
    for (const char* ext : {".ckpt", ".partial"})
      if (test::exists(tmp / (std::string("b.h5") + ext)))
        std::filesystem::copy_file(tmp / (std::string("b.h5") + ext), tmp / (std::string("c.h5") + ext));
    core::H5File::open(tmp / "c.h5.ckpt", true).remove("/checkpoint/protocol/rows");
    dem::RunOptions rc = r;
    rc.output_path = tmp / "c.h5";
    try {
      dem::run_direct_shear(o, config, rc, tmp / "c.csv");
      ADD_FAILURE() << "resumed from a checkpoint without its protocol rows";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("'/checkpoint/protocol/rows' is missing"), std::string::npos)
          << e.what();
    }
  }
  const auto b2 = dem::run_direct_shear(o, config, r, tmp / "b.csv");
  EXPECT_TRUE(b2.run.resumed);
  EXPECT_GT(b2.run.resumed_from_step, static_cast<std::int64_t>(steps[1]));

  auto fa = core::H5File::open(tmp / "a.h5");
  auto fb = core::H5File::open(tmp / "b.h5");
  for (const char* table : {"/direct_shear/series", "/direct_shear/preparation"}) {
    ASSERT_EQ(fa.table_columns(table), fb.table_columns(table));
    for (const auto& c : fa.table_columns(table))
      EXPECT_EQ(fa.read_table_column(table, c), fb.read_table_column(table, c)) << table << " " << c;
  }
  const auto sa = fa.list("/snapshots"), sb = fb.list("/snapshots");
  ASSERT_EQ(sa, sb);
  EXPECT_EQ(fa.read_double("/snapshots/" + sa.back() + "/position"),
            fb.read_double("/snapshots/" + sb.back() + "/position"));
  EXPECT_EQ(test::slurp(tmp / "a.csv"), test::slurp(tmp / "b.csv"));
  EXPECT_EQ(a.final_stress_ratio, b2.final_stress_ratio);
  // The wall view resumes too: the same frames, none twice.
  for (const auto& c : fa.table_columns("/wall/frames"))
    EXPECT_EQ(fa.read_table_column("/wall/frames", c), fb.read_table_column("/wall/frames", c)) << c;
  EXPECT_EQ(fa.read_int64("/wall/id"), fb.read_int64("/wall/id"));
  EXPECT_EQ(fa.read_double("/wall/position"), fb.read_double("/wall/position"));
}

TEST(DirectShear, BadConfigurationsAreOneLineErrorsNamingTheKey) {
  struct Case {
    const char* set;
    const char* key;
  };
  const Case cases[] = {
      {"box.width_m=0.0015", "direct_shear.box.width_m"},   // narrower than a bead
      {"box.length_m=0.001", "direct_shear.box.length_m"},  //
      {"shear.normal_stress_Pa=0", "direct_shear.shear.normal_stress_Pa"},
      {"shear.normal_stress_Pa=-5", "direct_shear.shear.normal_stress_Pa"},
      {"sample.beads_per_chain=0", "direct_shear.sample.beads_per_chain"},
      {"box.gap_m=0.002", "direct_shear.box.gap_m"},  // as wide as a bead
      {"shear.speed_m_s=0", "direct_shear.shear.speed_m_s"},
      {"contact.kn_N_m=-1", "direct_shear.contact.kn_N_m"},
      {"shear.target_strain=1.5", "direct_shear.shear.target_strain"},
      {"shear.platen=weights", "direct_shear.shear.platen"},
      {"shear.platen_mass_kg=-1", "direct_shear.shear.platen_mass_kg"},
      // a k_theta given while the scaling would replace it
      {"links.k_theta_Nm_rad=0.12", "direct_shear.links.k_theta_Nm_rad"},
      {"sample.k_theta_per_sigma_d3=-1", "direct_shear.sample.k_theta_per_sigma_d3"},
  };
  for (const auto& c : cases) {
    core::Json j = dem::to_json(dem::DirectShearOptions{});
    core::apply_override(j, c.set);
    try {
      dem::direct_shear_from_json(j);
      ADD_FAILURE() << c.set << " was accepted";
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(c.key), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
  // An unknown key (apply_override refuses it, so put it in by hand).
  {
    core::Json j = dem::to_json(dem::DirectShearOptions{});
    j["box"]["colour"] = 2;
    EXPECT_THROW(dem::direct_shear_from_json(j), ConfigError);
  }
  // Through the CLI: exit code 2, one line, nothing written.
  test::TempDir tmp;
  const auto r =
      test::run_cli("dem run " + quick_scene() + " -o " + (tmp / "x.h5") + " --set shear.speed_m_s=0 -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("direct_shear.shear.speed_m_s"), std::string::npos) << r.err;
  EXPECT_FALSE(test::exists(tmp / "x.h5"));
  EXPECT_FALSE(test::exists(tmp / "x.h5.partial"));
}

// Density scaling at the factor docs/dem.md recommends for sweeps (10,
// "Speed against accuracy") scales the inertia, never the weight: the
// quasi-static curve stays within the grown samples' scatter. Three samples
// each way; the statistic is each run's mean stress ratio over
// gamma in [0.03, 0.1], after the initial rise.
TEST(DirectShear, DensityScalingByTenLeavesTheCurveWithinTheSeedScatter) {
  test::TempDir tmp;
  auto mean_eta = [&](double scale, int seed) {
    core::Json config;
    short_quick_options(config, 0.1);
    config["sample"]["seed"] = seed;
    config["particles"]["density_scale"] = scale;
    const auto o = dem::direct_shear_from_json(config);
    dem::RunOptions r;
    r.progress = false;
    const std::string stem = tmp / ("s" + std::to_string(seed) + "_x" + std::to_string(int(scale)));
    r.output_path = stem + ".h5";
    const std::string csv = stem + ".csv";
    dem::run_direct_shear(o, config, r, csv);
    const auto t = core::read_csv(csv);
    const auto& g = t.column("shear_strain", csv);
    const auto& eta = t.column("stress_ratio", csv);
    double sum = 0;
    int n = 0;
    for (std::size_t k = 0; k < g.size(); ++k)
      if (g[k] >= 0.03 && g[k] <= 0.1) {
        sum += eta[k];
        ++n;
      }
    EXPECT_GT(n, 10);
    return sum / n;
  };
  auto stats = [](const std::vector<double>& v, double& mean, double& var) {
    mean = 0;
    for (double x : v) mean += x / v.size();
    var = 0;
    for (double x : v) var += (x - mean) * (x - mean) / (v.size() - 1);
  };
  std::vector<double> plain, scaled;
  for (int seed = 1; seed <= 3; ++seed) {
    plain.push_back(mean_eta(1.0, seed));
    scaled.push_back(mean_eta(10.0, seed));
  }
  double m1, v1, m10, v10;
  stats(plain, m1, v1);
  stats(scaled, m10, v10);
  // Within two standard errors of the difference of the means (Welch).
  const double se = std::sqrt(v1 / plain.size() + v10 / scaled.size());
  ::testing::Test::RecordProperty("eta_x1", std::to_string(m1) + " +- " + std::to_string(std::sqrt(v1)));
  ::testing::Test::RecordProperty("eta_x10", std::to_string(m10) + " +- " + std::to_string(std::sqrt(v10)));
  EXPECT_LT(std::abs(m10 - m1), 2 * se) << "eta " << m1 << " (x1) against " << m10 << " (x10), se " << se;
  // Measured (2026-12-25): 0.66 +- 0.11 unscaled, 0.69 +- 0.02 at 10x, so the
  // bound is about 0.13 in eta; scaling the weight with the inertia, as before
  // the fidelity fix, raised eta to 1.2-1.8 at 100x. The means must be those
  // of a sheared sample:
  EXPECT_GT(m1, 0.3);
  EXPECT_LT(m1, 1.0);
}

// shear.platen = "dead_load": the servo consolidates, then a light platen
// (the lightest the step resolves) under the constant force sigma_n L W
// holds the stress while shearing. The interval means of the platen force
// stay at the load (the platen's mean acceleration over an interval is
// small), the platen moves with the sample, and a platen too light for the
// step is refused in one line before anything is written.
TEST(DirectShear, DeadLoadPlatenHoldsTheNormalStressAndMovesWithTheSample) {
  test::TempDir tmp;
  core::Json config;
  quick_options(config);
  config["shear"]["platen"] = "dead_load";
  const auto o = dem::direct_shear_from_json(config);
  dem::RunOptions r;
  r.output_path = tmp / "dead.h5";
  r.progress = false;
  const auto sum = dem::run_direct_shear(o, config, r, tmp / "dead.csv");
  EXPECT_EQ(sum.escaped, 0u);
  auto f = core::H5File::open(tmp / "dead.h5");
  EXPECT_EQ(f.attr_string("/direct_shear", "platen"), "dead_load");
  // n_c k dt^2 / 0.1^2, n_c the beads of one close-packed layer
  const double nc = 0.016 * 0.016 / (2 * std::sqrt(3.0) * 1e-6), dt = f.attr_double("/info", "dt_s");
  const double M = nc * 1e5 * dt * dt / 0.01;
  EXPECT_NEAR(f.attr_double("/direct_shear", "platen_mass_kg"), M, 1e-9 * M);
  const auto sigma = f.read_table_column("/direct_shear/series", "nominal_normal_stress_Pa");
  const auto gamma = f.read_table_column("/direct_shear/series", "shear_strain");
  const auto h = f.read_table_column("/direct_shear/series", "platen_height_m");
  ASSERT_GT(sigma.size(), 20u);
  double h_lo = h[0], h_hi = h[0];
  for (std::size_t i = 1; i < sigma.size(); ++i) {
    EXPECT_NEAR(sigma[i] / 30000.0, 1.0, 0.01) << "at shear strain " << gamma[i];
    h_lo = std::min(h_lo, h[i]);
    h_hi = std::max(h_hi, h[i]);
  }
  EXPECT_GT(h_hi - h_lo, 1e-5);  // the platen follows the sample's volume change

  config["shear"]["platen_mass_kg"] = 1e-9;
  const auto light = dem::direct_shear_from_json(config);
  r.output_path = tmp / "light.h5";
  try {
    dem::run_direct_shear(light, config, r, "");
    ADD_FAILURE() << "a 1e-9 kg platen was accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("direct_shear.shear.platen_mass_kg"), std::string::npos) << m;
    EXPECT_NE(m.find("use at least"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  EXPECT_FALSE(test::exists(tmp / "light.h5"));
  EXPECT_FALSE(test::exists(tmp / "light.h5.partial"));
}

// preparation.friction_scale: the pour and the taps at reduced bead-bead
// friction pack the sample denser; consolidation and shearing get the
// contact's own mu_s and mu_r back; the reduced friction is part of the
// checkpoint, so a run stopped in the pour resumes to the same curve.
TEST(DirectShear, ReducedPreparationFrictionPacksDenserAndTheCheckpointKeepsIt) {
  test::TempDir tmp;
  core::Json config;
  const auto o = short_quick_options(config, 0.01);
  dem::RunOptions r;
  r.progress = false;
  r.output_path = tmp / "full.h5";
  const auto full = dem::run_direct_shear(o, config, r, "");

  config["preparation"]["friction_scale"] = 0.0;
  const auto o0 = dem::direct_shear_from_json(config);
  r.output_path = tmp / "a.h5";
  const auto a = dem::run_direct_shear(o0, config, r, tmp / "a.csv");
  EXPECT_GT(a.packing_fraction, full.packing_fraction + 0.01)
      << "frictionless preparation " << a.packing_fraction << ", full friction " << full.packing_fraction;
  EXPECT_EQ(a.escaped, 0u);

  // Stopped in the pour, the checkpoint holds the reduced friction; stopped
  // while shearing, the contact's own.
  auto fa = core::H5File::open(tmp / "a.h5");
  const auto stage = fa.read_table_column("/direct_shear/preparation", "stage");
  const auto step = fa.read_table_column("/direct_shear/preparation", "step");
  ASSERT_GT(stage.size(), 3u);
  ASSERT_EQ(stage[1], stage[0]);  // the first rows are the pour's
  // A run of b.h5 stopped at `stop`: the friction its checkpoint holds.
  auto stop_at = [&](std::int64_t stop) {
    r.output_path = tmp / "b.h5";
    r.stop_after_step = stop;
    r.resume = false;
    r.force = true;
    EXPECT_TRUE(dem::run_direct_shear(o0, config, r, tmp / "b.csv").run.stopped_early) << "stop " << stop;
    auto ck = core::H5File::open(tmp / "b.h5.ckpt");
    auto mu = ck.read_double("/checkpoint/state/contact_mu_s");  // one value each: {mu_s, mu_r}
    for (double v : ck.read_double("/checkpoint/state/contact_mu_r")) mu.push_back(v);
    return mu;
  };
  const auto in_shear =
      static_cast<std::int64_t>(fa.read_table_column("/direct_shear/series", "step")[1]) + 5;
  EXPECT_EQ(stop_at(in_shear), (std::vector<double>{o.contact.mu_s, o.contact.mu_r}));
  EXPECT_EQ(stop_at(static_cast<std::int64_t>(step[1]) + 11), (std::vector<double>{0.0, 0.0}));
  r.stop_after_step = -1;
  r.resume = true;
  r.force = false;
  const auto b = dem::run_direct_shear(o0, config, r, tmp / "b.csv");
  EXPECT_TRUE(b.run.resumed);
  EXPECT_EQ(b.packing_fraction, a.packing_fraction);
  EXPECT_EQ(b.final_stress_ratio, a.final_stress_ratio);
  EXPECT_EQ(test::slurp(tmp / "a.csv"), test::slurp(tmp / "b.csv"));
}

// The bending stop follows the load: k_theta = 437.5 sigma_n d^3 by default
// (0.35 N m/rad at 100 kPa for 2 mm beads), into the engine's scene; with
// the scaling off, links.k_theta_Nm_rad as given.
TEST(DirectShear, BendingStopScalesWithTheNormalStressUnlessGivenInNewtonMetres) {
  core::Json config;
  dem::DirectShearOptions o = quick_options(config);
  o.shear.normal_stress_Pa = 30e3;
  EXPECT_NEAR(o.k_theta_Nm_rad(), 0.105, 1e-12);
  EXPECT_NEAR(dem::direct_shear_scene(o).links.k_theta_Nm_rad, 0.105, 1e-12);
  o.shear.normal_stress_Pa = 100e3;
  EXPECT_NEAR(o.k_theta_Nm_rad(), 0.35, 1e-12);
  o.sample.radius_m = 2e-3;  // d^3: 8x
  EXPECT_NEAR(o.k_theta_Nm_rad(), 2.8, 1e-12);
  o.sample.radius_m = 1e-3;
  o.sample.k_theta_per_sigma_d3 = 0;
  o.links.k_theta_Nm_rad = 0.12;
  EXPECT_NO_THROW(o.validate());
  EXPECT_EQ(o.k_theta_Nm_rad(), 0.12);
  EXPECT_EQ(dem::direct_shear_scene(o).links.k_theta_Nm_rad, 0.12);
}

TEST(DirectShear, SceneIsAClosedSplitBoxWithTheSampleInside) {
  core::Json config;
  const auto o = quick_options(config);
  const auto s = dem::direct_shear_scene(o);
  EXPECT_EQ(s.walls.size(), 12u);
  ASSERT_EQ(s.groups.size(), 3u);
  EXPECT_EQ(s.groups[0].name, "lower");
  EXPECT_EQ(s.groups[1].name, "upper");
  EXPECT_EQ(s.groups[2].name, "platen");
  const double gap = 0.5e-3;  // half the bead radius by default
  EXPECT_DOUBLE_EQ(o.gap(), gap);
  // The upper side walls start a gap above the lower ones.
  EXPECT_NEAR(s.walls[1].point_m[2] + s.walls[1].half_v_m[2] + gap,
              s.walls[6].point_m[2] - s.walls[6].half_v_m[2], 1e-12);
  const double platen_z = s.walls[11].point_m[2];
  for (const auto& p : s.particles.positions_m) {
    EXPECT_GE(p[0], 1e-3 - 1e-12);
    EXPECT_LE(p[0], 0.016 - 1e-3 + 1e-12);
    EXPECT_GE(p[1], 1e-3 - 1e-12);
    EXPECT_LE(p[1], 0.016 - 1e-3 + 1e-12);
    EXPECT_GE(p[2], 1e-3 - 1e-12);
    EXPECT_LT(p[2], platen_z);
  }
  // Enough beads to fill the box to its depth at the expected packing.
  const double vb = 4.0 / 3.0 * M_PI * 1e-9;
  const double fill = s.particles.positions_m.size() * vb / (0.016 * 0.016 * (0.012 + gap));
  EXPECT_NEAR(fill, dem::expected_packing_for(4), 0.02);
  EXPECT_EQ(s.chains.chain_length, 4);
}

TEST(DirectShear, DilatancyIsTheWindowedSlopeOfTheHeight) {
  std::vector<double> x, y, q;
  for (int i = 0; i <= 100; ++i) {
    const double d = i * 1e-4;
    x.push_back(d);
    y.push_back(0.02 + 0.15 * d + ((i % 2) ? 1e-7 : -1e-7));  // linear + alternating noise
    q.push_back(3.0 * d * d);
  }
  const auto s = dem::windowed_slope(x, y, 5e-4);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(s[i], 0.15, 2e-3) << i;
  // A centred window gives the exact derivative of a parabola away from the ends.
  const auto sq = dem::windowed_slope(x, q, 5e-4);
  for (std::size_t i = 5; i + 5 < sq.size(); ++i) EXPECT_NEAR(sq[i], 6.0 * x[i], 1e-9) << i;
  EXPECT_TRUE(std::isnan(dem::windowed_slope({1.0}, {2.0}, 1.0)[0]));
}

TEST(DirectShear, DefaultsPrintAndReadBackUnchanged) {
  const auto r = test::run_cli("config --defaults direct_shear");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = core::Json::parse(r.out);
  EXPECT_EQ(dem::to_json(dem::direct_shear_from_json(j)), j);
}

// A preparation stage that runs out of time is an error by default (exit 2,
// one line naming the limit, nothing published, the partial file kept for
// its preparation rows); with preparation.on_timeout = "continue" the run
// goes on and the warning is printed even with -q.
TEST(DirectShear, PourThatDoesNotSettleIsAnErrorUnlessTheConfigSaysContinue) {
  test::TempDir tmp;
  const std::string sets =
      " --threads 1 -q --set preparation.taps=0 --set preparation.pour_min_s=0.002"
      " --set preparation.pour_max_s=0.002 --set shear.target_strain=0.004 --set shear.ramp_strain=0.002 "
      "--set "
      "output.snapshot_every_strain=0"
      " --set output.contacts=false";
  const auto r = test::run_cli("dem run " + quick_scene() + " -o " + (tmp / "a.h5") + sets);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("the pour did not settle within direct_shear.preparation.pour_max_s"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("on_timeout"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(test::exists(tmp / "a.h5"));
  EXPECT_TRUE(test::exists(tmp / "a.h5.partial"));

  const auto c = test::run_cli("dem run " + quick_scene() + " -o " + (tmp / "b.h5") + sets +
                               " --set preparation.on_timeout=continue");
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.err.find("warning: the pour did not settle"), std::string::npos) << c.err;
  EXPECT_TRUE(test::exists(tmp / "b.h5"));
  auto f = core::H5File::open(tmp / "b.h5");
  EXPECT_NE(f.attr_string("/direct_shear", "warnings").find("the pour did not settle"), std::string::npos);

  const auto bad = test::run_cli("dem run " + quick_scene() + " -o " + (tmp / "c.h5") + sets +
                                 " --set preparation.on_timeout=maybe");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("direct_shear.preparation.on_timeout"), std::string::npos) << bad.err;
}

// The wall view (issue 13): frame 0 is the beads within the layer at the
// start of shearing, frames follow at a constant frame rate (a camera's),
// and every recorded bead lies within the layer's depth of the wall.
TEST_F(QuickShear, WallViewRecordsTheLayerBehindTheTransparentWallAtAConstantFrameRate) {
  const dem::WallView v = dem::read_wall_view(file("quick.h5"));
  core::Json config;
  const auto o = quick_options(config);
  EXPECT_EQ(v.wall, "y_min");
  EXPECT_DOUBLE_EQ(v.depth_m, 1.5 * 2 * o.sample.radius_m);
  // 0.1 strain at 0.001 per frame (of time at full speed) and frame 0; the
  // ramp takes twice as long over its 0.005: 5 frames more.
  ASSERT_GE(v.frames.size(), 104u);
  ASSERT_LE(v.frames.size(), 106u);
  const std::int64_t steps = v.frames[1].step - v.frames[0].step;
  for (std::size_t k = 1; k < v.frames.size(); ++k) {
    EXPECT_EQ(v.frames[k].step - v.frames[k - 1].step, steps) << "frame " << k;
    EXPECT_NEAR(v.frames[k].time_s - v.frames[k - 1].time_s, v.frame_interval_s, 1e-12);
    EXPECT_GT(v.frames[k].shear_strain, v.frames[k - 1].shear_strain);
  }
  // At full speed a frame is 0.001 of strain.
  const auto& last = v.frames.back();
  EXPECT_NEAR(last.shear_strain - v.frames[v.frames.size() - 2].shear_strain, 0.001, 2e-5);
  for (const auto& f : v.frames) {
    ASSERT_GT(f.size(), 20u);
    std::set<std::int64_t> ids(f.id.begin(), f.id.end());
    EXPECT_EQ(ids.size(), f.size());
    for (std::size_t b = 0; b < f.size(); ++b) EXPECT_LE(std::abs(f.position_m[3 * b + 1]), v.depth_m);
  }
  // Frame 0 is the snapshot at gamma = 0 seen through the layer.
  core::H5File h = core::H5File::open(file("quick.h5"));
  std::string first;
  for (const auto& name : h.list("/snapshots"))
    if (h.has_attr("/snapshots/" + name, "shear_strain") &&
        h.attr_double("/snapshots/" + name, "shear_strain") == 0.0)
      first = name;
  ASSERT_FALSE(first.empty());
  const auto pos = h.read_double("/snapshots/" + first + "/position");
  std::set<std::int64_t> in_layer;
  for (std::size_t i = 0; i < pos.size() / 3; ++i)
    if (std::abs(pos[3 * i + 1]) <= v.depth_m) in_layer.insert(static_cast<std::int64_t>(i));
  EXPECT_EQ(in_layer, std::set<std::int64_t>(v.frames[0].id.begin(), v.frames[0].id.end()));
}

// PIV of the wall renders against the DEM's own truth (issue 13, part 2): the
// normalised velocity profile of the quick run, over gamma 0.05-0.1 (the
// quick run ends at 0.1; the paper's window 0.15-0.16 is past it), from PIV
// with the beads preset agrees with the truth's within 0.1 of the shear
// speed on every row, and the vectors within 0.15 px rms.
TEST_F(QuickShear, PivOfTheWallRendersFollowsTheTruthVelocityProfile) {
  const dem::WallView view = dem::read_wall_view(file("quick.h5"));
  dem::RenderOptions r;
  r.every_frames = 5;  // 0.005 strain between frames: ~0.6 px at the lower half
  r.strain_min = 0.05;
  r.strain_max = 0.1;
  const piv::PivOptions po = piv::options_from_json(piv::preset_json("beads"));
  r.truth.window_px = po.windows_px.back();
  r.truth.step_px = po.step_px(po.windows_px.size() - 1);
  const dem::WallTruth truth = dem::wall_truth(view, r);
  const auto sel = dem::selected_frames(view, r);
  ASSERT_GE(sel.size(), 8u);
  std::vector<core::PivPair> measured;
  double err2 = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k + 1 < sel.size(); ++k) {
    const auto a = dem::render_wall_frame(view, sel[k], r.camera);
    const auto b = dem::render_wall_frame(view, sel[k + 1], r.camera);
    core::PivPair p = truth.pairs[k];
    p.field = piv::analyze(a.image, b.image, po).field;
    const auto& t = truth.pairs[k].field;
    ASSERT_EQ(p.field.nx(), t.nx());
    ASSERT_EQ(p.field.ny(), t.ny());
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t.valid[i] && p.field.valid[i]) {
        err2 += std::pow(p.field.u[i] - t.u[i], 2) + std::pow(p.field.v[i] - t.v[i], 2);
        ++n;
      }
    measured.push_back(std::move(p));
  }
  ASSERT_GT(n, 100u);
  const double rms = std::sqrt(err2 / n);
  std::vector<std::size_t> all(measured.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  const auto pt = compare::velocity_profile(truth.header, truth.pairs, all);
  const auto pm = compare::velocity_profile(truth.header, measured, all);
  double worst = 0;
  std::size_t rows = 0;
  for (std::size_t r2 = 0; r2 < pt.y_px.size(); ++r2) {
    if (!std::isfinite(pt.vx_norm[r2]) || !std::isfinite(pm.vx_norm[r2])) continue;
    worst = std::max(worst, std::abs(pt.vx_norm[r2] - pm.vx_norm[r2]));
    ++rows;
  }
  std::printf(
      "PIV (beads preset) of the quick renders: vector rms error %.4f px over %zu vectors; profile: "
      "largest difference %.4f v_shear over %zu rows\n",
      rms, n, worst, rows);
  EXPECT_GE(rows, 5u);
  EXPECT_LT(worst, 0.1);
  EXPECT_LT(rms, 0.15);
  // The truth profile runs from the held half (~0) to the moving one (~1).
  EXPECT_LT(pt.vx_norm[0], 0.2);
}

// The command line: render, refuse to overwrite, and strain reading both the
// truth and the run itself.
TEST_F(QuickShear, RenderCliWritesFramesAndATruthThatStrainReads) {
  test::TempDir d;
  const std::string run = file("quick.h5");
  auto r = test::run_cli("dem render " + run + " -o " + d / "frames" + " --every 10 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(test::exists(d / "frames/frame_000000.png"));
  EXPECT_TRUE(test::exists(d / "frames/frame_000010.png"));
  EXPECT_FALSE(test::exists(d / "frames/frame_000011.png"));  // 105 frames, every 10th
  EXPECT_TRUE(test::exists(d / "frames/truth_beads.csv"));
  const auto header = core::read_piv_header(d / "frames/truth.h5");
  EXPECT_EQ(header.frame_files.size(), 11u);
  EXPECT_EQ(core::read_piv_pairs(d / "frames/truth.h5").size(), 10u);
  // render.json is a configuration render reads back.
  r = test::run_cli("dem render " + run + " -o " + d / "again" + " --config " + d / "frames/render.json" +
                    " --every 10 -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // Nothing is overwritten without --force.
  r = test::run_cli("dem render " + run + " -o " + d / "frames" + " --every 10 -q");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  // The run is never overwritten by an output, even with --force.
  std::filesystem::copy_file(run, d / "frames/truth.h5", std::filesystem::copy_options::overwrite_existing);
  r = test::run_cli("dem render " + d / "frames/truth.h5" + " -o " + d / "frames --every 10 -q --force");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(test::slurp(d / "frames/truth.h5"), test::slurp(run));
  r = test::run_cli("dem render " + run + " -o " + d / "frames --every 10 -q --force");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // PIV of the frames takes the truth's calibration.
  r = test::run_cli("piv " + d / "frames" + " -o " + d / "piv.h5 --windows 32 -q --calibration-from " +
                    d / "frames/truth.h5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto pc = core::read_piv_header(d / "piv.h5").calibration;
  EXPECT_DOUBLE_EQ(pc.mm_per_px, header.calibration.mm_per_px);
  EXPECT_DOUBLE_EQ(pc.frame_interval_s, header.calibration.frame_interval_s);
  EXPECT_DOUBLE_EQ(pc.shear_speed_mm_per_s, header.calibration.shear_speed_mm_per_s);
  EXPECT_DOUBLE_EQ(header.calibration.frame_interval_s, 10 * dem::read_wall_view(run).frame_interval_s);
  r = test::run_cli("strain " + d / "frames/truth.h5" + " -o " + d / "truth_strain.h5 -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = test::run_cli("strain " + run + " -o " + d / "run_strain.h5 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(core::H5File::open(d / "run_strain.h5").attr_string("/", "source_kind"), "dem_wall_truth");
  // Bad input: one line naming the problem.
  r = test::run_cli("dem render " + run + " -o " + d / "x" + " --strain 0.5:0.6 -q");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("strain_min"), std::string::npos) << r.err;
  r = test::run_cli("dem render " + run + " -o " + d / "y" + " --strain abc -q");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("LO:HI"), std::string::npos) << r.err;
}
