#include "shearlab/core/csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"

namespace shearlab::core {

int CsvTable::find(const std::string& name) const {
  for (std::size_t k = 0; k < header.size(); ++k)
    if (header[k] == name) return static_cast<int>(k);
  return -1;
}

const std::vector<double>& CsvTable::column(const std::string& name, const std::string& where) const {
  int k = find(name);
  if (k < 0) throw InputError(where + ": missing column '" + name + "'");
  return columns[static_cast<std::size_t>(k)];
}

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) {
    auto b = cell.find_first_not_of(" \t\r");
    auto e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

CsvTable read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open CSV '" + path + "': check the path");
  CsvTable t;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    t.header = split(line);
    break;
  }
  if (t.header.empty()) throw InputError("CSV '" + path + "' is empty (expected a header line)");
  t.columns.resize(t.header.size());
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    auto cells = split(line);
    if (cells.size() != t.header.size())
      throw InputError("CSV '" + path + "' line " + std::to_string(line_no) + " has " +
                       std::to_string(cells.size()) + " cells, the header has " +
                       std::to_string(t.header.size()));
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const std::string& c = cells[k];
      double v;
      if (c.empty() || c == "nan" || c == "NaN" || c == "NAN") {
        v = NAN;
      } else {
        char* end = nullptr;
        v = std::strtod(c.c_str(), &end);
        if (end == c.c_str() || *end != '\0')
          throw InputError("CSV '" + path + "' line " + std::to_string(line_no) + ", column '" +
                           t.header[k] + "': '" + c + "' is not a number");
      }
      t.columns[k].push_back(v);
    }
  }
  return t;
}

void write_csv(const std::string& path, const CsvTable& table) {
  std::ostringstream os;
  for (std::size_t k = 0; k < table.header.size(); ++k) os << (k ? "," : "") << table.header[k];
  os << '\n';
  char buf[64];
  for (std::size_t r = 0; r < table.rows(); ++r) {
    for (std::size_t k = 0; k < table.columns.size(); ++k) {
      double v = table.columns[k][r];
      if (std::isnan(v))
        std::snprintf(buf, sizeof buf, "nan");
      else
        std::snprintf(buf, sizeof buf, "%.9g", v);
      os << (k ? "," : "") << buf;
    }
    os << '\n';
  }
  write_text_atomic(path, os.str());
}

void write_field_csv(const std::string& path, const VectorField& f) {
  CsvTable t;
  t.header = {"x", "y", "u", "v", "valid"};
  for (const auto& [name, values] : f.extra) t.header.push_back(name);
  t.columns.resize(t.header.size());
  for (std::size_t i = 0; i < f.ny(); ++i) {
    for (std::size_t j = 0; j < f.nx(); ++j) {
      std::size_t k = f.index(i, j);
      t.columns[0].push_back(f.x[j]);
      t.columns[1].push_back(f.y[i]);
      t.columns[2].push_back(f.u[k]);
      t.columns[3].push_back(f.v[k]);
      t.columns[4].push_back(f.valid[k]);
      std::size_t c = 5;
      for (const auto& [name, values] : f.extra) t.columns[c++].push_back(values[k]);
    }
  }
  write_csv(path, t);
}

namespace {

// Unique sorted coordinates, merging values closer than a relative tolerance
// (CSV round-off).
std::vector<double> unique_coords(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  double span = v.empty() ? 0.0 : std::abs(v.back() - v.front());
  double tol = 1e-9 * std::max(1.0, span);
  for (double a : v)
    if (out.empty() || a - out.back() > tol) out.push_back(a);
  return out;
}

std::size_t locate(const std::vector<double>& grid, double value) {
  auto it = std::lower_bound(grid.begin(), grid.end(), value - 1e-9 * std::max(1.0, std::abs(value)));
  return static_cast<std::size_t>(it - grid.begin());
}

}  // namespace

VectorField read_field_csv(const std::string& path) {
  CsvTable t = read_csv(path);
  const auto& x = t.column("x", "CSV '" + path + "'");
  const auto& y = t.column("y", "CSV '" + path + "'");
  const auto& u = t.column("u", "CSV '" + path + "'");
  const auto& v = t.column("v", "CSV '" + path + "'");
  int valid_col = t.find("valid");
  if (t.rows() == 0) throw InputError("CSV '" + path + "' has a header but no rows");
  for (std::size_t r = 0; r < t.rows(); ++r)
    if (!std::isfinite(x[r]) || !std::isfinite(y[r]))
      throw InputError("CSV '" + path + "' row " + std::to_string(r + 2) + ": x and y must be finite");
  VectorField f;
  f.x = unique_coords(x);
  f.y = unique_coords(y);
  if (f.size() != t.rows())
    throw InputError("CSV '" + path + "' is not a regular grid: " + std::to_string(t.rows()) + " rows but " +
                     std::to_string(f.nx()) + " distinct x times " + std::to_string(f.ny()) +
                     " distinct y (every x,y combination must appear exactly once)");
  if (f.nx() > 2) {
    // A rectilinear grid with uneven spacing is not what the fits assume.
    double dx = (f.x.back() - f.x.front()) / static_cast<double>(f.nx() - 1);
    for (std::size_t j = 1; j < f.nx(); ++j)
      if (std::abs(f.x[j] - f.x[j - 1] - dx) > 1e-6 * std::abs(dx) + 1e-9)
        throw InputError("CSV '" + path + "' is not a regular grid: x spacing varies near x=" +
                         std::to_string(f.x[j]));
  }
  if (f.ny() > 2) {
    double dy = (f.y.back() - f.y.front()) / static_cast<double>(f.ny() - 1);
    for (std::size_t i = 1; i < f.ny(); ++i)
      if (std::abs(f.y[i] - f.y[i - 1] - dy) > 1e-6 * std::abs(dy) + 1e-9)
        throw InputError("CSV '" + path + "' is not a regular grid: y spacing varies near y=" +
                         std::to_string(f.y[i]));
  }
  f.allocate();
  std::vector<std::uint8_t> seen(f.size(), 0);
  std::vector<int> extra_cols;
  for (std::size_t c = 0; c < t.header.size(); ++c) {
    const auto& h = t.header[c];
    if (h != "x" && h != "y" && h != "u" && h != "v" && h != "valid") {
      extra_cols.push_back(static_cast<int>(c));
      f.extra[h].assign(f.size(), NAN);
    }
  }
  for (std::size_t r = 0; r < t.rows(); ++r) {
    std::size_t j = locate(f.x, x[r]), i = locate(f.y, y[r]);
    std::size_t k = f.index(i, j);
    if (seen[k])
      throw InputError("CSV '" + path + "' row " + std::to_string(r + 2) + ": duplicate grid point x=" +
                       std::to_string(x[r]) + ", y=" + std::to_string(y[r]));
    seen[k] = 1;
    f.u[k] = u[r];
    f.v[k] = v[r];
    bool ok = std::isfinite(u[r]) && std::isfinite(v[r]);
    if (valid_col >= 0) ok = ok && t.columns[static_cast<std::size_t>(valid_col)][r] != 0.0;
    f.valid[k] = ok ? 1 : 0;
    for (int c : extra_cols) f.extra[t.header[static_cast<std::size_t>(c)]][k] = t.columns[static_cast<std::size_t>(c)][r];
  }
  return f;
}

}  // namespace shearlab::core
