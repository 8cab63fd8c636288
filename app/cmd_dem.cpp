// shearlab dem: discrete-element simulation of bead chains.
//   shearlab dem run scene.json -o run.h5 [--set key.path=value ...] [--force] [--resume] [--threads N]
//   shearlab dem check scene.json [--set ...]
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "shearlab/dem/engine.hpp"
#include "shearlab/dem/run.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::app {

namespace {

struct DemArgs {
  std::string scene;
  std::string output;
  std::vector<std::string> sets;
  bool force = false;
  bool resume = false;
  bool quiet = false;
  int threads = -1;
  long long stop_after = -1;
};

dem::Scene load_scene(const DemArgs& a, core::Json& config) {
  config = load_config(a.scene, a.sets, "dem");
  if (a.threads >= 0) config["threads"] = a.threads;
  std::string base = std::filesystem::path(a.scene).parent_path().string();
  if (base.empty()) base = ".";
  return dem::scene_from_json(config, base);
}

}  // namespace

void register_dem(CLI::App& root) {
  auto* dem_cmd =
      root.add_subcommand("dem", "Discrete-element simulation of beads and bead chains (docs/dem.md)");
  dem_cmd->require_subcommand(1);
  auto a = std::make_shared<DemArgs>();

  auto* run =
      dem_cmd->add_subcommand("run", "Run a scene and write time series, snapshots and contacts to HDF5");
  run->add_option("scene", a->scene, "Scene JSON (see 'shearlab config --defaults dem')")->required();
  run->add_option("-o,--output", a->output, "Output HDF5 file (an XDMF sidecar .xmf is written beside it)")
      ->required();
  run->add_option("--set", a->sets, "Override a scene key: key.path=value (repeatable)");
  run->add_flag("--force", a->force, "Overwrite an existing output");
  run->add_flag("--resume", a->resume, "Continue from OUTPUT.ckpt if a previous run left one");
  run->add_option("--threads", a->threads, "OpenMP threads (overrides the scene's 'threads'; 0 = default)");
  run->add_flag("-q,--quiet", a->quiet, "No progress line");
  run->add_option("--stop-after-step", a->stop_after,
                  "Testing aid: stop after this step as if killed (leaves OUTPUT.partial and OUTPUT.ckpt)")
      ->group("");
  run->callback([a] {
    core::Json config;
    const dem::Scene scene = load_scene(*a, config);
    dem::RunOptions o;
    o.output_path = a->output;
    o.force = a->force;
    o.resume = a->resume;
    o.progress = !a->quiet;
    o.stop_after_step = a->stop_after;
    const auto s = dem::run_scene(scene, config, o);
    if (!a->quiet) {
      std::fprintf(stderr, "[dem] %s\n", dem::describe(s.info).c_str());
      if (s.resumed)
        std::fprintf(stderr, "[dem] resumed from the checkpoint at step %lld\n",
                     static_cast<long long>(s.resumed_from_step));
      std::fprintf(stderr,
                   "[dem] %lld steps in %.3f s: %.4g particle-steps/s (pair+walls %.2f s, links %.2f s, "
                   "gather+kick %.2f s, integrate %.2f s, neighbour %.2f s)\n",
                   static_cast<long long>(s.steps), s.wall_s, s.particle_steps_per_s, s.times.pair,
                   s.times.link, s.times.gather, s.times.integrate, s.times.neighbor);
    }
    if (s.stopped_early)
      std::fprintf(stderr, "[dem] stopped after step %lld on request; continue with --resume\n",
                   static_cast<long long>(s.final_step));
    else
      std::printf("%s\n", a->output.c_str());
  });

  auto* check = dem_cmd->add_subcommand("check", "Validate a scene and print its set-up (no step runs)");
  check->add_option("scene", a->scene, "Scene JSON")->required();
  check->add_option("--set", a->sets, "Override a scene key: key.path=value (repeatable)");
  check->add_option("--threads", a->threads, "OpenMP threads");
  check->callback([a] {
    core::Json config;
    const dem::Scene scene = load_scene(*a, config);
    dem::Engine e(scene);
    std::printf("%s\n", dem::describe(e.info()).c_str());
  });
}

}  // namespace shearlab::app
