// shearlab dem render: the camera's view of a direct shear run's wall and
// the truth field it carries (docs/dem.md, "Wall view").
//   shearlab dem render RUN.h5 -o DIR [--config F] [--set render.camera.px_per_mm=10] [--every K]
//                       [--strain LO:HI] [--force] [-q]
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/dem/wall_view.hpp"

namespace shearlab::app {

void register_dem_render(CLI::App* dem_cmd) {
  struct Args {
    std::string run, output, config, strain;
    std::vector<std::string> sets;
    int every = 0;
    bool force = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = dem_cmd->add_subcommand(
      "render",
      "Render a direct shear run's transparent wall as the lab's camera sees it, with the true "
      "displacement field");
  cmd->footer(
      "Needs a run that recorded its wall view (output.wall_every_strain, on by default). Writes\n"
      "DIR/frame_000000.png ... (one per selected frame), DIR/truth.h5 (the beads' displacement between\n"
      "frames as the camera sees it, on a PIV grid: the PIV file's schema, so 'shearlab strain' reads it),\n"
      "DIR/truth_beads.csv (per bead and pair) and DIR/render.json (the options, for --config).\n"
      "Keys: 'shearlab config --keys render'. Example:\n"
      "  shearlab dem run data_samples/dem/quick.json -o quick.h5\n"
      "  shearlab dem render quick.h5 -o frames/ && shearlab piv frames/ -o piv.h5 --preset beads");
  cmd->add_option("run", a->run, "A finished direct shear run (.h5) with a wall view")->required();
  cmd->add_option("-o,--output", a->output, "Output folder")->required();
  cmd->add_option("--config", a->config, "JSON configuration (see 'shearlab config --defaults render')");
  cmd->add_option("--set", a->sets,
                  "Override one key: --set render.camera.px_per_mm=10 (the 'render.' prefix may be left out; "
                  "repeatable)");
  cmd->add_option("--every", a->every, "Render every K-th recorded frame (render.every_frames)");
  cmd->add_option("--strain", a->strain, "Frames with shear strain in LO:HI only (render.strain_min/max)");
  cmd->add_flag("--force", a->force, "Overwrite existing outputs in DIR");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress on stderr");
  cmd->callback([a] {
    core::check_outputs({{a->output, core::OutputKind::Folder, "-o"}});
    core::require_input_file(a->run, "a direct shear run (.h5)");
    core::Json j = load_config(a->config, a->sets, "render");
    if (a->every != 0) j["every_frames"] = a->every;
    if (!a->strain.empty()) {
      double lo = 0, hi = 0;
      parse_range(a->strain, "--strain", lo, hi);
      j["strain_min"] = lo;
      j["strain_max"] = hi;
    }
    const dem::RenderOptions o = dem::render_options_from_json(j);
    const auto s = dem::render_wall(a->run, a->output, o, a->force, !a->quiet);
    if (!a->quiet) {
      std::fprintf(stderr, "[render] %zu frames of %d x %d px and %zu truth pairs in %.1f s\n", s.frames,
                   s.width_px, s.height_px, s.pairs, s.seconds);
      std::fprintf(
          stderr,
          "[render] the frames' calibration, for shearlab piv: --mm-per-px %.9g --frame-interval-s %.9g "
          "--shear-speed-mm-per-s %.9g\n",
          s.calibration.mm_per_px, s.calibration.frame_interval_s, s.calibration.shear_speed_mm_per_s);
    }
    std::printf("%s\n%s\n", s.truth_h5.c_str(), s.beads_csv.c_str());
  });
}

}  // namespace shearlab::app
