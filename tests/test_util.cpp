#include "test_util.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace shearlab::test {

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "shearlab-test-XXXXXX").string();
  char* p = mkdtemp(tmpl.data());
  path_ = p ? p : "";
}

TempDir::~TempDir() {
  std::error_code ec;
  if (!path_.empty()) std::filesystem::remove_all(path_, ec);
}

bool exists(const std::string& path) { return std::filesystem::exists(path); }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

RunResult run_cli(const std::string& args) { return run_shell(cli() + " " + args); }

std::string h5py_unavailable() {
  if (!exists(system_python())) return system_python() + " is absent (Debian package python3)";
  const RunResult r = run_shell(system_python() + " -c 'import h5py'");
  if (r.exit_code != 0)
    return "h5py is not installed for " + system_python() + " (Debian package python3-h5py)";
  return "";
}

RunResult check_xdmf(const std::vector<std::string>& files) {
  std::string cmd = system_python() + " '" + source_dir() + "/tests/xdmf_check.py'";
  for (const auto& f : files) cmd += " '" + f + "'";
  return run_shell(cmd);
}

RunResult run_shell(const std::string& command) {
  TempDir tmp;
  std::string out = tmp / "out.txt", err = tmp / "err.txt";
  std::string cmd = command + " >" + out + " 2>" + err + " </dev/null";
  int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace shearlab::test
