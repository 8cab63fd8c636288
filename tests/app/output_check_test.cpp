// Every output location is checked before any work (core::check_outputs at
// the top of each command): a file where a folder is expected, a folder where
// a file is expected, a read-only folder or a name too long is one line,
// exit 2, and nothing is written; a run never fails at its end for want of a
// place to put its result. Plus the smaller messages of issue 15 item 9.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>

#include "test_util.hpp"

using namespace shearlab;
using test::run_cli;
namespace fs = std::filesystem;

namespace {

std::string q(const std::string& s) { return "'" + s + "'"; }
std::string sample(const std::string& name) { return q(test::source_dir() + "/data_samples/dem/" + name); }

/// Exit 2, one line with every needle, no temporary named.
void expect_one_line(const test::RunResult& r, const std::vector<std::string>& needles,
                     const std::string& what) {
  EXPECT_EQ(r.exit_code, 2) << what << ": " << r.err;
  EXPECT_EQ(r.err.rfind("shearlab: error: ", 0), 0u) << what << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": " << r.err;
  for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << what << ": " << r.err;
  EXPECT_EQ(r.err.find(".tmp-"), std::string::npos) << what << ": " << r.err;
}

std::size_t entries(const std::string& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    (void)e;
    ++n;
  }
  return n;
}

class OutputCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(
        run_cli("synth --field uniform -n 2 --width 128 --height 128 -o " + q(t_ / "f") + " -q").exit_code,
        0);
    ASSERT_EQ(run_cli("piv " + pair() + " -o " + q(t_ / "field.csv") + " -q").exit_code, 0);
    std::ofstream(t_ / "file.txt") << "not a folder\n";
    fs::create_directories(t_ / "dir.h5");
  }
  std::string pair() const { return q(t_ / "f/frame_000.png") + " " + q(t_ / "f/frame_001.png"); }
  test::TempDir t_;
};

TEST_F(OutputCheck, AFileWhereAFolderIsExpectedIsRefusedBeforeAnyWork) {
  const std::string file = t_ / "file.txt";
  expect_one_line(run_cli("piv " + pair() + " -o " + q(t_ / "p.csv") + " --png " + q(file) + " -q"),
                  {"--png", "is a file"}, "piv --png FILE");
  EXPECT_FALSE(fs::exists(t_ / "p.csv")) << "the CSV was written before the error";
  expect_one_line(
      run_cli("strain " + q(t_ / "field.csv") + " -o " + q(t_ / "s.csv") + " --png " + q(file) + " -q"),
      {"--png", "is a file"}, "strain --png FILE");
  EXPECT_FALSE(fs::exists(t_ / "s.csv"));
  expect_one_line(run_cli("synth --field uniform -n 2 -o " + q(file) + " -q"), {"-o", "is a file"},
                  "synth -o FILE");
  expect_one_line(
      run_cli("dem sweep " + sample("quick.json") + " -o " + q(file) + " --N 1 --sigma-kpa 30 -q"),
      {"-o", "is a file"}, "dem sweep -o FILE");
  expect_one_line(run_cli("piv " + pair() + " -o " + q(file + "/p.csv") + " -q"), {"is a file"},
                  "piv -o FILE/p.csv");
  expect_one_line(run_cli("piv " + q(t_ / "f") + " -o " + q(file + "/") + " -q"), {"is a file"},
                  "piv -o FILE/");
}

TEST_F(OutputCheck, AFolderWhereAFileIsExpectedIsRefusedEvenWithForce) {
  const std::string dir = t_ / "dir.h5";
  const auto t0 = std::chrono::steady_clock::now();
  expect_one_line(run_cli("dem run " + sample("quick.json") + " -o " + q(dir) + " --force -q"),
                  {"-o", "is a folder"}, "dem run -o DIR --force");
  expect_one_line(run_cli("dem run " + sample("quick.json") + " -o " + q(t_ / "q.h5") + " --csv " +
                          q(t_ / "dir.h5") + " -q"),
                  {"--csv", "is a folder"}, "dem run --csv DIR");
  // Refused at once, not after the simulation.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
  EXPECT_FALSE(fs::exists(t_ / "q.h5.partial"));
  expect_one_line(run_cli("strain " + q(t_ / "field.csv") + " -o " + q(dir) + " --force -q"), {"is a folder"},
                  "strain -o DIR");
  expect_one_line(run_cli("piv " + pair() + " -o " + q(dir) + " --force -q"), {"is a folder"},
                  "piv pair -o DIR");
  EXPECT_TRUE(fs::is_directory(dir));
  EXPECT_EQ(entries(dir), 0u);
}

// As root, permission bits stop nothing: the folder is on a read-only mount.
TEST_F(OutputCheck, AReadOnlyFolderIsRefusedBeforeAnyWorkByEverySubcommand) {
  test::SmallDisk disk;
  if (!disk.ok()) GTEST_SKIP() << disk.why();
  fs::create_directories(disk / "ro");
  ASSERT_TRUE(disk.remount_read_only(true));
  const std::string ro = disk / "ro";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"piv " + pair() + " -o " + q(ro + "/p.csv") + " -q", "-o"},
      {"piv " + pair() + " -o " + q(t_ / "p.csv") + " --png " + q(ro + "/png") + " -q", "--png"},
      {"piv " + q(t_ / "f") + " -o " + q(ro + "/csv/") + " -q", "-o"},
      {"strain " + q(t_ / "field.csv") + " -o " + q(t_ / "s.csv") + " --png " + q(ro) + " -q", "--png"},
      {"strain " + q(t_ / "field.csv") + " -o " + q(ro + "/s.h5") + " -q", "ro/s.h5"},
      {"synth --field uniform -n 2 -o " + q(ro + "/frames") + " -q", "-o"},
      {"dem run " + sample("bounce.json") + " -o " + q(ro + "/d.h5") + " -q", "-o"},
      {"dem run " + sample("quick.json") + " -o " + q(t_ / "q.h5") + " --csv " + q(ro + "/q.csv") + " -q",
       "--csv"},
      {"dem sweep " + sample("quick.json") + " -o " + q(ro + "/sweep") + " --N 1 --sigma-kpa 30 -q", "-o"},
  };
  for (const auto& [args, option] : cases) expect_one_line(run_cli(args), {option, "read-only"}, args);
  for (const char* name : {"p.csv", "s.csv", "q.h5", "q.h5.partial", "q.h5.ckpt"})
    EXPECT_FALSE(fs::exists(t_ / name)) << name << " was written before the error";
}

// ENAMETOOLONG is a name too long, not "disk full or no permission?"; a
// name that fits but leaves no room for the temporary is refused as well.
TEST_F(OutputCheck, AFileNameTooLongForTheFileSystemIsSaidToBeTooLong) {
  for (std::size_t n : {300u, 245u}) {
    const std::string name = std::string(n - 4, 'a') + ".csv";
    expect_one_line(run_cli("piv " + pair() + " -o " + q(t_ / name) + " -q"), {"too long"},
                    std::to_string(n));
    expect_one_line(run_cli("strain " + q(t_ / "field.csv") + " -o " + q(t_ / name) + " -q"), {"too long"},
                    std::to_string(n));
  }
}

TEST(DemCli, AFolderGivenAsTheSceneIsSaidToBeAFolder) {
  test::TempDir t;
  expect_one_line(run_cli("dem run " + q(t.path()) + " -o " + q(t / "x.h5") + " -q"),
                  {"is a folder", "scene .json file"}, "dem run DIR");
  expect_one_line(run_cli("dem check " + q(t.path())), {"is a folder", "scene .json file"}, "dem check DIR");
  expect_one_line(run_cli("piv a.png b.png -o " + q(t / "x.csv") + " --config " + q(t.path())),
                  {"is a folder", "JSON config file"}, "piv --config DIR");
}

TEST(DemCli, ASceneNamedOtherThanDirectShearIsSaidToBeUnknown) {
  test::TempDir t;
  std::ofstream(t / "s.json") << R"({"scene": "direct-shear", "box": {"length_m": 0.02}})";
  const auto r = run_cli("dem check " + q(t / "s.json"));
  expect_one_line(r, {"\"scene\" = \"direct-shear\" is not known", "\"direct_shear\""}, "dem check");
  EXPECT_EQ(r.err.find("unknown configuration key"), std::string::npos) << r.err;
}

TEST(DemSweepCli, AGenericSceneIsSaidNotToBeADirectShearScene) {
  test::TempDir t;
  const auto r =
      run_cli("dem sweep " + sample("bounce.json") + " -o " + q(t / "sweep") + " --N 1 --sigma-kpa 30 -q");
  expect_one_line(r, {"not a direct shear scene", "dem run"}, "dem sweep bounce.json");
  EXPECT_EQ(r.err.find("unknown"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t / "sweep"));
}

// A resume that is refused (another configuration) opens nothing for
// writing: the file keeps its bytes and its modification time.
TEST(PivCliResume, ARefusedResumeLeavesTheFileAndItsModificationTimeAsTheyWere) {
  test::TempDir t;
  ASSERT_EQ(run_cli("synth --field uniform -n 3 --width 128 --height 128 -o " + q(t / "f") + " -q").exit_code,
            0);
  const std::string out = t / "seq.h5";
  ASSERT_EQ(run_cli("piv " + q(t / "f") + " -o " + q(out) + " --windows 32,16 -q").exit_code, 0);
  const timespec old_times[2] = {{1000000000, 0}, {1000000000, 0}};  // 2001: far from now
  ASSERT_EQ(utimensat(AT_FDCWD, out.c_str(), old_times, 0), 0);
  const std::string bytes = test::slurp(out);
  const auto r = run_cli("piv " + q(t / "f") + " -o " + q(out) + " --windows 64,32 -q");
  expect_one_line(r, {"different configuration"}, "resume with other windows");
  struct stat st {};
  ASSERT_EQ(stat(out.c_str(), &st), 0);
  EXPECT_EQ(st.st_mtim.tv_sec, 1000000000) << "the refused resume touched the file";
  EXPECT_EQ(test::slurp(out), bytes);
}

}  // namespace
