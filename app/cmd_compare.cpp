// shearlab compare: an experiment against DEM runs, one HTML report
// (docs/compare.md); shearlab experiment: a sensor log as the DEM's series.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "shearlab/compare/report.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/piv/batch.hpp"
#include "shearlab/piv/options.hpp"

namespace shearlab::app {

void register_compare(CLI::App& root, int argc, char** argv) {
  struct Args {
    compare::CompareOptions o;
    std::string output, profile, zones, zone_time;
    bool force = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  for (int i = 0; i < argc; ++i) a->o.command += (i ? " " : "") + std::string(argv[i]);
  auto* cmd = root.add_subcommand("compare",
                                  "Set DEM runs against an experiment: curves, velocity profiles, "
                                  "shear zones, metrics and one HTML report");
  cmd->footer(
      "EXP.json describes the experiment (keys: 'shearlab config --keys experiment'): the sensor logs of "
      "its\n"
      "repeats with their column names and scales, the box, and optionally the PIV file of its images. DEM\n"
      "runs with a wall view give velocity profiles and shear zones through their camera's truth. Writes\n"
      "DIR/index.html (self-contained: figures inline), metrics.json, metrics.csv and the figures. Example:\n"
      "  shearlab compare --exp exp.json --dem N4_seed1.h5 --dem N4_seed2.h5 -o report/");
  cmd->add_option("--exp", a->o.experiment, "Experiment description (.json)")->required();
  cmd->add_option("--dem", a->o.dem_runs, "A finished DEM direct shear run (.h5); repeatable")->required();
  cmd->add_option("-o,--output", a->output, "Output folder")->required();
  cmd->add_option(
      "--profile-strain", a->profile,
      "Velocity profiles over pairs with mid shear strain in LO:HI (default 0.15:0.16, the paper's "
      "Fig. 4)");
  cmd->add_option(
      "--zone-strain", a->zones,
      "Shear zones over pairs in LO:HI (default 0.054:0.108, the paper's 13-26 min at 0.25 mm/min)");
  cmd->add_option("--zone-time-s", a->zone_time,
                  "Or the shear-zone window as lab time LO:HI, s after the first sensor log's start (the "
                  "paper's 780:1560), turned into shear strain by that log");
  cmd->add_option("--gamma-max", a->o.gamma_max, "Curve metrics over gamma in [0, this]")
      ->capture_default_str();
  cmd->add_flag(
      "--curves-only", a->o.curves_only,
      "Compare the stress-ratio and dilatancy curves alone (no profiles or zones; DEM runs without a "
      "wall view are then accepted)");
  cmd->add_flag("--force", a->force, "Overwrite existing outputs in the folder");
  cmd->add_flag("-q,--quiet", a->quiet, "No summary");
  cmd->callback([a] {
    if (!a->profile.empty())
      parse_range(a->profile, "--profile-strain", a->o.profile_strain_min, a->o.profile_strain_max);
    if (!a->zones.empty()) parse_range(a->zones, "--zone-strain", a->o.zone_strain_min, a->o.zone_strain_max);
    if (!a->zone_time.empty())
      parse_range(a->zone_time, "--zone-time-s", a->o.zone_time_min_s, a->o.zone_time_max_s);
    if (!a->zones.empty() && !a->zone_time.empty())
      throw ConfigError("--zone-strain and --zone-time-s both set the shear-zone window: give one");
    core::check_outputs({{a->output, core::OutputKind::Folder, "-o"}});
    // The experiment's images, measured here (compare itself takes fields):
    // DIR/experiment_piv.h5, resumed when run again.
    const compare::ExperimentOptions e = compare::load_experiment(a->o.experiment);
    if (!e.images.empty() && !a->o.curves_only) {
      const std::string out = a->output + "/experiment_piv.h5";
      piv::PivOptions po = piv::options_from_json(e.piv_preset.empty() ? core::Json::object()
                                                                       : piv::preset_json(e.piv_preset));
      piv::BatchOptions b;
      b.output = out;
      b.force = a->force;
      b.progress = !a->quiet;
      b.calibration = {e.images_mm_per_px, e.images_frame_interval_s, e.images_shear_speed_mm_per_s};
      core::Json stored;
      stored["piv"] = piv::to_json(po);
      stored["images"] = e.images;
      b.config_json = stored.dump();
      piv::run_sequence(piv::plan_sequence(e.images, 1, 0, -1), po, b);
      a->o.experiment_piv = out;
    }
    const auto r = compare::run_compare(a->o, a->output, a->force);
    for (const auto& w : r.warnings) std::fprintf(stderr, "[compare] warning: %s\n", w.c_str());
    std::printf("%s\n%s\n%s\n", r.index_html.c_str(), r.metrics_json.c_str(), r.metrics_csv.c_str());
  });

  struct ExpArgs {
    std::string experiment, output;
    bool force = false;
  };
  auto b = std::make_shared<ExpArgs>();
  auto* ex = root.add_subcommand("experiment",
                                 "Turn an experiment's sensor logs into the DEM's series columns "
                                 "(gamma, tau, sigma, eta, dilatancy) and their mean +- std");
  ex->footer(
      "Writes DIR/<log>_series.csv per repeat (time_s, shear_displacement_m, shear_strain, shear_stress_Pa,\n"
      "normal_stress_Pa, stress_ratio, dilatancy) and DIR/mean.csv (shear_strain, stress_ratio_mean,\n"
      "stress_ratio_std, dilatancy_mean, dilatancy_std). Definitions: docs/compare.md.");
  ex->add_option("experiment", b->experiment, "Experiment description (.json)")->required();
  ex->add_option("-o,--output", b->output, "Output folder")->required();
  ex->add_flag("--force", b->force, "Overwrite existing outputs");
  ex->callback([b] {
    core::check_outputs({{b->output, core::OutputKind::Folder, "-o"}});
    const auto e = compare::load_experiment(b->experiment);
    std::vector<compare::ShearCurve> logs;
    for (const auto& p : e.sensor_logs) logs.push_back(compare::read_sensor_log(p, e));
    std::vector<std::string> outs;
    for (const auto& l : logs) {
      std::string stem = l.label;
      if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".csv") == 0) stem.resize(stem.size() - 4);
      outs.push_back(b->output + "/" + stem + "_series.csv");
    }
    outs.push_back(b->output + "/mean.csv");
    for (const auto& p : outs) core::guard_output(p, b->force);
    for (std::size_t i = 0; i < logs.size(); ++i) {
      const auto& l = logs[i];
      core::CsvTable t;
      t.header = {"time_s",           "shear_displacement_m", "shear_strain", "shear_stress_Pa",
                  "normal_stress_Pa", "stress_ratio",         "dilatancy"};
      t.columns = {l.time_s, l.delta_m, l.gamma, l.tau_Pa, l.sigma_Pa, l.eta, l.dilatancy};
      core::write_csv(outs[i], t);
    }
    const auto band = compare::average_curves(logs, e.name);
    core::CsvTable m;
    m.header = {"shear_strain", "stress_ratio_mean", "stress_ratio_std", "dilatancy_mean", "dilatancy_std"};
    m.columns = {band.gamma, band.eta_mean, band.eta_std, band.dilatancy_mean, band.dilatancy_std};
    core::write_csv(outs.back(), m);
    for (const auto& p : outs) std::printf("%s\n", p.c_str());
  });
}

}  // namespace shearlab::app
