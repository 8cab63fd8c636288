#include "shearlab/core/piv_file.hpp"

#include <gtest/gtest.h>

#include "piv_file_sample.hpp"
#include "shearlab/core/error.hpp"
#include "test_util.hpp"

using namespace shearlab::core;
using shearlab::test::header;
using shearlab::test::pair;

TEST(PivFile, WritesResumesAndReadsPairsInOrder) {
  shearlab::test::TempDir tmp;
  std::string path = tmp / "p.h5";
  {
    auto w = PivFileWriter::create(path, header());
    w.write_pair(1, pair(1));
  }
  {
    auto w = PivFileWriter::resume(path, R"({"k":1})");
    EXPECT_EQ(w.done(), (std::set<std::int64_t>{1}));
    w.write_pair(0, pair(0));
  }
  auto h = read_piv_header(path);
  EXPECT_EQ(h.frame_files.size(), 3u);
  EXPECT_DOUBLE_EQ(h.calibration.mm_per_px, 0.1);
  auto pairs = read_piv_pairs(path);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].frame_a, 0);
  EXPECT_DOUBLE_EQ(pairs[1].field.u[4], 2.25);
  EXPECT_EQ(pairs[1].field.valid[2], 0);
  EXPECT_DOUBLE_EQ(pairs[0].field.extra.at("peak_ratio")[5], 2.0);
  EXPECT_EQ(pairs[0].field.extra.count("u_mm"), 0u);
}

TEST(PivFile, ResumeWithOtherConfigurationIsRefused) {
  shearlab::test::TempDir tmp;
  std::string path = tmp / "p.h5";
  { PivFileWriter::create(path, header()); }
  EXPECT_THROW(PivFileWriter::resume(path, R"({"k":2})"), shearlab::InputError);
}

TEST(PivFile, ShearSpeedCalibrationAddsNormalisedVelocities) {
  shearlab::test::TempDir tmp;
  std::string path = tmp / "p.h5";
  PivHeader h = header();
  h.calibration.mm_per_px = 0.1;
  h.calibration.frame_interval_s = 0.5;
  h.calibration.shear_speed_mm_per_s = 0.2;
  {
    auto w = PivFileWriter::create(path, h);
    w.write_pair(0, pair(0));  // u = 1.25 px over one frame
  }
  auto f = H5File::open(path);
  auto vx = f.read_double("/pairs/000000/vx_mm_per_s");
  auto vn = f.read_double("/pairs/000000/vx_norm");
  EXPECT_DOUBLE_EQ(vx[4], 1.25 * 0.1 / 0.5);        // 0.25 mm/s
  EXPECT_DOUBLE_EQ(vn[4], 1.25 * 0.1 / 0.5 / 0.2);  // 1.25 shear speeds
  EXPECT_DOUBLE_EQ(read_piv_header(path).calibration.shear_speed_mm_per_s, 0.2);
  EXPECT_EQ(read_piv_pairs(path)[0].field.extra.count("vx_norm"), 0u);
}
