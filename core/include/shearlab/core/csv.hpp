// CSV for small things: tables of numbers with a header line, and vector
// fields on a regular grid (columns x,y,u,v[,valid,...]).
#pragma once

#include <string>
#include <vector>

#include "shearlab/core/field.hpp"

namespace shearlab::core {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;  ///< one vector per header entry

  /// Index of a column; -1 if absent.
  int find(const std::string& name) const;
  /// Column by name; throws InputError naming the file if absent.
  const std::vector<double>& column(const std::string& name, const std::string& where) const;
  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
};

/// Reads a numeric CSV with one header line. "nan", "NaN" and empty cells
/// read as NaN. Throws InputError naming file and line on a wrong number of
/// cells or a non-numeric cell.
CsvTable read_csv(const std::string& path);

/// Writes atomically with 9 significant digits (NaN written as "nan").
void write_csv(const std::string& path, const CsvTable& table);

/// Writes x,y,u,v,valid then the extra channels, one row per node, rows in
/// grid order (y outer, x inner).
void write_field_csv(const std::string& path, const VectorField& field);

/// Reads x,y,u,v[,valid] (any row order) into a regular grid. Throws
/// InputError if the points do not form a complete rectilinear grid, naming
/// the first missing or duplicated node. Rows with NaN u or v become
/// valid = 0. Other numeric columns become extra channels.
VectorField read_field_csv(const std::string& path);

}  // namespace shearlab::core
