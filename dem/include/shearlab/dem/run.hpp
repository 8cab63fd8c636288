// Running a scene to an HDF5 file: observers every N steps (time series,
// snapshots with contact lists), periodic checkpoints and restart, an XDMF
// sidecar for ParaView. This is what `shearlab dem run` calls.
//
// Files for `-o run.h5`:
//   run.h5.partial  the output being written (renamed to run.h5 at the end)
//   run.h5.ckpt     the last checkpoint: a copy of the partial output at the
//                   checkpoint step plus /checkpoint (the engine's full state);
//                   written under a temporary name and renamed, so a run
//                   killed at any moment leaves a usable one
//   run.xmf         XDMF sidecar for the snapshots (written at the end)
// A resumed run (resume = true) continues from run.h5.ckpt and ends with the
// same run.h5, bit for bit, as an uninterrupted run with the same threads.
#pragma once

#include <cstdint>
#include <string>

#include "shearlab/core/json_options.hpp"
#include "shearlab/dem/engine.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::dem {

struct RunOptions {
  std::string output_path;
  bool force = false;    ///< overwrite an existing output
  bool resume = false;   ///< continue from <output>.ckpt when it exists
  bool progress = true;  ///< progress line on stderr
  /// Test hook: stop right after this step as a kill would (the partial
  /// output and checkpoint stay, nothing is finalised); < 0 = off.
  std::int64_t stop_after_step = -1;
};

struct RunSummary {
  std::int64_t steps = 0;  ///< steps taken by this invocation
  std::int64_t final_step = 0;
  double simulated_s = 0;
  double wall_s = 0;
  double particle_steps_per_s = 0;
  bool resumed = false;
  std::int64_t resumed_from_step = 0;
  bool stopped_early = false;
  EngineInfo info;
  StageTimes times;
};

/// Schema name and version of the files written here.
inline constexpr const char* kDemSchema = "shearlab.dem";
/// 2: the direct shear series and preparation rows are compound tables
/// (columns by name), no longer [nrow, ncol] matrices with a column list.
inline constexpr int kDemSchemaVersion = 2;

/// Runs scene.time.steps steps writing the output described above. config is
/// the complete configuration recorded in the file (and compared on resume).
RunSummary run_scene(const Scene& scene, const core::Json& config, const RunOptions& options);

/// One-paragraph human summary of the engine set-up (bead count, dt, limit).
std::string describe(const EngineInfo& info);

/// "pair 1.20 s, walls 0.10 s, links 0.05 s, gather+kick 0.08 s, integrate
/// 0.10 s, neighbour 0.02 s": the time of each pass of the step.
std::string describe(const StageTimes& times);

}  // namespace shearlab::dem
