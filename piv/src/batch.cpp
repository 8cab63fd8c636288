// Pairs and sequences of files through the engine.
#include "shearlab/piv/batch.hpp"

#include <omp.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/core/progress.hpp"
#include "shearlab/core/xdmf.hpp"
#include "shearlab/piv/pivlab_mat.hpp"

namespace shearlab::piv {

namespace {

std::string size_text(const core::ImageF& im) {
  return std::to_string(im.width) + "x" + std::to_string(im.height);
}

void check_same_size(const core::ImageF& ref, const std::string& ref_path, const core::ImageF& im,
                     const std::string& path) {
  if (im.width == ref.width && im.height == ref.height) return;
  throw InputError("image '" + path + "' is " + size_text(im) + " px but '" + ref_path + "' is " +
                   size_text(ref) + " px: all frames must have the same size");
}

/// Refuses to overwrite existing pictures without --force.
void guard_pngs(const std::string& dir, const std::vector<std::string>& stems, bool force) {
  if (dir.empty() || force) return;
  for (const auto& s : stems)
    for (const std::string& name : piv_picture_files(s)) {
      const std::string p = dir + "/" + name;
      if (core::file_exists(p))
        throw OutputError("'" + p +
                          "' exists: pass --force to overwrite the pictures, or choose another --png folder");
    }
}

bool is_h5(const std::string& ext) { return ext == ".h5" || ext == ".hdf5"; }

void count(BatchSummary& s, const PivResult& r) {
  s.vectors += static_cast<std::size_t>(r.summary.vectors);
  s.valid += static_cast<std::size_t>(r.summary.valid);
  s.replaced += static_cast<std::size_t>(r.summary.replaced);
  if (!r.summary.passes.empty()) {
    s.beyond_quarter += static_cast<std::size_t>(r.summary.passes.front().beyond_quarter);
    s.first_window_px = std::max(s.first_window_px, r.summary.passes.front().window_px);
  }
  s.probe_max_displacement_px = std::max(s.probe_max_displacement_px, r.summary.probe_displacement_px);
}

core::PivHeader make_header(const Analyzer& an, const std::vector<std::string>& names, int w, int h,
                            const BatchOptions& b) {
  core::PivHeader hd;
  const Grid& g = an.output_grid();
  for (int j = 0; j < g.nx; ++j) hd.x_px.push_back(g.cx(j));
  for (int i = 0; i < g.ny; ++i) hd.y_px.push_back(g.cy(i));
  hd.frame_files = names;
  hd.image_width_px = w;
  hd.image_height_px = h;
  hd.calibration = b.calibration;
  hd.config_json = b.config_json;
  return hd;
}

using FrameMask = std::vector<std::uint8_t>;

// The union of a pair's two frame masks (excluded = 1).
std::unique_ptr<FrameMask> unite(const FrameMask& a, const FrameMask& b) {
  auto m = std::make_unique<FrameMask>(a);
  for (std::size_t k = 0; k < m->size(); ++k) (*m)[k] = (*m)[k] || b[k];
  return m;
}

// The pair's frame masks (MaskOptions::frame_masks_dir), united; null if none.
std::unique_ptr<FrameMask> pair_mask(const PivOptions& o, const std::string& path_a,
                                     const std::string& path_b, int width, int height) {
  if (o.mask.frame_masks_dir.empty()) return nullptr;
  return unite(load_frame_mask(o.mask.frame_masks_dir, path_a, width, height),
               load_frame_mask(o.mask.frame_masks_dir, path_b, width, height));
}

// The last two frames' decoded data, by frame index: consecutive pairs share
// a frame, so each image (and frame mask) is read once.
template <class T>
class RecentFrames {
 public:
  template <class Load>
  const T& get(int frame, Load&& load) {
    for (int c = 0; c < 2; ++c)
      if (index_[c] == frame) return value_[c];
    const int slot = index_[0] < index_[1] ? 0 : 1;
    value_[slot] = load(frame);
    index_[slot] = frame;
    return value_[slot];
  }

 private:
  int index_[2] = {-1, -1};
  T value_[2];
};

}  // namespace

std::string file_stem(const std::string& path) {
  std::string n = core::file_name(path);
  const auto dot = n.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? n : n.substr(0, dot);
}

SequencePlan plan_sequence(const std::string& folder, int stride, int first, int last) {
  if (stride < 1) throw ConfigError("--stride = " + std::to_string(stride) + " is invalid: must be >= 1");
  if (!core::is_directory(folder)) {
    if (!core::file_exists(folder))
      throw InputError("folder '" + folder + "' does not exist: check the path");
    throw InputError("'" + folder + "' is a file: give a folder of frames, or two images A B for one pair");
  }
  SequencePlan p;
  p.frame_paths = core::list_images(folder);  // InputError if none
  const int n = static_cast<int>(p.frame_paths.size());
  if (n < 2)
    throw InputError("folder '" + folder + "' holds only one image ('" + core::file_name(p.frame_paths[0]) +
                     "'): a sequence needs at least two frames");
  if (last < 0) last = n - 1;
  if (first < 0 || first >= n || last >= n || last < first) {
    std::ostringstream os;
    os << "frame range --first " << first << " --last " << last << " does not fit the " << n << " frames of '"
       << folder << "': use 0 <= first <= last <= " << n - 1;
    throw InputError(os.str());
  }
  for (int i = first; i + stride <= last; ++i) p.pairs.emplace_back(i, i + stride);
  if (p.pairs.empty()) {
    std::ostringstream os;
    os << "no pair (i, i + " << stride << ") fits the frames " << first << ".." << last << " of '" << folder
       << "': lower --stride or widen --first/--last";
    throw InputError(os.str());
  }
  return p;
}

std::string partial_path(const std::string& output) { return output + ".partial"; }

BatchSummary run_pair(const std::string& path_a, const std::string& path_b, const PivOptions& options,
                      const BatchOptions& batch) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string ext = core::extension_lower(batch.output);
  if (ext != ".csv" && ext != ".mat" && !is_h5(ext))
    throw ConfigError("output '" + batch.output + "' must end in .csv, .h5 (HDF5) or .mat (PIVlab)");
  options.validate();
  std::string format_a, format_b;
  if (options.mask.auto_static) require_static_frames(2);
  const core::ImageF a = load_image(path_a, &format_a);
  const core::ImageF b = load_image(path_b, &format_b);
  check_same_format(format_a, path_a, format_b, path_b);
  check_same_size(a, path_a, b, path_b);
  Analyzer an(options, a.width, a.height);
  core::guard_output(batch.output, batch.force);
  if (is_h5(ext)) core::guard_output(core::xdmf_sidecar_path(batch.output), batch.force);
  const std::string stem = file_stem(path_a);
  guard_pngs(batch.png_dir, {stem}, batch.force);
  if (!options.mask.frame_masks_dir.empty())
    for (const std::string* f : {&path_a, &path_b}) frame_mask_path(options.mask.frame_masks_dir, *f);

  const PivResult r = an.analyze(a, b, true, pair_mask(options, path_a, path_b, a.width, a.height).get());
  core::PivPair p;
  p.frame_a = 0;
  p.frame_b = 1;
  p.file_a = core::file_name(path_a);
  p.file_b = core::file_name(path_b);
  p.field = r.field;
  if (ext == ".csv") {
    write_piv_csv(batch.output, r.field);
  } else if (ext == ".mat") {
    write_pivlab_mat(batch.output, {p}, batch.calibration);
  } else {
    core::AtomicPath out(batch.output);
    {
      auto w = core::PivFileWriter::create(out.temp(),
                                           make_header(an, {p.file_a, p.file_b}, a.width, a.height, batch));
      w.write_pair(0, p);
      w.close();
    }
    // The sidecar first, from the temporary: a failure publishes neither.
    core::write_piv_xdmf(out.temp(), batch.output);
    out.commit();
  }
  if (!batch.png_dir.empty()) write_piv_pngs(batch.png_dir, stem, a, r.field);
  BatchSummary s;
  s.pairs_total = s.pairs_computed = 1;
  count(s, r);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

namespace {

/// Where the pairs of a sequence go: one HDF5 file, one PIVlab .mat file
/// (built through a partial HDF5 file) or one CSV per pair in a folder.
class SequenceStore {
 public:
  virtual ~SequenceStore() = default;
  virtual bool done(int k) const = 0;
  virtual void write(int k, const core::PivPair& p) = 0;
  /// After the last pair: the output appears complete.
  virtual void finish() = 0;
  /// The run failed before any pair was stored.
  virtual void abandon() {}
  bool resumed = false;
};

/// One HDF5 file written pair by pair into "<output>.partial" and renamed
/// (or, for a .mat output, converted) when complete.
class H5Store : public SequenceStore {
 public:
  H5Store(const BatchOptions& batch, const core::PivHeader& header, bool to_mat)
      : output_(batch.output),
        partial_(partial_path(batch.output)),
        to_mat_(to_mat),
        calibration_(header.calibration) {
    auto check_frames = [&](const std::string& path) {
      const auto old = core::read_piv_header(path);
      if (old.frame_files != header.frame_files || old.x_px != header.x_px || old.y_px != header.y_px)
        throw InputError(
            "'" + path +
            "' was written for other frames of this folder (files added, removed or renamed): pass "
            "--force to start it over, or choose another output");
    };
    // Checked read-only before the file is opened for writing: a refused
    // resume leaves it as it was, modification time included.
    auto resume_from = [&](const std::string& path) {
      core::PivFileWriter::check_resumable(path, batch.config_json);
      check_frames(path);
      writer_.emplace(core::PivFileWriter::resume(path, batch.config_json));
      writing_ = path;
      resumed = true;
    };
    if (to_mat) core::guard_output(output_, batch.force);  // a finished .mat cannot be resumed
    if (!batch.force && core::file_exists(partial_)) {
      resume_from(partial_);
    } else if (!to_mat && !batch.force && core::file_exists(output_)) {
      // A finished file of this configuration (or one completed in place by an
      // older version): add what is missing in place.
      resume_from(output_);
    } else {
      // A sidecar without its .h5 is someone else's file.
      if (!to_mat && !core::file_exists(output_))
        core::guard_output(core::xdmf_sidecar_path(output_), batch.force);
      core::guard_output(partial_, true);
      std::remove(partial_.c_str());
      writer_.emplace(core::PivFileWriter::create(partial_, header));
      writing_ = partial_;
      created_ = true;
    }
  }
  bool done(int k) const override { return writer_->done().count(k) > 0; }
  void write(int k, const core::PivPair& p) override { writer_->write_pair(k, p); }
  void abandon() override {
    // A fresh partial file that holds no finished pair is removed: a failure
    // on the first frames leaves nothing behind (later failures leave a
    // resumable partial file, and the previous output untouched).
    if (!created_) return;
    writer_->close();
    std::remove(partial_.c_str());
  }
  void finish() override {
    writer_->close();
    if (to_mat_) {
      write_pivlab_mat(output_, core::read_piv_pairs(partial_), calibration_);
      std::remove(partial_.c_str());
      return;
    }
    // The sidecar before the rename: a failure leaves the partial file to
    // resume from and the previous output as it was. Also after a resume
    // that had nothing to do.
    core::write_piv_xdmf(writing_, output_);
    if (writing_ == partial_) {
      std::error_code ec;
      std::filesystem::rename(partial_, output_, ec);
      if (ec)
        throw OutputError("cannot publish '" + output_ + "' (" + core::write_failure_reason(ec.value()) +
                          "): the finished pairs stay in '" + partial_ + "' for a resume");
    }
  }

 private:
  std::string output_, partial_;
  bool to_mat_;
  core::Calibration calibration_;
  std::optional<core::PivFileWriter> writer_;
  std::string writing_;   // the file the pairs go to
  bool created_ = false;  // a fresh partial file
};

/// One CSV per pair in a folder, with the manifest kCsvManifest that records
/// the configuration and the frames: a run with the same manifest skips the
/// pairs whose CSV exists; any other run needs --force.
class CsvDirStore : public SequenceStore {
 public:
  CsvDirStore(const SequencePlan& plan, const BatchOptions& batch, const std::vector<std::string>& names)
      : dir_(batch.output) {
    core::Json m;
    m["schema"] = "shearlab.piv.csv_folder";
    m["config"] = core::Json::parse(batch.config_json);
    m["frames"] = names;
    const std::string manifest = dir_ + "/" + kCsvManifest;
    for (const auto& pr : plan.pairs) paths_.push_back(dir_ + "/" + pair_csv_name(plan, pr));
    if (!batch.force && core::file_exists(manifest)) {
      core::Json old;
      try {
        old = core::Json::parse(read_text(manifest));
      } catch (const std::exception&) {
      }
      if (old != m)
        throw InputError("'" + manifest +
                         "' records another configuration or other frames: pass --force to rewrite the "
                         "folder's CSVs, or choose another output folder");
      resumed = true;
      for (std::size_t k = 0; k < paths_.size(); ++k)
        if (core::file_exists(paths_[k])) done_.insert(static_cast<int>(k));
    } else {
      // --force: this run's old CSVs go before the new manifest, so a killed
      // rebuild can never resume onto results of the previous configuration.
      for (const auto& path : paths_) {
        core::guard_output(path, batch.force);
        std::remove(path.c_str());
      }
      core::ensure_dir(dir_);
      core::write_text_atomic(manifest, m.dump(2) + "\n");
    }
  }
  bool done(int k) const override { return done_.count(k) > 0; }
  void write(int k, const core::PivPair& p) override {
    write_piv_csv(paths_[static_cast<std::size_t>(k)], p.field);
  }
  void finish() override {}

 private:
  static std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string dir_;
  std::vector<std::string> paths_;
  std::set<int> done_;
};

}  // namespace

bool is_folder_output(const std::string& output) {
  return !output.empty() && (output.back() == '/' || core::is_directory(output));
}

std::string pair_csv_name(const SequencePlan& plan, const std::pair<int, int>& pair) {
  return file_stem(plan.frame_paths[static_cast<std::size_t>(pair.first)]) + "__" +
         file_stem(plan.frame_paths[static_cast<std::size_t>(pair.second)]) + ".csv";
}

BatchSummary run_sequence(const SequencePlan& plan, const PivOptions& options, const BatchOptions& batch) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string ext = core::extension_lower(batch.output);
  const bool folder = is_folder_output(batch.output);
  if (ext == ".csv" && !folder)
    throw ConfigError(
        "output '" + batch.output +
        "' is one CSV file, but a folder of frames gives one field per pair: name an output folder "
        "for one CSV per pair (e.g. -o '" +
        batch.output.substr(0, batch.output.size() - 4) + "/'), or a .h5 or .mat file");
  if (!folder && !is_h5(ext) && ext != ".mat")
    throw ConfigError("output '" + batch.output +
                      "' must end in .h5 (one HDF5 file) or .mat (PIVlab), or be a folder ending in '/' (one "
                      "CSV per pair)");
  options.validate();
  const std::string& first_path = plan.frame_paths[plan.pairs.front().first];
  std::string first_format;
  const core::ImageF first = load_image(first_path, &first_format);
  Analyzer an(options, first.width, first.height);
  std::vector<std::string> names;
  for (const auto& p : plan.frame_paths) names.push_back(core::file_name(p));
  const core::PivHeader header = make_header(an, names, first.width, first.height, batch);

  BatchSummary s;
  s.pairs_total = static_cast<int>(plan.pairs.size());
  std::unique_ptr<SequenceStore> store_to;
  if (folder)
    store_to = std::make_unique<CsvDirStore>(plan, batch, names);
  else
    store_to = std::make_unique<H5Store>(batch, header, ext == ".mat");
  s.resumed = store_to->resumed;
  std::vector<int> todo;
  std::vector<std::string> stems;
  for (int k = 0; k < s.pairs_total; ++k) {
    if (store_to->done(k)) {
      ++s.pairs_skipped;
      continue;
    }
    todo.push_back(k);
    stems.push_back(file_stem(plan.frame_paths[plan.pairs[k].first]));
  }
  guard_pngs(batch.png_dir, stems, batch.force);
  // Every frame to analyse has its mask, before anything is written.
  if (!options.mask.frame_masks_dir.empty())
    for (int k : todo)
      for (int f : {plan.pairs[k].first, plan.pairs[k].second})
        frame_mask_path(options.mask.frame_masks_dir, plan.frame_paths[f]);

  core::Progress progress("piv", static_cast<double>(todo.size()), "pairs", batch.progress && !todo.empty());
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const bool across_pairs = threads > 1 && todo.size() >= 2 * static_cast<std::size_t>(threads);

  auto load_checked = [&](int frame) {
    const std::string& path = plan.frame_paths[frame];
    std::string format;
    core::ImageF im = load_image(path, &format);
    check_same_format(first_format, first_path, format, path);
    check_same_size(first, first_path, im, path);
    return im;
  };
  auto store = [&](int k, const core::ImageF& a, const PivResult& r) {
    core::PivPair p;
    p.frame_a = plan.pairs[k].first;
    p.frame_b = plan.pairs[k].second;
    p.file_a = names[p.frame_a];
    p.file_b = names[p.frame_b];
    p.field = r.field;
    store_to->write(k, p);
    if (!batch.png_dir.empty())
      write_piv_pngs(batch.png_dir, file_stem(plan.frame_paths[p.frame_a]), a, r.field);
    count(s, r);
    ++s.pairs_computed;
  };

  try {
    // The static regions (mask.auto_static) from the frames the pairs span,
    // once, and added to every pair's own mask.
    std::unique_ptr<FrameMask> still;
    if (options.mask.auto_static && !todo.empty()) {
      const int lo = plan.pairs.front().first, hi = plan.pairs.back().second;
      still = std::make_unique<FrameMask>(static_mask(
          options.mask, hi - lo + 1, [&](int i) { return load_checked(lo + i); }, first.width, first.height));
      s.static_frames = std::min(hi - lo + 1, options.mask.auto_static_frames);
      for (std::uint8_t e : *still) s.static_masked_px += e;
      s.static_masked_share = double(s.static_masked_px) / double(still->size());
    }
    // A pair's mask: its frames' masks (if any) and the static regions.
    auto with_static = [&](std::unique_ptr<FrameMask> pm) {
      if (!still) return pm;
      return pm ? unite(*pm, *still) : std::make_unique<FrameMask>(*still);
    };
    if (across_pairs) {
      // One pair per thread; HDF5 and the pictures are written one at a time.
      // Of several failures the earliest pair's is reported (pairs start in
      // order), so a bad frame is named as the sequential run names it.
      std::exception_ptr error;
      std::size_t error_at = todo.size();
      std::atomic<bool> failed{false};
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
      for (std::size_t t = 0; t < todo.size(); ++t) {
        if (failed.load()) continue;
        try {
          const int k = todo[t];
          const core::ImageF a = load_checked(plan.pairs[k].first);
          const core::ImageF b = load_checked(plan.pairs[k].second);
          const auto pm = with_static(pair_mask(options, plan.frame_paths[plan.pairs[k].first],
                                                plan.frame_paths[plan.pairs[k].second], a.width, a.height));
          const PivResult r = an.analyze(a, b, false, pm.get());
#pragma omp critical(shearlab_piv_store)
          store(k, a, r);
          progress.advance();
        } catch (...) {
#pragma omp critical(shearlab_piv_error)
          if (t < error_at) {
            error = std::current_exception();
            error_at = t;
          }
          failed = true;
        }
      }
      if (error) std::rethrow_exception(error);
    } else {
      RecentFrames<core::ImageF> images;
      RecentFrames<FrameMask> masks;
      auto load_mask = [&](int frame) {
        return load_frame_mask(options.mask.frame_masks_dir, plan.frame_paths[frame], first.width,
                               first.height);
      };
      for (int k : todo) {
        const core::ImageF a_copy = images.get(plan.pairs[k].first, load_checked);  // B's may evict A's slot
        const core::ImageF& b = images.get(plan.pairs[k].second, load_checked);
        std::unique_ptr<FrameMask> pm;
        if (!options.mask.frame_masks_dir.empty()) {
          const FrameMask ma = masks.get(plan.pairs[k].first, load_mask);  // a copy, as A's image
          pm = unite(ma, masks.get(plan.pairs[k].second, load_mask));
        }
        pm = with_static(std::move(pm));
        const PivResult r = an.analyze(a_copy, b, true, pm.get());
        store(k, a_copy, r);
        progress.advance();
      }
    }
  } catch (...) {
    if (s.pairs_computed == 0) store_to->abandon();
    throw;
  }
  store_to->finish();
  progress.finish();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace shearlab::piv
