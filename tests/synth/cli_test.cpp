// `shearlab synth`: files written, truth readable and exact, --force rule,
// one-line errors for bad options.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/synth/synth.hpp"
#include "test_util.hpp"

namespace shearlab::synth {
namespace {

using test::run_cli;
using test::TempDir;

int count_lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(SynthCli, WritesFramesTruthJsonAndTruthH5) {
  TempDir t;
  auto r = run_cli(
      "synth --field tanh_band --kind beads -n 3 --width 160 --height 120 --set field.U_px=3 "
      "--set field.dilation_px=0.2 -q -o " +
      t.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"frame_000.png", "frame_001.png", "frame_002.png", "truth.json", "truth.h5"})
    EXPECT_TRUE(test::exists(t / f)) << f;
  EXPECT_FALSE(test::exists(t / "frame_003.png"));

  core::Json tj = core::Json::parse(test::slurp(t / "truth.json"));
  EXPECT_EQ(tj["schema"], "shearlab.synth");
  EXPECT_EQ(tj["field"]["kind"], "tanh_band");
  EXPECT_EQ(tj["field"]["U_px"], 3.0);
  EXPECT_EQ(tj["field"]["y0_px"], 59.5);  // "centre" resolved
  EXPECT_EQ(tj["image_size"][0], 160);

  auto h5 = core::H5File::open(t / "truth.h5");
  h5.require_schema("shearlab.synth", 1);
  std::vector<std::size_t> dims;
  auto u = h5.read_double("/increment/u", &dims);
  ASSERT_EQ(dims, (std::vector<std::size_t>{120, 160}));
  auto v = h5.read_double("/increment/v");
  auto xs = h5.read_double("/grid/x"), ys = h5.read_double("/grid/y");
  SynthConfig c = synth_config_from_json(tj["config"]);
  for (std::size_t i = 0; i < ys.size(); i += 7)
    for (std::size_t j = 0; j < xs.size(); j += 11) {
      auto [eu, ev] = displacement(c.field, xs[j], ys[i]);
      EXPECT_EQ(u[i * xs.size() + j], eu);
      EXPECT_EQ(v[i * xs.size() + j], ev);
    }
  EXPECT_EQ(h5.attr_string("/increment/u", "units"), "px/frame");
  auto cu = h5.read_double("/cumulative/u", &dims);
  EXPECT_EQ(dims, (std::vector<std::size_t>{3, 120, 160}));
  auto cv = h5.read_double("/cumulative/v");
  auto cum = cumulative_on_grid(c.field, xs, ys, 3);
  for (int k = 0; k < 3; ++k)
    for (std::size_t q = 0; q < xs.size() * ys.size(); q += 97) {
      EXPECT_EQ(cu[k * xs.size() * ys.size() + q], cum[k].u[q]);
      EXPECT_EQ(cv[k * xs.size() * ys.size() + q], cum[k].v[q]);
    }
  // The dilation lifted the top after two increments.
  EXPECT_LT(cv[2 * xs.size() * ys.size()], -0.39);
  auto ox = h5.read_double("/objects/x", &dims);
  EXPECT_EQ(dims[0], 3u);
  EXPECT_EQ(h5.read_strings("/frames").size(), 3u);
  // Config stored and valid as --config input.
  EXPECT_NO_THROW(synth_config_from_json(core::Json::parse(h5.attr_string("/", "config_json"))));
}

TEST(SynthCli, WrittenFramesEqualTheLibraryRendering) {
  TempDir t;
  auto r = run_cli(
      "synth -n 2 --width 96 --height 64 --seed 7 --set image.noise_sigma=2 --set field.u0_px=0.4 -q -o " +
      t.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  SynthConfig c = synth_config_from_json(core::Json::parse(test::slurp(t / "truth.json"))["config"]);
  EXPECT_EQ(c.image.seed, 7u);
  auto seq = make_sequence(c.image, c.field, 2);
  for (int k = 0; k < 2; ++k) {
    cv::Mat m = cv::imread(t / ("frame_00" + std::to_string(k) + ".png"), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(m.type(), CV_8UC1);
    for (int i = 0; i < 64; ++i)
      for (int j = 0; j < 96; ++j) ASSERT_EQ(m.at<std::uint8_t>(i, j), seq.frames[k].at(i, j));
  }
}

TEST(SynthCli, SixteenBitTiffIsWritten) {
  TempDir t;
  auto r = run_cli("synth --format tif --bit-depth 16 --width 64 --height 48 -q -o " + t.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  cv::Mat m = cv::imread(t / "frame_001.tif", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(m.type(), CV_16UC1);
  double mx;
  cv::minMaxLoc(m, nullptr, &mx);
  EXPECT_GT(mx, 255.0 * 100);  // 16-bit scale, not 8-bit values in a 16-bit file
}

TEST(SynthCli, RefusesToOverwriteWithoutForce) {
  TempDir t;
  ASSERT_EQ(run_cli("synth -n 2 --width 32 --height 32 -q -o " + t.path()).exit_code, 0);
  std::string before = test::slurp(t / "frame_000.png");
  auto r = run_cli("synth -n 2 --width 32 --height 32 --seed 5 -q -o " + t.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_EQ(test::slurp(t / "frame_000.png"), before);
  r = run_cli("synth -n 2 --width 32 --height 32 --seed 5 --force -q -o " + t.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(test::slurp(t / "frame_000.png"), before);
}

struct BadCase {
  const char* args;
  const char* message;
};

TEST(SynthCli, BadOptionsGiveOneLineErrorsAndWriteNothing) {
  const BadCase cases[] = {
      {"--width 0", "image.width_px = 0"},
      {"--set image.density_ppp=-0.5", "image.density_ppp = -0.5"},
      {"--set image.particle_diameter_px=0", "image.particle_diameter_px = 0"},
      {"--field shearband", "field.kind = \"shearband\" is not known"},
      {"--kind spheres", "image.kind = \"spheres\""},
      {"-n 0", "n_frames = 0"},
      {"--format jpg", "format = \"jpg\""},
      {"--bit-depth 12", "image.bit_depth = 12"},
      {"--set field.w_px=0", "field.w_px = 0"},
      {"--set image.packing_fraction=0.95", "image.packing_fraction = 0.95"},
      {"--set image.densty_ppp=0.1", "densty_ppp"},
      {"--set image.seed=-3", "image.seed"},
      {"-n 100 --width 2048 --height 2048", "set synth.truth_step_px to"},
  };
  for (const auto& c : cases) {
    TempDir t;
    std::string out = t / "out";
    auto r = run_cli(std::string("synth -q ") + c.args + " -o " + out);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << c.args << ": " << r.err;
    EXPECT_FALSE(test::exists(out + "/frame_000.png")) << c.args;
  }
}

TEST(SynthCli, ConfigWithUnknownKeyIsAnError) {
  TempDir t;
  {
    std::ofstream f(t / "c.json");
    f << R"({"image": {"kind": "beads"}, "field": {"kind": "rotation", "angel_deg": 2}})";
  }
  auto r = run_cli("synth --config " + (t / "c.json") + " -q -o " + (t / "out"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("angel_deg"), std::string::npos) << r.err;
}

TEST(SynthCli, DefaultsRoundTripThroughConfig) {
  TempDir t;
  auto d = run_cli("config --defaults synth");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  core::Json j = core::Json::parse(d.out);
  EXPECT_EQ(j["field"]["x0_px"], "centre");
  j["image"]["width_px"] = 48;
  j["image"]["height_px"] = 40;
  j["field"]["kind"] = "sinusoid";
  {
    std::ofstream f(t / "c.json");
    f << j.dump(2);
  }
  auto r = run_cli("synth --config " + (t / "c.json") + " -q -o " + (t / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  core::Json tj = core::Json::parse(test::slurp(t / "out/truth.json"));
  EXPECT_EQ(tj["field"]["kind"], "sinusoid");
  EXPECT_EQ(tj["field"]["x0_px"], 23.5);
}

}  // namespace
}  // namespace shearlab::synth
