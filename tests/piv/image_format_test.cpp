// Pixel formats: float images in [0, 1] are read on the 8-bit scale (so the
// grey-level thresholds keep their meaning) and other floats are refused;
// the frames of one sequence (or one pair) share one bit depth and type, else
// a one-line error names the first frame that differs.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/piv/piv.hpp"
#include "test_util.hpp"

using namespace shearlab;
using test::run_cli;

namespace {

std::string q(const std::string& s) { return "'" + s + "'"; }

/// An 8-bit frame rewritten as another type, scaled by `scale`.
void convert(const std::string& from, const std::string& to, int type, double scale) {
  const cv::Mat m = cv::imread(from, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(m.empty()) << from;
  cv::Mat out;
  m.convertTo(out, type, scale);
  ASSERT_TRUE(cv::imwrite(to, out)) << to;
}

void expect_one_line(const test::RunResult& r, const std::vector<std::string>& needles,
                     const std::string& what) {
  EXPECT_EQ(r.exit_code, 2) << what << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": " << r.err;
  for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << what << ": " << r.err;
}

}  // namespace

TEST(PivImages, FloatImagesInZeroToOneAreReadOnTheEightBitScale) {
  test::TempDir t;
  cv::Mat f(3, 4, CV_32F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) f.at<float>(r, c) = static_cast<float>(r * 4 + c) / 11.0f;
  ASSERT_TRUE(cv::imwrite(t / "f.tif", f));
  std::string format;
  const auto im = piv::load_image(t / "f.tif", &format);
  EXPECT_EQ(format, "32-bit float grey");
  EXPECT_FLOAT_EQ(im.at(0, 0), 0.0f);
  EXPECT_NEAR(im.at(2, 3), 255.0f, 1e-3);
  EXPECT_NEAR(im.at(1, 1), 255.0f * 5 / 11, 1e-3);
}

TEST(PivImages, FloatImagesOutsideZeroToOneAreRefusedWithTheirRange) {
  test::TempDir t;
  cv::Mat f(3, 4, CV_32F, cv::Scalar(0.5));
  f.at<float>(1, 2) = 3.0f;
  ASSERT_TRUE(cv::imwrite(t / "big.tif", f));
  try {
    piv::load_image(t / "big.tif");
    ADD_FAILURE() << "a float image with values up to 3 was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("32-bit float"), std::string::npos) << m;
    EXPECT_NE(m.find("[0.5, 3]"), std::string::npos) << m;
    EXPECT_NE(m.find("[0, 1]"), std::string::npos) << m;
  }
}

// Issue 15: a float TIFF pair in [0, 1] gave 0 valid vectors with exit 0.
TEST(PivCliImages, AFloatTiffPairInZeroToOneGivesTheFieldOfItsEightBitTwin) {
  test::TempDir t;
  ASSERT_EQ(
      run_cli("synth --field uniform --set synth.field.u0_px=1.5 -n 2 -o " + q(t / "f") + " -q").exit_code,
      0);
  convert(t / "f/frame_000.png", t / "a.tif", CV_32F, 1.0 / 255.0);
  convert(t / "f/frame_001.png", t / "b.tif", CV_32F, 1.0 / 255.0);
  const auto r =
      run_cli("piv " + q(t / "a.tif") + " " + q(t / "b.tif") + " -o " + q(t / "float.csv") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(run_cli("piv " + q(t / "f/frame_000.png") + " " + q(t / "f/frame_001.png") + " -o " +
                    q(t / "u8.csv") + " -q")
                .exit_code,
            0);
  const auto fl = core::read_field_csv(t / "float.csv"), u8 = core::read_field_csv(t / "u8.csv");
  EXPECT_EQ(fl.count_valid(), u8.count_valid());
  EXPECT_GT(fl.count_valid(), fl.size() / 2);
}

TEST(PivCliImages, MixedBitDepthsInASequenceNameTheFirstFrameThatDiffers) {
  test::TempDir t;
  ASSERT_EQ(run_cli("synth --field uniform -n 5 --width 128 --height 128 -o " + q(t / "f") + " -q").exit_code,
            0);
  // Frames 2 and 4 become 16-bit (same picture, x 257).
  for (const char* k : {"2", "4"}) {
    const std::string p = t / (std::string("f/frame_00") + k + ".png");
    convert(p, p, CV_16U, 257.0);
  }
  for (const char* threads : {"1", "2"}) {
    const auto r = run_cli("piv " + q(t / "f") + " -o " + q(t / (std::string("seq") + threads + ".h5")) +
                           " --windows 32,16 --threads " + threads + " -q");
    expect_one_line(r, {"frame_002.png", "16-bit grey", "8-bit grey", "frame_000.png"},
                    std::string("--threads ") + threads);
    EXPECT_FALSE(test::exists(t / (std::string("seq") + threads + ".h5")));
  }
  expect_one_line(run_cli("piv " + q(t / "f/frame_001.png") + " " + q(t / "f/frame_002.png") + " -o " +
                          q(t / "pair.csv") + " -q"),
                  {"frame_002.png", "16-bit grey"}, "a mixed pair");
  EXPECT_FALSE(test::exists(t / "pair.csv"));
}
