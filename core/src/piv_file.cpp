#include "shearlab/core/piv_file.hpp"

#include <cstdio>
#include <cstdlib>

#include "shearlab/core/error.hpp"

namespace shearlab::core {

std::string piv_pair_group(std::int64_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "/pairs/%06lld", static_cast<long long>(index));
  return buf;
}

const Fields<Calibration>& calibration_fields() {
  static const Fields<Calibration> table = [] {
    Fields<Calibration> f;
    f.add("mm_per_px", &Calibration::mm_per_px, "mm/px", "Image scale; 0 = not given").range(closed(0, 1e6));
    f.add("frame_interval_s", &Calibration::frame_interval_s, "s", "Time between frames; 0 = not given")
        .range(closed(0, 1e9));
    f.add("shear_speed_mm_per_s", &Calibration::shear_speed_mm_per_s, "mm/s",
          "Speed of the moving half of the shear box; 0 = not given")
        .range(closed(0, 1e6));
    return f;
  }();
  return table;
}

PivFileWriter::PivFileWriter(H5File file) : file_(std::move(file)) {}

PivFileWriter PivFileWriter::create(const std::string& path, const PivHeader& h) {
  PivFileWriter w(H5File::create(path));
  auto& f = w.file_;
  f.stamp_root(kPivSchema, kPivSchemaVersion, h.config_json);
  f.write("/grid/x", h.x_px);
  f.set_attr("/grid/x", "units", "px");
  f.write("/grid/y", h.y_px);
  f.set_attr("/grid/y", "units", "px");
  f.write("/frames/files", h.frame_files);
  f.set_attr("/", "image_width_px", static_cast<std::int64_t>(h.image_width_px));
  f.set_attr("/", "image_height_px", static_cast<std::int64_t>(h.image_height_px));
  f.set_attr("/", "mm_per_px", h.calibration.mm_per_px);
  f.set_attr("/", "frame_interval_s", h.calibration.frame_interval_s);
  f.set_attr("/", "shear_speed_mm_per_s", h.calibration.shear_speed_mm_per_s);
  f.create_group("/pairs");
  f.flush();
  w.calibration_ = h.calibration;
  return w;
}

void PivFileWriter::check_resumable(const std::string& path, const std::string& expected_config_json) {
  const H5File f = H5File::open(path);
  f.require_schema(kPivSchema, kPivSchemaVersion);
  if (f.attr_string("/", "config_json") != expected_config_json)
    throw InputError("'" + path +
                     "' was written with a different configuration: pass --force to start it over, "
                     "or choose another output");
}

PivFileWriter PivFileWriter::resume(const std::string& path, const std::string& expected_config_json) {
  // Opening for writing stamps the file: refuse before that.
  check_resumable(path, expected_config_json);
  PivFileWriter w(H5File::open(path, true));
  auto& f = w.file_;
  w.calibration_.mm_per_px = f.attr_double("/", "mm_per_px");
  w.calibration_.frame_interval_s = f.attr_double("/", "frame_interval_s");
  if (f.has_attr("/", "shear_speed_mm_per_s"))
    w.calibration_.shear_speed_mm_per_s = f.attr_double("/", "shear_speed_mm_per_s");
  for (const auto& name : f.list("/pairs")) {
    // A pair group counts only once its last dataset was written.
    if (f.has_attr("/pairs/" + name, "complete")) w.done_.insert(std::strtoll(name.c_str(), nullptr, 10));
  }
  return w;
}

void PivFileWriter::write_pair(std::int64_t index, const PivPair& p) {
  const std::string g = piv_pair_group(index);
  file_.remove(g);
  file_.create_group(g);
  const auto& fld = p.field;
  std::vector<std::size_t> dims{fld.ny(), fld.nx()};
  file_.write(g + "/u", fld.u, dims);
  file_.set_attr(g + "/u", "units", "px");
  file_.write(g + "/v", fld.v, dims);
  file_.set_attr(g + "/v", "units", "px");
  file_.write(g + "/valid", fld.valid, dims);
  for (const auto& [name, values] : fld.extra) {
    file_.write(g + "/" + name, values, dims);
    // A channel named ..._px (the uncertainty) is a length in px.
    if (name.size() > 3 && name.compare(name.size() - 3, 3, "_px") == 0)
      file_.set_attr(g + "/" + name, "units", "px");
  }
  if (calibration_.has_length()) {
    // Physical copies for users who never want to think in pixels.
    std::vector<double> um(fld.u), vm(fld.v);
    double s = calibration_.mm_per_px;
    double t = calibration_.has_time() ? calibration_.frame_interval_s * double(p.frame_b - p.frame_a) : 0.0;
    for (auto& a : um) a *= t > 0 ? s / t : s;
    for (auto& a : vm) a *= t > 0 ? s / t : s;
    const char* unit = t > 0 ? "mm/s" : "mm";
    file_.write(g + (t > 0 ? "/vx_mm_per_s" : "/u_mm"), um, dims);
    file_.set_attr(g + (t > 0 ? "/vx_mm_per_s" : "/u_mm"), "units", unit);
    file_.write(g + (t > 0 ? "/vy_mm_per_s" : "/v_mm"), vm, dims);
    file_.set_attr(g + (t > 0 ? "/vy_mm_per_s" : "/v_mm"), "units", unit);
    if (t > 0 && calibration_.has_shear_speed()) {
      // Velocity as a fraction of the shear speed (1 = moving with the box half).
      for (auto& a : um) a /= calibration_.shear_speed_mm_per_s;
      for (auto& a : vm) a /= calibration_.shear_speed_mm_per_s;
      file_.write(g + "/vx_norm", um, dims);
      file_.set_attr(g + "/vx_norm", "units", "1 (velocity / shear_speed_mm_per_s)");
      file_.write(g + "/vy_norm", vm, dims);
      file_.set_attr(g + "/vy_norm", "units", "1 (velocity / shear_speed_mm_per_s)");
    }
  }
  file_.set_attr(g, "frame_a", p.frame_a);
  file_.set_attr(g, "frame_b", p.frame_b);
  file_.set_attr(g, "file_a", p.file_a);
  file_.set_attr(g, "file_b", p.file_b);
  file_.set_attr(g, "complete", static_cast<std::int64_t>(1));
  file_.flush();
  done_.insert(index);
}

PivHeader read_piv_header(const std::string& path) {
  H5File f = H5File::open(path);
  f.require_schema(kPivSchema, kPivSchemaVersion);
  PivHeader h;
  h.x_px = f.read_double("/grid/x");
  h.y_px = f.read_double("/grid/y");
  h.frame_files = f.read_strings("/frames/files");
  h.image_width_px = static_cast<int>(f.attr_int("/", "image_width_px"));
  h.image_height_px = static_cast<int>(f.attr_int("/", "image_height_px"));
  h.calibration.mm_per_px = f.attr_double("/", "mm_per_px");
  h.calibration.frame_interval_s = f.attr_double("/", "frame_interval_s");
  if (f.has_attr("/", "shear_speed_mm_per_s"))
    h.calibration.shear_speed_mm_per_s = f.attr_double("/", "shear_speed_mm_per_s");
  // An infinite scale would turn every length into inf and every width into NaN downstream.
  Violations bad;
  calibration_fields().check(h.calibration, "calibration", bad);
  if (!bad.empty()) {
    std::string what;
    for (const auto& m : bad.messages()) what += (what.empty() ? "" : "; ") + m;
    throw InputError("'" + path + "' holds an invalid calibration (" + what +
                     "): run shearlab piv again with valid --mm-per-px / --frame-interval-s");
  }
  h.config_json = f.attr_string("/", "config_json");
  return h;
}

std::vector<PivPair> read_piv_pairs(const std::string& path) {
  PivHeader h = read_piv_header(path);
  H5File f = H5File::open(path);
  std::vector<PivPair> pairs;
  for (const auto& name : f.list("/pairs")) {
    const std::string g = "/pairs/" + name;
    if (!f.has_attr(g, "complete")) continue;  // interrupted pair
    PivPair p;
    p.frame_a = f.attr_int(g, "frame_a");
    p.frame_b = f.attr_int(g, "frame_b");
    p.file_a = f.attr_string(g, "file_a");
    p.file_b = f.attr_string(g, "file_b");
    auto& fld = p.field;
    fld.x = h.x_px;
    fld.y = h.y_px;
    fld.u = f.read_double(g + "/u");
    fld.v = f.read_double(g + "/v");
    fld.valid = f.read_uint8(g + "/valid");
    for (const auto& member : f.list(g)) {
      if (member == "u" || member == "v" || member == "valid" || member == "u_mm" || member == "v_mm" ||
          member == "vx_mm_per_s" || member == "vy_mm_per_s" || member == "vx_norm" || member == "vy_norm")
        continue;
      fld.extra[member] = f.read_double(g + "/" + member);
    }
    fld.length_unit = "px";
    fld.time_unit = "pair";
    fld.check("'" + path + "' " + g);
    pairs.push_back(std::move(p));
  }
  return pairs;
}

}  // namespace shearlab::core
