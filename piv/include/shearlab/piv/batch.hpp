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
  std::string output;   ///< .csv or .h5 for a pair, .h5 for a sequence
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
  double seconds = 0.0;
  bool resumed = false;
};

/// One pair to opt.output (.csv, .h5 or .hdf5). Everything is checked
/// (files, sizes, options, output) before anything is written; the output
/// appears atomically. Throws InputError / ConfigError / OutputError.
BatchSummary run_pair(const std::string& path_a, const std::string& path_b, const PivOptions& options,
                      const BatchOptions& batch);

/// A sequence into one HDF5 file. Pairs are written one by one (each flushed
/// and marked complete) into partial_path(output), which is renamed to the
/// output when the last pair is done: the output path only ever holds a
/// complete file. A run finds, in this order: a partial file -> resumed
/// (finished pairs skipped); an existing output -> resumed in place (usually
/// nothing to do). Either must have the same config_json and frames, else
/// InputError unless force, which starts a fresh partial file (the old output
/// survives until the rebuild is complete). Pairs run in parallel (one per
/// thread) when there are at least twice as many pairs as threads.
BatchSummary run_sequence(const SequencePlan& plan, const PivOptions& options, const BatchOptions& batch);

/// The in-progress file of a sequence output: "<output>.partial".
std::string partial_path(const std::string& output);

/// File name without folder and extension ("frame_001").
std::string file_stem(const std::string& path);

}  // namespace shearlab::piv
