// The fuzz corpus (tests/fuzz/corpus, fixed, made by make_corpus.py) through
// the CLI, one test per input: damaged and mutated configs (piv, strain,
// synth), DEM scenes, strain fields, images and folders of frames. Each run
// must end with exit 0 or 2 (never 3, an internal error, nor a signal), an
// error must be one line, and an error must leave no output (a sequence's
// resumable .partial aside).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <ostream>

#include "test_util.hpp"

using namespace shearlab;
namespace fs = std::filesystem;

namespace {

struct Input {
  std::string name;  ///< test name: kind and file
  std::string kind;  ///< configs/piv, configs/strain, configs/synth, scenes, fields, images, sequences
  std::string path;
};

// Test names already say which input; this keeps CTest's names short.
void PrintTo(const Input& in, std::ostream* os) {
  *os << in.kind << "/" << fs::path(in.path).filename().string();
}

std::string corpus_dir() { return test::source_dir() + "/tests/fuzz/corpus"; }

std::string identifier(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

std::vector<Input> corpus() {
  std::vector<Input> out;
  for (const char* kind :
       {"configs/piv", "configs/strain", "configs/synth", "scenes", "fields", "images", "sequences"}) {
    const fs::path dir = fs::path(corpus_dir()) / kind;
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(dir)) entries.push_back(e.path());
    std::sort(entries.begin(), entries.end());
    for (const auto& p : entries)
      out.push_back({identifier(std::string(kind) + "_" + p.filename().string()), kind, p.string()});
  }
  return out;
}

std::string q(const std::string& s) { return "'" + s + "'"; }

/// The command lines an input is given to, writing into out.
std::vector<std::string> commands(const Input& in, const std::string& out) {
  const std::string image = q(corpus_dir() + "/images/good_64x64.png");
  if (in.kind == "configs/piv")
    return {"piv " + image + " " + image + " -o " + q(out + "/p.csv") + " --config " + q(in.path) + " -q"};
  if (in.kind == "configs/strain")
    return {"strain " + q(corpus_dir() + "/fields/good.csv") + " -o " + q(out + "/s.csv") + " --config " +
            q(in.path) + " -q"};
  if (in.kind == "configs/synth") return {"synth -o " + q(out + "/f") + " --config " + q(in.path) + " -q"};
  if (in.kind == "scenes") return {"dem check " + q(in.path)};  // dem run follows when it is refused
  if (in.kind == "fields") return {"strain " + q(in.path) + " -o " + q(out + "/s.csv") + " -q"};
  if (in.kind == "images")
    return {"piv " + q(in.path) + " " + q(in.path) + " -o " + q(out + "/p.csv") + " --windows 32,16 -q"};
  return {"piv " + q(in.path) + " -o " + q(out + "/s.h5") + " --windows 32,16 -q"};
}

/// Files in dir but a sequence's ".partial", which holds the pairs finished
/// before a bad frame for a resume (docs/piv.md): the output itself is absent.
std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (!e.is_directory() && e.path().extension() != ".partial") files.push_back(e.path().string());
  return files;
}

/// Exit 0 or 2; on 2 one line and nothing written. Returns the exit code.
int check_run(const std::string& args, const std::string& out) {
  // A run that hangs is a finding too: killed after two minutes.
  const auto r = test::run_shell("timeout -s KILL 120 " + test::cli() + " " + args);
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2)
      << "exit " << r.exit_code << " (3: internal error, 128+N: signal N, 137: killed after 120 s)\n"
      << args << "\n"
      << r.err;
  if (r.exit_code != 0) {
    EXPECT_EQ(r.err.rfind("shearlab: error: ", 0), 0u) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
    for (const auto& f : files_in(out)) ADD_FAILURE() << "written on error: " << f << "\n" << args;
  }
  return r.exit_code;
}

class FuzzReplay : public ::testing::TestWithParam<Input> {};

TEST_P(FuzzReplay, EndsWithExitZeroOrAOneLineErrorAndWritesNothingOnError) {
  const Input& in = GetParam();
  test::TempDir out;
  for (const auto& args : commands(in, out.path())) {
    const int rc = check_run(args, out.path());
    // A scene the check refuses must be refused by run too, before any step
    // (a scene the check accepts is not run: it could simulate for long).
    if (in.kind == "scenes" && rc == 2)
      check_run("dem run " + q(in.path) + " -o " + q(out / "d.h5") + " -q", out.path());
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, FuzzReplay, ::testing::ValuesIn(corpus()),
                         [](const ::testing::TestParamInfo<Input>& info) { return info.param.name; });

}  // namespace
