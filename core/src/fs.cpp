#include "shearlab/core/fs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <filesystem>

#include "shearlab/core/error.hpp"

namespace fs = std::filesystem;

namespace shearlab::core {

bool file_exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

bool is_directory(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

std::string file_name(const std::string& path) { return fs::path(path).filename().string(); }

std::string extension_lower(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

void guard_not_input(const std::string& output, const std::vector<std::string>& inputs,
                     const std::string& option) {
  if (output.empty()) throw ConfigError(option + " '' is empty: give the path to write to");
  for (const auto& in : inputs) {
    std::error_code ec;
    const bool same = fs::exists(output, ec) && fs::equivalent(output, in, ec) && !ec;
    if (same || fs::weakly_canonical(output, ec) == fs::weakly_canonical(in, ec))
      throw ConfigError(option + " '" + output + "' is the input '" + in +
                        "': write the result under another name (not even --force overwrites an input)");
  }
}

void ensure_dir(const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path))
    throw OutputError("cannot create folder '" + path + "': " + ec.message());
}

void guard_output(const std::string& path, bool force) {
  if (file_exists(path) && !force)
    throw OutputError("'" + path + "' exists: pass --force to overwrite it, or choose another output");
  auto parent = fs::path(path).parent_path().string();
  if (!parent.empty()) ensure_dir(parent);
}

AtomicPath::AtomicPath(std::string final_path) : final_(std::move(final_path)) {
  fs::path p(final_);
  // Keep the extension last: some writers (OpenCV) choose the format from it.
  temp_ = (p.parent_path() / (".tmp-" + std::to_string(getpid()) + "-" + p.filename().string())).string();
}

std::string published_path(const std::string& path) {
  const fs::path p(path);
  const std::string name = p.filename().string();
  if (name.rfind(".tmp-", 0) != 0) return path;
  const auto dash = name.find('-', 5);
  return dash == std::string::npos ? path : (p.parent_path() / name.substr(dash + 1)).string();
}

AtomicPath::~AtomicPath() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicPath::commit() {
  std::error_code ec;
  fs::rename(temp_, final_, ec);
  // Named for what the user asked for: the temporary is gone with the object.
  if (ec)
    throw OutputError("cannot publish '" + final_ + "' (" + write_failure_reason(ec.value()) +
                      "): nothing was published");
  committed_ = true;
}

std::string write_failure_reason(int err) {
  switch (err) {
    case ENOSPC:
    case EDQUOT:
      return "disk full";
    case EROFS:
      return "read-only file system";
    case EACCES:
    case EPERM:
      return "no permission";
    case ENAMETOOLONG:
      return "file name too long";
    case EISDIR:
      return "a folder is in the way";
    case ENOENT:
    case ENOTDIR:
      return "its folder does not exist";
    default:
      return "disk full or no permission?";
  }
}

void write_file_checked(const std::string& path, const std::string& bytes) {
  // POSIX calls rather than a stream: each write and the close report their
  // errno (a stream's close in a destructor reports nothing).
  int err = 0;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) {
    err = errno;
  } else {
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0 && err == 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        err = n < 0 ? errno : ENOSPC;
      } else {
        p += n;
        left -= static_cast<std::size_t>(n);
      }
    }
    if (::close(fd) != 0 && err == 0) err = errno;
  }
  if (err != 0)
    throw OutputError("cannot write '" + published_path(path) + "' (" + write_failure_reason(err) +
                      "): nothing was published");
}

void write_bytes_atomic(const std::string& path, const std::string& bytes) {
  AtomicPath out(path);
  write_file_checked(out.temp(), bytes);
  out.commit();
}

void write_text_atomic(const std::string& path, const std::string& text) { write_bytes_atomic(path, text); }

namespace {

// Room a file name needs beyond its own length: AtomicPath's ".tmp-<pid>-"
// prefix, or the ".partial"/".ckpt" suffix of a resumable output.
constexpr std::size_t kTempNameRoom = 24;

std::string shorten(const std::string& name) {
  return name.size() <= 40 ? name : name.substr(0, 20) + "..." + name.substr(name.size() - 12);
}

bool stat_path(const fs::path& p, struct stat& st) { return ::stat(p.c_str(), &st) == 0; }

void check_output(const PlannedOutput& o) {
  const std::string shown = o.option + " '" + o.path + "'";
  std::string trimmed = o.path;
  while (trimmed.size() > 1 && trimmed.back() == '/') trimmed.pop_back();
  if (trimmed.size() >= PATH_MAX)
    throw OutputError(shown + ": the path is too long (" + std::to_string(trimmed.size()) +
                      " characters, at most " + std::to_string(PATH_MAX - 1) + ")");
  const fs::path target(trimmed);
  struct stat st {};
  const bool exists = stat_path(target, st);
  if (exists && o.kind == OutputKind::File && S_ISDIR(st.st_mode))
    throw OutputError(shown +
                      " is a folder: give the name of the file to write (not even --force replaces a "
                      "folder)");
  if (exists && o.kind == OutputKind::Folder && !S_ISDIR(st.st_mode))
    throw OutputError(shown + " is a file: give a folder (the outputs go inside it)");

  // The folder written in: the output's own folder, or the nearest existing
  // one above it (where the missing folders will be created).
  fs::path dir = (exists && o.kind == OutputKind::Folder) ? target : target.parent_path();
  std::vector<std::string> missing;  // names to create, innermost first
  if (!(exists && o.kind == OutputKind::Folder)) missing.push_back(target.filename().string());
  if (!exists) {
    while (!dir.empty() && !stat_path(dir, st)) {
      missing.push_back(dir.filename().string());
      dir = dir.parent_path();
    }
  }
  if (dir.empty()) dir = target.is_absolute() ? fs::path("/") : fs::path(".");
  if (!stat_path(dir, st))
    throw OutputError(shown + ": cannot look at folder '" + dir.string() + "' (" +
                      write_failure_reason(errno) + ")");
  if (!S_ISDIR(st.st_mode))
    throw OutputError(shown + ": '" + dir.string() + "' is a file, so no folder can be made there");
  if (::faccessat(AT_FDCWD, dir.c_str(), W_OK | X_OK, AT_EACCESS) != 0)
    throw OutputError(shown + ": cannot write in folder '" + dir.string() + "' (" +
                      write_failure_reason(errno) + "): choose another output");
  long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  if (name_max <= 0) name_max = NAME_MAX;
  for (std::size_t k = 0; k < missing.size(); ++k) {
    // The file itself is first written under a longer temporary name.
    const std::size_t room = (k == 0 && o.kind == OutputKind::File) ? kTempNameRoom : 0;
    const std::size_t limit = static_cast<std::size_t>(name_max) - room;
    if (missing[k].size() > limit)
      throw OutputError(shown + ": the name '" + shorten(missing[k]) + "' is too long (" +
                        std::to_string(missing[k].size()) + " characters, at most " + std::to_string(limit) +
                        (room ? " here, leaving room for the temporary name written first)" : " here)"));
  }
}

}  // namespace

void check_outputs(const std::vector<PlannedOutput>& outputs) {
  for (const auto& o : outputs)
    if (!o.path.empty()) check_output(o);
}

void require_input_file(const std::string& path, const std::string& what) {
  if (is_directory(path)) throw InputError("'" + path + "' is a folder: expected " + what);
  if (!file_exists(path)) throw InputError("'" + path + "' does not exist: expected " + what);
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i0 = i, j0 = j;
      while (i0 < a.size() && a[i0] == '0') ++i0;
      while (j0 < b.size() && b[j0] == '0') ++j0;
      std::size_t i1 = i0, j1 = j0;
      while (i1 < a.size() && std::isdigit(static_cast<unsigned char>(a[i1]))) ++i1;
      while (j1 < b.size() && std::isdigit(static_cast<unsigned char>(b[j1]))) ++j1;
      if (i1 - i0 != j1 - j0) return (i1 - i0) < (j1 - j0);
      int c = a.compare(i0, i1 - i0, b, j0, j1 - j0);
      if (c != 0) return c < 0;
      i = i1;
      j = j1;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return (a.size() - i) < (b.size() - j);
  return a < b;
}

bool is_image_file(const std::string& path) {
  static const char* exts[] = {".tif", ".tiff", ".png", ".bmp", ".jpg", ".jpeg"};
  std::string e = extension_lower(path);
  return std::any_of(std::begin(exts), std::end(exts), [&](const char* x) { return e == x; });
}

std::vector<std::string> list_images(const std::string& folder) {
  if (!is_directory(folder)) throw InputError("'" + folder + "' is not a folder");
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    if (is_image_file(name)) names.push_back(name);
  }
  if (names.empty())
    throw InputError("folder '" + folder + "' holds no images (.tif, .tiff, .png, .bmp, .jpg, .jpeg)");
  std::sort(names.begin(), names.end(), natural_less);
  std::vector<std::string> paths;
  for (const auto& n : names) paths.push_back((fs::path(folder) / n).string());
  return paths;
}

}  // namespace shearlab::core
