// shearlab strain: Green-Lagrange strain, principal strains, zero-extension
// lines and shear zones of a PIV sequence (HDF5) or of one field (CSV).
#include <cmath>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/core/xdmf.hpp"
#include "shearlab/dem/run.hpp"
#include "shearlab/dem/wall_view.hpp"
#include "shearlab/strain/output.hpp"
#include "shearlab/strain/shear_zone.hpp"
#include "shearlab/strain/strain.hpp"

namespace shearlab::app {

namespace {

// A CSV's positions are in whatever unit its author used; say so instead of
// pretending they are px.
constexpr const char* kCsvUnit = "x,y units";

struct StrainArgs {
  std::string input, output, png_dir, config, window;
  std::vector<std::string> sets;
  bool force = false, quiet = false;
};

// "--window frames:100:400" -> window.mode / window.range.
void apply_window_flag(core::Json& j, const std::string& text) {
  const auto a = text.find(':'), b = text.rfind(':');
  if (a == std::string::npos || a == b)
    throw ConfigError("--window '" + text + "' must be MODE:LO:HI, e.g. frames:100:400, time_s:780:1560 or " +
                      "shear_strain:0.05:0.1");
  double lo = 0, hi = 0;
  try {
    lo = std::stod(text.substr(a + 1, b - a - 1));
    hi = std::stod(text.substr(b + 1));
  } catch (const std::exception&) {
    throw ConfigError("--window '" + text + "': LO and HI must be numbers (MODE:LO:HI)");
  }
  j["window"]["mode"] = text.substr(0, a);
  j["window"]["range"] = {lo, hi};
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

void print_zones(const strain::ShearZones& z, const strain::StrainOptions& o, double mm,
                 const std::string& unit, const std::string& gradient_unit) {
  std::cout << "shear zones (|dVx/dy| "
            << (o.shear_zone.threshold == strain::ZoneThreshold::FractionOfMax ? ">= p * max"
                                                                               : ">= (1 - p) * max")
            << ", max " << fmt(z.max_gradient) << " " << gradient_unit
            << "), mean width over columns (band at " << fmt(z.band_angle_deg) << " deg; across it: x cos)\n";
  const bool inclined = std::abs(z.band_angle_deg) >= 1.0;
  for (const auto& w : strain::width_report(z, mm, o.calibration.bead_diameter_mm)) {
    std::cout << "  p = " << fmt(100 * w.level) << " %: " << fmt(w.mean_width) << " " << unit;
    if (mm > 0) std::cout << " = " << fmt(w.mean_width_mm) << " mm = " << fmt(w.mean_width_bd) << " b_d";
    if (inclined) {
      std::cout << "; across the band " << fmt(w.mean_width_normal) << " " << unit;
      if (mm > 0) std::cout << " = " << fmt(w.mean_width_normal_bd) << " b_d";
    }
    if (w.truncated) std::cout << " (" << w.truncated << " columns reach the field edge)";
    std::cout << "\n";
  }
}

// Every field allocates ~25 maps of nx*ny doubles. glibc serves blocks over
// 128 KB with fresh mmap pages and trims freed heap back to the kernel, so
// each pair page-faults all of them again: on a 512 x 512 grid that was 3/4
// of the time (190 ms -> 50 ms per field with this tuning, bench/strain).
// Keep freed memory for reuse instead; the process is short-lived.
void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

bool is_dem_run(const std::string& path) {
  const core::H5File f = core::H5File::open(path);
  return f.has_attr("/", "schema") && f.attr_string("/", "schema") == dem::kDemSchema;
}

void run_strain(const StrainArgs& a) {
  // Where the results go is checked first: a run must not fail at its end.
  core::check_outputs(
      {{a.output, core::OutputKind::File, "-o"}, {a.png_dir, core::OutputKind::Folder, "--png"}});
  keep_freed_memory();
  core::Json j = load_config(a.config, a.sets, "strain");
  if (!a.window.empty()) apply_window_flag(j, a.window);
  const strain::StrainOptions o = strain::strain_options_from_json(j);
  o.validate();
  const std::string config_json = strain::to_json(o).dump();
  core::guard_not_input(a.output, {a.input});
  const std::string in_ext = core::extension_lower(a.input), out_ext = core::extension_lower(a.output);
  const bool in_h5 = in_ext == ".h5" || in_ext == ".hdf5", in_csv = in_ext == ".csv";
  const bool out_h5 = out_ext == ".h5" || out_ext == ".hdf5", out_csv = out_ext == ".csv";
  if (!in_h5 && !in_csv)
    throw InputError(
        "'" + a.input +
        "': the input must be a PIV file (.h5), a DEM direct shear run (.h5) or one field as CSV (.csv)");
  if (!core::file_exists(a.input)) throw InputError("'" + a.input + "' does not exist: check the path");
  if (in_h5 && !out_h5)
    throw ConfigError("-o '" + a.output + "': a PIV sequence gives an HDF5 file, name it .h5");
  if (in_csv && !out_h5 && !out_csv)
    throw ConfigError("-o '" + a.output + "': name the output .csv (per-node table) or .h5 (strain file)");
  core::guard_output(a.output, a.force);
  if (out_h5) core::guard_output(core::xdmf_sidecar_path(a.output), a.force);  // its ParaView sidecar

  strain::StrainFileInfo info;
  info.source_file = core::file_name(a.input);
  info.bead_diameter_mm = o.calibration.bead_diameter_mm;

  if (in_csv) {
    if (o.window.mode != strain::WindowMode::All)
      throw ConfigError(
          "strain.window.mode = \"" + std::string(strain::to_string(o.window.mode)) +
          "\" selects pairs of a PIV sequence; a CSV input is one field (leave window.mode \"all\")");
    const core::VectorField field = core::read_field_csv(a.input);
    const double mm = o.calibration.mm_per_px;
    strain::StrainSummary sum;
    strain::StrainField s = strain::compute(field, o, mm, &sum);
    s.length_unit = kCsvUnit;
    const strain::ShearZones zones = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
    if (out_csv) {
      strain::write_strain_csv(a.output, s, zones);
    } else {
      info.source_kind = "csv";
      info.length_unit = kCsvUnit;
      info.mm_per_unit = mm;
      strain::StrainFileWriter w(a.output, config_json, o, info, s.x, s.y);
      w.write_result(s, s.dudy, "1", zones, nullptr);
      w.commit(sum);
    }
    if (!a.png_dir.empty())
      strain::write_maps(a.png_dir, s, "1", zones, o, mm, sum.zel_radius_x, sum.zel_radius_y, "");
    std::cout << "strain: " << s.nx() << " x " << s.ny() << " nodes, " << sum.valid_out << " with strain ("
              << sum.valid_in << " valid vectors in), "
              << (o.gradient.method == strain::GradientMethod::PlaneFit
                      ? "plane fit " + std::to_string(2 * sum.fit_radius_x + 1) + " x " +
                            std::to_string(2 * sum.fit_radius_y + 1) + " nodes"
                      : std::string("central differences"))
              << ", " << sum.zel_nodes << " nodes with ZELs -> " << a.output << "\n";
    print_zones(zones, o, mm, kCsvUnit, "per field");
    return;
  }

  // A DEM direct shear run is read through its wall view: the truth field
  // of the default camera (dem render's), the same schema PIV writes.
  core::PivHeader header;
  std::vector<core::PivPair> pairs;
  const bool dem_run = is_dem_run(a.input);
  if (dem_run) {
    dem::WallTruth t = dem::wall_truth(dem::read_wall_view(a.input), dem::RenderOptions{}, !a.quiet);
    header = std::move(t.header);
    pairs = std::move(t.pairs);
  } else {
    header = core::read_piv_header(a.input);
    pairs = core::read_piv_pairs(a.input);
  }
  core::Calibration cal = header.calibration;
  if (o.calibration.mm_per_px > 0) cal.mm_per_px = o.calibration.mm_per_px;
  if (o.calibration.frame_interval_s > 0) cal.frame_interval_s = o.calibration.frame_interval_s;
  info.source_kind = dem_run ? "dem_wall_truth" : "piv";
  info.length_unit = "px";
  info.mm_per_unit = cal.mm_per_px;
  info.frame_interval_s = cal.frame_interval_s;
  strain::StrainFileWriter writer(a.output, config_json, o, info, header.x_px, header.y_px);
  struct SinkState {
    strain::StrainFileWriter* w;
    bool write;
  } state{&writer, o.output.write_pairs};
  auto sink = [](void* user, std::size_t index, const core::PivPair& p, const strain::StrainField& s) {
    auto* st = static_cast<SinkState*>(user);
    if (st->write) st->w->write_pair(index, p.frame_a, p.frame_b, s);
  };
  const strain::SequenceResult r = strain::analyze_sequence(pairs, cal, o, sink, &state, !a.quiet);
  writer.write_result(r.mean, r.dvxdy, r.dvxdy_unit, r.zones, &r);
  writer.commit(r.summary);
  if (!a.png_dir.empty()) {
    std::string suffix = " (mean of " + std::to_string(r.pairs_in_window) + " pairs)";
    strain::write_maps(a.png_dir, r.mean, r.dvxdy_unit, r.zones, o, cal.mm_per_px, r.summary.zel_radius_x,
                       r.summary.zel_radius_y, suffix);
  }
  std::cout << "strain: " << pairs.size() << " pairs, " << r.pairs_in_window << " in the window ("
            << strain::to_string(o.window.mode) << "), grid " << r.x.size() << " x " << r.y.size() << ", "
            << (o.gradient.method == strain::GradientMethod::PlaneFit
                    ? "plane fit " + std::to_string(2 * r.summary.fit_radius_x + 1) + " x " +
                          std::to_string(2 * r.summary.fit_radius_y + 1) + " nodes"
                    : std::string("central differences"))
            << ", dominant-ZEL window " << 2 * r.summary.zel_radius_x + 1 << " x "
            << 2 * r.summary.zel_radius_y + 1 << " nodes -> " << a.output << "\n";
  print_zones(r.zones, o, cal.mm_per_px, "px", r.dvxdy_unit);
}

}  // namespace

void register_strain(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "strain", "Compute strain, zero-extension lines and shear zones from PIV displacement fields");
  cmd->footer(
      "Incremental Green-Lagrange strain, principal strains, zero-extension lines (ZELs) and time-averaged\n"
      "shear zones (|dVx/dy| >= 30/50/70/90 % of its maximum) of a PIV sequence or of one field.\n"
      "Image axes (x right, y down); angles in degrees from +x towards +y, modulo 180.\n"
      "Examples:\n"
      "  shearlab strain piv.h5 -o strain.h5 --png maps/ --window time_s:780:1560\n"
      "  shearlab strain field.csv -o out.csv --set strain.gradient.method=central_difference\n"
      "  shearlab strain run.h5 -o dem_strain.h5   (a DEM run: the true motion its wall view shows)\n"
      "All settings: 'shearlab config --defaults strain'; docs/strain.md.");
  auto a = std::make_shared<StrainArgs>();
  cmd->add_option("input", a->input,
                  "PIV file (.h5, schema shearlab.piv; also dem render's truth.h5), a DEM direct shear run "
                  "(.h5 with a wall view: its truth field at the default camera) or one field as CSV "
                  "(x,y,u,v[,valid])")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Output: .h5 (strain file, docs/hdf5_schema.md; name.xdmf beside it opens in ParaView) or, "
                  "for CSV input, .csv")
      ->required();
  cmd->add_option("--png", a->png_dir,
                  "Folder for PNG maps (shear zones with dominant ZELs, e1, e2, volumetric)");
  cmd->add_option("--config", a->config, "JSON configuration (see 'shearlab config --defaults strain')");
  cmd->add_option(
      "--set", a->sets,
      "Override one key, spelled as errors print it: --set strain.gradient.fit_radius_nodes=3 (the "
      "'strain.' prefix may be left out; repeatable)");
  cmd->add_option("--window", a->window,
                  "Steady-state window MODE:LO:HI (frames:100:400, time_s:780:1560, shear_strain:0.05:0.1)");
  cmd->add_flag("--force", a->force, "Overwrite an existing output");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress on stderr");
  cmd->callback([a] { run_strain(*a); });
}

}  // namespace shearlab::app
