// Helpers shared by the tests: paths to the source tree, the bundled test
// data (tests/data, see its PROVENANCE.md) and the built CLI, temporary folders, and running the CLI
// capturing its output.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace shearlab::test {

inline std::string source_dir() { return SHEARLAB_SOURCE_DIR; }
/// tests/data in the source tree: real images copied with their licences.
inline std::string data_dir() { return std::string(SHEARLAB_SOURCE_DIR) + "/tests/data"; }
inline std::string cli() { return SHEARLAB_CLI; }

/// A fresh empty folder under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct RunResult {
  int exit_code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// A folder of results shared by the tests of one test binary (CTest runs
/// each test in its own process): named after name and the binary's
/// identity (size, mtime), filled by make(folder) once, under a file lock,
/// by the first process that gets there; the others wait and reuse it.
/// make's failure (an exception) is rethrown as its message in every process
/// that finds the folder unfinished.
std::string shared_results(const std::string& name, const std::function<void(const std::string&)>& make);

/// Runs `shearlab <args>` through the shell; args are passed verbatim.
RunResult run_cli(const std::string& args);

/// Runs a shell command line, capturing stdout and stderr.
RunResult run_shell(const std::string& command);

/// The Python that has h5py on Debian (python3-h5py): always /usr/bin/python3,
/// never a python3 earlier on PATH.
inline std::string system_python() { return "/usr/bin/python3"; }
/// "" when system_python() exists and imports h5py, else why not (the reason
/// a test gives GTEST_SKIP).
std::string h5py_unavailable();
/// Runs tests/xdmf_check.py on the given .xdmf/.xmf files (quoted here).
RunResult check_xdmf(const std::vector<std::string>& files);

/// A small tmpfs mounted on a fresh folder, for full-disk and read-only
/// tests. Mounting needs root (CI runs as root): where it is not allowed,
/// ok() is false and why() says why, for GTEST_SKIP.
class SmallDisk {
 public:
  explicit SmallDisk(const std::string& size = "1m");
  ~SmallDisk();
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;
  bool ok() const { return mounted_; }
  const std::string& why() const { return why_; }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }
  /// Fills the disk so that about free_bytes remain (0: completely full).
  void fill_leaving(std::size_t free_bytes);
  /// Removes what fill_leaving() wrote.
  void free_space();
  /// Remounts the disk read-only (true) or read-write (false).
  bool remount_read_only(bool read_only);
  /// Files directly on the disk whose name starts with ".tmp-" (what a
  /// failed atomic write would leave).
  std::vector<std::string> temporaries() const;

 private:
  TempDir dir_;
  std::string path_, size_, why_;
  bool mounted_ = false;
};

/// True if the file exists.
bool exists(const std::string& path);

/// Reads a whole file (empty string if missing).
std::string slurp(const std::string& path);

}  // namespace shearlab::test
