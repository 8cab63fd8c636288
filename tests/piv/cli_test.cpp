// `shearlab piv` end to end: outputs, bad input, --force, resume.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "piv_test_util.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/image_io.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/synth/synth.hpp"

using namespace shearlab;
using shearlab::test::run_cli;
using shearlab::test::TempDir;
namespace fs = std::filesystem;

namespace {
std::string syn(const std::string& name) { return piv::testing::synthetic_dir() + name; }
std::string q(const std::string& s) { return "'" + s + "'"; }
// Fast settings: the CLI tests check behaviour, not accuracy.
const std::string kFast = " --windows 32,16 --set final_iterations=0 -q";

std::string pair_args() { return q(syn("uniform_s0.3_A.png")) + " " + q(syn("uniform_s0.3_B.png")); }

/// Exit code non-zero, one-line error containing `needle`.
void expect_error(const test::RunResult& r, const std::string& needle) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  const auto first_newline = r.err.find('\n');
  EXPECT_TRUE(first_newline == std::string::npos || first_newline + 1 == r.err.size())
      << "not one line: " << r.err;
}

/// A folder of n frames (copies of anchor images, all 512x512).
void make_frames(const std::string& dir, int n) {
  fs::create_directories(dir);
  const char* src[] = {"uniform_s0.3_A.png", "uniform_s0.3_B.png", "uniform_s0.6_A.png", "uniform_s0.6_B.png",
                       "linshear_A.png"};
  for (int k = 0; k < n; ++k) fs::copy_file(syn(src[k % 5]), dir + "/frame" + std::to_string(k + 1) + ".png");
}
}  // namespace

TEST(PivCli, PairToCsvHasTheDocumentedHeaderAndGrid) {
  TempDir t;
  auto r = run_cli("piv " + pair_args() + " -o " + q(t / "f.csv") + kFast);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = test::slurp(t / "f.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "x,y,u,v,valid,peak_ratio,correlation,replaced,uncertainty_u_px,uncertainty_v_px,uncertainty_px");
  const auto tab = core::read_csv(t / "f.csv");
  EXPECT_EQ(tab.rows(), 63u * 63u);               // (512 - 16) / 8 + 1 = 63 nodes per axis
  EXPECT_DOUBLE_EQ(tab.column("x", "")[0], 7.5);  // (16 - 1) / 2
  EXPECT_DOUBLE_EQ(tab.column("x", "")[1], 15.5);
  EXPECT_NEAR(tab.column("u", "")[70], 0.3, 0.05);
  EXPECT_NEAR(tab.column("v", "")[70], -0.15, 0.05);
}

TEST(PivCli, PairToHdf5CarriesCalibrationAndIsReadable) {
  TempDir t;
  auto r = run_cli("piv " + pair_args() + " -o " + q(t / "f.h5") + kFast +
                   " --mm-per-px 0.05 --frame-interval-s 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto pairs = core::read_piv_pairs(t / "f.h5");
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].file_a, "uniform_s0.3_A.png");
  auto f = core::H5File::open(t / "f.h5");
  EXPECT_EQ(f.attr_string("/", "schema"), "shearlab.piv");
  auto vx = f.read_double("/pairs/000000/vx_mm_per_s");
  const std::size_t k = pairs[0].field.index(10, 10);
  EXPECT_NEAR(vx[k], pairs[0].field.u[k] * 0.05 / 0.5, 1e-9);
  EXPECT_NE(f.attr_string("/", "config_json").find("windows_px"), std::string::npos);
}

TEST(PivCli, ExistingOutputIsKeptWithoutForceAndReplacedWithIt) {
  TempDir t;
  { std::ofstream(t / "f.csv") << "old"; }
  auto r = run_cli("piv " + pair_args() + " -o " + q(t / "f.csv") + kFast);
  expect_error(r, "--force");
  EXPECT_EQ(test::slurp(t / "f.csv"), "old");
  r = run_cli("piv " + pair_args() + " -o " + q(t / "f.csv") + kFast + " --force");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(test::slurp(t / "f.csv"), "old");
}

TEST(PivCli, BadInputsGiveOneLineErrorsAndWriteNothing) {
  TempDir t;
  const std::string out = t / "sub/out.csv";
  const std::string o = " -o " + q(out) + kFast;
  // Missing file.
  expect_error(run_cli("piv " + q(t / "none.png") + " " + q(syn("uniform_s0.3_B.png")) + o),
               "does not exist");
  // Truncated image.
  {
    const std::string full = test::slurp(syn("uniform_s0.3_A.png"));
    std::ofstream(t / "cut.png", std::ios::binary) << full.substr(0, full.size() / 2);
  }
  expect_error(run_cli("piv " + q(t / "cut.png") + " " + q(syn("uniform_s0.3_B.png")) + o),
               "cannot read image");
  // A and B of different sizes.
  expect_error(run_cli("piv " + q(syn("uniform_s0.3_A.png")) + " " +
                       q(test::data_dir() + "/pivlab/PIVlab_Karman_02.bmp") + o),
               "same size");
  // Empty folder, folder of one image.
  fs::create_directories(t / "empty");
  expect_error(run_cli("piv " + q(t / "empty") + " -o " + q(t / "sub/o.h5") + kFast), "holds no images");
  make_frames(t / "one", 1);
  expect_error(run_cli("piv " + q(t / "one") + " -o " + q(t / "sub/o.h5") + kFast), "only one image");
  // Window larger than the image, overlap >= 1, a mask over everything.
  {
    // A 300 x 200 crop of a real recording: smaller than a 400 px window.
    const std::string full = test::data_dir() + "/pivlab/PIVlab_Karman_01.bmp";
    cv::imwrite(t / "small.png", cv::imread(full, cv::IMREAD_GRAYSCALE)(cv::Rect(0, 0, 300, 200)));
  }
  expect_error(run_cli("piv " + q(t / "small.png") + " " + q(t / "small.png") + " -o " + q(out) +
                       " --windows 400,200 -q"),
               "larger than the image");
  expect_error(run_cli("piv " + pair_args() + o + " --overlap 1"), "piv.overlap = 1");
  {
    std::ofstream(t / "mask.json")
        << R"({"mask": {"polygons": [[[-5, -5], [600, -5], [600, 600], [-5, 600]]]}})";
  }
  expect_error(run_cli("piv " + pair_args() + o + " --config " + q(t / "mask.json")), "mask");
  // A truncated frame inside a folder: error, and no sequence file left.
  make_frames(t / "trunc", 3);
  {
    const std::string full = test::slurp(t / "trunc/frame2.png");
    std::ofstream(t / "trunc/frame2.png", std::ios::binary | std::ios::trunc)
        << full.substr(0, full.size() / 4);
  }
  auto rt = run_cli("piv " + q(t / "trunc") + " -o " + q(t / "sub/t.h5") + kFast);
  EXPECT_NE(rt.exit_code, 0);
  EXPECT_NE(rt.err.find("frame2.png"), std::string::npos) << rt.err;
  // Unknown key.
  expect_error(run_cli("piv " + pair_args() + o + " --set validation.nope=1"), "nope");
  EXPECT_FALSE(fs::exists(t / "sub/t.h5"));
  EXPECT_FALSE(fs::exists(t / "sub/out.csv"));
  EXPECT_FALSE(fs::exists(t / "sub/o.h5"));
}

// These flags were ignored (--overlap -0.5 or nan, --threads -5) or stored
// (--mm-per-px nan; inf made every velocity NaN): each is checked as the key
// it sets, a one-line error with exit code 2, and nothing is written.
TEST(PivCli, FlagValuesAreValidatedAsTheKeysTheySet) {
  TempDir t;
  const std::string o = " -o " + q(t / "out.h5") + kFast;
  const struct {
    std::string flags, message;
  } cases[] = {
      {"--overlap -0.5", "piv.overlap = -0.5 is out of range: must be in [0, 1)"},
      {"--overlap nan", "piv.overlap = nan is out of range: must be in [0, 1)"},
      {"--threads -5", "piv.threads = -5 is out of range: must be in [0, 1024]"},
      {"--mm-per-px nan", "--mm-per-px = nan is out of range: must be in [0, 1e+06]"},
      {"--mm-per-px inf", "--mm-per-px = inf is out of range: must be in [0, 1e+06]"},
      {"--mm-per-px 0.1 --frame-interval-s -1",
       "--frame-interval-s = -1 is out of range: must be in [0, 1e+09]"},
      {"--mm-per-px 0.1 --frame-interval-s 1 --shear-speed-mm-per-s inf", "--shear-speed-mm-per-s = inf"},
      {"--overlap 2 --mm-per-px -1",
       "2 invalid values in piv: (1) piv.overlap = 2 is out of range: must be in [0, 1); (2) --mm-per-px = "
       "-1"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli("piv " + pair_args() + o + " " + c.flags);
    EXPECT_EQ(r.exit_code, 2) << c.flags << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.flags << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.flags << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(t / "out.h5"));
  // A given 0 is a value too, not "unset".
  EXPECT_EQ(run_cli("piv " + pair_args() + o + " --overlap 0 --threads 1").exit_code, 0);
}

TEST(PivCli, SequenceIsWrittenResumedAndGuardedByConfig) {
  TempDir t;
  make_frames(t / "frames", 4);
  const std::string out = t / "seq.h5";
  const std::string base = "piv " + q(t / "frames") + " -o " + q(out) + kFast;
  auto r = run_cli(base);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto pairs = core::read_piv_pairs(out);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[1].file_a, "frame2.png");
  EXPECT_EQ(pairs[1].file_b, "frame3.png");
  const double u_pair0 = pairs[0].field.u[pairs[0].field.index(20, 20)];
  EXPECT_NEAR(u_pair0, 0.3, 0.05);  // frame1 -> frame2 is the 0.3 px pair

  // Simulate an interrupted run: drop pair 2, rerun, only that one is redone.
  {
    auto f = core::H5File::open(out, true);
    f.remove("/pairs/000002");
  }
  r = run_cli("piv " + q(t / "frames") + " -o " + q(out) + " --windows 32,16 --set final_iterations=0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("resumed, 2 already done"), std::string::npos) << r.out;
  EXPECT_EQ(core::read_piv_pairs(out).size(), 3u);
  r = run_cli("piv " + q(t / "frames") + " -o " + q(out) + " --windows 32,16 --set final_iterations=0");
  EXPECT_NE(r.out.find("nothing to do"), std::string::npos) << r.out;

  // A killed run leaves only "<output>.partial" with the pairs it finished:
  // the next run resumes it and renames it into place.
  fs::rename(out, out + ".partial");
  {
    auto f = core::H5File::open(out + ".partial", true);
    f.remove("/pairs/000001");
  }
  r = run_cli("piv " + q(t / "frames") + " -o " + q(out) + " --windows 32,16 --set final_iterations=0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("resumed, 2 already done"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out + ".partial"));
  EXPECT_EQ(core::read_piv_pairs(out).size(), 3u);

  // Another configuration: refused without --force, rebuilt with it.
  r = run_cli(base + " --overlap 0.25");
  expect_error(r, "--force");
  EXPECT_EQ(core::read_piv_pairs(out).size(), 3u);
  r = run_cli(base + " --overlap 0.25 --force --stride 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  pairs = core::read_piv_pairs(out);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[1].frame_a, 1);
  EXPECT_EQ(pairs[1].frame_b, 3);
  EXPECT_EQ(pairs[0].field.x[1] - pairs[0].field.x[0], 12.0);  // 16 * (1 - 0.25)
}

TEST(PivCli, PngOptionWritesTheFourPicturesPerPair) {
  TempDir t;
  auto r = run_cli("piv " + pair_args() + " -o " + q(t / "f.csv") + kFast + " --png " + q(t / "png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"quiver", "magnitude", "u", "v"})
    EXPECT_GT(fs::file_size(t / ("png/uniform_s0.3_A_" + std::string(s) + ".png")), 1000u) << s;
}

// Every picture the pair gets is guarded: an existing uncertainty map or
// SVG is refused in one line and left as it was, unless --force.
TEST(PivCli, ExistingUncertaintyMapOrSvgIsNotOverwrittenWithoutForce) {
  TempDir t;
  const std::string args = "piv " + pair_args() + " -o " + q(t / "f.csv") + kFast + " --png " + q(t / "png");
  ASSERT_EQ(run_cli(args).exit_code, 0);
  EXPECT_GT(fs::file_size(t / "png/uniform_s0.3_A_uncertainty.png"), 1000u);
  for (const char* name : {"uniform_s0.3_A_uncertainty.png", "uniform_s0.3_A_v.svg"}) {
    fs::remove(t / "f.csv");
    for (const auto& e : fs::directory_iterator(t / "png"))
      if (e.path().filename() != name) fs::remove(e.path());
    { std::ofstream(t / ("png/" + std::string(name))) << "mine"; }
    auto r = run_cli(args);
    EXPECT_NE(r.exit_code, 0) << name;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(test::slurp(t / ("png/" + std::string(name))), "mine") << name;
    EXPECT_FALSE(test::exists(t / "f.csv")) << name;
    EXPECT_EQ(run_cli(args + " --force").exit_code, 0) << name;
    EXPECT_NE(test::slurp(t / ("png/" + std::string(name))), "mine") << name;
  }
}

TEST(PivCli, DefaultsPrintedByConfigAreAcceptedBack) {
  TempDir t;
  auto r = run_cli("config --defaults piv");
  ASSERT_EQ(r.exit_code, 0);
  { std::ofstream(t / "piv.json") << r.out; }
  r = run_cli("piv " + pair_args() + " -o " + q(t / "f.csv") + " --config " + q(t / "piv.json") + kFast);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(PivCli, DisplacementsBeyondAQuarterOfTheFirstWindowAreWarnedAbout) {
  test::TempDir t;
  const std::string pair = q(syn("uniform_s5.3_A.png")) + " " + q(syn("uniform_s5.3_B.png"));
  // 5.3 px > 16 / 4 with the windows as configured: warned, also with -q
  auto r =
      run_cli("piv " + pair + " -o " + q(t / "a.csv") + " --windows 16 -q --set auto_first_window=false");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("quarter of the first 16 px window"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--windows 32,16"), std::string::npos) << r.err;
  // By default the probe puts a 32 px pass first, says so, and the rule holds.
  r = run_cli("piv " + pair + " -o " + q(t / "g.csv") + " --windows 16 -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("passes up to 32 px were put before the configured 16 px"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("quarter of the first"), std::string::npos) << r.err;
  EXPECT_NEAR(core::read_csv(t / "g.csv").column("u", "")[500], 5.3, 0.05);
  // 5.3 px < 32 / 4: silent
  r = run_cli("piv " + pair + " -o " + q(t / "b.csv") + " --windows 32,16 -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("quarter"), std::string::npos) << r.err;
}

// --auto-mask through the CLI: synth writes sand below a void whose surface
// rises; with the flag the void gets no valid vector and the sand keeps 90 %.
TEST(PivCli, AutoMaskFlagLeavesTheVoidWithoutVectors) {
  test::TempDir t;
  auto r = run_cli(
      "synth -q -n 2 --width 256 --height 256 --field uniform --set synth.field.v0_px=-0.4 "
      "--set synth.field.u0_px=0.3 --set synth.image.void_depth_px=96 "
      "--set synth.image.noise_sigma=3 -o " +
      q(t / "void"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string pair = q(t / "void/frame_000.png") + " " + q(t / "void/frame_001.png");
  auto void_valid = [&](const std::string& csv) {
    const auto tab = core::read_csv(csv);
    const auto y = tab.column("y", ""), valid = tab.column("valid", "");
    int n = 0;
    for (std::size_t k = 0; k < y.size(); ++k)
      n += y[k] + 7.5 < 95 && valid[k] != 0;  // window above the surface
    return n;
  };
  r = run_cli("piv " + pair + " -o " + q(t / "on.csv") + " --auto-mask -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(void_valid(t / "on.csv"), 0);
  const auto tab = core::read_csv(t / "on.csv");
  const auto y = tab.column("y", ""), valid = tab.column("valid", "");
  int sand = 0, sand_valid = 0;
  for (std::size_t k = 0; k < y.size(); ++k)
    if (y[k] - 7.5 > 100) {
      ++sand;
      sand_valid += valid[k] != 0;
    }
  EXPECT_GE(sand_valid, 0.9 * sand);
}

// piv.mask.frame_masks_dir: one mask per frame for a surface that moves. On
// sand below a rising void (synth), masks that black out each frame's void
// leave it without valid or replaced vectors in every pair; a frame without
// its mask is a one-line error before anything is written.
TEST(PivCli, FrameMasksFollowAMovingSurface) {
  test::TempDir t;
  synth::SynthOptions so;
  so.width_px = so.height_px = 256;
  so.noise_sigma = 3;
  so.void_depth_px = 90;
  synth::FieldSpec fs;
  fs.u0_px = 0.3;
  fs.v0_px = -1.5;  // the surface rises 1.5 px a frame
  const auto seq = synth::make_sequence(so, fs, 3);
  fs::create_directories(t / "frames");
  fs::create_directories(t / "masks");
  for (int k = 0; k < 3; ++k) {
    const std::string name = "frame_" + std::to_string(k) + ".png";
    core::write_image(t / ("frames/" + name), seq.frames[k], 8);
    core::ImageF m(256, 256, 255.0f);
    for (int c = 0; c < 256; ++c)
      for (int r = 0; r < 256 && r < seq.scenes[k].surface_y[c] + 1; ++r) m.at(r, c) = 0.0f;
    core::write_image(t / ("masks/" + name), m, 8);
  }
  auto r = run_cli("piv " + q(t / "frames") + " -o " + q(t / "f.h5") +
                   " -q --set mask.frame_masks_dir=" + q(t / "masks"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto pairs = core::read_piv_pairs(t / "f.h5");
  ASSERT_EQ(pairs.size(), 2u);
  for (std::size_t p = 0; p < 2; ++p) {
    const auto& f = pairs[p].field;
    const auto& rep = f.extra.at("replaced");
    int sand = 0, sand_valid = 0;
    for (std::size_t i = 0; i < f.ny(); ++i)
      for (std::size_t j = 0; j < f.nx(); ++j) {
        const std::size_t k = f.index(i, j);
        // The higher surface of the pair is frame p + 1's.
        const double top = seq.scenes[p + 1].surface_y[std::size_t(f.x[j])];
        if (f.y[i] < top) {
          EXPECT_FALSE(f.valid[k]) << "pair " << p << " node " << k;
          EXPECT_EQ(rep[k], 0.0) << "pair " << p << " node " << k;
        } else if (f.y[i] - 7.5 > seq.scenes[p].surface_y[std::size_t(f.x[j])] + 2) {
          ++sand;
          sand_valid += f.valid[k];
        }
      }
    EXPECT_GE(sand_valid, 0.9 * sand) << "pair " << p;
  }
  fs::remove(t / "masks/frame_2.png");
  r = run_cli("piv " + q(t / "frames") + " -o " + q(t / "g.h5") +
              " -q --set mask.frame_masks_dir=" + q(t / "masks"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("frame 'frame_2.png' has no mask"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(test::exists(t / "g.h5"));
}
