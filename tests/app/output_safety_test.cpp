// Outputs never destroy anything: a full disk (each HDF5 writer: piv,
// strain, dem run) fails with one line and exit 2, publishes nothing, leaves
// no temporary file, and an earlier output of the same name stays as it was.
// The disk is a small tmpfs mounted for the test (needs root, as in CI; the
// test is skipped where mounting is not allowed). And an output is never an
// input (even with --force, even through a link) nor an empty path.
#include <gtest/gtest.h>

#include <algorithm>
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
    if (!small_.ok()) GTEST_SKIP() << small_.why();
    // Inputs live outside the small disk.
    ASSERT_EQ(
        run_cli("synth --field uniform --set synth.field.u0_px=0.3 -n 3 -o " + q(tmp_ / "frames") + " -q")
            .exit_code,
        0);
  }
  /// Fills the disk so that about free_bytes remain (0: completely full).
  void fill_leaving(std::size_t free_bytes) { small_.fill_leaving(free_bytes); }
  /// Exit 2, one line naming the output and saying the disk may be full,
  /// and no temporary or partial file left but what resume needs.
  void expect_refused(const test::RunResult& r, const std::string& name, const std::string& folder = "") {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("shearlab: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("disk"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find(".tmp-"), std::string::npos) << "names a temporary: " << r.err;
    for (const auto& e : fs::directory_iterator(folder.empty() ? disk_ : folder))
      EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << "left behind: " << e.path();
  }
  std::string frame(int k) const { return q(tmp_ / ("frames/frame_00" + std::to_string(k) + ".png")); }

  test::TempDir tmp_;
  test::SmallDisk small_;
  const std::string disk_ = small_.path();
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

// CSV and PIVlab .mat: an earlier result of another configuration survives.
TEST_F(FullDisk, PivPairCsvAndMatFailWithOneLineAndKeepTheEarlierOutputs) {
  for (const char* name : {"p.csv", "p.mat"})
    ASSERT_EQ(run_cli("piv " + frame(0) + " " + frame(1) + " -o " + q(disk_ + "/" + name) + " -q").exit_code,
              0);
  const std::string csv = test::slurp(disk_ + "/p.csv"), mat = test::slurp(disk_ + "/p.mat");
  fill_leaving(0);
  for (const char* name : {"p.csv", "p.mat"})
    expect_refused(run_cli("piv " + frame(0) + " " + frame(1) + " -o " + q(disk_ + "/" + name) +
                           " --windows 64,32 -q --force"),
                   name);
  EXPECT_EQ(test::slurp(disk_ + "/p.csv"), csv) << "the earlier CSV changed";
  EXPECT_EQ(test::slurp(disk_ + "/p.mat"), mat) << "the earlier .mat changed";
}

// The figures are drawn in memory and written by shearlab: libpng says
// nothing of its own, and no picture is published.
TEST_F(FullDisk, PivPicturesFailWithOneLineAndNothingFromLibpng) {
  fill_leaving(0);
  const auto r = run_cli("piv " + frame(0) + " " + frame(1) + " -o " + q(tmp_ / "p.csv") + " --png " +
                         q(disk_ + "/png") + " -q");
  expect_refused(r, "frame_000_quiver.png", disk_ + "/png");
  EXPECT_EQ(r.err.find("libpng"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("Write Error"), std::string::npos) << r.err;
  for (const auto& e : fs::directory_iterator(disk_ + "/png")) ADD_FAILURE() << "published: " << e.path();
}

// One CSV per pair: the pair that did not fit is not published, the ones
// before it are complete, and the same command resumes once there is room.
TEST_F(FullDisk, PivCsvFolderFailsWithOneLineAndResumesOnceThereIsSpace) {
  const std::string args = " --windows 64,32 -q";
  ASSERT_EQ(run_cli("piv " + q(tmp_ / "frames") + " -o " + q(tmp_ / "ref/") + args).exit_code, 0);
  const std::string a = "frame_000__frame_001.csv", b = "frame_001__frame_002.csv";
  auto pages = [&](const std::string& name) { return (fs::file_size(tmp_ / ("ref/" + name)) + 4095) / 4096; };
  // Room for the manifest, the first CSV and half of the second.
  fill_leaving(4096 * (pages("shearlab_piv.json") + pages(a) + pages(b) / 2));
  const std::string out = disk_ + "/csv/";
  const std::string cmd = "piv " + q(tmp_ / "frames") + " -o " + q(out) + args;
  expect_refused(run_cli(cmd), b, out);
  EXPECT_EQ(test::slurp(out + a), test::slurp(tmp_ / ("ref/" + a)));
  EXPECT_FALSE(fs::exists(out + b));
  small_.free_space();
  const auto r = run_cli(cmd);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::slurp(out + b), test::slurp(tmp_ / ("ref/" + b)));
}

TEST_F(FullDisk, StrainCsvFailsWithOneLineAndKeepsTheEarlierOutput) {
  const std::string field = tmp_ / "field.csv", out = disk_ + "/s.csv";
  ASSERT_EQ(run_cli("piv " + frame(0) + " " + frame(1) + " -o " + q(field) + " --windows 64,32 -q").exit_code,
            0);
  ASSERT_EQ(run_cli("strain " + q(field) + " -o " + q(out) + " -q").exit_code, 0);
  const std::string before = test::slurp(out);
  fill_leaving(0);
  expect_refused(run_cli("strain " + q(field) + " -o " + q(out) +
                         " --set strain.gradient.method=central_difference -q --force"),
                 "s.csv");
  EXPECT_EQ(test::slurp(out), before) << "the earlier output changed";
}

// Frames, truth.h5 and truth.json are published together at the end: a
// full disk on the second frame leaves the earlier sequence as it was.
TEST_F(FullDisk, SynthFailsWithOneLineAndKeepsTheEarlierSequence) {
  const std::string out = disk_ + "/f", args = " --field uniform -n 3 --width 128 --height 128 -q";
  ASSERT_EQ(run_cli("synth -o " + q(out) + args).exit_code, 0);
  std::vector<std::pair<std::string, std::string>> before;
  for (const auto& e : fs::directory_iterator(out)) before.emplace_back(e.path(), test::slurp(e.path()));
  fill_leaving(fs::file_size(out + "/frame_000.png") * 3 / 2);
  const auto r = run_cli("synth -o " + q(out) + args + " --seed 7 --force");
  expect_refused(r, "frame_00", out);
  EXPECT_EQ(r.err.find("libpng"), std::string::npos) << r.err;
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, before.size());
  for (const auto& [path, bytes] : before) EXPECT_EQ(test::slurp(path), bytes) << path << " changed";
}

// The same without root: writes under the output folder fail as on a full
// disk through a preloaded write(2) (tests/fault/fail_writes.c), so these
// run everywhere. Each CLI writer that goes through write(2): CSV, JSON,
// HDF5, XDMF, figures, synth's frames.
class InjectedFullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(out_);
    ASSERT_EQ(run_cli("synth --field uniform --set synth.field.u0_px=0.3 -n 2 --width 128 --height 128 -o " +
                      q(tmp_ / "frames") + " -q")
                  .exit_code,
              0);
  }
  /// The command with every write under out_ failing after `after` bytes.
  test::RunResult run_full(const std::string& args, std::size_t after = 0) {
    // A preloaded library before an ASan runtime is fine here.
    return test::run_shell("SHEARLAB_FAIL_WRITES_UNDER=" + q(fs::canonical(out_).string()) +
                           " SHEARLAB_FAIL_WRITES_AFTER=" + std::to_string(after) +
                           " LD_PRELOAD=" + q(SHEARLAB_FAIL_WRITES_LIB) +
                           " ASAN_OPTIONS=\"$ASAN_OPTIONS:verify_asan_link_order=0\" " + test::cli() + " " +
                           args);
  }
  std::string pair() const {
    return q(tmp_ / "frames/frame_000.png") + " " + q(tmp_ / "frames/frame_001.png");
  }
  test::TempDir tmp_;
  const std::string out_ = tmp_ / "out";
};

TEST_F(InjectedFullDisk, EveryWriterFailsWithOneLineAndKeepsTheEarlierOutput) {
  ASSERT_EQ(run_cli("piv " + pair() + " -o " + q(tmp_ / "field.csv") + " -q").exit_code, 0);
  const std::string o = out_ + "/";
  struct Case {
    std::string args, name;  ///< command (run once normally, then on the full disk), what the error names
    std::vector<std::string> kept;  ///< earlier outputs that must stay as they were
  };
  const std::vector<Case> cases = {
      {"piv " + pair() + " -o " + q(o + "p.csv"), "p.csv", {"p.csv"}},
      {"piv " + pair() + " -o " + q(o + "p.h5"), "p.h5", {"p.h5", "p.xdmf"}},
      {"piv " + q(tmp_ / "frames") + " -o " + q(o + "csv/"), "shearlab_piv.json", {"csv/shearlab_piv.json"}},
      {"strain " + q(tmp_ / "field.csv") + " -o " + q(o + "s.csv"), "s.csv", {"s.csv"}},
      {"strain " + q(tmp_ / "field.csv") + " -o " + q(o + "s.h5"), "s.h5", {"s.h5", "s.xdmf"}},
      {"piv " + pair() + " -o " + q(tmp_ / "other.csv") + " --png " + q(o + "png"),
       "frame_000_quiver.png",
       {"png/frame_000_quiver.png", "png/frame_000_quiver.svg"}},
      {"synth --field uniform -n 2 --width 64 --height 64 -o " + q(o + "f"),
       "frame_000.png",
       {"f/frame_000.png", "f/truth.json"}},
  };
  for (const auto& c : cases) {
    ASSERT_EQ(run_cli(c.args + " -q").exit_code, 0) << c.args;
    std::vector<std::string> before;
    for (const auto& k : c.kept) before.push_back(test::slurp(o + k));
    const auto r = run_full(c.args + " -q --force");
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.name), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find("disk full"), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(r.err.find(".tmp-"), std::string::npos) << c.args << "\n" << r.err;
    for (std::size_t k = 0; k < c.kept.size(); ++k)
      EXPECT_EQ(test::slurp(o + c.kept[k]), before[k]) << c.kept[k] << " changed: " << c.args;
    for (const auto& e : fs::recursive_directory_iterator(out_))
      EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << "left behind: " << e.path();
  }
}

// HDF5 failing late (after its first writes) is one line as well, and
// publishes nothing.
TEST_F(InjectedFullDisk, Hdf5FailingAfterItsFirstWritesPublishesNothing) {
  ASSERT_EQ(run_cli("piv " + pair() + " -o " + q(tmp_ / "ref.h5") + " -q").exit_code, 0);
  const std::size_t size = fs::file_size(tmp_ / "ref.h5");
  for (std::size_t after : {size / 10, size / 2, size * 9 / 10}) {
    const auto r = run_full("piv " + pair() + " -o " + q(out_ + "/p.h5") + " -q --force", after);
    EXPECT_EQ(r.exit_code, 2) << after << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << after << "\n" << r.err;
    EXPECT_FALSE(fs::exists(out_ + "/p.h5")) << after;
    EXPECT_FALSE(fs::exists(out_ + "/p.xdmf")) << after;
  }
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
