// shearlab dem sweep: the paper's matrix of direct shear tests and its
// figures (docs/dem.md, "Sweep").
//   shearlab dem sweep BASE.json -o DIR [--N 1,4,8,10,12,24] [--sigma-kpa 30,60,100]
//                      [--seeds K] [--set key=value ...] [--threads T] [--force] [-q]
//   shearlab dem sweep --plot-only -o DIR [--analyze]
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/dem/analyze.hpp"
#include "shearlab/dem/direct_shear.hpp"
#include "shearlab/dem/sweep.hpp"

namespace shearlab::app {

namespace {

struct SweepArgs {
  std::string base;
  std::string output;
  std::vector<int> beads_per_chain = dem::SweepOptions{}.beads_per_chain;
  std::vector<double> normal_stress_kPa = dem::SweepOptions{}.normal_stress_kPa;
  int seeds = dem::SweepOptions{}.seeds;
  std::vector<std::string> sets;
  double hardening_from_strain = dem::SweepOptions{}.hardening_from_strain;
  int threads = 0;
  bool threads_given = false;  // a given value, negative too, must reach validation
  bool force = false;
  bool quiet = false;
  bool plot_only = false;
  bool analyze = false;
};

// --analyze: dem analyze on every finished run, then the micromechanics
// across runs.
void run_analysis(const SweepArgs& a) {
  dem::AnalyzeOptions o;
  o.png = true;
  o.quiet = a.quiet;
  o.force = a.force;
  const auto out = dem::analyze_sweep(dem::find_sweep_cases(a.output), a.output, o);
  if (!a.quiet)
    std::fprintf(stderr, "[sweep] micromechanics of %zu runs (%zu analyzed now)\n", out.cases, out.analyzed);
  std::printf("%s\n", out.csv.c_str());
  for (const auto& p : out.pngs) std::printf("%s\n", p.c_str());
}

void print_outputs(const dem::SweepOutputs& o) {
  std::printf("%s\n%s\n%s\n%s\n", o.strain_png.c_str(), o.dilatancy_png.c_str(), o.summary_csv.c_str(),
              o.ensemble_csv.c_str());
}

}  // namespace

void register_dem_sweep(CLI::App* dem_cmd) {
  auto a = std::make_shared<SweepArgs>();
  auto* cmd = dem_cmd->add_subcommand(
      "sweep", "Run direct shear tests for every chain length N and normal stress, then draw the figures");
  cmd->footer(
      "Draws the paper's stress-ratio figures and summary.csv; resumable: finished runs are skipped,\n"
      "interrupted ones continue. Example: shearlab dem sweep data_samples/dem/quick.json -o sweep/ --N 1,4\n"
      "--sigma-kpa 30");
  cmd->add_option("base", a->base,
                  "Direct-shear config JSON (\"scene\": \"direct_shear\"; see 'shearlab config --defaults "
                  "direct_shear'); not needed with --plot-only");
  cmd->add_option("-o,--output", a->output, "Output folder: one N<N>_<sigma>kPa.h5/.csv per run, figures")
      ->required();
  cmd->add_option("--N", a->beads_per_chain, "Chain lengths (beads per chain), comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--sigma-kpa", a->normal_stress_kPa, "Normal stresses in kPa, comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option(
         "--seeds", a->seeds,
         "Runs per (N, sigma), each with another grown sample (sample.seed + k - 1); the figures draw "
         "their mean with a +-1 std band, ensemble.csv their mean and std")
      ->capture_default_str();
  cmd->add_option("--set", a->sets,
                  "Override a key of BASE for every run, e.g. --set direct_shear.shear.speed_m_s=0.005 (the "
                  "'direct_shear.' prefix may be left out; repeatable)");
  cmd->add_option("--threads", a->threads, "OpenMP threads per run (overrides BASE's 'threads'; 0 = default)")
      ->each([a](const std::string&) { a->threads_given = true; });
  cmd->add_option("--hardening-from", a->hardening_from_strain,
                  "summary.csv 'hardening' = eta(final) - eta(gamma = this strain)")
      ->capture_default_str();
  cmd->add_flag("--force", a->force, "Rerun every case, overwriting finished runs and ignoring checkpoints");
  cmd->add_flag("--plot-only", a->plot_only,
                "Only redraw the figures and summary.csv from the CSVs in the output folder");
  cmd->add_flag("--analyze", a->analyze,
                "Also run 'dem analyze' on every finished run (DIR/analysis/<stem>/, skipped when done) and "
                "write micromechanics.csv, micromechanics.png and rev_split.png across the runs");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress lines");
  cmd->callback([a] {
    core::check_outputs({{a->output, core::OutputKind::Folder, "-o"}});
    if (!a->plot_only && !a->base.empty()) {
      // Said plainly, before the direct shear reader lists the scene's keys
      // as unknown ones.
      core::require_input_file(a->base, "a direct shear config .json file");
      if (!dem::is_direct_shear(core::load_json_file(a->base)))
        throw ConfigError(
            "'" + a->base +
            "' is not a direct shear scene (no \"scene\": \"direct_shear\"): dem sweep runs direct "
            "shear tests; run other scenes with 'shearlab dem run'");
    }
    if (a->plot_only) {
      if (!a->base.empty())
        throw ConfigError("--plot-only reads the CSVs in -o DIR: drop the config '" + a->base + "'");
      core::check(a->hardening_from_strain > 0, "--hardening-from", a->hardening_from_strain, "> 0");
      print_outputs(dem::plot_sweep(a->output, a->hardening_from_strain));
      if (a->analyze) run_analysis(*a);
      return;
    }
    if (a->base.empty())
      throw ConfigError("dem sweep needs the direct-shear config BASE.json (or --plot-only to redraw)");
    dem::SweepOptions o;
    o.beads_per_chain = a->beads_per_chain;
    o.normal_stress_kPa = a->normal_stress_kPa;
    o.seeds = a->seeds;
    o.output_dir = a->output;
    o.force = a->force;
    o.progress = !a->quiet;
    o.hardening_from_strain = a->hardening_from_strain;
    o.validate();  // before reading BASE: a bad matrix is the quicker message
    for (const auto& set : a->sets) {
      const std::string key = core::override_key(set, "direct_shear");
      if (key == "direct_shear.sample.beads_per_chain" || key == "direct_shear.shear.normal_stress_Pa")
        throw ConfigError("--set " + set + " conflicts with the sweep matrix: use --N and --sigma-kpa");
    }
    core::ensure_dir(o.output_dir);
    core::Json config = load_config(a->base, a->sets, "direct_shear");
    if (a->threads_given) config["threads"] = a->threads;
    const dem::SweepSummary s = dem::run_sweep(config, o);
    for (const auto& w : s.warnings) std::fprintf(stderr, "[sweep] warning: %s\n", w.c_str());
    if (!a->quiet)
      std::fprintf(stderr, "[sweep] %zu runs: %zu ran, %zu resumed, %zu finished before\n", s.cases, s.ran,
                   s.resumed, s.skipped);
    print_outputs(s.outputs);
    if (a->analyze) run_analysis(*a);
  });
}

}  // namespace shearlab::app
