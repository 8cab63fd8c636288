// The direct shear run: pour -> taps -> servo consolidation -> shearing, with
// series rows, snapshots, checkpoints and resume (direct_shear.hpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "../run_file.hpp"
#include "../run_io.hpp"
#include "protocol.hpp"
#include "rig.hpp"
#include "series.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/progress.hpp"
#include "shearlab/dem/analyze.hpp"
#include "shearlab/dem/direct_shear.hpp"
#include "wall_record.hpp"

namespace shearlab::dem {

using core::Json;
using namespace ds;

namespace {
constexpr const char* kP = "direct_shear";
/// k_theta / (sigma_n d^3) that keeps fewer than 1 % of bends beyond
/// theta_max + 2 deg and none beyond + 5 deg in a full-size N = 12 run at
/// 100 kPa (docs/dem.md, "Bending stop").
constexpr double kBendStopRatio = 400.0;
}  // namespace

DirectShearSummary run_direct_shear(const DirectShearOptions& o, const Json& config, const RunOptions& opt,
                                    const std::string& csv_path) {
  detail::RunFile rf(opt, config);
  if (!csv_path.empty()) core::guard_output(csv_path, opt.force);

  const Scene scene = direct_shear_scene(o);
  Engine e(scene);
  ShearRig P(o, e);
  P.check_platen();
  Protocol p;
  DirectShearSummary sum;
  sum.run.info = e.info();
  sum.beads = e.size();
  sum.run.resumed = rf.open(
      [&](core::H5File& h) {
        detail::write_info(h, e.info());
        h.create_group("/direct_shear");
        write_static_attrs(h, o, P.geo(), e, o.shear.platen == "dead_load" ? P.platen_mass() : 0.0);
        h.write("/direct_shear/preparation_columns", prep_columns());
        h.write("/direct_shear/columns", direct_shear_columns());
      },
      [&](const core::H5File& h) {
        e.load_state(h, "/checkpoint");
        load_protocol(h, p);
      });
  if (sum.run.resumed)
    sum.run.resumed_from_step = e.step_count();
  else
    P.start_pour();

  const auto& pr = o.preparation;
  const double dt = P.dt();
  auto t_stage = [&] { return static_cast<double>(e.step_count() - p.stage_start_step) * dt; };
  auto checkpoint = [&] {
    rf.checkpoint([&](core::H5File& h) {
      e.save_state(h, "/checkpoint");
      save_protocol(h, p);
    });
  };
  // A preparation row when one is due (every preparation_series_every_s).
  auto prep_row = [&](double unbalanced_ratio) {
    if (e.time_s() < p.next_prep_row_s) return;
    write_prep_row(rf.file(), P, e, p.stage, unbalanced_ratio);
    p.next_prep_row_s += o.output.preparation_series_every_s;
  };
  auto write_shear_snapshot = [&](double delta) {
    core::H5File& f = rf.file();
    const std::string g = detail::write_snapshot(f, e, o.output.contacts);
    f.set_attr(g, "shear_strain", delta / P.geo().L);
    f.set_attr(g, "shear_displacement_m", delta);
    const auto rb = P.region_bounds(delta);
    f.set_attr(g, "region_bounds_m", std::vector<double>(rb.begin(), rb.end()));
    f.set_attr(g, "region_bounds_meaning",
               "x_min, x_max, z_min, z_max of the deformation region, engine frame");
    if (!f.exists(g + "/in_deformation_region")) {
      const auto mask = P.region_mask(delta);
      f.write(g + "/in_deformation_region", mask);
      f.set_attr(g + "/in_deformation_region", "meaning",
                 "1: centre inside the deformation region (see /direct_shear region_* attributes)");
      // L/L0 from the initiation, dem analyze's default convention (the
      // fixed upper half's far wall, docs/dem.md, "Micromechanics").
      const Region region = deformation_region(rb, P.geo().W, delta);
      std::vector<double> along(mask.size(), std::numeric_limits<double>::quiet_NaN());
      for (std::size_t i = 0; i < mask.size(); ++i)
        if (mask[i]) along[i] = region.along(e.position(i)[0]);
      f.write(g + "/region_along", along);
      f.set_attr(g + "/region_along", "meaning",
                 "L/L0 of the beads in the deformation region from the fixed half's far wall (0) to "
                 "the moving half's trailing wall (1); NaN outside");
    }
  };
  // Warnings are printed also with -q (it hides progress, not problems).
  auto warn = [&](const std::string& w) {
    sum.warnings.push_back(w);
    std::fprintf(stderr, "[dem] warning: %s\n", w.c_str());
  };
  // A preparation stage that ran out of time: an error unless the
  // configuration says to go on (preparation.on_timeout).
  auto timed_out = [&](const std::string& what) {
    if (o.preparation.on_timeout == "continue") return;
    checkpoint();
    rf.close_unfinished();
    throw RunError(
        what + " (at step " + std::to_string(e.step_count()) + ", t = " + std::to_string(e.time_s()) +
        " s); raise that limit, or set " + kP +
        ".preparation.on_timeout = \"continue\" to shear regardless; the preparation rows are in '" +
        rf.output() + ".partial'");
  };

  // A series row with a NaN or infinite stress or height means the sample
  // or the servo failed (no beads under the platen, an exploded step):
  // stop instead of writing a series nobody should plot.
  auto check_row = [&](const std::vector<double>& row) {
    for (int c : {cTau, cSigma, cEta, cH})
      if (!std::isfinite(row[static_cast<std::size_t>(c)])) {
        checkpoint();
        rf.close_unfinished();
        throw RunError("the shear series became non-finite at step " + std::to_string(e.step_count()) +
                       " (column " + direct_shear_columns()[static_cast<std::size_t>(c)] +
                       "): the sample lost contact with the platen or the step is unstable; lower " +
                       std::string(kP) + ".time.dt_safety or check the preparation rows in '" + rf.output() +
                       ".partial'");
      }
  };
  // The bending stop holds theta_max within 2 deg only while it is stiff
  // against the load: k_theta >= kBendStopRatio sigma_n d^3 (docs/dem.md).
  const double d = 2 * P.geo().r, k_need = kBendStopRatio * o.shear.normal_stress_Pa * d * d * d;
  if (!sum.run.resumed && e.info().bends > 0 && o.k_theta_Nm_rad() < k_need)
    warn("the bending stop k_theta = " + std::to_string(o.k_theta_Nm_rad()) + " N m/rad is below " +
         std::to_string(k_need) + " = " + std::to_string(static_cast<int>(kBendStopRatio)) +
         " sigma_n d^3: bends will pass theta_max by more than 2 degrees "
         "(see the series' bend columns); raise " +
         (o.sample.k_theta_per_sigma_d3 > 0 ? "sample.k_theta_per_sigma_d3" : "links.k_theta_Nm_rad"));
  const double I_nominal = P.inertial_number(o.shear.normal_stress_Pa);
  if (!sum.run.resumed && I_nominal > 1e-3)
    warn("inertial number " + std::to_string(I_nominal) +
         " > 1e-3 at the target normal stress: the shear is not quasi-static; lower shear.speed_m_s");

  const auto t0 = std::chrono::steady_clock::now();
  auto last_ckpt = t0;
  const std::int64_t first = e.step_count();
  std::unique_ptr<core::Progress> prog;
  int prog_stage = -1;
  ForceMeans& means = p.means;

  auto stage_clock = t0;
  while (p.stage != kDone) {
    const int stage_before = p.stage;
    if (opt.progress && prog_stage != p.stage) {
      prog.reset();
      prog_stage = p.stage;
      if (p.stage == kShear)
        prog = std::make_unique<core::Progress>("dem shear", o.target_displacement() / P.geo().L, "strain");
      else
        prog =
            std::make_unique<core::Progress>(std::string("dem ") + stage_name(p.stage), 0.0, "s simulated");
    }
    const std::int64_t s = e.step_count();
    if (p.stage == kPour) {
      e.step(pr.check_every_steps);
      if (prog) prog->set(t_stage());
      const double ratio = P.unbalanced_ratio();
      const bool settled = ratio < pr.unbalanced_force_ratio;
      prep_row(ratio);
      if ((t_stage() >= pr.pour_min_s && settled) || t_stage() >= pr.pour_max_s) {
        if (!settled) {
          p.pour_timeout = 1;
          timed_out(
              "the pour did not settle within " + std::string(kP) + ".preparation.pour_max_s = " +
              std::to_string(pr.pour_max_s) + " s: the unbalanced force ratio is " + std::to_string(ratio) +
              ", above preparation.unbalanced_force_ratio = " + std::to_string(pr.unbalanced_force_ratio));
        }
        p.prep_time_s[0] = t_stage();
        p.stage_start_step = e.step_count();
        if (pr.taps > 0) {
          p.stage = kTap;
          p.tap = 0;
          p.tap_phase = 0;
          P.start_tap_phase(p);
        } else {
          P.start_consolidation(p);
        }
        checkpoint();
      }
    } else if (p.stage == kTap) {
      e.step(std::min(pr.check_every_steps, std::max<std::int64_t>(0, p.phase_end_step - s)));
      if (prog) prog->set(t_stage());
      if (e.time_s() >= p.next_prep_row_s) prep_row(P.unbalanced_ratio());
      if (e.step_count() >= p.phase_end_step) {
        if (p.tap_phase == 0) {
          p.tap_phase = 1;
          P.start_tap_phase(p);
        } else if (++p.tap < pr.taps) {
          p.tap_phase = 0;
          P.start_tap_phase(p);
        } else {
          p.prep_time_s[1] = t_stage();
          P.start_consolidation(p);
          checkpoint();
        }
      }
    } else if (p.stage == kConsolidate) {
      e.step(pr.check_every_steps);
      if (prog) prog->set(t_stage());
      const double ratio = P.unbalanced_ratio();
      prep_row(ratio);
      const double err = std::abs(P.platen_stress() - o.shear.normal_stress_Pa) / o.shear.normal_stress_Pa;
      const bool eq = err < pr.stress_tolerance && ratio < pr.unbalanced_force_ratio;
      if ((t_stage() >= pr.consolidation_min_s && eq) || t_stage() >= pr.consolidation_max_s) {
        if (!eq) {
          p.consolidation_timeout = 1;
          timed_out("consolidation did not reach equilibrium within " + std::string(kP) +
                    ".preparation.consolidation_max_s = " + std::to_string(pr.consolidation_max_s) +
                    " s: platen stress " + std::to_string(P.platen_stress()) + " Pa against " +
                    std::to_string(o.shear.normal_stress_Pa) + " Pa, unbalanced force ratio " +
                    std::to_string(ratio));
        }
        p.prep_time_s[2] = t_stage();
        P.start_shear(p);
        write_shear_snapshot(0.0);
        p.snapshots = 1;
        if (o.output.wall_every_strain > 0) {
          record_wall_frame(rf.file(), o, P, e, p, 0);
          p.wall_frames = 1;
        }
        means.reset();
        P.sample_forces(means);
        rf.file().append_rows("/direct_shear/raw", P.shear_row(p, means), cCount);
        p.rows = 1;
        means.reset();
        checkpoint();
      }
    } else {  // shear
      const std::int64_t next_row = P.row_step(p, p.rows);
      const std::int64_t next_snap = P.snapshot_step(p, p.snapshots);
      const std::int64_t next_wall = P.wall_frame_step(p, p.wall_frames);
      const std::int64_t target =
          std::min({next_row, next_snap, next_wall, p.shear_end_step, s + pr.check_every_steps});
      // Per step: drive the lower half, step, add the wall forces to the
      // row's means. The rig touches only wall groups, so the steps run as
      // one batch (one parallel region per step).
      if (target > s) {
        P.drive(p);
        e.step(target - s, [&] {
          P.sample_forces(means);
          P.drive(p);
        });
        P.sample_forces(means);
      }
      const std::int64_t now = e.step_count();
      const double delta = P.shear_disp(p);
      if (now == next_row) {
        const auto row = P.shear_row(p, means);
        means.reset();
        rf.file().append_rows("/direct_shear/raw", row, cCount);
        ++p.rows;
        check_row(row);
        const double err = std::abs(row[cSigmaNominal] - o.shear.normal_stress_Pa) / o.shear.normal_stress_Pa;
        if (row[cGamma] >= o.output.series_every_strain * 0.999)
          p.max_stress_error = std::max(p.max_stress_error, err);
        p.max_inertial = std::max(p.max_inertial, row[cI]);
      }
      if (now == next_snap) {
        write_shear_snapshot(delta);
        ++p.snapshots;
      }
      if (now == next_wall) {
        record_wall_frame(rf.file(), o, P, e, p, p.wall_frames);
        ++p.wall_frames;
      }
      if (prog) prog->set(delta / P.geo().L);
      if (now >= p.shear_end_step && now >= next_row) p.stage = kDone;
    }
    const auto tnow = std::chrono::steady_clock::now();
    sum.stage_wall_s[stage_before] += std::chrono::duration<double>(tnow - stage_clock).count();
    stage_clock = tnow;
    if (p.stage != kDone && o.output.checkpoint_every_wall_s > 0 &&
        std::chrono::duration<double>(tnow - last_ckpt).count() >= o.output.checkpoint_every_wall_s) {
      checkpoint();
      last_ckpt = tnow;
    }
    if (opt.stop_after_step >= 0 && e.step_count() >= opt.stop_after_step && p.stage != kDone) {
      // Test hook: as a kill right after a checkpoint would leave things.
      checkpoint();
      sum.run.stopped_early = true;
      break;
    }
  }
  if (prog) prog->finish();
  detail::fill_run_summary(sum.run, e, first, t0);
  sum.packing_fraction = p.phi0;
  sum.height_m = p.h0;
  sum.normal_stress_Pa = p.sigma0;
  sum.max_stress_error = p.max_stress_error;
  sum.max_inertial_number = p.max_inertial;
  if (p.pour_timeout) warn("the pour did not settle within preparation.pour_max_s; went on regardless");
  if (p.consolidation_timeout)
    warn(
        "consolidation did not reach equilibrium within preparation.consolidation_max_s; went on regardless");
  if (p.max_inertial > 1e-3)
    warn("largest inertial number while shearing " + std::to_string(p.max_inertial) +
         " > 1e-3 (not quasi-static)");
  if (sum.run.stopped_early) {
    rf.close_unfinished();
    return sum;
  }
  const std::vector<double> table = finish_tables(rf.file(), o, P, p, sum);
  finish_wall_view(rf.file(), o, P);
  rf.publish();
  if (!csv_path.empty()) write_series_csv(csv_path, table);
  return sum;
}

}  // namespace shearlab::dem
