// The run-file lifecycle (run_file.hpp): guard, partial file, checkpoints,
// resume, publish.
#include "run_file.hpp"

#include <filesystem>

#include "run_io.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"

namespace shearlab::dem::detail {

namespace fs = std::filesystem;

namespace {

/// Copies src to dst through a temporary name and a rename (atomic).
void copy_atomic(const std::string& src, const std::string& dst) {
  const std::string tmp = dst + ".tmp";
  std::error_code ec;
  fs::copy_file(src, tmp, fs::copy_options::overwrite_existing, ec);
  if (ec) throw OutputError("cannot write checkpoint '" + tmp + "': " + ec.message());
  fs::rename(tmp, dst, ec);
  if (ec) throw OutputError("cannot move '" + tmp + "' to '" + dst + "': " + ec.message());
}

}  // namespace

RunFile::RunFile(const RunOptions& opt, const core::Json& config)
    : output_(opt.output_path),
      partial_(opt.output_path + ".partial"),
      ckpt_(opt.output_path + ".ckpt"),
      xmf_(fs::path(opt.output_path).replace_extension(".xmf").string()),
      config_(config.dump()),
      resume_(opt.resume) {
  if (output_.empty()) throw ConfigError("no output file given: pass -o run.h5");
  core::guard_output(output_, opt.force);
}

bool RunFile::open(const std::function<void(core::H5File&)>& create,
                   const std::function<void(const core::H5File&)>& load) {
  if (resume_ && core::file_exists(ckpt_)) {
    {
      auto c = core::H5File::open(ckpt_);
      if (c.attr_string("/", "config_json") != config_)
        throw InputError("checkpoint '" + ckpt_ +
                         "' was written for a different configuration: rerun without --resume (or restore "
                         "the original scene and --set options)");
    }
    std::error_code ec;
    fs::copy_file(ckpt_, partial_, fs::copy_options::overwrite_existing, ec);
    if (ec) throw OutputError("cannot copy '" + ckpt_ + "' to '" + partial_ + "': " + ec.message());
    file_.emplace(core::H5File::open(partial_, true));
    load(*file_);
    resumed_ = true;
    return true;
  }
  file_.emplace(core::H5File::create(partial_));
  file_->stamp_root(kDemSchema, kDemSchemaVersion, config_);
  create(*file_);
  return false;
}

void RunFile::checkpoint(const std::function<void(core::H5File&)>& save) {
  auto& f = *file_;
  if (f.exists("/checkpoint")) f.remove("/checkpoint");
  save(f);
  f.close();
  copy_atomic(partial_, ckpt_);
  file_.emplace(core::H5File::open(partial_, true));
}

void RunFile::close_unfinished() { file_->close(); }

void RunFile::publish() {
  auto& f = *file_;
  if (f.exists("/checkpoint")) f.remove("/checkpoint");
  f.close();
  std::error_code ec;
  fs::rename(partial_, output_, ec);
  if (ec) throw OutputError("cannot move '" + partial_ + "' to '" + output_ + "': " + ec.message());
  fs::remove(ckpt_, ec);
  write_xdmf(output_, xmf_);
}

}  // namespace shearlab::dem::detail
