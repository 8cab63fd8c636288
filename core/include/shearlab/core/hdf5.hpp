// A small RAII layer over the HDF5 C API: files, groups, datasets with
// attributes, and extendible tables for time series. Every shearlab file
// follows docs/hdf5_schema.md; stamp_root() writes the attributes that the
// schema requires at "/" (schema name and version, code version, config).
//
// Errors become shearlab::InputError (reading) or OutputError (writing) that
// name the file and the object.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace shearlab::core {

class H5File {
 public:
  /// Creates (truncates) a file for writing.
  static H5File create(const std::string& path);
  /// Opens an existing file, read-only or read-write.
  static H5File open(const std::string& path, bool writable = false);

  H5File(H5File&& other) noexcept;
  H5File& operator=(H5File&& other) noexcept;
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  ~H5File();

  const std::string& path() const { return path_; }
  void flush();
  void close();

  /// True if every component of an absolute path ("/a/b/c") exists.
  bool exists(const std::string& object_path) const;
  /// Creates a group and any missing parents.
  void create_group(const std::string& group_path);
  /// Names of the members of a group, sorted.
  std::vector<std::string> list(const std::string& group_path) const;
  /// Deletes a link (dataset or group) if it exists.
  void remove(const std::string& object_path);

  // Datasets. dims are row-major (C order); an empty dims means 1-D of
  // data.size(). Datasets over 4096 elements are chunked and deflated.
  void write(const std::string& path, const std::vector<double>& data,
             std::vector<std::size_t> dims = {});
  void write(const std::string& path, const std::vector<float>& data,
             std::vector<std::size_t> dims = {});
  void write(const std::string& path, const std::vector<std::int32_t>& data,
             std::vector<std::size_t> dims = {});
  void write(const std::string& path, const std::vector<std::int64_t>& data,
             std::vector<std::size_t> dims = {});
  void write(const std::string& path, const std::vector<std::uint8_t>& data,
             std::vector<std::size_t> dims = {});
  void write(const std::string& path, const std::vector<std::string>& data);

  std::vector<double> read_double(const std::string& path, std::vector<std::size_t>* dims = nullptr) const;
  std::vector<float> read_float(const std::string& path, std::vector<std::size_t>* dims = nullptr) const;
  std::vector<std::int32_t> read_int32(const std::string& path, std::vector<std::size_t>* dims = nullptr) const;
  std::vector<std::int64_t> read_int64(const std::string& path, std::vector<std::size_t>* dims = nullptr) const;
  std::vector<std::uint8_t> read_uint8(const std::string& path, std::vector<std::size_t>* dims = nullptr) const;
  std::vector<std::string> read_strings(const std::string& path) const;
  std::vector<std::size_t> dims(const std::string& path) const;

  /// Appends rows to an extendible 2-D double table [n, ncols] (created on
  /// True if object_path exists and is a dataset (not a group).
  bool is_dataset(const std::string& object_path) const;

  /// Element type of a dataset, as XDMF names it: kind "Float", "Int",
  /// "UInt", "UChar" (1-byte unsigned), "Char" (1-byte signed), "String" or
  /// "Other", and the size in bytes.
  struct ElementType {
    std::string kind;
    std::size_t bytes = 0;
  };
  ElementType element_type(const std::string& path) const;

  /// A table readable by name (h5py: f[path]["stress_ratio"], pandas:
  /// pd.DataFrame(f[path][()])): a 1-D compound dataset of float64 fields,
  /// one per column, in order, and the string-array attributes `columns` and
  /// `units` (the unit of each column, same order). columns[c] holds the
  /// values of column c; all must have the same length.
  void write_table(const std::string& path, const std::vector<std::string>& names,
                   const std::vector<std::vector<double>>& columns, const std::vector<std::string>& units);
  /// Field names of a compound table, in order.
  std::vector<std::string> table_columns(const std::string& path) const;
  /// One field of a compound table; throws InputError if absent.
  std::vector<double> read_table_column(const std::string& path, const std::string& name) const;

  /// first use, unlimited first dimension). row.size() must be a multiple of
  /// ncols.
  void append_rows(const std::string& path, const std::vector<double>& rows, std::size_t ncols);

  // Attributes on any object ("/" for the file).
  void set_attr(const std::string& object_path, const std::string& name, const std::string& value);
  void set_attr(const std::string& object_path, const std::string& name, const char* value);
  void set_attr(const std::string& object_path, const std::string& name, double value);
  void set_attr(const std::string& object_path, const std::string& name, std::int64_t value);
  void set_attr(const std::string& object_path, const std::string& name, int value);
  void set_attr(const std::string& object_path, const std::string& name, const std::vector<double>& value);
  bool has_attr(const std::string& object_path, const std::string& name) const;
  void set_attr(const std::string& object_path, const std::string& name,
                const std::vector<std::string>& value);
  std::string attr_string(const std::string& object_path, const std::string& name) const;
  double attr_double(const std::string& object_path, const std::string& name) const;
  std::int64_t attr_int(const std::string& object_path, const std::string& name) const;
  std::vector<double> attr_doubles(const std::string& object_path, const std::string& name) const;

  /// Writes the root attributes every shearlab file carries: schema,
  /// schema_version, code_version, created_utc and config_json.
  void stamp_root(const std::string& schema, int schema_version, const std::string& config_json);

  /// Throws InputError unless "/" has schema == expected and schema_version
  /// <= max_version (readers check before they read).
  void require_schema(const std::string& expected, int max_version) const;

 private:
  H5File(std::int64_t id, std::string path, bool writable);
  std::int64_t id_ = -1;
  std::string path_;
  bool writable_ = false;
};

/// The version string compiled into this build ("0.1.0+<git describe>").
std::string code_version();

}  // namespace shearlab::core
