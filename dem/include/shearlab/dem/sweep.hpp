// The paper's matrix of direct shear tests (Sarate et al., Figs. 2-3):
// every chain length N against every normal stress sigma_n, one
// run_direct_shear() each, then the two paper figures and a table. This is
// what `shearlab dem sweep` calls.
//
//   dem::SweepOptions o;                         // N = 1..24, 30/60/100 kPa
//   o.output_dir = "sweep";
//   auto s = dem::run_sweep(base_config, o);     // runs, plots, summary.csv
//
// Files in the output folder, for each case (N, sigma, seed k) the stem
// "N<N>_<sigma>kPa" for the first seed and "N<N>_<sigma>kPa_s<k>" for seed
// k >= 2 (sigma printed as an integer when integral, else with up to 10
// significant digits: "N12_30kPa", "N1_30.88kPa", "N12_100kPa_s3"):
//   <stem>.h5            the run (dem::run_direct_shear); its presence means
//                        "finished": a later sweep skips the case
//   <stem>.h5.ckpt       checkpoint of an unfinished run: a later sweep
//                        continues it (RunOptions::resume)
//   <stem>.csv           the shear series (columns direct_shear_columns())
//   <stem>.summary.json  the run's DirectShearSummary figures (beads, wall
//                        time, ...), written when the run finishes
// and for the whole folder (every <stem>.csv present, not only this matrix,
// so a sweep extended in several invocations plots as one):
//   stress_ratio_strain.png     Fig. 2: eta vs shear strain gamma, one
//                               panel per N, one line per sigma_n
//   stress_ratio_dilatancy.png  Fig. 3: eta vs dilatancy dh/d(delta)
//   (each figure also as .svg beside the .png)
//                               (with several seeds of a case: their mean
//                               and a +-1 std band, as the paper's figures)
//   summary.csv                 one row per case and seed (SweepRow)
//   ensemble.csv                one row per (N, sigma): the number of seeds,
//                               mean and std of each figure of summary.csv
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "shearlab/core/fields.hpp"
#include "shearlab/dem/direct_shear.hpp"
#include "shearlab/dem/run.hpp"

namespace shearlab::dem {

struct SweepOptions {
  /// Chain lengths N (beads per chain), each >= 1; duplicates are dropped.
  /// Default: the paper's simulated lengths.
  std::vector<int> beads_per_chain{1, 4, 8, 10, 12, 24};
  /// Normal stresses sigma_n, kPa, each > 0; duplicates are dropped. The
  /// paper's experiments span 30.88 to 100.75 kPa.
  std::vector<double> normal_stress_kPa{30, 60, 100};
  /// Seeds per (N, sigma), >= 1: seed k runs with sample.seed = the base
  /// config's seed + k - 1 (another grown sample, the same protocol).
  int seeds = 1;
  /// Output folder, created if missing (required).
  std::string output_dir;
  /// Rerun every case, overwriting finished runs and ignoring checkpoints.
  bool force = false;
  /// "[sweep] run k/M ..." lines and each run's own progress on stderr.
  bool progress = true;
  /// Shear strain gamma at which the reference stress ratio of the
  /// "hardening" column is read, > 0 (see SweepRow::hardening).
  double hardening_from_strain = 0.05;

  /// Throws one ConfigError naming every offending value by its flag (empty
  /// matrix, N outside [1, 100000], sigma outside (0, 1e6] kPa, seeds
  /// outside [1, 1000], no output folder, hardening_from_strain outside
  /// (0, 1]).
  void validate() const;
};

/// The options of SweepOptions (core/fields.hpp); set by flags, so messages
/// name the flags (--N, --sigma-kpa, --seeds, --hardening-from).
const core::Fields<SweepOptions>& sweep_fields();

/// One cell of the matrix and its files.
struct SweepCase {
  int beads_per_chain = 1;
  double normal_stress_kPa = 0;
  int seed = 1;              ///< 1, 2, ...: the k-th seed of (N, sigma)
  std::string stem;          ///< "N12_30kPa", "N12_30kPa_s2"
  std::string h5_path;       ///< <dir>/<stem>.h5
  std::string csv_path;      ///< <dir>/<stem>.csv
  std::string summary_path;  ///< <dir>/<stem>.summary.json
};

/// What a sweep does with a case.
enum class SweepCaseState {
  Run,     ///< no finished output: run it
  Resume,  ///< <stem>.h5.ckpt left by an unfinished run: continue it
  Done,    ///< <stem>.h5 exists: skip it
};

/// "30", "30.88", "100.75": sigma in kPa as it appears in file names.
std::string format_kpa(double kpa);
/// "N12_30kPa" (seed 1), "N12_30kPa_s2".
std::string sweep_stem(int beads_per_chain, double normal_stress_kPa, int seed = 1);
SweepCase sweep_case(const std::string& dir, int beads_per_chain, double normal_stress_kPa, int seed = 1);
/// The matrix in run order: N outer, sigma, then seed, each in the order
/// given.
std::vector<SweepCase> sweep_cases(const SweepOptions& o);
SweepCaseState sweep_case_state(const SweepCase& c, bool force);
/// Cases whose <stem>.csv is in dir, sorted by N, sigma, seed (names that
/// do not parse as a stem are ignored). Empty if dir is missing.
std::vector<SweepCase> find_sweep_cases(const std::string& dir);

/// The base configuration with sample.beads_per_chain = N and
/// shear.normal_stress_Pa = sigma * 1000 (rounded to 1 mPa so 30.88 kPa
/// gives 30880 Pa exactly); for seed k >= 2 also sample.seed = the base's
/// seed (default 1) + k - 1.
core::Json sweep_case_config(const core::Json& base_config, const SweepCase& c);

/// How a sweep runs one case; injectable so the bookkeeping can be tested
/// without the DEM.
struct SweepRunner {
  /// Throws ConfigError if config is not a valid case; called for every case
  /// before the first run, so a typo fails at once. May be empty.
  std::function<void(const core::Json& config)> check;
  /// Runs the case writing c.h5_path (as options.output_path) and c.csv_path.
  std::function<DirectShearSummary(const core::Json& config, const SweepCase& c, const RunOptions& options)>
      run;
  /// Throws InputError if the finished c.h5_path was written with another
  /// config than this one: a sweep must not skip a case whose result belongs
  /// to other settings. Called for every finished case (without --force)
  /// before the first case runs. May be empty.
  std::function<void(const core::Json& config, const SweepCase& c)> check_finished;
};

/// direct_shear_from_json() and run_direct_shear(); a finished case must
/// hold the same config (check_finished_run).
SweepRunner direct_shear_runner();

/// Throws InputError naming the first key that differs when the finished run
/// file h5_path was written with another config than `config` (the root
/// attribute config_json). Both are compared as direct_shear_from_json reads
/// them, defaults filled in, so a key added in a later version does not
/// count unless its value differs. "threads" is left out: it changes the
/// summation order, not the physics of a finished result.
void check_finished_run(const std::string& h5_path, const core::Json& config);

/// One row of summary.csv. NaN where a value is not available.
struct SweepRow {
  int beads_per_chain = 0;
  double normal_stress_kPa = 0;
  int seed = 1;
  /// Bead count, from <stem>.summary.json.
  double beads = 0;
  /// Column packing_fraction of the first series row (start of shearing).
  double packing_fraction = 0;
  /// Largest stress ratio eta = tau / sigma and the shear strain where it is
  /// reached (raw series, no smoothing).
  double peak_stress_ratio = 0, strain_at_peak = 0;
  /// Shear strain and stress ratio of the last row (with a finite eta).
  double final_strain = 0, final_stress_ratio = 0;
  /// eta(final) - eta(gamma = hardening_from_strain), eta interpolated
  /// linearly in gamma: > 0 strain hardening (long chains), < 0 softening
  /// after the peak (loose beads, N = 1). NaN if the run ends before that
  /// strain.
  double hardening = 0;
  /// Last finite dilatancy dh/d(delta) (the centred window leaves the last
  /// rows NaN) and the largest.
  double final_dilatancy = 0, max_dilatancy = 0;
  /// Stress ratio at gamma = 0.2 (interpolated; NaN if the run ends before).
  double stress_ratio_at_0_2 = 0;
  /// Largest column inertial_number (quasi-static: << 1e-3).
  double max_inertial_number = 0;
  /// Wall-clock time of the run, s, from <stem>.summary.json; of the last
  /// invocation only when the run was resumed.
  double wall_s = 0;
};

/// Header of summary.csv, in order.
const std::vector<std::string>& sweep_summary_columns();

/// The figures ensemble.csv averages over the seeds of each (N, sigma): the
/// columns of summary.csv from packing_fraction on; ensemble.csv holds N,
/// normal_stress_kPa, seeds, then <figure>_mean and <figure>_std (sample
/// standard deviation, n - 1; NaN for one seed) for each.
const std::vector<std::string>& sweep_ensemble_figures();

/// Mean and sample standard deviation of the finite values (NaN mean for
/// none, NaN std for fewer than 2).
std::pair<double, double> mean_and_std(const std::vector<double>& v);

/// The row of a case from its CSV (and its summary.json if present).
/// Throws InputError naming the CSV if it is missing, empty or lacks a
/// column.
SweepRow summarize_case(const SweepCase& c, double hardening_from_strain = 0.05);

struct SweepOutputs {
  std::string strain_png, dilatancy_png, summary_csv, ensemble_csv;
  std::vector<SweepRow> rows;
};

/// Writes the two figures and summary.csv in dir for the given cases
/// (overwriting earlier ones: they are derived files). Throws InputError
/// if cases is empty.
SweepOutputs write_sweep_outputs(const std::vector<SweepCase>& cases, const std::string& dir,
                                 double hardening_from_strain = 0.05);

struct SweepSummary {
  std::size_t cases = 0;    ///< cases in the matrix
  std::size_t ran = 0;      ///< run from the start
  std::size_t resumed = 0;  ///< continued from a checkpoint
  std::size_t skipped = 0;  ///< finished before
  std::vector<std::string> warnings;
  SweepOutputs outputs;
};

/// Runs every case of the matrix not finished before (see SweepCaseState),
/// then write_sweep_outputs() over every <stem>.csv in o.output_dir. A run
/// that throws stops the sweep (finished cases stay; rerun to continue).
SweepSummary run_sweep(const core::Json& base_config, const SweepOptions& o,
                       const SweepRunner& runner = direct_shear_runner());

/// write_sweep_outputs() over the CSVs already in dir; throws InputError
/// "no N*_*kPa.csv in DIR: run the sweep first" if there are none.
SweepOutputs plot_sweep(const std::string& dir, double hardening_from_strain = 0.05);

}  // namespace shearlab::dem
