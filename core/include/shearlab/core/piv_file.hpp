// The PIV file (schema "shearlab.piv", docs/hdf5_schema.md): one displacement
// field per image pair on one shared grid, written pair by pair so a long
// batch can be resumed, and read back as core::VectorField values by any
// module (strain reads PIV files without depending on piv).
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/core/fields.hpp"
#include "shearlab/core/hdf5.hpp"

namespace shearlab::core {

inline constexpr const char* kPivSchema = "shearlab.piv";
inline constexpr int kPivSchemaVersion = 1;

/// Optional physical calibration; 0 means "not given".
struct Calibration {
  double mm_per_px = 0.0;         ///< image scale, mm per pixel
  double frame_interval_s = 0.0;  ///< time between consecutive frames, s
  /// Speed of the moving half of the shear box, mm/s: velocities are also
  /// written normalised by it (the paper's normalised velocity profiles).
  /// Needs mm_per_px and frame_interval_s.
  double shear_speed_mm_per_s = 0.0;
  bool has_length() const { return mm_per_px > 0.0; }
  bool has_time() const { return frame_interval_s > 0.0; }
  bool has_shear_speed() const { return shear_speed_mm_per_s > 0.0 && has_length() && has_time(); }
};

/// Its keys and ranges (core/fields.hpp): what `shearlab piv` accepts for
/// --mm-per-px, --frame-interval-s and --shear-speed-mm-per-s and what a PIV
/// file may hold (read_piv_header refuses anything else).
const Fields<Calibration>& calibration_fields();

/// One analysed pair. field positions are window centres in frame A (px),
/// u, v the displacement from A to B (px); extra channels as PIV wrote them.
struct PivPair {
  std::int64_t frame_a = 0;  ///< index of frame A in /frames/files
  std::int64_t frame_b = 1;
  std::string file_a, file_b;  ///< file names (no folder)
  VectorField field;
};

/// Header of a PIV file: everything but the pairs.
struct PivHeader {
  std::vector<double> x_px, y_px;        ///< grid shared by all pairs
  std::vector<std::string> frame_files;  ///< all frames of the sequence, natural order
  int image_width_px = 0, image_height_px = 0;
  Calibration calibration;
  std::string config_json;  ///< the configuration that produced the file
};

/// Writes a PIV file pair by pair. The file is flushed after every pair so a
/// killed run loses at most the pair in progress.
class PivFileWriter {
 public:
  /// Creates a new file (truncating) with the header.
  static PivFileWriter create(const std::string& path, const PivHeader& header);
  /// Opens an existing file to add pairs; throws InputError if it is not a
  /// PIV file or its config_json differs from expected_config_json (the
  /// message tells to pass --force to start over).
  static PivFileWriter resume(const std::string& path, const std::string& expected_config_json);

  /// The checks of resume(), on the file opened read-only: a refusal leaves
  /// the file untouched (opening for writing would change its mtime).
  static void check_resumable(const std::string& path, const std::string& expected_config_json);

  /// Pair indices already stored (group names under /pairs).
  const std::set<std::int64_t>& done() const { return done_; }
  /// Stores pair number `index` (its position in the list of pairs).
  void write_pair(std::int64_t index, const PivPair& pair);
  void close() { file_.close(); }
  const std::string& path() const { return file_.path(); }

 private:
  explicit PivFileWriter(H5File file);
  H5File file_;
  Calibration calibration_;
  std::set<std::int64_t> done_;
};

/// Reads the header only. Throws InputError if its calibration is not one
/// calibration_fields() allows (a NaN or infinite scale, say).
PivHeader read_piv_header(const std::string& path);
/// Reads every pair in index order. Fields carry length_unit "px" and
/// time_unit "pair" (u, v are displacements over one pair).
std::vector<PivPair> read_piv_pairs(const std::string& path);

/// Group name of pair `index` ("/pairs/000042").
std::string piv_pair_group(std::int64_t index);

}  // namespace shearlab::core
