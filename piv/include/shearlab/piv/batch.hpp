// Running the engine over files: one pair -> CSV or HDF5, a sequence of
// frames -> one HDF5 file (schema shearlab.piv, docs/hdf5_schema.md), with
// resume, --force, progress, pictures and OpenMP across pairs.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "shearlab/core/piv_file.hpp"
#include "shearlab/piv/piv.hpp"

namespace shearlab::piv {

/// Frames of a folder and the pairs to analyse.
struct SequencePlan {
  std::vector<std::string> frame_paths;    ///< all image files of the folder, natural order
  std::vector<std::pair<int, int>> pairs;  ///< (frame a, frame b) indices, in order
};

/// Pairs (i, i + stride) for first <= i, i + stride <= last (frame indices,
/// 0-based, inclusive; last < 0 = the last frame). Throws InputError for a
/// missing or empty folder, a folder of one image, or a range without pairs;
/// ConfigError for stride < 1.
SequencePlan plan_sequence(const std::string& folder, int stride, int first, int last);

struct BatchOptions {
  /// .csv, .h5 or .mat for a pair; .h5, .mat or a folder (one CSV per pair)
  /// for a sequence.
  std::string output;
  bool force = false;   ///< overwrite / start over
  std::string png_dir;  ///< "" = no pictures
  core::Calibration calibration;
  std::string config_json;  ///< stored in the file; resume requires the same
  bool progress = true;     ///< progress line on stderr
};

struct BatchSummary {
  int pairs_total = 0;
  int pairs_skipped = 0;  ///< already in the file (resumed)
  int pairs_computed = 0;
  std::size_t vectors = 0, valid = 0, replaced = 0;
  /// First-pass vectors longer than a quarter of the first window (the
  /// one-quarter rule), summed over the pairs; first_window_px the largest
  /// first window of any pair (auto_first_window may grow it per pair).
  std::size_t beyond_quarter = 0;
  int first_window_px = 0;
  /// The largest displacement auto_first_window's probe found in any pair (px).
  double probe_max_displacement_px = 0.0;
  /// mask.auto_static: pixels it excludes from every pair, their share of
  /// the image, and the frames it sampled (0 when off or nothing was
  /// computed).
  std::size_t static_masked_px = 0;
  double static_masked_share = 0.0;
  int static_frames = 0;
  double seconds = 0.0;
  bool resumed = false;
};

/// One pair to opt.output (.csv, .h5 or .hdf5 with its XDMF sidecar, or a
/// PIVlab .mat file). Everything is checked
/// (files, sizes, options, output) before anything is written; the output
/// appears atomically. Throws InputError / ConfigError / OutputError.
BatchSummary run_pair(const std::string& path_a, const std::string& path_b, const PivOptions& options,
                      const BatchOptions& batch);

/// A sequence into one HDF5 file (output .h5), one PIVlab .mat file (.mat)
/// or one CSV per pair (an output folder, is_folder_output()).
///
/// HDF5: pairs are written one by one (each flushed
/// and marked complete) into partial_path(output), which is renamed to the
/// output when the last pair is done: the output path only ever holds a
/// complete file. A run finds, in this order: a partial file -> resumed
/// (finished pairs skipped); an existing output -> resumed in place (usually
/// nothing to do). Either must have the same config_json and frames, else
/// InputError unless force, which starts a fresh partial file (the old output
/// survives until the rebuild is complete). Pairs run in parallel (one per
/// thread) when there are at least twice as many pairs as threads. When the
/// file is complete (also after a resume with nothing to do) its XDMF
/// sidecar core::xdmf_sidecar_path(output) is written; a sidecar that exists
/// without its .h5 is refused unless force.
///
/// .mat: the pairs go to the partial HDF5 file as above (so a killed run
/// resumes), which is converted to the .mat (write_pivlab_mat) and removed
/// when complete. An existing .mat is refused unless force (a finished .mat
/// cannot be resumed).
///
/// Folder: one CSV per pair, pair_csv_name() (columns of write_piv_csv),
/// each written atomically, plus the manifest kCsvManifest (configuration and
/// frames) written before the first pair. A folder whose manifest equals this
/// run's resumes: pairs whose CSV exists are skipped. A different manifest is
/// an InputError, and a CSV of this run that exists without a manifest an
/// OutputError, unless force (then every pair is recomputed and rewritten).
BatchSummary run_sequence(const SequencePlan& plan, const PivOptions& options, const BatchOptions& batch);

/// The manifest of a CSV folder: JSON {"schema": "shearlab.piv.csv_folder",
/// "config": <the run's config_json>, "frames": [file names]}.
inline constexpr const char* kCsvManifest = "shearlab_piv.json";

/// True for an output that names a folder: ends in '/' or is an existing
/// folder.
bool is_folder_output(const std::string& output);

/// "<stem of frame a>__<stem of frame b>.csv", e.g. frame_000__frame_001.csv.
std::string pair_csv_name(const SequencePlan& plan, const std::pair<int, int>& pair);

/// The in-progress file of a sequence output: "<output>.partial".
std::string partial_path(const std::string& output);

/// File name without folder and extension ("frame_001").
std::string file_stem(const std::string& path);

}  // namespace shearlab::piv
