// Writing images and the truth files (truth.json, truth.h5).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/image_io.hpp"
#include "shearlab/core/progress.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {

namespace {

std::string frame_name(int k, ImageFormat f) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "frame_%03d.%s", k, to_string(f));
  return buf;
}

std::vector<double> grid_axis(int n_px, int step) {
  std::vector<double> a;
  for (int i = 0; i < n_px; i += step) a.push_back(i);
  return a;
}

}  // namespace

SynthSummary write_sequence(const SynthConfig& config, const std::string& dir, bool force,
                            bool show_progress) {
  config.validate();
  const int n = config.n_frames;
  std::vector<std::string> names;
  for (int k = 0; k < n; ++k) names.push_back(frame_name(k, config.format));
  // Refuse before writing anything.
  core::ensure_dir(dir);
  for (const auto& name : names) core::guard_output(dir + "/" + name, force);
  core::guard_output(dir + "/truth.json", force);
  core::guard_output(dir + "/truth.h5", force);

  const core::Json cfg = to_json(config);
  SynthSummary summary;
  Scene scene = make_initial_scene(config.image, config.field, n, &summary);
  // /objects holds every object in every frame: keep that in memory too.
  if (static_cast<double>(scene.size()) * n > 32.0 * 1024 * 1024)
    throw ConfigError(
        "synth.n_frames = " + std::to_string(n) + " with " + std::to_string(scene.size()) +
        " objects is more than 33554432 object positions for truth.h5: write fewer frames "
        "per run (e.g. " +
        std::to_string(std::max<std::size_t>(1, (32u << 20) / std::max<std::size_t>(1, scene.size()))) + ")");
  std::vector<Scene> scenes;
  // Every file is written under its temporary name and all are published at
  // the end: a failure (a full disk) publishes nothing and leaves an earlier
  // sequence in the folder as it was.
  std::vector<std::unique_ptr<core::AtomicPath>> outputs;
  auto start_output = [&](const std::string& name) -> const std::string& {
    outputs.push_back(std::make_unique<core::AtomicPath>(dir + "/" + name));
    return outputs.back()->temp();
  };
  core::Progress progress("synth", n, "frames", show_progress);
  for (int k = 0; k < n; ++k) {
    if (k > 0) advance_scene(config.image, config.field, scene, k, &summary);
    const std::string& temp = start_output(names[k]);
    core::write_file_checked(
        temp, core::encode_image(names[k], render_frame(config.image, scene, k), config.image.bit_depth));
    scenes.push_back(scene);
    progress.advance();
  }
  progress.finish();

  // truth.h5: the exact field on the grid, per increment and cumulative.
  const auto xs = grid_axis(config.image.width_px, config.truth_step_px);
  const auto ys = grid_axis(config.image.height_px, config.truth_step_px);
  const core::VectorField inc = truth_on_grid(config.field, xs, ys);
  {
    auto h5 = core::H5File::create(start_output("truth.h5"));
    h5.stamp_root(kSchema, kSchemaVersion, cfg.dump());
    h5.set_attr("/", "field_kind", to_string(config.field.kind));
    h5.set_attr("/", "formula", config.field.formula());
    h5.set_attr("/", "motion",
                "incremental: x_{k+1} = x_k + d(x_k) for every object; /increment is d on the grid of "
                "frame k for any k");
    h5.set_attr("/", "n_frames", n);
    h5.set_attr("/", "width_px", config.image.width_px);
    h5.set_attr("/", "height_px", config.image.height_px);
    h5.set_attr("/", "image_kind", to_string(config.image.kind));
    h5.set_attr("/", "seed", static_cast<std::int64_t>(config.image.seed));
    h5.write("/frames", names);
    h5.create_group("/grid");
    h5.write("/grid/x", xs);
    h5.set_attr("/grid/x", "units", "px");
    h5.write("/grid/y", ys);
    h5.set_attr("/grid/y", "units", "px");
    h5.create_group("/increment");
    const std::vector<std::size_t> d2 = {ys.size(), xs.size()};
    h5.write("/increment/u", inc.u, d2);
    h5.write("/increment/v", inc.v, d2);
    for (const char* c : {"/increment/u", "/increment/v"}) {
      h5.set_attr(c, "units", "px/frame");
      h5.set_attr(c, "description",
                  "exact displacement from frame k to k+1 of the point at (grid/x, grid/y) in frame k");
    }
    h5.create_group("/cumulative");
    // Frame 0 -> k by the objects' own rule (as cumulative_on_grid, without
    // holding n VectorFields): x_{k+1} = x_k + d(x_k).
    const std::size_t nodes = xs.size() * ys.size();
    std::vector<double> cu(nodes * n, 0.0), cv(nodes * n, 0.0), px(nodes), py(nodes);
    for (std::size_t i = 0; i < ys.size(); ++i)
      for (std::size_t j = 0; j < xs.size(); ++j) {
        px[i * xs.size() + j] = xs[j];
        py[i * xs.size() + j] = ys[i];
      }
    for (int k = 1; k < n; ++k)
      for (std::size_t q = 0; q < nodes; ++q) {
        auto [du, dv] = displacement(config.field, px[q], py[q]);
        px[q] += du;
        py[q] += dv;
        cu[k * nodes + q] = px[q] - xs[q % xs.size()];
        cv[k * nodes + q] = py[q] - ys[q / xs.size()];
      }
    const std::vector<std::size_t> d3 = {static_cast<std::size_t>(n), ys.size(), xs.size()};
    h5.write("/cumulative/u", cu, d3);
    h5.write("/cumulative/v", cv, d3);
    for (const char* c : {"/cumulative/u", "/cumulative/v"}) {
      h5.set_attr(c, "units", "px");
      h5.set_attr(
          c, "description",
          "displacement from frame 0 to frame k of the material point at (grid/x, grid/y) in frame 0");
    }
    // The objects themselves, frame by frame.
    const std::size_t m = scene.size();
    std::vector<double> ox, oy, oi;
    std::vector<std::uint8_t> ob;
    for (const auto& s : scenes) {
      ox.insert(ox.end(), s.x.begin(), s.x.end());
      oy.insert(oy.end(), s.y.begin(), s.y.end());
      oi.insert(oi.end(), s.intensity.begin(), s.intensity.end());
      ob.insert(ob.end(), s.born.begin(), s.born.end());
    }
    const std::vector<std::size_t> dm = {static_cast<std::size_t>(n), m};
    h5.create_group("/objects");
    h5.set_attr("/objects", "margin_px", scene.margin_px);
    h5.write("/objects/x", ox, dm);
    h5.set_attr("/objects/x", "units", "px");
    h5.write("/objects/y", oy, dm);
    h5.set_attr("/objects/y", "units", "px");
    h5.write("/objects/diameter", scene.diameter);
    h5.set_attr("/objects/diameter", "units", "px");
    h5.write("/objects/intensity", oi, dm);
    h5.set_attr("/objects/intensity", "units",
                config.image.kind == ImageKind::Particles ? "grey (8-bit scale)" : "1 (brightness factor)");
    h5.write("/objects/born", ob, dm);
    h5.close();
  }

  // truth.json: the formula and everything needed to regenerate.
  core::Json t;
  t["schema"] = kSchema;
  t["schema_version"] = kSchemaVersion;
  t["code_version"] = core::code_version();
  t["generator"] = "shearlab synth";
  t["image_size"] = {config.image.width_px, config.image.height_px};
  t["image_kind"] = to_string(config.image.kind);
  t["seed"] = config.image.seed;
  t["coordinates"] =
      "x = column index, y = row index (downwards), pixel (i,j) centre at (j,i); u = +x, v = +y (downwards) "
      "displacement, px";
  t["field"] = to_json(config.field);
  t["formula"] = config.field.formula();
  t["motion"] =
      "incremental: every object at x_k in frame k is at x_k + d(x_k) in frame k+1; so d(x) is the exact "
      "displacement of frame-k points for every pair (k, k+1); truth.h5 /cumulative holds frame 0 -> k";
  if (config.image.kind == ImageKind::Beads)
    t["note"] =
        "bead images are piecewise rigid: every pixel of a bead moves by d(bead centre); d(x) is the "
        "continuum "
        "field the packing follows; bead centres per frame are in truth.h5 /objects";
  t["frames"] = names;
  t["summary"] = {{"n_objects", summary.n_objects},
                  {"margin_px", summary.margin_px},
                  {"packing_fraction", summary.packing_fraction},
                  {"max_overlap_px", summary.max_overlap_px},
                  {"relaxation_sweeps", summary.relaxation_sweeps},
                  {"replaced", summary.replaced}};
  t["config"] = cfg;
  core::write_file_checked(start_output("truth.json"), t.dump(1) + "\n");
  for (auto& o : outputs) o->commit();
  return summary;
}

}  // namespace shearlab::synth
