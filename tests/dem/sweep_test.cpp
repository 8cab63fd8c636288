// The direct-shear sweep: file naming, per-case configs, the summary table
// from known series, the figures' panel grid, resuming (with an injected
// runner, no DEM), the CLI's input errors and one tiny real sweep.
#include "shearlab/dem/sweep.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/plot.hpp"
#include "test_util.hpp"

namespace shearlab::dem {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A shear series CSV with the columns the sweep reads (plus one it does
// not, to check columns are found by name): gamma = 0, 0.002, ..., gamma_end,
// eta(gamma) given; dilatancy 0.1 * eta with the last two rows NaN (the
// centred window); packing 0.6 + gamma; inertial number 1e-4 * (1 + gamma).
void write_series(const std::string& path, const std::function<double(double)>& eta, double gamma_end = 0.2,
                  double last_row_offset = 0) {
  core::CsvTable t;
  t.header = {"shear_displacement_m", "shear_strain",     "dilatancy",
              "stress_ratio",         "packing_fraction", "inertial_number"};
  t.columns.assign(t.header.size(), {});
  const int n = static_cast<int>(std::lround(gamma_end / 0.002));
  for (int k = 0; k <= n; ++k) {
    const double g = 0.002 * k + (k == n ? last_row_offset : 0.0);
    t.columns[0].push_back(0.06 * g);
    t.columns[1].push_back(g);
    t.columns[2].push_back(k >= n - 1 ? kNaN : 0.1 * eta(g));
    t.columns[3].push_back(eta(g));
    t.columns[4].push_back(0.6 + g);
    t.columns[5].push_back(1e-4 * (1 + g));
  }
  core::write_csv(path, t);
}

double softening(double g) { return 0.5 + 0.3 * std::exp(-std::pow((g - 0.03) / 0.01, 2)); }
double hardening(double g) { return 0.3 + 1.5 * g; }

std::pair<int, int> png_size(const std::string& path) {
  const cv::Mat m = cv::imread(path);
  return {m.cols, m.rows};
}

std::size_t files_starting_with(const std::string& dir, const std::string& prefix) {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().rfind(prefix, 0) == 0) ++n;
  return n;
}

TEST(DemSweep, FileStemsPrintSigmaAsIntegerWhenIntegral) {
  EXPECT_EQ(format_kpa(30), "30");
  EXPECT_EQ(format_kpa(100.0), "100");
  EXPECT_EQ(format_kpa(30.88), "30.88");
  EXPECT_EQ(format_kpa(100.75), "100.75");
  EXPECT_EQ(sweep_stem(12, 30), "N12_30kPa");
  const SweepCase c = sweep_case("out/dir", 1, 30.88);
  EXPECT_EQ(c.h5_path, "out/dir/N1_30.88kPa.h5");
  EXPECT_EQ(c.csv_path, "out/dir/N1_30.88kPa.csv");
}

TEST(DemSweep, MatrixRunsNOuterSigmaInnerWithoutDuplicates) {
  SweepOptions o;
  o.output_dir = "d";
  o.beads_per_chain = {12, 1, 12};
  o.normal_stress_kPa = {60, 30};
  const auto cases = sweep_cases(o);
  ASSERT_EQ(cases.size(), 4u);
  EXPECT_EQ(cases[0].stem, "N12_60kPa");
  EXPECT_EQ(cases[1].stem, "N12_30kPa");
  EXPECT_EQ(cases[2].stem, "N1_60kPa");
  EXPECT_EQ(cases[3].stem, "N1_30kPa");
}

TEST(DemSweep, CaseConfigSetsChainLengthAndNormalStressOnly) {
  core::Json base = {{"scene", "direct_shear"},
                     {"sample", {{"beads_per_chain", 1}, {"seed", 7}}},
                     {"shear", {{"normal_stress_Pa", 1.0}, {"speed_m_s", 0.02}}}};
  const core::Json j = sweep_case_config(base, sweep_case("d", 12, 30.88));
  EXPECT_EQ(j["sample"]["beads_per_chain"].get<int>(), 12);
  EXPECT_EQ(j["shear"]["normal_stress_Pa"].get<double>(), 30880.0);
  EXPECT_EQ(j["sample"]["seed"].get<int>(), 7);
  EXPECT_EQ(j["shear"]["speed_m_s"].get<double>(), 0.02);
  EXPECT_EQ(j["scene"].get<std::string>(), "direct_shear");
}

TEST(DemSweep, InvalidMatrixIsAConfigErrorNamingTheValue) {
  SweepOptions o;
  o.output_dir = "d";
  o.beads_per_chain = {};
  EXPECT_THROW(o.validate(), ConfigError);
  o.beads_per_chain = {4, 0};
  try {
    o.validate();
    FAIL() << "N = 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--N = 0"), std::string::npos) << e.what();
  }
  o.beads_per_chain = {4};
  o.normal_stress_kPa = {30, -1};
  EXPECT_THROW(o.validate(), ConfigError);
  o.normal_stress_kPa = {30};
  o.output_dir = "";
  EXPECT_THROW(o.validate(), ConfigError);
}

TEST(DemSweep, SummaryRowHasPeakStrainAtPeakAndHardeningOfTheSeries) {
  test::TempDir tmp;
  const SweepCase soft = sweep_case(tmp.path(), 1, 30), hard = sweep_case(tmp.path(), 24, 30);
  write_series(soft.csv_path, softening);
  write_series(hard.csv_path, hardening);

  const SweepRow s = summarize_case(soft);
  EXPECT_EQ(s.beads_per_chain, 1);
  EXPECT_EQ(s.normal_stress_kPa, 30);
  EXPECT_NEAR(s.peak_stress_ratio, 0.8, 1e-8);
  EXPECT_NEAR(s.strain_at_peak, 0.03, 1e-8);
  EXPECT_NEAR(s.final_strain, 0.2, 1e-8);
  EXPECT_NEAR(s.final_stress_ratio, softening(0.2), 1e-8);
  // eta(0.2) - eta(0.05): softening after the peak is negative.
  EXPECT_NEAR(s.hardening, softening(0.2) - softening(0.05), 1e-7);
  EXPECT_LT(s.hardening, -0.005);
  EXPECT_NEAR(s.final_dilatancy, 0.1 * softening(0.196), 1e-8);  // last finite row
  EXPECT_NEAR(s.packing_fraction, 0.6, 1e-8);
  EXPECT_NEAR(s.max_inertial_number, 1e-4 * 1.2, 1e-12);
  EXPECT_TRUE(std::isnan(s.beads));  // no summary.json
  EXPECT_TRUE(std::isnan(s.wall_s));

  const SweepRow h = summarize_case(hard);
  EXPECT_NEAR(h.peak_stress_ratio, 0.6, 1e-8);
  EXPECT_NEAR(h.strain_at_peak, 0.2, 1e-8);
  EXPECT_NEAR(h.hardening, 1.5 * (0.2 - 0.05), 1e-7);
  // Between two rows eta is interpolated linearly: exact for a linear series.
  EXPECT_NEAR(summarize_case(hard, 0.0513).hardening, 1.5 * (0.2 - 0.0513), 1e-7);
  // A run that ends before the reference strain has no hardening value.
  write_series(hard.csv_path, hardening, 0.04);
  EXPECT_TRUE(std::isnan(summarize_case(hard).hardening));
}

TEST(DemSweep, SummaryCsvHasOneRowPerCaseWithTheSidecarFigures) {
  test::TempDir tmp;
  write_series(sweep_case(tmp.path(), 4, 60).csv_path, hardening);
  write_series(sweep_case(tmp.path(), 1, 30).csv_path, softening);
  write_series(sweep_case(tmp.path(), 1, 100).csv_path, softening);
  core::write_text_atomic(sweep_case(tmp.path(), 4, 60).summary_path, R"({"beads": 1234, "wall_s": 56.5})");
  const SweepOutputs out = plot_sweep(tmp.path());
  const core::CsvTable t = core::read_csv(out.summary_csv);
  EXPECT_EQ(t.header, sweep_summary_columns());
  ASSERT_EQ(t.rows(), 3u);
  // Sorted by N then sigma.
  const auto& n = t.column("N", "summary");
  const auto& sigma = t.column("normal_stress_kPa", "summary");
  EXPECT_EQ(n, (std::vector<double>{1, 1, 4}));
  EXPECT_EQ(sigma, (std::vector<double>{30, 100, 60}));
  EXPECT_NEAR(t.column("peak_stress_ratio", "summary")[0], 0.8, 1e-8);
  EXPECT_NEAR(t.column("strain_at_peak", "summary")[0], 0.03, 1e-8);
  EXPECT_NEAR(t.column("hardening", "summary")[2], 0.225, 1e-7);
  EXPECT_EQ(t.column("beads", "summary")[2], 1234);
  EXPECT_EQ(t.column("wall_s", "summary")[2], 56.5);
  EXPECT_TRUE(std::isnan(t.column("wall_s", "summary")[0]));
}

TEST(DemSweep, FiguresHaveOnePanelPerChainLengthInAGrid) {
  test::TempDir one, four, six;
  for (double s : {30.0, 60.0}) write_series(sweep_case(one.path(), 1, s).csv_path, softening);
  for (int n : {1, 4, 12, 24})
    for (double s : {30.88, 100.75}) write_series(sweep_case(four.path(), n, s).csv_path, hardening);
  for (int n : {1, 4, 8, 10, 12, 24}) write_series(sweep_case(six.path(), n, 30).csv_path, hardening);

  const SweepOutputs o1 = plot_sweep(one.path());
  const auto [w, h] = png_size(o1.strain_png);
  ASSERT_GT(w, 200);
  ASSERT_GT(h, 200);
  EXPECT_EQ(png_size(o1.dilatancy_png), std::make_pair(w, h));

  const SweepOutputs o4 = plot_sweep(four.path());  // 2 x 2 as in the paper
  EXPECT_EQ(png_size(o4.strain_png), std::make_pair(2 * w, 2 * h));
  EXPECT_EQ(png_size(o4.dilatancy_png), std::make_pair(2 * w, 2 * h));
  const SweepOutputs o6 = plot_sweep(six.path());  // 3 x 2
  EXPECT_EQ(png_size(o6.strain_png), std::make_pair(3 * w, 2 * h));
  EXPECT_EQ(png_size(o6.dilatancy_png), std::make_pair(3 * w, 2 * h));
  // Drawn directly as subpages: no temporary panel files; an SVG of each.
  EXPECT_EQ(files_starting_with(six.path(), ".tmp"), 0u);
  EXPECT_GT(test::slurp(o6.strain_png).size(), 10000u);
  for (const std::string& png : {o6.strain_png, o6.dilatancy_png}) {
    const std::string svg = test::slurp(png.substr(0, png.size() - 4) + ".svg");
    EXPECT_NE(
        svg.find("width=\"" + std::to_string(3 * w) + "pt\" height=\"" + std::to_string(2 * h) + "pt\""),
        std::string::npos)
        << png;
  }
}

// Pixels within 12 grey levels of colour c.
int count_colour(const cv::Mat& img, core::Rgb c) {
  int n = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int k = 0; k < img.cols; ++k) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, k);
      if (std::abs(p[2] - c.r) <= 12 && std::abs(p[1] - c.g) <= 12 && std::abs(p[0] - c.b) <= 12) ++n;
    }
  return n;
}

TEST(DemSweep, FiguresDrawOneColouredLinePerNormalStressInEveryPanel) {
  // Colours by stress rank: 30 kPa blue, 60 kPa orange (tab10), in both
  // panels. The legends sit right of the plots, in the last 150 px of a
  // panel at least: counted left of them, only curves are seen.
  const core::Rgb blue{31, 119, 180}, orange{255, 127, 14};
  test::TempDir tmp;
  for (int n : {1, 4}) {
    write_series(sweep_case(tmp.path(), n, 30).csv_path, softening);
    write_series(sweep_case(tmp.path(), n, 60).csv_path, hardening);
  }
  const SweepOutputs o = plot_sweep(tmp.path());
  for (const std::string& png : {o.strain_png, o.dilatancy_png}) {
    const cv::Mat img = cv::imread(png);
    ASSERT_FALSE(img.empty()) << png;
    ASSERT_EQ(img.cols % 2, 0);
    for (int panel = 0; panel < 2; ++panel) {
      const cv::Mat plot = img(cv::Rect(panel * img.cols / 2, 0, img.cols / 2 - 160, img.rows));
      EXPECT_GT(count_colour(plot, blue), 150) << png << " panel " << panel;
      EXPECT_GT(count_colour(plot, orange), 150) << png << " panel " << panel;
    }
  }
  // Only 30 kPa present: no orange anywhere.
  test::TempDir single;
  write_series(sweep_case(single.path(), 1, 30).csv_path, softening);
  const cv::Mat img = cv::imread(plot_sweep(single.path()).strain_png);
  EXPECT_GT(count_colour(img(cv::Rect(0, 0, img.cols - 160, img.rows)), blue), 150);
  EXPECT_EQ(count_colour(img, orange), 0);
}

TEST(DemSweep, SeedsRunEachCaseWithConsecutiveSampleSeeds) {
  SweepOptions o;
  o.output_dir = "d";
  o.beads_per_chain = {4};
  o.normal_stress_kPa = {30, 100};
  o.seeds = 3;
  const auto cases = sweep_cases(o);
  ASSERT_EQ(cases.size(), 6u);
  EXPECT_EQ(cases[0].stem, "N4_30kPa");  // seed 1 keeps the single-seed name
  EXPECT_EQ(cases[1].stem, "N4_30kPa_s2");
  EXPECT_EQ(cases[2].stem, "N4_30kPa_s3");
  EXPECT_EQ(cases[3].stem, "N4_100kPa");
  EXPECT_EQ(cases[2].h5_path, "d/N4_30kPa_s3.h5");
  const core::Json base = {{"scene", "direct_shear"}, {"sample", {{"seed", 7}}}};
  EXPECT_EQ(sweep_case_config(base, cases[0])["sample"]["seed"].get<std::uint64_t>(), 7u);
  EXPECT_EQ(sweep_case_config(base, cases[2])["sample"]["seed"].get<std::uint64_t>(), 9u);
  const core::Json no_seed = {{"scene", "direct_shear"}};
  EXPECT_FALSE(sweep_case_config(no_seed, cases[0])["sample"].contains("seed"));
  EXPECT_EQ(sweep_case_config(no_seed, cases[1])["sample"]["seed"].get<std::uint64_t>(), 2u);
  o.seeds = 0;
  try {
    o.validate();
    FAIL() << "seeds = 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--seeds"), std::string::npos) << e.what();
  }
}

TEST(DemSweep, StressRatioAtTwoTenthsTakesALastRowThatMissesItByAStepsRounding) {
  // A run's last row lies where the step count ends: gamma = 0.2 - 4e-7 in
  // some full-size runs. That is gamma = 0.2, not a series that stops short.
  test::TempDir tmp;
  write_series(sweep_case(tmp.path(), 4, 30).csv_path, hardening, 0.2, -4e-7);
  write_series(sweep_case(tmp.path(), 4, 60).csv_path, hardening, 0.198);  // stops short: NaN
  const core::CsvTable s = core::read_csv(plot_sweep(tmp.path()).summary_csv);
  const auto& at = s.column("stress_ratio_at_0.2", "summary");
  ASSERT_EQ(at.size(), 2u);
  EXPECT_NEAR(at[0], hardening(0.2 - 4e-7), 1e-12);
  EXPECT_TRUE(std::isnan(at[1]));
}

TEST(DemSweep, EnsembleCsvHasTheMeanAndStdOfEveryFigureOverTheSeeds) {
  // Three seeds of N = 4 at 30 kPa whose eta differ by a constant -0.1, 0,
  // +0.1: every eta figure has the mean of the middle one and std 0.1;
  // the strains of the peak are equal (std 0). One seed at 60 kPa: std NaN.
  test::TempDir tmp;
  const double shift[] = {-0.1, 0.0, 0.1};
  for (int k = 1; k <= 3; ++k)
    write_series(sweep_case(tmp.path(), 4, 30, k).csv_path,
                 [&](double g) { return hardening(g) + shift[k - 1]; });
  write_series(sweep_case(tmp.path(), 4, 60).csv_path, hardening);
  write_series(tmp / "N4_30kPa_sx.csv", hardening);  // not a stem: ignored
  const auto found = find_sweep_cases(tmp.path());
  ASSERT_EQ(found.size(), 4u);
  EXPECT_EQ(found[2].seed, 3);
  const SweepOutputs out = plot_sweep(tmp.path());
  const core::CsvTable s = core::read_csv(out.summary_csv);
  EXPECT_EQ(s.column("seed", "summary"), (std::vector<double>{1, 2, 3, 1}));
  const core::CsvTable e = core::read_csv(out.ensemble_csv);
  ASSERT_EQ(e.rows(), 2u);
  EXPECT_EQ(e.column("seeds", "ensemble"), (std::vector<double>{3, 1}));
  const double peak = hardening(0.2);
  EXPECT_NEAR(e.column("peak_stress_ratio_mean", "ensemble")[0], peak, 1e-9);
  EXPECT_NEAR(e.column("peak_stress_ratio_std", "ensemble")[0], 0.1, 1e-9);
  EXPECT_NEAR(e.column("stress_ratio_at_0.2_mean", "ensemble")[0], peak, 1e-9);
  EXPECT_NEAR(e.column("final_stress_ratio_std", "ensemble")[0], 0.1, 1e-9);
  EXPECT_NEAR(e.column("strain_at_peak_std", "ensemble")[0], 0.0, 1e-12);
  EXPECT_NEAR(e.column("hardening_std", "ensemble")[0], 0.0, 1e-9);  // the shift cancels
  EXPECT_NEAR(e.column("max_dilatancy_mean", "ensemble")[0], 0.1 * hardening(0.2 - 0.004), 1e-9);
  EXPECT_TRUE(std::isnan(e.column("peak_stress_ratio_std", "ensemble")[1]));
  for (const auto& f : sweep_ensemble_figures()) {
    EXPECT_GE(e.find(f + "_mean"), 0) << f;
    EXPECT_GE(e.find(f + "_std"), 0) << f;
  }
  // The strain figure shades the +-1 std band: translucent blue (alpha 0.25
  // over white) left of the legend.
  const cv::Mat img = cv::imread(out.strain_png);
  const core::Rgb shade{199, 221, 236};  // 0.75 * 255 + 0.25 * (31, 119, 180)
  EXPECT_GT(count_colour(img(cv::Rect(0, 0, img.cols - 160, img.rows)), shade), 5000);
  const cv::Mat dil = cv::imread(out.dilatancy_png);  // the mean line only (antialiased edges aside)
  EXPECT_LT(count_colour(dil(cv::Rect(0, 0, dil.cols - 160, dil.rows)), shade), 500);
}

TEST(DemSweep, MeanAndStdSkipNonFiniteValues) {
  const auto a = mean_and_std({1.0, 2.0, 3.0, kNaN});
  EXPECT_DOUBLE_EQ(a.first, 2.0);
  EXPECT_DOUBLE_EQ(a.second, 1.0);
  EXPECT_TRUE(std::isnan(mean_and_std({5.0}).second));
  EXPECT_TRUE(std::isnan(mean_and_std({kNaN}).first));
}

// A runner that records its calls and writes what a finished run leaves.
struct FakeRunner {
  struct Call {
    std::string stem;
    core::Json config;
    RunOptions options;
  };
  std::vector<Call> calls;
  SweepRunner runner() {
    SweepRunner r;
    r.run = [this](const core::Json& config, const SweepCase& c, const RunOptions& o) {
      calls.push_back({c.stem, config, o});
      write_series(c.csv_path, c.beads_per_chain == 1 ? softening : hardening);
      std::ofstream(o.output_path) << "finished";
      std::error_code ec;
      std::filesystem::remove(o.output_path + ".ckpt", ec);
      DirectShearSummary s;
      s.beads = 100u * static_cast<std::size_t>(c.beads_per_chain);
      s.run.wall_s = 2.5;
      s.run.resumed = o.resume;
      return s;
    };
    return r;
  }
};

TEST(DemSweep, SkipsFinishedRunsResumesCheckpointsAndRerunsWithForce) {
  test::TempDir tmp;
  SweepOptions o;
  o.output_dir = tmp / "sweep";
  o.beads_per_chain = {1, 4, 8};
  o.normal_stress_kPa = {30};
  o.progress = false;
  core::ensure_dir(o.output_dir);
  const SweepCase done = sweep_case(o.output_dir, 1, 30), ckpt = sweep_case(o.output_dir, 4, 30);
  std::ofstream(done.h5_path) << "finished before";
  write_series(done.csv_path, softening);
  std::ofstream(ckpt.h5_path + ".ckpt") << "checkpoint";
  const core::Json base = {{"scene", "direct_shear"}, {"threads", 1}};

  FakeRunner fake;
  SweepSummary s = run_sweep(base, o, fake.runner());
  ASSERT_EQ(fake.calls.size(), 2u);
  EXPECT_EQ(fake.calls[0].stem, "N4_30kPa");
  EXPECT_TRUE(fake.calls[0].options.resume);
  EXPECT_FALSE(fake.calls[0].options.force);
  EXPECT_EQ(fake.calls[1].stem, "N8_30kPa");
  EXPECT_FALSE(fake.calls[1].options.resume);
  EXPECT_EQ(fake.calls[1].options.output_path, sweep_case(o.output_dir, 8, 30).h5_path);
  EXPECT_EQ(fake.calls[1].config["sample"]["beads_per_chain"].get<int>(), 8);
  EXPECT_EQ(fake.calls[1].config["shear"]["normal_stress_Pa"].get<double>(), 30000.0);
  EXPECT_EQ(fake.calls[1].config["threads"].get<int>(), 1);
  EXPECT_EQ(test::slurp(done.h5_path), "finished before");
  EXPECT_EQ(s.cases, 3u);
  EXPECT_EQ(s.skipped, 1u);
  EXPECT_EQ(s.resumed, 1u);
  EXPECT_EQ(s.ran, 1u);
  ASSERT_EQ(s.outputs.rows.size(), 3u);
  EXPECT_TRUE(std::isnan(s.outputs.rows[0].wall_s));  // finished before, no sidecar
  EXPECT_EQ(s.outputs.rows[2].beads, 800);
  EXPECT_EQ(s.outputs.rows[2].wall_s, 2.5);
  EXPECT_TRUE(test::exists(s.outputs.strain_png));
  EXPECT_TRUE(test::exists(s.outputs.dilatancy_png));

  // Everything finished: nothing runs, the figures are redrawn.
  fake.calls.clear();
  s = run_sweep(base, o, fake.runner());
  EXPECT_TRUE(fake.calls.empty());
  EXPECT_EQ(s.skipped, 3u);
  EXPECT_EQ(s.outputs.rows.size(), 3u);

  o.force = true;
  s = run_sweep(base, o, fake.runner());
  ASSERT_EQ(fake.calls.size(), 3u);
  for (const auto& c : fake.calls) {
    EXPECT_TRUE(c.options.force);
    EXPECT_FALSE(c.options.resume);
  }
  EXPECT_EQ(test::slurp(done.h5_path), "finished");
}

// A finished case is skipped only when its file holds the case's own config:
// another sigma_n (or any other key) is a one-line error naming the key,
// never a result silently reused under the wrong settings.
TEST(DemSweep, FinishedRunWrittenWithOtherSettingsIsAnErrorNamingTheKeyButThreadsDoNotCount) {
  test::TempDir tmp;
  const std::string h5 = tmp / "N1_30kPa.h5";
  const core::Json written = {
      {"scene", "direct_shear"}, {"threads", 1}, {"shear", {{"normal_stress_Pa", 30000.0}}}};
  core::H5File::create(h5).stamp_root("shearlab-dem", 1, written.dump());
  core::Json same = written;
  same["threads"] = 2;
  EXPECT_NO_THROW(check_finished_run(h5, same));
  core::Json other = written;
  other["shear"]["normal_stress_Pa"] = 60000.0;
  other["sample"] = {{"seed", 3}};
  try {
    check_finished_run(h5, other);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("/sample/seed: 1 in the file, 3 now, and 1 more"), std::string::npos) << m;
    EXPECT_NE(m.find("--force"), std::string::npos) << m;
  }
  const std::string bare = tmp / "bare.h5";
  core::H5File::create(bare).close();
  EXPECT_THROW(check_finished_run(bare, written), InputError);

  // run_sweep asks the runner before it skips a finished case, and before
  // any case runs: the finished case comes second, the unfinished first one
  // must not run.
  SweepOptions o;
  o.output_dir = tmp / "sweep";
  o.beads_per_chain = {4, 1};
  o.normal_stress_kPa = {30};
  o.progress = false;
  core::ensure_dir(o.output_dir);
  const SweepCase done = sweep_case(o.output_dir, 1, 30);
  std::ofstream(done.h5_path) << "finished before";
  write_series(done.csv_path, softening);
  FakeRunner fake;
  SweepRunner r = fake.runner();
  r.check_finished = [](const core::Json&, const SweepCase& c) {
    throw InputError("'" + c.h5_path + "' was written with other settings");
  };
  try {
    run_sweep({{"scene", "direct_shear"}}, o, r);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("sweep case N1_30kPa: '", 0), 0u) << e.what();
  }
  EXPECT_TRUE(fake.calls.empty());
}

// A file written before a key existed holds no value for it: the key takes
// its default on both sides, so the finished run still counts.
TEST(DemSweep, FinishedRunFromBeforeAKeyExistedCountsWhenTheRestIsEqual) {
  test::TempDir tmp;
  const std::string h5 = tmp / "N1_30kPa.h5";
  core::Json now = to_json(DirectShearOptions{});
  core::Json old = now;
  old["preparation"].erase("on_timeout");
  core::H5File::create(h5).stamp_root("shearlab-dem", 1, old.dump());
  EXPECT_NO_THROW(check_finished_run(h5, now));
  now["preparation"]["on_timeout"] = "continue";
  EXPECT_THROW(check_finished_run(h5, now), InputError);
  core::Json unknown = old;
  unknown["preparation"]["renamed_key"] = 1;
  core::H5File::create(tmp / "x.h5").stamp_root("shearlab-dem", 1, unknown.dump());
  try {
    check_finished_run(tmp / "x.h5", to_json(DirectShearOptions{}));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read"), std::string::npos) << e.what();
  }
}

TEST(DemSweep, EveryCaseIsCheckedBeforeTheFirstRun) {
  test::TempDir tmp;
  SweepOptions o;
  o.output_dir = tmp.path();
  o.beads_per_chain = {1, 4, 8};
  o.normal_stress_kPa = {30};
  o.progress = false;
  FakeRunner fake;
  SweepRunner r = fake.runner();
  r.check = [](const core::Json& config) {
    if (config["sample"]["beads_per_chain"].get<int>() == 8) throw ConfigError("N = 8 rejected");
  };
  EXPECT_THROW(run_sweep(core::Json::object(), o, r), ConfigError);
  EXPECT_TRUE(fake.calls.empty());
}

TEST(DemSweep, AFailingRunNamesItsCaseAndStopsTheSweep) {
  test::TempDir tmp;
  SweepOptions o;
  o.output_dir = tmp.path();
  o.beads_per_chain = {1, 4, 8};
  o.normal_stress_kPa = {30};
  o.progress = false;
  std::ofstream(sweep_case(tmp.path(), 4, 30).h5_path + ".ckpt") << "checkpoint";
  FakeRunner fake;
  SweepRunner r = fake.runner();
  const auto run = r.run;
  r.run = [run](const core::Json& config, const SweepCase& c, const RunOptions& ro) {
    if (c.beads_per_chain == 4) throw InputError("checkpoint written for a different configuration");
    return run(config, c, ro);
  };
  try {
    run_sweep(core::Json::object(), o, r);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sweep case N4_30kPa: checkpoint written"), std::string::npos) << m;
    EXPECT_NE(m.find("N4_30kPa.h5.ckpt' to start this case over"), std::string::npos) << m;
  }
  ASSERT_EQ(fake.calls.size(), 1u);  // N = 1 ran, N = 8 did not
  EXPECT_EQ(fake.calls[0].stem, "N1_30kPa");
}

TEST(DemSweep, PlotOnlyWithoutCsvsSaysToRunTheSweepFirst) {
  test::TempDir tmp;
  std::ofstream(tmp / "notes.csv") << "a,b\n1,2\n";
  try {
    plot_sweep(tmp.path());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run the sweep first"), std::string::npos) << e.what();
  }
}

TEST(DemSweepCli, BadInputIsAOneLineErrorWithExitCode2) {
  test::TempDir tmp;
  const std::string base = tmp / "base.json";
  std::ofstream(base) << R"({"scene": "direct_shear"})";
  std::ofstream(tmp / "file") << "x";
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {base + " -o " + (tmp / "o") + " --N 4,0", "--N = 0 is out of range: must be in [1, 100000]"},
      {base + " -o " + (tmp / "o") + " --sigma-kpa 30,0",
       "--sigma-kpa = 0 is out of range: must be in (0, 1e+06]"},
      {base + " -o " + (tmp / "o") + " --N 0 --sigma-kpa 0",
       "2 invalid values in the sweep: (1) --N = 0 is out of range: must be in [1, 100000]; (2) --sigma-kpa "
       "= 0"},
      {base + " -o " + (tmp / "o") + " --threads -1", "direct_shear.threads = -1 is out of range"},
      {base + " -o " + (tmp / "file") + "/sub", "is a file, so no folder can be made there"},
      {"--plot-only -o " + (tmp / "o"), "run the sweep first"},
      {"-o " + (tmp / "o"), "needs the direct-shear config"},
      {base + " -o " + (tmp / "o") + " --N 1 --sigma-kpa 30 --set shear.no_such_key=1", "no_such_key"},
      {base + " -o " + (tmp / "o") + " --set sample.beads_per_chain=4", "use --N and --sigma-kpa"},
  };
  for (const auto& c : cases) {
    const auto r = test::run_cli("dem sweep " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(test::exists(tmp / "o/N1_30kPa.h5"));
}

// A real sweep on data_samples/dem/quick.json shrunk further to seconds (no
// taps, density scaled 100x, sheared to gamma = 0.06, one thread: OpenMP
// threads spinning on a loaded 2-core machine made it 50x slower). The
// first case (N = 1) is left half-done by `dem run --stop-after-step` under
// the very config the sweep builds, so the sweep must resume it; a second
// sweep finds both finished.
TEST(DemSweepCli, SweepsATinyMatrixResumesACheckpointAndSkipsFinishedRuns) {
  test::TempDir tmp;
  const std::string base = test::source_dir() + "/data_samples/dem/quick.json", dir = tmp / "sweep";
  const std::string sets =
      " --threads 1 --set preparation.taps=0 --set preparation.pour_min_s=0.02 --set "
      "particles.density_scale=100"
      " --set shear.speed_m_s=0.002 --set shear.target_strain=0.06 --set output.snapshot_every_strain=0"
      " --set preparation.pour_max_s=20"
      " --set output.contacts=false --set output.checkpoint_every_wall_s=0";
  const SweepCase n1 = sweep_case(dir, 1, 30), n4 = sweep_case(dir, 4, 30);
  core::ensure_dir(dir);
  const auto partial = test::run_cli(
      "dem run " + base + " -o " + n1.h5_path + " --csv " + n1.csv_path + " -q" + sets +
      " --set sample.beads_per_chain=1 --set shear.normal_stress_Pa=30000.0 --stop-after-step 12000");
  ASSERT_EQ(partial.exit_code, 0) << partial.err;
  ASSERT_TRUE(test::exists(n1.h5_path + ".ckpt"));
  ASSERT_FALSE(test::exists(n1.h5_path));

  const std::string sweep = "dem sweep " + base + " -o " + dir + " --N 1,4 --sigma-kpa 30" + sets;
  const auto r = test::run_cli(sweep);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("[sweep] run 1/2 N=1 sigma=30 kPa: resuming from the checkpoint"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("[sweep] run 2/2 N=4 sigma=30 kPa"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 runs: 1 ran, 1 resumed, 0 finished before"), std::string::npos) << r.err;
  for (const auto& c : {n1, n4}) {
    EXPECT_TRUE(test::exists(c.h5_path)) << c.h5_path;
    EXPECT_FALSE(test::exists(c.h5_path + ".ckpt")) << c.h5_path;
    EXPECT_TRUE(test::exists(c.csv_path)) << c.csv_path;
  }
  const std::string strain_png = dir + "/stress_ratio_strain.png";
  EXPECT_NE(r.out.find(strain_png), std::string::npos) << r.out;
  const auto [w, h] = png_size(strain_png);
  EXPECT_EQ(png_size(dir + "/stress_ratio_dilatancy.png"), std::make_pair(w, h));
  EXPECT_GT(w, 2 * h);  // two panels side by side

  const core::CsvTable t = core::read_csv(dir + "/summary.csv");
  ASSERT_EQ(t.rows(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(t.column("N", "summary")[k], k == 0 ? 1 : 4);
    EXPECT_GT(t.column("beads", "summary")[k], 200);
    EXPECT_GT(t.column("packing_fraction", "summary")[k], 0.35);
    EXPECT_LT(t.column("packing_fraction", "summary")[k], 0.7);
    EXPECT_NEAR(t.column("final_strain", "summary")[k], 0.06, 0.003);
    EXPECT_GT(t.column("peak_stress_ratio", "summary")[k], 0.05);
    EXPECT_GT(t.column("max_inertial_number", "summary")[k], 0);
    EXPECT_GT(t.column("wall_s", "summary")[k], 0);
    EXPECT_TRUE(std::isfinite(t.column("hardening", "summary")[k]));
  }

  // The resumed case equals the same case run in one go, row for row.
  const std::string fresh = tmp / "fresh";
  const auto one_go = test::run_cli("dem sweep " + base + " -o " + fresh + " --N 1 --sigma-kpa 30 -q" + sets);
  ASSERT_EQ(one_go.exit_code, 0) << one_go.err;
  EXPECT_EQ(test::slurp(sweep_case(fresh, 1, 30).csv_path), test::slurp(n1.csv_path));

  // Everything finished: nothing runs, nothing is rewritten but the figures.
  const std::string h5_before = test::slurp(n4.h5_path);
  const auto again = test::run_cli(sweep);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("[sweep] run 1/2 N=1 sigma=30 kPa: done"), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("2 runs: 0 ran, 0 resumed, 2 finished before"), std::string::npos) << again.err;
  EXPECT_EQ(test::slurp(n4.h5_path), h5_before);
  // The same folder swept with another setting: an error naming the key, the
  // results untouched.
  const auto other = test::run_cli(sweep + " --set shear.target_strain=0.07");
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(
      other.err.find("sweep case N1_30kPa: '" + n1.h5_path +
                     "' was written with other settings (/shear/target_strain: 0.06 in the file, 0.07 now)"),
      std::string::npos)
      << other.err;
  EXPECT_EQ(test::slurp(n4.h5_path), h5_before);

  const auto plot = test::run_cli("dem sweep --plot-only -o " + dir);
  ASSERT_EQ(plot.exit_code, 0) << plot.err;
  EXPECT_EQ(core::read_csv(dir + "/summary.csv").column("wall_s", "summary"), t.column("wall_s", "summary"));
  // Without the sweep's summary.json (a run made by `dem run`), bead count
  // and wall time come from the .h5 attributes: the same figures.
  std::filesystem::remove(n4.summary_path);
  ASSERT_EQ(test::run_cli("dem sweep --plot-only -o " + dir).exit_code, 0);
  const core::CsvTable u = core::read_csv(dir + "/summary.csv");
  EXPECT_EQ(u.column("beads", "summary"), t.column("beads", "summary"));
  EXPECT_EQ(u.column("wall_s", "summary"), t.column("wall_s", "summary"));
}

}  // namespace
}  // namespace shearlab::dem
