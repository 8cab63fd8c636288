// Outputs never destroy anything: a full disk (each HDF5 writer: piv,
// strain, dem run) fails with one line and exit 2, publishes nothing, leaves
// no temporary file, and an earlier output of the same name stays as it was.
// The disk is a small tmpfs mounted for the test (needs root, as in CI; the
// test is skipped where mounting is not allowed). And an output is never an
// input (even with --force, even through a link) nor an empty path.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "test_util.hpp"

using namespace shearlab;
using test::run_cli;
namespace fs = std::filesystem;

namespace {

std::string q(const std::string& s) { return "'" + s + "'"; }

class FullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    disk_ = tmp_ / "disk";
    fs::create_directories(disk_);
    if (mount("tmpfs", disk_.c_str(), "tmpfs", 0, "size=1m") != 0)
      GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << std::strerror(errno);
    mounted_ = true;
    // Inputs live outside the small disk.
    ASSERT_EQ(
        run_cli("synth --field uniform --set synth.field.u0_px=0.3 -n 3 -o " + q(tmp_ / "frames") + " -q")
            .exit_code,
        0);
  }
  void TearDown() override {
    if (mounted_) umount2(disk_.c_str(), MNT_DETACH);
  }
  /// Fills the disk so that about free_bytes remain.
  void fill_leaving(std::size_t free_bytes) {
    struct statvfs st {};
    ASSERT_EQ(statvfs(disk_.c_str(), &st), 0);
    const std::size_t avail = st.f_bavail * st.f_frsize;
    std::ofstream f(disk_ + "/fill", std::ios::binary);
    if (avail > free_bytes) {
      const std::vector<char> zeros(avail - free_bytes, 0);
      f.write(zeros.data(), static_cast<std::streamsize>(zeros.size()));
    }
  }
  /// Exit 2, one line naming the output and saying the disk may be full,
  /// and no temporary or partial file left but what resume needs.
  void expect_refused(const test::RunResult& r, const std::string& name) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("shearlab: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("disk"), std::string::npos) << r.err;
    for (const auto& e : fs::directory_iterator(disk_))
      EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << "left behind: " << e.path();
  }
  std::string frame(int k) const { return q(tmp_ / ("frames/frame_00" + std::to_string(k) + ".png")); }

  test::TempDir tmp_;
  std::string disk_;
  bool mounted_ = false;
};

TEST_F(FullDisk, PivPairFailsWithOneLineAndKeepsTheEarlierOutput) {
  const std::string out = disk_ + "/p.h5";
  ASSERT_EQ(run_cli("piv " + frame(0) + " " + frame(1) + " -o " + q(out) + " -q").exit_code, 0);
  const std::string before = test::slurp(out);
  fill_leaving(16 * 1024);
  expect_refused(run_cli("piv " + frame(0) + " " + frame(1) + " -o " + q(out) + " -q --force"), "p.h5");
  EXPECT_EQ(test::slurp(out), before) << "the earlier output changed";
}

TEST_F(FullDisk, PivSequenceAndStrainFailWithOneLineAndPublishNothing) {
  const std::string piv_out = tmp_ / "seq.h5";
  ASSERT_EQ(run_cli("piv " + q(tmp_ / "frames") + " -o " + q(piv_out) + " -q").exit_code, 0);
  fill_leaving(16 * 1024);
  const auto seq = run_cli("piv " + q(tmp_ / "frames") + " -o " + q(disk_ + "/seq.h5") + " -q");
  EXPECT_EQ(seq.exit_code, 2) << seq.err;
  EXPECT_FALSE(fs::exists(disk_ + "/seq.h5"));
  expect_refused(run_cli("strain " + q(piv_out) + " -o " + q(disk_ + "/s.h5") + " -q"), "s.h5");
  EXPECT_FALSE(fs::exists(disk_ + "/s.h5"));
}

TEST_F(FullDisk, DemRunFailsWithOneLineAndPublishesNothing) {
  fill_leaving(16 * 1024);
  const auto r = run_cli("dem run " + q(test::source_dir() + "/data_samples/dem/bounce.json") + " -o " +
                         q(disk_ + "/d.h5") + " -q");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("disk"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(disk_ + "/d.h5"));
}

}  // namespace

namespace {

/// Exit 2 with one line containing needle.
void expect_one_line(const test::RunResult& r, const std::string& needle, const std::string& what) {
  EXPECT_EQ(r.exit_code, 2) << what << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": " << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": " << r.err;
}

// Even --force must not write over an input, under its own name or a link.
TEST(OutputGuard, AnOutputThatIsAnInputIsRefusedByEverySubcommandEvenWithForce) {
  test::TempDir t;
  ASSERT_EQ(run_cli("synth --field uniform -n 2 -o " + q(t / "f") + " -q").exit_code, 0);
  const std::string a = t / "f/frame_000.png", b = t / "f/frame_001.png";
  const std::string a_bytes = test::slurp(a);
  fs::create_symlink(a, t / "link.png");
  expect_one_line(run_cli("piv " + q(a) + " " + q(b) + " -o " + q(a) + " --force -q"), "is the input",
                  "piv -o A");
  expect_one_line(run_cli("piv " + q(a) + " " + q(b) + " -o " + q(t / "link.png") + " --force -q"),
                  "is the input", "piv -o link to A");
  EXPECT_EQ(test::slurp(a), a_bytes);
  ASSERT_EQ(run_cli("piv " + q(a) + " " + q(b) + " -o " + q(t / "field.csv") + " -q").exit_code, 0);
  const std::string csv = test::slurp(t / "field.csv");
  expect_one_line(run_cli("strain " + q(t / "field.csv") + " -o " + q(t / "field.csv") + " --force -q"),
                  "is the input", "strain -o input");
  EXPECT_EQ(test::slurp(t / "field.csv"), csv);
  const std::string scene = t / "bounce.json";
  fs::copy_file(test::source_dir() + "/data_samples/dem/bounce.json", scene);
  const std::string scene_bytes = test::slurp(scene);
  expect_one_line(run_cli("dem run " + q(scene) + " -o " + q(scene) + " --force -q"), "is the input",
                  "dem run -o scene");
  EXPECT_EQ(test::slurp(scene), scene_bytes);
  expect_one_line(run_cli("dem run " + q(scene) + " -o " + q(t / "run.json") + " -q"), "name it .h5",
                  "dem run -o .json");
}

TEST(OutputGuard, AnEmptyOutputPathIsRefused) {
  expect_one_line(run_cli("synth --field uniform -n 2 -o '' -q"), "is empty", "synth -o ''");
  expect_one_line(run_cli("dem run " + q(test::source_dir() + "/data_samples/dem/bounce.json") + " -o '' -q"),
                  "is empty", "dem run -o ''");
}

}  // namespace
