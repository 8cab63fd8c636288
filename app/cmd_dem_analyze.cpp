// shearlab dem analyze: the micromechanics of a direct shear run (docs/dem.md,
// "Micromechanics").
//   shearlab dem analyze RUN.h5 -o DIR [--png] [--rev-length-d 6] [--rev-stride-d 1] [--bins 10]
//                        [--initiation fixed|moving] [--network-radius-per-N 6.3e-5] [--force] [-q]
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/dem/analyze.hpp"

namespace shearlab::app {

void register_dem_analyze(CLI::App* dem_cmd) {
  struct Args {
    std::string run, output;
    dem::AnalyzeOptions o;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = dem_cmd->add_subcommand(
      "analyze",
      "Micromechanics of a direct shear run: link tension, Z_nc, rotations and the stress split along the "
      "deformation region");
  cmd->footer(
      "Reads every shear snapshot (they need contact lists: output.contacts, on by default) and writes\n"
      "DIR/analysis.h5 (+ analysis.xmf for ParaView: beads and the force network as lines), summary.csv\n"
      "(one row per snapshot), profiles.csv, rev.csv, znc.csv, rev_convergence.csv, bond_correlation.csv\n"
      "and with --png the figures. L/L0 = 0 is the initiation end (--initiation). Example:\n"
      "shearlab dem run data_samples/dem/quick.json -o quick.h5 && shearlab dem analyze quick.h5 -o quick_an "
      "--png");
  cmd->add_option("run", a->run, "A finished direct shear run (.h5 written by 'shearlab dem run')")
      ->required();
  cmd->add_option("-o,--output", a->output, "Output folder")->required();
  cmd->add_option("--rev-length-d", a->o.rev_length_diameters,
                  "REV length along the region in bead diameters (the REV spans the region's thickness and "
                  "the box width)")
      ->capture_default_str();
  cmd->add_option("--rev-stride-d", a->o.rev_stride_diameters, "REV centres every this many bead diameters")
      ->capture_default_str();
  cmd->add_option("--bins", a->o.bins, "L/L0 bins of the profiles")->capture_default_str();
  cmd->add_option("--initiation", a->o.initiation,
                  "Which end is L/L0 = 0: 'fixed' (the fixed upper half's far wall, where the chains jam and "
                  "pull) or 'moving' (the moving lower half's trailing wall)")
      ->capture_default_str();
  cmd->add_option("--network-radius-per-N", a->o.network_radius_m_per_N,
                  "Force-network line radius per newton, m/N (the paper's Fig. 6: 6.3e-5)")
      ->capture_default_str();
  cmd->add_option("--network-slab-d", a->o.network_slab_diameters,
                  "Network figures: draw the lines within this y slab (bead diameters) about the box's "
                  "mid-plane; 0 = all (the XDMF always holds all)")
      ->capture_default_str();
  cmd->add_flag("--png", a->o.png, "Also draw the figures (PNG + SVG)");
  cmd->add_flag("--force", a->o.force, "Overwrite existing outputs in DIR");
  cmd->add_flag("-q,--quiet", a->o.quiet, "No progress line");
  cmd->callback([a] {
    core::check_outputs({{a->output, core::OutputKind::Folder, "-o"}});
    const auto out = dem::analyze_run(a->run, a->output, a->o);
    if (!a->o.quiet)
      std::fprintf(stderr, "[analyze] %zu states, %.2f s per state\n", out.states, out.seconds_per_state);
    std::printf("%s\n%s\n", out.h5.c_str(), out.summary_csv.c_str());
    for (const auto& p : out.pngs) std::printf("%s\n", p.c_str());
  });
}

}  // namespace shearlab::app
