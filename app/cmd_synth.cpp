// shearlab synth: synthetic particle or bead images with a known displacement.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::app {

namespace {

struct SynthArgs {
  std::string output, config, field, kind, format;
  std::vector<std::string> sets;
  int n_frames = 0, bit_depth = 0, width = 0, height = 0;
  long long seed = 0;
  bool force = false, quiet = false;
  // Which flags were given (a given 0 must reach validation, not mean "unset").
  CLI::Option *o_frames = nullptr, *o_depth = nullptr, *o_width = nullptr, *o_height = nullptr,
              *o_seed = nullptr;
};

void run_synth(const SynthArgs& a) {
  core::check_outputs({{a.output, core::OutputKind::Folder, "-o"}});
  core::Json j = load_config(a.config, a.sets, "synth");
  // Flags win over the file and --set: they are the common settings.
  if (!a.field.empty()) j["field"]["kind"] = a.field;
  if (!a.kind.empty()) j["image"]["kind"] = a.kind;
  if (!a.format.empty()) j["format"] = a.format;
  if (a.o_frames->count()) j["n_frames"] = a.n_frames;
  if (a.o_depth->count()) j["image"]["bit_depth"] = a.bit_depth;
  if (a.o_width->count()) j["image"]["width_px"] = a.width;
  if (a.o_height->count()) j["image"]["height_px"] = a.height;
  if (a.o_seed->count()) j["image"]["seed"] = a.seed;
  synth::SynthConfig c = synth::synth_config_from_json(j);
  core::guard_not_input(a.output, {});  // an empty folder name would write into /
  synth::SynthSummary s = synth::write_sequence(c, a.output, a.force, !a.quiet);
  if (!a.quiet) {
    std::cout << "wrote " << c.n_frames << " frame(s) " << c.image.width_px << "x" << c.image.height_px << " "
              << synth::to_string(c.image.kind) << " (" << s.n_objects << " objects";
    if (c.image.kind == synth::ImageKind::Beads)
      std::cout << ", packing fraction " << s.packing_fraction << ", max overlap " << s.max_overlap_px
                << " px";
    std::cout << "), field " << synth::to_string(c.field.kind) << ", truth.json and truth.h5 to " << a.output
              << "\n";
  }
}

}  // namespace

void register_synth(CLI::App& root) {
  auto a = std::make_shared<SynthArgs>();
  auto* cmd = root.add_subcommand(
      "synth", "Write synthetic particle or bead images that move by a known displacement (to test PIV)");
  cmd->footer(
      "Images of PIV particles or shaded beads in a dense packing moving by an exactly known\n"
      "displacement field, plus truth.json (formula, parameters, seed) and truth.h5 (the field on the\n"
      "pixel grid per frame increment and cumulative from frame 0). Motion is incremental: an object\n"
      "at x in frame k is at x + d(x) in frame k+1. All settings: 'shearlab config --defaults synth';\n"
      "docs/synth.md.\n"
      "Example: shearlab synth --field tanh_band --kind beads -n 8 -o out/ --set synth.field.U_px=3");
  cmd->add_option("-o,--output", a->output, "Output folder (frame_000.png ..., truth.json, truth.h5)")
      ->required();
  cmd->add_option("--field", a->field,
                  "Displacement field: uniform, linear_shear, tanh_band, rotation, sinusoid");
  cmd->add_option("--kind", a->kind, "Image kind: particles (PIV spots) or beads (shaded spheres)");
  a->o_frames = cmd->add_option("-n,--frames", a->n_frames, "Number of frames (2 = a pair; default 2)");
  cmd->add_option("--format", a->format, "Image file format: png or tif (default png)");
  a->o_depth = cmd->add_option("--bit-depth", a->bit_depth, "Bits per pixel: 8 or 16 (default 8)");
  a->o_width = cmd->add_option("--width", a->width, "Image width in px (default 512)");
  a->o_height = cmd->add_option("--height", a->height, "Image height in px (default 512)");
  a->o_seed =
      cmd->add_option("--seed", a->seed, "Random seed >= 0 (default 1); the same seed gives the same images");
  cmd->add_option("--config", a->config, "JSON configuration (see 'shearlab config --defaults synth')");
  cmd->add_option(
         "--set", a->sets,
         "Override one key, spelled as errors print it: --set synth.field.U_px=3 (the 'synth.' prefix may "
         "be left out; repeatable)")
      ->take_all();
  cmd->add_flag("--force", a->force, "Overwrite existing frames and truth files");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress or summary output");
  cmd->callback([a] { run_synth(*a); });
}

}  // namespace shearlab::app
