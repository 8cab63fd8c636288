#include "test_util.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

std::string shared_results(const std::string& name, const std::function<void(const std::string&)>& make) {
  // Keyed by this test program and by the CLI it runs: a fixture made by
  // an older shearlab (the test program unchanged) must not be reused.
  struct stat st {
  }, cl{};
  stat("/proc/self/exe", &st);
  stat(cli().c_str(), &cl);
  const std::string dir =
      (std::filesystem::temp_directory_path() /
       ("shearlab_" + name + "_" + std::to_string(st.st_size) + "_" + std::to_string(st.st_mtime) + "_" +
        std::to_string(cl.st_size) + "_" + std::to_string(cl.st_mtime)))
          .string();
  std::filesystem::create_directories(dir);
  const int lock = open((dir + "/lock").c_str(), O_CREAT | O_RDWR, 0644);
  flock(lock, LOCK_EX);
  std::string error;
  if (!exists(dir + "/done")) {
    try {
      make(dir);
      std::ofstream(dir + "/done") << "ok\n";
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  flock(lock, LOCK_UN);
  close(lock);
  if (!error.empty()) throw std::runtime_error(error);
  return dir;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

SmallDisk::SmallDisk(const std::string& size) : path_(dir_ / "disk"), size_(size) {
  std::filesystem::create_directories(path_);
  if (mount("tmpfs", path_.c_str(), "tmpfs", 0, ("size=" + size_).c_str()) != 0)
    why_ = std::string("cannot mount a tmpfs here (needs root): ") + std::strerror(errno);
  else
    mounted_ = true;
}

SmallDisk::~SmallDisk() {
  if (mounted_) umount2(path_.c_str(), MNT_DETACH);
}

void SmallDisk::fill_leaving(std::size_t free_bytes) {
  std::FILE* f = std::fopen((path_ + "/fill").c_str(), "ab");
  if (!f) return;
  struct statvfs st {};
  if (free_bytes > 0 && statvfs(path_.c_str(), &st) == 0) {
    const std::size_t avail = st.f_bavail * st.f_frsize;
    if (avail > free_bytes) {
      const std::vector<char> zeros(avail - free_bytes, 0);
      std::fwrite(zeros.data(), 1, zeros.size(), f);
    }
  } else {
    // Until the disk refuses (then not even one more page fits).
    const std::vector<char> page(4096, 0);
    while (std::fwrite(page.data(), 1, page.size(), f) == page.size() && std::fflush(f) == 0) {
    }
  }
  std::fclose(f);
}

void SmallDisk::free_space() { std::remove((path_ + "/fill").c_str()); }

bool SmallDisk::remount_read_only(bool read_only) {
  const unsigned long flags = MS_REMOUNT | (read_only ? MS_RDONLY : 0);
  return mount("tmpfs", path_.c_str(), "tmpfs", flags, ("size=" + size_).c_str()) == 0;
}

std::vector<std::string> SmallDisk::temporaries() const {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(path_))
    if (e.path().filename().string().rfind(".tmp-", 0) == 0) out.push_back(e.path().string());
  return out;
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
