// shearlab piv: image pairs and folders -> displacement fields (docs/piv.md).
#include <cstdio>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/piv/batch.hpp"
#include "shearlab/piv/options.hpp"

namespace shearlab::app {

namespace {

struct PivArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::string windows;
  double overlap = -1.0;
  std::string config;
  std::vector<std::string> sets;
  std::string preset;
  std::string png;
  bool force = false;
  int threads = -1;
  double mm_per_px = 0.0;
  std::string calibration_from;
  double frame_interval_s = 0.0;
  double shear_speed_mm_per_s = 0.0;
  int stride = 1;
  int first = 0;
  int last = -1;
  bool quiet = false;
  bool auto_mask = false;
  // Which flags were given: a given value, NaN or negative, must reach validation.
  CLI::Option *o_overlap = nullptr, *o_threads = nullptr;
};

std::vector<int> parse_windows(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      int v = std::stoi(item, &used);
      if (used != item.size()) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw ConfigError("--windows '" + text +
                        "' is invalid: give window sizes in px separated by commas, e.g. 64,32,16");
    }
  }
  if (out.empty()) throw ConfigError("--windows '' is invalid: give window sizes in px, e.g. 64,32,16");
  return out;
}

void run(PivArgs a) {
  // Where the results go is checked first: a run must not fail at its end.
  // A folder of frames may go to a folder of CSVs; a pair always to a file.
  const bool to_folder = a.inputs.size() == 1 && piv::is_folder_output(a.output);
  core::check_outputs({{a.output, to_folder ? core::OutputKind::Folder : core::OutputKind::File, "-o"},
                       {a.png, core::OutputKind::Folder, "--png"}});
  // Defaults, then the preset, then the config file, then --set, then flags.
  core::Json j =
      load_config(a.config, a.sets, "piv", a.preset.empty() ? core::Json() : piv::preset_json(a.preset));
  if (!a.windows.empty()) j["windows_px"] = parse_windows(a.windows);
  if (a.o_overlap->count()) j["overlap"] = a.overlap;
  if (a.o_threads->count()) j["threads"] = a.threads;
  if (a.auto_mask) j["mask"]["auto_mask"] = true;
  // --calibration-from: another PIV file's calibration (dem render's
  // truth.h5 for its frames); the explicit flags win.
  if (!a.calibration_from.empty()) {
    core::require_input_file(a.calibration_from, "a PIV file (.h5) to take the calibration from");
    const core::Calibration c = core::read_piv_header(a.calibration_from).calibration;
    if (a.mm_per_px <= 0) a.mm_per_px = c.mm_per_px;
    if (a.frame_interval_s <= 0) a.frame_interval_s = c.frame_interval_s;
    if (a.shear_speed_mm_per_s <= 0) a.shear_speed_mm_per_s = c.shear_speed_mm_per_s;
  }
  // One list of every violation: the options and the calibration flags,
  // which are the keys of a PIV file's calibration.
  core::Violations bad;
  piv::PivOptions opt;
  piv::piv_fields().read(j, opt, "piv", bad);
  piv::piv_fields().check(opt, "piv", bad);
  const core::Calibration calibration{a.mm_per_px, a.frame_interval_s, a.shear_speed_mm_per_s};
  for (const auto& [key, flag] : {std::pair<const char*, const char*>{"mm_per_px", "--mm-per-px"},
                                  {"frame_interval_s", "--frame-interval-s"},
                                  {"shear_speed_mm_per_s", "--shear-speed-mm-per-s"}})
    core::calibration_fields().check_key(calibration, key, flag, bad);
  bad.throw_if_any("piv");
  if (a.frame_interval_s > 0.0 && a.mm_per_px <= 0.0)
    throw ConfigError("--frame-interval-s needs --mm-per-px: velocities are written in mm/s");
  if (a.shear_speed_mm_per_s > 0.0 && (a.mm_per_px <= 0.0 || a.frame_interval_s <= 0.0))
    throw ConfigError(
        "--shear-speed-mm-per-s needs --mm-per-px and --frame-interval-s: velocities are normalised in mm/s");

  piv::BatchOptions b;
  core::guard_not_input(a.output, a.inputs);
  b.output = a.output;
  b.force = a.force;
  b.png_dir = a.png;
  b.calibration.mm_per_px = a.mm_per_px;
  b.calibration.frame_interval_s = a.frame_interval_s;
  b.calibration.shear_speed_mm_per_s = a.shear_speed_mm_per_s;
  b.progress = !a.quiet;
  core::Json stored;
  // Threads change speed, not results: keep them out of the stored config
  // so a resumed run with another --threads still matches.
  piv::PivOptions for_file = opt;
  for_file.threads = 0;
  stored["piv"] = piv::to_json(for_file);
  stored["calibration"] = {{"mm_per_px", a.mm_per_px}, {"frame_interval_s", a.frame_interval_s}};
  if (a.shear_speed_mm_per_s > 0.0) stored["calibration"]["shear_speed_mm_per_s"] = a.shear_speed_mm_per_s;

  piv::BatchSummary s;
  if (a.inputs.size() == 2) {
    if (a.stride != 1 || a.first != 0 || a.last != -1)
      throw ConfigError("--stride/--first/--last apply to a folder of frames, not to a pair A B");
    stored["inputs"] = {core::file_name(a.inputs[0]), core::file_name(a.inputs[1])};
    b.config_json = stored.dump();
    s = piv::run_pair(a.inputs[0], a.inputs[1], opt, b);
  } else if (a.inputs.size() == 1) {
    const piv::SequencePlan plan = piv::plan_sequence(a.inputs[0], a.stride, a.first, a.last);
    stored["sequence"] = {
        {"stride", a.stride}, {"first", plan.pairs.front().first}, {"last", plan.pairs.back().second}};
    b.config_json = stored.dump();
    s = piv::run_sequence(plan, opt, b);
  } else {
    throw ConfigError("give two images (A B) for one pair or one folder of frames, not " +
                      std::to_string(a.inputs.size()) + " inputs");
  }
  if (!a.quiet) {
    if (s.pairs_computed == 0)
      std::printf("shearlab piv: '%s' already holds all %d pairs of this configuration: nothing to do\n",
                  a.output.c_str(), s.pairs_total);
    else
      std::printf(
          "shearlab piv: %d pair(s) -> '%s'%s: %zu vectors, %zu valid, %zu replaced, %.2f s\n",
          s.pairs_computed, a.output.c_str(),
          s.resumed ? (" (resumed, " + std::to_string(s.pairs_skipped) + " already done)").c_str() : "",
          s.vectors, s.valid, s.replaced, s.seconds);
  }
  // Printed also with -q: it changes what was computed, or is a problem
  // with the result, not progress.
  if (s.static_frames > 0)
    std::fprintf(
        stderr,
        "shearlab piv: note: mask.auto_static excludes %zu px (%.1f %% of the image) that do not change "
        "over %d frames\n",
        s.static_masked_px, 100.0 * s.static_masked_share, s.static_frames);
  if (!opt.windows_px.empty() && s.first_window_px > opt.windows_px.front())
    std::fprintf(
        stderr,
        "shearlab piv: note: displacements up to %.3g px need a first window of at least 4x that (the "
        "one-quarter rule), so passes up to %d px were put before the configured %d px "
        "(auto_first_window; --windows %d,... sets them yourself)\n",
        s.probe_max_displacement_px, s.first_window_px, opt.windows_px.front(), s.first_window_px);
  if (s.beyond_quarter > 0) {
    const int w = s.first_window_px;
    // With the probe, pairs may start with different windows: the count is
    // against each pair's own, w is the largest.
    if (!opt.windows_px.empty() && w > opt.windows_px.front())
      std::fprintf(
          stderr,
          "shearlab piv: warning: %zu first-pass vectors move more than a quarter of their pair's first "
          "window (up to %d px): too few particle pairs stay inside it (the one-quarter rule), so "
          "those vectors may be wrong; start with larger windows, e.g. --windows %d,%d\n",
          s.beyond_quarter, w, 2 * w, w);
    else
      std::fprintf(
          stderr,
          "shearlab piv: warning: %zu first-pass vectors move more than a quarter of the first %d px "
          "window (%.3g px): too few particle pairs stay inside it (the one-quarter rule), so those "
          "vectors may be wrong; start with a window of at least 4x the largest displacement, e.g. "
          "--windows %d,%d\n",
          s.beyond_quarter, w, 0.25 * w, 2 * w, w);
  }
}

}  // namespace

void register_piv(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "piv", "Measure displacement fields (PIV) from an image pair A B or a folder of frames");
  cmd->footer(
      "Cross-correlates each pair into a displacement field (CSV or HDF5, PNG pictures with --png).\n"
      "Positions are window centres in frame A (px, x = column to the right, y = row downward,\n"
      "origin at the centre of the top-left pixel); u, v are displacements A -> B in px.\n"
      "Examples:\n"
      "  shearlab piv A.tif B.tif -o field.csv\n"
      "  shearlab piv frames/ -o fields.h5 --stride 1 --png pictures/\n"
      "  shearlab piv frames/ -o fields.h5 --preset beads --set piv.validation.median_threshold=3\n"
      "  shearlab piv frames/ -o csv/                  (one CSV per pair, OpenPIV style)\n"
      "  shearlab piv frames/ -o fields.mat --mm-per-px 0.05 --frame-interval-s 0.04   (PIVlab)\n"
      "fields.h5 gets fields.xdmf beside it: 'paraview fields.xdmf'.\n"
      "All algorithm settings: 'shearlab config --defaults piv' (edit, pass back with --config).");
  auto a = std::make_shared<PivArgs>();
  cmd->add_option("inputs", a->inputs, "Two images A B (one pair), or one folder of frames (natural order)")
      ->required()
      ->expected(1, 2);
  cmd->add_option("-o,--output", a->output,
                  "Output. A pair: .csv, .h5 (+ .xdmf sidecar for ParaView) or .mat (PIVlab variables). "
                  "A folder: .h5 (+ .xdmf), .mat, or a folder ending in '/' for one CSV per pair "
                  "(<frameA>__<frameB>.csv + shearlab_piv.json). Running the same command again resumes a "
                  "killed run (and finds a finished .h5 or CSV folder complete)")
      ->required();
  cmd->add_option("--windows", a->windows,
                  "Window sizes of the passes in px, e.g. 64,32,16 (piv.windows_px)");
  a->o_overlap = cmd->add_option("--overlap", a->overlap, "Window overlap in [0, 1), e.g. 0.5 (piv.overlap)");
  cmd->add_option("--config", a->config,
                  "JSON file with PIV settings (keys of 'shearlab config --defaults piv')");
  cmd->add_option("--set", a->sets,
                  "Override one setting, spelled as errors print it: --set piv.validation.median_threshold=3 "
                  "(the 'piv.' prefix may be left out; repeatable)")
      ->allow_extra_args(false)
      ->take_all();
  cmd->add_option("--preset", a->preset,
                  "Named settings applied over the defaults, before --config: 'beads' (2 mm beads imaged at "
                  "10-20 px: windows 64,48,32, overlap 0.75, 3 extra iterations, CLAHE)");
  cmd->add_flag("--auto-mask", a->auto_mask,
                "Mask each pair's textureless (void, blank wall), saturated regions automatically "
                "(piv.mask.auto_mask; thresholds: shearlab config --keys piv)");
  cmd->add_option("--png", a->png,
                  "Folder for pictures per pair: quiver over image A, |V|, u, v and uncertainty maps");
  cmd->add_flag("--force", a->force, "Overwrite existing outputs (a sequence file is rebuilt from scratch)");
  a->o_threads = cmd->add_option("--threads", a->threads, "OpenMP threads (0 = all cores; default: all)");
  cmd->add_option("--mm-per-px", a->mm_per_px, "Image scale (mm per px): adds u_mm, v_mm to the HDF5 file");
  cmd->add_option("--frame-interval-s", a->frame_interval_s,
                  "Time between consecutive frames (s), with --mm-per-px: adds vx_mm_per_s, vy_mm_per_s");
  cmd->add_option(
      "--shear-speed-mm-per-s", a->shear_speed_mm_per_s,
      "Shear speed of the box (mm/s), with --mm-per-px and --frame-interval-s: adds vx_norm, vy_norm "
      "(velocity / shear speed)");
  cmd->add_option(
      "--calibration-from", a->calibration_from,
      "Take --mm-per-px, --frame-interval-s and --shear-speed-mm-per-s from this PIV file (e.g. the "
      "truth.h5 that 'shearlab dem render' writes beside its frames); flags given win");
  cmd->add_option("--stride", a->stride, "Folder: analyse pairs (i, i + stride) (default 1)");
  cmd->add_option("--first", a->first, "Folder: first frame index, 0-based (default 0)");
  cmd->add_option("--last", a->last, "Folder: last frame index, inclusive (default: the last frame)");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress line and no summary");
  cmd->callback([a] { run(*a); });
}

}  // namespace shearlab::app
