// Files and folders: atomic outputs, the --force rule, image folders in
// natural order.
#pragma once

#include <string>
#include <vector>

namespace shearlab::core {

/// Throws OutputError "'<path>' exists: pass --force to overwrite it" when
/// path exists and force is false. Creates the parent folder if missing.
void guard_output(const std::string& path, bool force);

/// Throws ConfigError before any work when an output would overwrite one of
/// the inputs (the same file, also through another name or a link), or is
/// empty: even --force must not destroy an input. option names the flag in
/// the message ("-o", "--csv").
void guard_not_input(const std::string& output, const std::vector<std::string>& inputs,
                     const std::string& option = "-o");

/// Creates a folder and its parents; throws OutputError on failure.
void ensure_dir(const std::string& path);

/// An output written under a temporary name beside its final path and renamed
/// into place by commit(), so a reader never sees a half-written file and a
/// killed run leaves the previous result intact. The temporary is removed if
/// commit() was not called.
class AtomicPath {
 public:
  explicit AtomicPath(std::string final_path);
  ~AtomicPath();
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;
  const std::string& temp() const { return temp_; }
  const std::string& final_path() const { return final_; }
  void commit();

 private:
  std::string final_, temp_;
  bool committed_ = false;
};

/// The path an atomic output is published under: AtomicPath's temporary
/// ("dir/.tmp-<pid>-name") gives "dir/name", any other path itself. For
/// messages, which should name what the user asked for.
std::string published_path(const std::string& path);

/// Writes bytes to a new file at path (usually an AtomicPath's temp()), every
/// write and the close checked; throws OutputError "cannot write '<published
/// path>' (<reason>): nothing was published" (write_failure_reason).
void write_file_checked(const std::string& path, const std::string& bytes);

/// Writes bytes to path atomically: every write and the close of the
/// temporary are checked, so a full disk is an OutputError "cannot write
/// '<path>' (<reason>): nothing was published" (write_failure_reason), the
/// temporary is removed and whatever path held before is untouched.
void write_bytes_atomic(const std::string& path, const std::string& bytes);

/// Writes text to path atomically (write_bytes_atomic).
void write_text_atomic(const std::string& path, const std::string& text);

/// Why a write failed, for a message, from an errno value: "disk full",
/// "read-only file system", "no permission", "file name too long", else
/// "disk full or no permission?".
std::string write_failure_reason(int err);

/// What an output path must be.
enum class OutputKind { File, Folder };

/// One output of a command, as check_outputs() checks it.
struct PlannedOutput {
  std::string path;  ///< "" = not requested (skipped)
  OutputKind kind = OutputKind::File;
  std::string option = "-o";  ///< the flag that named it, for the message
};

/// Checks, before any work, that every output can be written where it is
/// meant to go, so a run never fails after its work is done: a file is not an
/// existing folder and a folder not an existing file; the nearest existing
/// folder on the path is a folder that this process may write (a read-only
/// mount, missing permission, an immutable folder); no name is too long for
/// the file system (with room for the temporary name written first). Throws
/// OutputError, one line naming the option and the path. Creates and touches
/// nothing.
void check_outputs(const std::vector<PlannedOutput>& outputs);

/// Throws InputError unless path is an existing file (not a folder): what
/// names what was expected, e.g. "a scene .json file".
void require_input_file(const std::string& path, const std::string& what);

/// "frame2" < "frame10": digit runs compare by value.
bool natural_less(const std::string& a, const std::string& b);

/// True for the image extensions shearlab reads (tif, tiff, png, bmp, jpg,
/// jpeg, case-insensitive).
bool is_image_file(const std::string& path);

/// Image files directly inside a folder, in natural order. Throws InputError
/// if the folder is missing or holds no images.
std::vector<std::string> list_images(const std::string& folder);

bool file_exists(const std::string& path);
bool is_directory(const std::string& path);
std::string file_name(const std::string& path);        ///< last path component
std::string extension_lower(const std::string& path);  ///< ".png"

}  // namespace shearlab::core
