// `shearlab compare`: an experiment (sensor logs of its repeats, optionally
// the PIV of its images) against DEM direct shear runs, in one folder of
// figures, tables and a self-contained HTML page (docs/compare.md).
//
//   compare::CompareOptions o;
//   o.experiment = "exp.json";
//   o.dem_runs = {"N4_seed1.h5", "N4_seed2.h5"};
//   auto r = compare::run_compare(o, "report/", /*force=*/false);   // report/index.html
#pragma once

#include <string>
#include <vector>

#include "shearlab/compare/curves.hpp"
#include "shearlab/compare/profile.hpp"

namespace shearlab::compare {

struct CompareOptions {
  std::string experiment;  ///< experiment .json (ExperimentOptions)
  /// The experiment's PIV file when the caller measured its images (the
  /// experiment's `images`); "" = the file's own `piv`.
  std::string experiment_piv;
  std::vector<std::string> dem_runs;  ///< finished direct shear runs (.h5)
  /// Curve metrics over gamma in [0, gamma_max].
  double gamma_max = 0.2;
  /// Velocity profiles: pairs whose mid shear strain lies in this window
  /// (the paper's Fig. 4: 0.15-0.16).
  double profile_strain_min = 0.15, profile_strain_max = 0.16;
  /// Shear zones: pairs in this shear-strain window (the paper's 13-26 min
  /// at 0.25 mm/min in a 60 mm box: 0.054-0.108).
  double zone_strain_min = 0.054, zone_strain_max = 0.108;
  /// Or the zone window as lab time, s after the first sensor log's start
  /// (the paper's 780-1560 s), turned into shear strain by that log; both
  /// 0 = use the strain window.
  double zone_time_min_s = 0, zone_time_max_s = 0;
  /// The DEM wall view's truth grid (the beads preset's final pass).
  int truth_window_px = 32, truth_step_px = 8;
  /// Compare the curves only: no velocity profiles or shear zones, and DEM
  /// runs without a wall view are accepted (otherwise they are an error).
  bool curves_only = false;
  /// The command line, for the report's provenance.
  std::string command;
  bool progress = false;
};

struct CompareResult {
  std::string index_html, metrics_json, metrics_csv;
  std::vector<std::string> figures;
  std::vector<std::string> warnings;
};

/// Validates everything (files, columns, windows) before writing; refuses
/// existing outputs in dir without force. Throws ConfigError / InputError.
CompareResult run_compare(const CompareOptions& o, const std::string& dir, bool force);

/// SHA-256 of a file as 64 hex digits (OpenSSL); InputError if unreadable.
std::string sha256_file(const std::string& path);

}  // namespace shearlab::compare
