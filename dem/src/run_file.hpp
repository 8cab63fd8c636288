// The life of one run's output file, shared by dem::run_scene and the direct
// shear protocol (internal to the dem library):
//
//   RunFile rf(options, config_json);            // refuses an existing output
//   rf.open([&](H5File& f) { ...new file... },   // or resumes from run.h5.ckpt
//           [&](const H5File& f) { ...load engine and protocol state... });
//   ... rf.file().append_rows(...) ...
//   rf.checkpoint([&](H5File& f) { e.save_state(f, "/checkpoint"); });
//   rf.publish();                                // .partial -> run.h5, .ckpt gone, run.xmf
//
// Files for `-o run.h5`: run.h5.partial while running, run.h5.ckpt (the last
// checkpoint: a copy of the partial file holding /checkpoint, written under a
// temporary name and renamed, so a kill at any moment leaves a usable one),
// run.xmf (XDMF sidecar, written on publish).
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/dem/run.hpp"

namespace shearlab::dem::detail {

class RunFile {
 public:
  /// Refuses an empty output path, and an existing output without force.
  RunFile(const RunOptions& options, const core::Json& config);

  /// Resumes from the checkpoint when options.resume and it exists (the
  /// configuration must be the one it was written for; then load reads the
  /// state), else creates the partial file, stamps it (schema, version,
  /// config) and calls create. Returns true when resumed.
  bool open(const std::function<void(core::H5File&)>& create,
            const std::function<void(const core::H5File&)>& load);

  core::H5File& file() { return *file_; }
  bool resumed() const { return resumed_; }

  /// Replaces /checkpoint by what save writes there and publishes the file
  /// as the checkpoint.
  void checkpoint(const std::function<void(core::H5File&)>& save);

  /// A run stopped before its end: closes the partial file and leaves it and
  /// the checkpoint as a kill would.
  void close_unfinished();

  /// The end of a run: removes /checkpoint, closes, renames the partial file
  /// to the output, removes the checkpoint and writes the XDMF sidecar.
  void publish();

  const std::string& output() const { return output_; }

 private:
  std::string output_, partial_, ckpt_, xmf_, config_;
  bool resume_ = false, resumed_ = false;
  std::optional<core::H5File> file_;
};

}  // namespace shearlab::dem::detail
