// `shearlab compare` end to end (issue 13): a quick DEM run of seed 2,
// rendered and measured by PIV, plays the experiment (its series CSV read as
// a sensor log through the column mapping) against the run of seed 1. The
// report has every section and metric, and headless Chromium renders every
// figure without a console message.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>

#include "../test_util.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/core/piv_file.hpp"

using namespace shearlab;

namespace {

/// Two quick runs (seeds 1 and 2), the renders and PIV of seed 2, and the
/// report, made once per test binary (as QuickShear in tests/dem).
class CompareReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      dir_ = test::shared_results("compare", [](const std::string& d) {
        const std::string q = test::source_dir() + "/data_samples/dem/quick.json";
        const std::string steps[] = {
            "dem run " + q + " -o " + d + "/seed1.h5 --threads 1 -q --force",
            "dem run " + q + " -o " + d + "/seed2.h5 --csv " + d +
                "/seed2_series.csv --set sample.seed=2 "
                "--threads 1 -q --force",
            "dem render " + d + "/seed2.h5 -o " + d +
                "/seed2_frames --every 5 -q --force "
                "--set truth.window_px=32 --set truth.step_px=8",
            "piv " + d + "/seed2_frames -o " + d +
                "/seed2_piv.h5 --preset beads --force -q --threads 1 "
                "--calibration-from " +
                d + "/seed2_frames/truth.h5",
        };
        for (const auto& s : steps) {
          const auto r = test::run_cli(s);
          if (r.exit_code != 0) throw std::runtime_error("shearlab " + s + ": " + r.err);
        }
        std::filesystem::copy_file(test::source_dir() + "/data_samples/compare/dem_as_experiment.json",
                                   d + "/experiment.json", std::filesystem::copy_options::overwrite_existing);
        const auto r = test::run_cli("compare --exp " + d + "/experiment.json --dem " + d + "/seed1.h5 -o " +
                                     d + "/report --profile-strain 0.05:0.1 --zone-strain 0.05:0.1 --force");
        if (r.exit_code != 0) throw std::runtime_error("shearlab compare: " + r.err);
      });
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  void SetUp() override { ASSERT_TRUE(error_.empty()) << error_; }
  static std::string dir_, error_;
};
std::string CompareReport::dir_, CompareReport::error_;

}  // namespace

TEST_F(CompareReport, HasEverySectionAndTheMetricsForScripts) {
  const std::string html = test::slurp(dir_ + "/report/index.html");
  for (const char* id : {"inputs", "curves", "kinematics", "zones", "metrics", "provenance"})
    EXPECT_NE(html.find("<section id=\"" + std::string(id) + "\">"), std::string::npos) << id;
  EXPECT_NE(html.find("<table class=\"metrics\">"), std::string::npos);
  EXPECT_NE(html.find("<table class=\"kinematics\">"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);  // self-contained: nothing to fetch
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_GE(std::count(html.begin(), html.end(), '\n'), 20);
  // Inputs are checksummed: the SHA-256 of the experiment file, 64 hex digits.
  EXPECT_TRUE(std::regex_search(html, std::regex("<code>[0-9a-f]{64}</code>")));
  const core::Json m = core::Json::parse(test::slurp(dir_ + "/report/metrics.json"));
  ASSERT_EQ(m["pairs"].size(), 1u);
  const auto& p = m["pairs"][0];
  for (const char* k :
       {"rmse_stress_ratio", "rmse_dilatancy", "profile_rmse", "zone_width_difference_bd_p50"}) {
    ASSERT_TRUE(p[k].is_number()) << k << " = " << p[k].dump();
    EXPECT_GE(p[k].get<double>(), -10.0) << k;
  }
  // Two seeds of one scene: the same stress ratio within 0.2 rms, the same
  // velocity profile within 0.35 v_shear rms (the quick box is 8 beads long).
  EXPECT_LT(p["rmse_stress_ratio"].get<double>(), 0.2);
  EXPECT_LT(p["profile_rmse"].get<double>(), 0.35);
  ASSERT_EQ(m["kinematics"].size(), 2u);
  EXPECT_GT(m["kinematics"][0]["profile_pairs"].get<int>(), 3);
  const std::string csv = test::slurp(dir_ + "/report/metrics.csv");
  EXPECT_EQ(csv.rfind("dem,rmse_stress_ratio,", 0), 0u);
  EXPECT_NE(csv.find("seed1.h5,"), std::string::npos);
}

TEST_F(CompareReport, ChromiumRendersEveryFigureWithoutConsoleMessages) {
  const auto which = test::run_shell("command -v chromium");
  if (which.exit_code != 0) GTEST_SKIP() << "chromium is not installed (scripts/deps.sh installs it)";
  const std::string url = "file://" + dir_ + "/report/index.html";
  const std::string flags =
      "--headless --no-sandbox --disable-gpu --hide-scrollbars --virtual-time-budget=3000 ";
  const auto dom = test::run_shell("chromium " + flags +
                                   "--enable-logging=stderr --v=0 --window-size=1280,1000 "
                                   "--dump-dom '" +
                                   url + "'");
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  EXPECT_EQ(dom.err.find(":CONSOLE"), std::string::npos) << dom.err;
  std::smatch mb;
  ASSERT_TRUE(std::regex_search(dom.out, mb, std::regex("data-broken-images=\"(\\d+)\"")))
      << "script did not run";
  EXPECT_EQ(mb[1], "0");
  std::smatch mh;
  ASSERT_TRUE(std::regex_search(dom.out, mh, std::regex("data-height=\"(\\d+)\"")));
  const int height = std::stoi(mh[1]);
  std::vector<cv::Rect> rects;
  const std::regex rr("data-rect=\"(\\d+),(\\d+),(\\d+),(\\d+)\"");
  for (auto it = std::sregex_iterator(dom.out.begin(), dom.out.end(), rr); it != std::sregex_iterator(); ++it)
    rects.emplace_back(std::stoi((*it)[1]), std::stoi((*it)[2]), std::stoi((*it)[3]), std::stoi((*it)[4]));
  // Curves (2), profiles, and a zone map for each of the two sources.
  ASSERT_GE(rects.size(), 5u);
  const std::string shot = dir_ + "/report_shot.png";
  std::filesystem::remove(shot);
  const auto r = test::run_shell("chromium " + flags + "--window-size=1280," + std::to_string(height) +
                                 " --screenshot='" + shot + "' '" + url + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat img = cv::imread(shot, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty()) << r.err;
  for (const auto& rc : rects) {
    ASSERT_GT(rc.width, 100);
    ASSERT_GT(rc.height, 100);
    const cv::Rect in = rc & cv::Rect(0, 0, img.cols, img.rows);
    ASSERT_EQ(in.area(), rc.area()) << "figure outside the screenshot";
    cv::Scalar mean, sd;
    cv::meanStdDev(img(in), mean, sd);
    // A drawn figure: mostly light background with dark lines and text.
    EXPECT_GT(sd[0], 10.0) << "blank figure at " << rc.x << "," << rc.y;
    const cv::Mat dark = img(in) < 128;
    EXPECT_GT(cv::countNonZero(dark), 500) << "no ink in the figure at " << rc.x << "," << rc.y;
  }
}

TEST_F(CompareReport, BadInputIsAOneLineErrorAndWritesNothing) {
  test::TempDir d;
  auto r = test::run_cli("compare --exp " + dir_ + "/experiment.json --dem " + d / "missing.h5" + " -o " +
                         d / "rep");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  EXPECT_FALSE(test::exists(d / "rep/index.html"));
  {
    std::ofstream o(d / "bad.json");
    o << R"({"name": "x", "sensor_logs": ["nope.csv"], "box_lenght_m": 0.06})";
  }
  r = test::run_cli("compare --exp " + d / "bad.json" + " --dem " + dir_ + "/seed1.h5 -o " + d / "rep");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("box_lenght_m"), std::string::npos) << r.err;
  EXPECT_FALSE(test::exists(d / "rep/index.html"));
  // The existing report is not overwritten without --force.
  r = test::run_cli("compare --exp " + dir_ + "/experiment.json --dem " + dir_ + "/seed1.h5 -o " + dir_ +
                    "/report --profile-strain 0.05:0.1 --zone-strain 0.05:0.1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  // An output that is an input is refused, even with --force.
  std::filesystem::create_directories(d / "over");
  std::filesystem::copy_file(dir_ + "/seed1.h5", d / "over/metrics.csv");
  r = test::run_cli("compare --exp " + dir_ + "/experiment.json --dem " + d / "over/metrics.csv" + " -o " +
                    d / "over --force");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(test::exists(d / "over/index.html"));
  EXPECT_EQ(test::slurp(d / "over/metrics.csv"), test::slurp(dir_ + "/seed1.h5"));
  // A DEM run without a wall view: an error unless only curves are asked for.
  r = test::run_cli("dem run " + test::source_dir() + "/data_samples/dem/quick.json -o " + d / "nowall.h5" +
                    " --set output.wall_every_strain=0 --set shear.target_strain=0.02 --threads 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_cli("compare --exp " + dir_ + "/experiment.json --dem " + d / "nowall.h5" + " -o " +
                    d / "rep");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("has no wall view"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--curves-only"), std::string::npos) << r.err;
  EXPECT_FALSE(test::exists(d / "rep/index.html"));
  r = test::run_cli("compare --exp " + dir_ + "/experiment.json --dem " + d / "nowall.h5" + " --dem " + dir_ +
                    "/seed1.h5 -o " + d / "rep" + " --curves-only");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(test::exists(d / "rep/index.html"));
  // Curves only: no profile or zones for any source, not even the run with a wall view.
  EXPECT_FALSE(test::exists(d / "rep/velocity_profiles.png"));
  EXPECT_FALSE(test::exists(d / "rep/zones_dem_2"));
  EXPECT_FALSE(test::exists(d / "rep/zones_experiment"));
  EXPECT_TRUE(core::Json::parse(test::slurp(d / "rep/metrics.json"))["kinematics"].is_null());
  r = test::run_cli("compare --exp " + dir_ + "/experiment.json --dem " + dir_ + "/seed1.h5 -o " +
                    d / "rep2" + " --profile-strain 0.2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("LO:HI"), std::string::npos) << r.err;
}

// The experiment as an image folder: compare measures it itself (beads
// preset) and gives the same metrics as from the PIV file made by hand.
TEST_F(CompareReport, AnImageFolderIsMeasuredLikeThePivFileMadeByHand) {
  test::TempDir d;
  const auto cal = core::read_piv_header(dir_ + "/seed2_frames/truth.h5").calibration;
  core::Json e = core::load_json_file(dir_ + "/experiment.json");
  e.erase("piv");
  e["sensor_logs"] = {dir_ + "/seed2_series.csv"};
  e["images"] = dir_ + "/seed2_frames";
  e["images_mm_per_px"] = cal.mm_per_px;
  e["images_frame_interval_s"] = cal.frame_interval_s;
  e["images_shear_speed_mm_per_s"] = cal.shear_speed_mm_per_s;
  std::ofstream(d / "exp.json") << e.dump(2);
  const auto r = test::run_cli("compare --exp " + d / "exp.json" + " --dem " + dir_ + "/seed1.h5 -o " +
                               d / "rep" + " --profile-strain 0.05:0.1 --zone-strain 0.05:0.1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(test::exists(d / "rep/experiment_piv.h5"));
  const core::Json a = core::Json::parse(test::slurp(dir_ + "/report/metrics.json"));
  const core::Json b = core::Json::parse(test::slurp(d / "rep/metrics.json"));
  EXPECT_EQ(a["pairs"][0]["profile_rmse"], b["pairs"][0]["profile_rmse"]);
  EXPECT_EQ(a["pairs"][0]["zone_width_difference_bd_p30"], b["pairs"][0]["zone_width_difference_bd_p30"]);
  // Both sources of kinematics at once is a configuration error.
  e["piv"] = "x.h5";
  std::ofstream(d / "both.json") << e.dump(2);
  const auto r2 =
      test::run_cli("compare --exp " + d / "both.json" + " --dem " + dir_ + "/seed1.h5 -o " + d / "rep2");
  EXPECT_NE(r2.exit_code, 0);
  EXPECT_NE(r2.err.find("experiment.piv"), std::string::npos) << r2.err;
}
