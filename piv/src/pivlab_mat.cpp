// PIVlab .mat files through libmatio (MAT 5, zlib).
#include "shearlab/piv/pivlab_mat.hpp"

#include <matio.h>

#include <cerrno>
#include <cmath>
#include <limits>
#include <memory>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"

namespace shearlab::piv {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarFree>;

// matio prints its own complaints on stderr; shearlab's one-line error says
// what went wrong instead.
void quiet_matio(int, char*) {}

// matio does not report every failed write (a full disk), and a short file
// still closes: the file is read back, its last variable in full, before it
// is published.
bool reads_back(const std::string& path, int expected_vars, const char* last_name) {
  mat_t* m = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (!m) return false;
  int n = 0;
  while (matvar_t* v = Mat_VarReadNextInfo(m)) {
    ++n;
    Mat_VarFree(v);
  }
  const Var last(Mat_VarRead(m, last_name));
  Mat_Close(m);
  return n == expected_vars && last != nullptr;
}

/// A [rows, cols] double matrix from row-major values (MATLAB stores
/// column-major: element (i, j) at j * rows + i).
Var matrix(const std::vector<double>& row_major, std::size_t rows, std::size_t cols) {
  std::vector<double> cm(rows * cols);
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j) cm[j * rows + i] = row_major[i * cols + j];
  std::size_t dims[2] = {rows, cols};
  return Var(Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, cm.data(), 0));
}

Var scalar(const char* name, double value) {
  std::size_t dims[2] = {1, 1};
  return Var(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &value, 0));
}

Var text(const char* name, const std::string& s) {
  std::size_t dims[2] = {1, s.size()};
  return Var(Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT8, 2, dims, const_cast<char*>(s.data()), 0));
}

/// A [n, 1] cell array; the cells are owned by it once set.
Var cell(const char* name, std::vector<Var> items) {
  std::size_t dims[2] = {items.size(), 1};
  Var c(Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  for (std::size_t k = 0; k < items.size(); ++k)
    Mat_VarSetCell(c.get(), static_cast<int>(k), items[k].release());
  return c;
}

bool masked_or_blank(const core::VectorField& f, std::size_t k) {
  auto at = [&](const char* name) {
    const auto it = f.extra.find(name);
    return it == f.extra.end() ? 0.0 : it->second[k];
  };
  return !f.valid[k] && at("correlation") == 0.0 && at("peak_ratio") == 0.0 && at("replaced") == 0.0;
}

}  // namespace

PivlabCalibration pivlab_calibration(const core::Calibration& c, double frames_per_pair) {
  PivlabCalibration p;
  if (!c.has_length()) return p;
  p.calxy = c.mm_per_px / 1000.0;  // PIVlab calibrates in metres
  if (c.has_time()) {
    p.calu = p.calv = p.calxy / (c.frame_interval_s * frames_per_pair);
    p.units = "[m] respectively [m/s]";
  } else {
    p.calu = p.calv = p.calxy;
    p.units = "[m] respectively [m/frame]";
  }
  return p;
}

std::vector<double> pivlab_typevector(const core::VectorField& f, bool filtered) {
  std::vector<double> t(f.size());
  for (std::size_t k = 0; k < f.size(); ++k)
    t[k] = masked_or_blank(f, k) ? 0.0 : (f.valid[k] || !filtered ? 1.0 : 2.0);
  return t;
}

void write_pivlab_mat(const std::string& path, const std::vector<core::PivPair>& pairs,
                      const core::Calibration& calibration) {
  if (pairs.empty()) throw OutputError("internal: no pair to write to '" + path + "'");
  const double frames = static_cast<double>(pairs.front().frame_b - pairs.front().frame_a);
  const PivlabCalibration cal = pivlab_calibration(calibration, frames);
  const std::size_t ny = pairs.front().field.ny(), nx = pairs.front().field.nx();
  std::vector<Var> x, y, uo, vo, to, uf, vf, tf, us, vs;
  for (const auto& p : pairs) {
    const auto& f = p.field;
    std::vector<double> gx(f.size()), gy(f.size()), a(f.size()), b(f.size()), c(f.size()), d(f.size());
    for (std::size_t i = 0; i < ny; ++i)
      for (std::size_t j = 0; j < nx; ++j) {
        const std::size_t k = f.index(i, j);
        gx[k] = (f.x[j] + 1.0) * cal.calxy;
        gy[k] = (f.y[i] + 1.0) * cal.calxy;
        a[k] = f.valid[k] ? f.u[k] * cal.calu : kNaN;
        b[k] = f.valid[k] ? f.v[k] * cal.calv : kNaN;
        c[k] = f.u[k] * cal.calu;
        d[k] = f.v[k] * cal.calv;
      }
    x.push_back(matrix(gx, ny, nx));
    y.push_back(matrix(gy, ny, nx));
    uo.push_back(matrix(a, ny, nx));
    vo.push_back(matrix(b, ny, nx));
    to.push_back(matrix(pivlab_typevector(f, false), ny, nx));
    uf.push_back(matrix(c, ny, nx));
    vf.push_back(matrix(d, ny, nx));
    tf.push_back(matrix(pivlab_typevector(f, true), ny, nx));
    us.push_back(matrix({}, 0, 0));
    vs.push_back(matrix({}, 0, 0));
  }
  std::vector<Var> info;
  for (const char* line :
       {"Written by shearlab piv in the layout of PIVlab's MAT export, all frames.",
        "The first dimension of the cell arrays is the image pair (frame) number.",
        "x, y: 1-based pixel coordinates of the window centres in image A times calxy.",
        "typevector: 0 masked or blank window, 1 regular vector, 2 rejected by validation (filled or NaN).",
        "u_original, v_original: vectors that passed validation (NaN where rejected or masked).",
        "u_filtered, v_filtered: the final field including replaced vectors.",
        "u_smoothed, v_smoothed: empty (not computed separately)."})
    info.push_back(text(nullptr, line));

  static const int quiet = Mat_LogInitFunc("shearlab", quiet_matio);
  (void)quiet;
  core::AtomicPath out(path);
  errno = 0;
  mat_t* mat = Mat_CreateVer(out.temp().c_str(), nullptr, MAT_FT_MAT5);
  if (!mat)
    throw OutputError(
        "cannot create MATLAB file '" + path + "' (" +
        (errno ? core::write_failure_reason(errno) : std::string("disk full or no permission?")) +
        "): nothing was published");
  bool ok = true;
  int vars = 0;
  auto put = [&](Var v) {
    ok = ok && v && Mat_VarWrite(mat, v.get(), MAT_COMPRESSION_ZLIB) == 0;
    ++vars;
  };
  put(cell("x", std::move(x)));
  put(cell("y", std::move(y)));
  put(cell("u_original", std::move(uo)));
  put(cell("v_original", std::move(vo)));
  put(cell("typevector_original", std::move(to)));
  put(cell("u_filtered", std::move(uf)));
  put(cell("v_filtered", std::move(vf)));
  put(cell("typevector_filtered", std::move(tf)));
  put(cell("u_smoothed", std::move(us)));
  put(cell("v_smoothed", std::move(vs)));
  put(scalar("calxy", cal.calxy));
  put(scalar("calu", cal.calu));
  put(scalar("calv", cal.calv));
  put(text("units", cal.units));
  put(cell("information", std::move(info)));
  ok = Mat_Close(mat) == 0 && ok;
  if (!ok || !reads_back(out.temp(), vars, "information"))
    throw OutputError("cannot write MATLAB file '" + path +
                      "' (disk full or no permission?): nothing was published");
  out.commit();
}

}  // namespace shearlab::piv
