// Pairs and sequences of files through the engine.
#include "shearlab/piv/batch.hpp"

#include <filesystem>
#include <omp.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/progress.hpp"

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
    for (const char* kind : {"_quiver.png", "_magnitude.png", "_u.png", "_v.png"}) {
      const std::string p = dir + "/" + s + kind;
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
  if (ext != ".csv" && !is_h5(ext))
    throw ConfigError("output '" + batch.output + "' must end in .csv or .h5 (HDF5)");
  options.validate();
  const core::ImageF a = load_image(path_a);
  const core::ImageF b = load_image(path_b);
  check_same_size(a, path_a, b, path_b);
  Analyzer an(options, a.width, a.height);
  core::guard_output(batch.output, batch.force);
  const std::string stem = file_stem(path_a);
  guard_pngs(batch.png_dir, {stem}, batch.force);

  const PivResult r = an.analyze(a, b);
  if (ext == ".csv") {
    write_piv_csv(batch.output, r.field);
  } else {
    core::AtomicPath out(batch.output);
    {
      auto w = core::PivFileWriter::create(
          out.temp(),
          make_header(an, {core::file_name(path_a), core::file_name(path_b)}, a.width, a.height, batch));
      core::PivPair p;
      p.frame_a = 0;
      p.frame_b = 1;
      p.file_a = core::file_name(path_a);
      p.file_b = core::file_name(path_b);
      p.field = r.field;
      w.write_pair(0, p);
      w.close();
    }
    out.commit();
  }
  if (!batch.png_dir.empty()) write_piv_pngs(batch.png_dir, stem, a, r.field);
  BatchSummary s;
  s.pairs_total = s.pairs_computed = 1;
  count(s, r);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

BatchSummary run_sequence(const SequencePlan& plan, const PivOptions& options, const BatchOptions& batch) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string ext = core::extension_lower(batch.output);
  if (!is_h5(ext))
    throw ConfigError("output '" + batch.output +
                      "' must end in .h5: a sequence is written as one HDF5 file");
  options.validate();
  const std::string& first_path = plan.frame_paths[plan.pairs.front().first];
  const core::ImageF first = load_image(first_path);
  Analyzer an(options, first.width, first.height);
  std::vector<std::string> names;
  for (const auto& p : plan.frame_paths) names.push_back(core::file_name(p));
  const core::PivHeader header = make_header(an, names, first.width, first.height, batch);

  BatchSummary s;
  s.pairs_total = static_cast<int>(plan.pairs.size());
  // A sequence is built under "<output>.partial" and renamed to the output
  // when its last pair is done, so the output path only ever holds a complete
  // file. A killed run leaves the partial file, and the next run resumes it.
  const std::string partial = partial_path(batch.output);
  auto check_frames = [&](const std::string& path) {
    const auto old = core::read_piv_header(path);
    if (old.frame_files != names || old.x_px != header.x_px || old.y_px != header.y_px)
      throw InputError(
          "'" + path +
          "' was written for other frames of this folder (files added, removed or renamed): pass "
          "--force to start it over, or choose another output");
  };
  std::optional<core::PivFileWriter> writer;
  std::string writing;      // the file the pairs go to
  bool created = false;     // a fresh partial file
  if (!batch.force && core::file_exists(partial)) {
    writer.emplace(core::PivFileWriter::resume(partial, batch.config_json));
    check_frames(partial);
    writing = partial;
    s.resumed = true;
  } else if (!batch.force && core::file_exists(batch.output)) {
    // A finished file of this configuration (or one completed in place by an
    // older version): add what is missing in place.
    writer.emplace(core::PivFileWriter::resume(batch.output, batch.config_json));
    check_frames(batch.output);
    writing = batch.output;
    s.resumed = true;
  } else {
    core::guard_output(partial, true);
    std::remove(partial.c_str());
    writer.emplace(core::PivFileWriter::create(partial, header));
    writing = partial;
    created = true;
  }
  std::vector<int> todo;
  std::vector<std::string> stems;
  for (int k = 0; k < s.pairs_total; ++k) {
    if (writer->done().count(k)) {
      ++s.pairs_skipped;
      continue;
    }
    todo.push_back(k);
    stems.push_back(file_stem(plan.frame_paths[plan.pairs[k].first]));
  }
  guard_pngs(batch.png_dir, stems, batch.force);

  core::Progress progress("piv", static_cast<double>(todo.size()), "pairs", batch.progress && !todo.empty());
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const bool across_pairs = threads > 1 && todo.size() >= 2 * static_cast<std::size_t>(threads);

  auto load_checked = [&](int frame) {
    const std::string& path = plan.frame_paths[frame];
    core::ImageF im = load_image(path);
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
    writer->write_pair(k, p);
    if (!batch.png_dir.empty())
      write_piv_pngs(batch.png_dir, file_stem(plan.frame_paths[p.frame_a]), a, r.field);
    count(s, r);
    ++s.pairs_computed;
  };

  try {
    if (across_pairs) {
      // One pair per thread; HDF5 and the pictures are written one at a time.
      std::exception_ptr error;
      std::atomic<bool> failed{false};
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
      for (std::size_t t = 0; t < todo.size(); ++t) {
        if (failed.load()) continue;
        try {
          const int k = todo[t];
          const core::ImageF a = load_checked(plan.pairs[k].first);
          const core::ImageF b = load_checked(plan.pairs[k].second);
          const PivResult r = an.analyze(a, b, false);
#pragma omp critical(shearlab_piv_store)
          store(k, a, r);
          progress.advance();
        } catch (...) {
#pragma omp critical(shearlab_piv_error)
          if (!error) error = std::current_exception();
          failed = true;
        }
      }
      if (error) std::rethrow_exception(error);
    } else {
      // Consecutive pairs share frames: keep the last two decoded.
      int cached_index[2] = {-1, -1};
      core::ImageF cached[2];
      auto get = [&](int frame) -> const core::ImageF& {
        for (int c = 0; c < 2; ++c)
          if (cached_index[c] == frame) return cached[c];
        const int slot = cached_index[0] < cached_index[1] ? 0 : 1;
        cached[slot] = load_checked(frame);
        cached_index[slot] = frame;
        return cached[slot];
      };
      for (int k : todo) {
        const core::ImageF& a = get(plan.pairs[k].first);
        const core::ImageF a_copy = a;  // `get` for B may evict A's slot
        const core::ImageF& b = get(plan.pairs[k].second);
        const PivResult r = an.analyze(a_copy, b, true);
        store(k, a_copy, r);
        progress.advance();
      }
    }
  } catch (...) {
    // A fresh partial file that holds no finished pair is removed: a failure
    // on the first frames leaves nothing behind (later failures leave a
    // resumable partial file, and the previous output untouched).
    if (created && s.pairs_computed == 0) {
      writer->close();
      std::remove(partial.c_str());
    }
    throw;
  }
  writer->close();
  if (writing == partial) {
    std::error_code ec;
    std::filesystem::rename(partial, batch.output, ec);
    if (ec)
      throw OutputError("cannot move '" + partial + "' to '" + batch.output + "': " + ec.message());
  }
  progress.finish();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace shearlab::piv
