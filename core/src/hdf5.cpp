#include "shearlab/core/hdf5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <ctime>
#include <numeric>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"

namespace shearlab::core {
namespace {

static_assert(sizeof(hid_t) == sizeof(std::int64_t), "hid_t must be 64-bit (HDF5 >= 1.10)");

// HDF5 prints a stack trace on every failed call by default; we report our
// own. And it closes whatever is still open when the process exits: a file
// whose close failed (a full disk) stays open inside the library and that
// last close crashes (exit 139 after our own error line). Files are always
// closed explicitly, so the exit handler is switched off; this must come
// before the library's first call, which is the next line.
struct SilenceHdf5 {
  SilenceHdf5() {
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
};
const SilenceHdf5 silence_hdf5;

// Closes an HDF5 handle of any kind when it goes out of scope.
class Handle {
 public:
  explicit Handle(hid_t id = -1) : id_(id) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) H5Oclose_or_other(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  static void H5Oclose_or_other(hid_t id) {
    switch (H5Iget_type(id)) {
      case H5I_DATASET:
        H5Dclose(id);
        break;
      case H5I_GROUP:
        H5Gclose(id);
        break;
      case H5I_DATASPACE:
        H5Sclose(id);
        break;
      case H5I_DATATYPE:
        H5Tclose(id);
        break;
      case H5I_ATTR:
        H5Aclose(id);
        break;
      case H5I_GENPROP_LST:
        H5Pclose(id);
        break;
      default:
        H5Oclose(id);
        break;
    }
  }
  hid_t id_;
};

template <class T>
hid_t native_type();
template <>
hid_t native_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t native_type<float>() {
  return H5T_NATIVE_FLOAT;
}
template <>
hid_t native_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
hid_t native_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
hid_t native_type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}

std::string parent_of(const std::string& path) {
  auto slash = path.find_last_of('/');
  if (slash == std::string::npos || slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

std::string code_version() { return SHEARLAB_VERSION_STRING; }

H5File::H5File(std::int64_t id, std::string path, bool writable)
    : id_(id), path_(std::move(path)), writable_(writable) {}

H5File H5File::create(const std::string& path) {
  std::FILE* probe = std::fopen(path.c_str(), "rb");
  const bool existed = probe != nullptr;
  if (probe) std::fclose(probe);
  errno = 0;
  hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) {
    // The library's open() leaves its errno: say which of the usual causes it was.
    const int err = errno;
    if (!existed) std::remove(path.c_str());  // a full disk can leave an empty file behind
    throw OutputError("cannot create HDF5 file '" + published_path(path) + "' (" +
                      (err ? write_failure_reason(err) : std::string("disk full or no permission?")) +
                      "): nothing was published");
  }
  return H5File(id, path, true);
}

H5File H5File::open(const std::string& path, bool writable) {
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError("'" + path + "' is missing or not an HDF5 file");
  hid_t id = H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw InputError("cannot open HDF5 file '" + path + "' (truncated or locked?)");
  return H5File(id, path, writable);
}

H5File::H5File(H5File&& other) noexcept
    : id_(other.id_), path_(std::move(other.path_)), writable_(other.writable_) {
  other.id_ = -1;
}

H5File& H5File::operator=(H5File&& other) noexcept {
  if (this != &other) {
    close();
    id_ = other.id_;
    path_ = std::move(other.path_);
    writable_ = other.writable_;
    other.id_ = -1;
  }
  return *this;
}

H5File::~H5File() {
  // A destructor cannot report: writers call close() themselves before they
  // publish a file, so a failure there is an error and here only cleanup.
  if (id_ >= 0) H5Fclose(id_);
}

void H5File::close() {
  if (id_ < 0) return;
  const herr_t status = H5Fclose(id_);
  id_ = -1;
  if (status < 0 && writable_)
    throw OutputError("cannot finish writing '" + published_path(path_) +
                      "' (disk full or no permission?): nothing was published; free space and run again");
}

void H5File::flush() {
  if (id_ >= 0 && H5Fflush(id_, H5F_SCOPE_GLOBAL) < 0)
    throw OutputError("cannot write '" + published_path(path_) +
                      "' to disk (disk full?): nothing was published; free space and run again");
}

bool H5File::exists(const std::string& object_path) const {
  if (object_path == "/") return true;
  std::size_t pos = 1;
  while (true) {
    auto slash = object_path.find('/', pos);
    std::string prefix = object_path.substr(0, slash);
    if (H5Lexists(id_, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    pos = slash + 1;
  }
}

void H5File::create_group(const std::string& group_path) {
  if (exists(group_path)) return;
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle g(H5Gcreate2(id_, group_path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!g.ok())
    throw OutputError("cannot create group " + group_path + " in '" + published_path(path_) +
                      "' (disk full or no permission?)");
}

std::vector<std::string> H5File::list(const std::string& group_path) const {
  std::vector<std::string> names;
  if (!exists(group_path)) return names;
  Handle g(H5Gopen2(id_, group_path.c_str(), H5P_DEFAULT));
  if (!g.ok()) return names;
  H5G_info_t info;
  H5Gget_info(g.get(), &info);
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    ssize_t n = H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(n), '\0');
    H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), n + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

void H5File::remove(const std::string& object_path) {
  if (exists(object_path)) H5Ldelete(id_, object_path.c_str(), H5P_DEFAULT);
}

namespace {

template <class T>
void write_dataset(hid_t file, const std::string& file_path, const std::string& path,
                   const std::vector<T>& data, std::vector<std::size_t> dims) {
  if (dims.empty()) dims = {data.size()};
  std::size_t n = std::accumulate(dims.begin(), dims.end(), std::size_t{1}, std::multiplies<>());
  if (n != data.size()) throw OutputError("internal: dataset " + path + " dims do not match its data size");
  std::vector<hsize_t> hd(dims.begin(), dims.end());
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0) H5Ldelete(file, path.c_str(), H5P_DEFAULT);
  Handle space(H5Screate_simple(static_cast<int>(hd.size()), hd.data(), nullptr));
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (n > 4096) {
    std::vector<hsize_t> chunk = hd;
    // Chunk along the first dimension so one chunk stays around 64k elements.
    std::size_t rest = n / dims[0];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(hd[0], 65536 / std::max<std::size_t>(1, rest)));
    for (std::size_t k = 1; k < chunk.size(); ++k) chunk[k] = hd[k];
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_deflate(dcpl.get(), 4);
  }
  Handle ds(
      H5Dcreate2(file, path.c_str(), native_type<T>(), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!ds.ok() || H5Dwrite(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    throw OutputError("cannot write dataset " + path + " to '" + published_path(file_path) +
                      "' (disk full or no permission?)");
}

template <class T>
std::vector<T> read_dataset(hid_t file, const std::string& file_path, const std::string& path,
                            std::vector<std::size_t>* dims_out) {
  Handle ds(H5Dopen2(file, path.c_str(), H5P_DEFAULT));
  if (!ds.ok()) throw InputError("'" + file_path + "' has no dataset " + path);
  Handle space(H5Dget_space(ds.get()));
  int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> hd(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), hd.data(), nullptr);
  std::size_t n = 1;
  for (auto d : hd) n *= d;
  std::vector<T> out(n);
  if (n > 0 && H5Dread(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw InputError("cannot read dataset " + path + " from '" + file_path + "' (wrong type or corrupt)");
  if (dims_out) dims_out->assign(hd.begin(), hd.end());
  return out;
}

}  // namespace

void H5File::write(const std::string& p, const std::vector<double>& d, std::vector<std::size_t> dims) {
  write_dataset(id_, path_, p, d, std::move(dims));
}
void H5File::write(const std::string& p, const std::vector<float>& d, std::vector<std::size_t> dims) {
  write_dataset(id_, path_, p, d, std::move(dims));
}
void H5File::write(const std::string& p, const std::vector<std::int32_t>& d, std::vector<std::size_t> dims) {
  write_dataset(id_, path_, p, d, std::move(dims));
}
void H5File::write(const std::string& p, const std::vector<std::int64_t>& d, std::vector<std::size_t> dims) {
  write_dataset(id_, path_, p, d, std::move(dims));
}
void H5File::write(const std::string& p, const std::vector<std::uint8_t>& d, std::vector<std::size_t> dims) {
  write_dataset(id_, path_, p, d, std::move(dims));
}

void H5File::write(const std::string& path, const std::vector<std::string>& data) {
  remove(path);
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  hsize_t n = data.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle ds(H5Dcreate2(id_, path.c_str(), type.get(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  std::vector<const char*> ptrs;
  for (const auto& s : data) ptrs.push_back(s.c_str());
  if (!ds.ok() || (n > 0 && H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0))
    throw OutputError("cannot write dataset " + path + " to '" + published_path(path_) +
                      "' (disk full or no permission?)");
}

std::vector<double> H5File::read_double(const std::string& p, std::vector<std::size_t>* d) const {
  return read_dataset<double>(id_, path_, p, d);
}
std::vector<float> H5File::read_float(const std::string& p, std::vector<std::size_t>* d) const {
  return read_dataset<float>(id_, path_, p, d);
}
std::vector<std::int32_t> H5File::read_int32(const std::string& p, std::vector<std::size_t>* d) const {
  return read_dataset<std::int32_t>(id_, path_, p, d);
}
std::vector<std::int64_t> H5File::read_int64(const std::string& p, std::vector<std::size_t>* d) const {
  return read_dataset<std::int64_t>(id_, path_, p, d);
}
std::vector<std::uint8_t> H5File::read_uint8(const std::string& p, std::vector<std::size_t>* d) const {
  return read_dataset<std::uint8_t>(id_, path_, p, d);
}

std::vector<std::string> H5File::read_strings(const std::string& path) const {
  Handle ds(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!ds.ok()) throw InputError("'" + path_ + "' has no dataset " + path);
  Handle space(H5Dget_space(ds.get()));
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space.get(), &n, nullptr);
  Handle ftype(H5Dget_type(ds.get()));
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5Tget_cset(ftype.get()));
  std::vector<char*> ptrs(n, nullptr);
  std::vector<std::string> out;
  if (n == 0) return out;
  if (H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0)
    throw InputError("cannot read string dataset " + path + " from '" + path_ + "'");
  for (auto* p : ptrs) out.emplace_back(p ? p : "");
  H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, ptrs.data());
  return out;
}

std::vector<std::size_t> H5File::dims(const std::string& path) const {
  Handle ds(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!ds.ok()) throw InputError("'" + path_ + "' has no dataset " + path);
  Handle space(H5Dget_space(ds.get()));
  int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> hd(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), hd.data(), nullptr);
  return std::vector<std::size_t>(hd.begin(), hd.end());
}

bool H5File::is_dataset(const std::string& object_path) const {
  if (!exists(object_path)) return false;
  H5O_info_t info;
#if H5_VERSION_GE(1, 12, 0)
  if (H5Oget_info_by_name3(id_, object_path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return false;
#else
  if (H5Oget_info_by_name(id_, object_path.c_str(), &info, H5P_DEFAULT) < 0) return false;
#endif
  return info.type == H5O_TYPE_DATASET;
}

H5File::ElementType H5File::element_type(const std::string& path) const {
  Handle ds(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!ds.ok()) throw InputError("'" + path_ + "' has no dataset " + path);
  Handle type(H5Dget_type(ds.get()));
  ElementType t;
  t.bytes = H5Tget_size(type.get());
  switch (H5Tget_class(type.get())) {
    case H5T_FLOAT:
      t.kind = "Float";
      break;
    case H5T_INTEGER: {
      const bool is_signed = H5Tget_sign(type.get()) == H5T_SGN_2;
      if (t.bytes == 1)
        t.kind = is_signed ? "Char" : "UChar";
      else
        t.kind = is_signed ? "Int" : "UInt";
      break;
    }
    case H5T_STRING:
      t.kind = "String";
      break;
    default:
      t.kind = "Other";
      break;
  }
  return t;
}

void H5File::write_table(const std::string& path, const std::vector<std::string>& names,
                         const std::vector<std::vector<double>>& columns,
                         const std::vector<std::string>& units) {
  if (names.size() != columns.size() || units.size() != columns.size() || names.empty())
    throw OutputError("internal: table " + path + " has mismatched names, columns and units");
  const std::size_t rows = columns[0].size();
  for (const auto& c : columns)
    if (c.size() != rows) throw OutputError("internal: table " + path + " has columns of different lengths");
  const std::size_t nc = columns.size();
  Handle type(H5Tcreate(H5T_COMPOUND, nc * sizeof(double)));
  for (std::size_t c = 0; c < nc; ++c)
    H5Tinsert(type.get(), names[c].c_str(), c * sizeof(double), H5T_NATIVE_DOUBLE);
  std::vector<double> packed(rows * nc);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < nc; ++c) packed[r * nc + c] = columns[c][r];
  remove(path);
  hsize_t n = rows;
  Handle space(H5Screate_simple(1, &n, nullptr));
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle ds(H5Dcreate2(id_, path.c_str(), type.get(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!ds.ok() ||
      (rows > 0 && H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, packed.data()) < 0))
    throw OutputError("cannot write table " + path + " to '" + published_path(path_) +
                      "' (disk full or no permission?)");
  set_attr(path, "columns", names);
  set_attr(path, "units", units);
}

std::vector<std::string> H5File::table_columns(const std::string& path) const {
  Handle ds(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!ds.ok()) throw InputError("'" + path_ + "' has no dataset " + path);
  Handle type(H5Dget_type(ds.get()));
  if (H5Tget_class(type.get()) != H5T_COMPOUND)
    throw InputError("dataset " + path + " in '" + path_ + "' is not a table (compound dataset)");
  std::vector<std::string> out;
  const int n = H5Tget_nmembers(type.get());
  for (int k = 0; k < n; ++k) {
    char* name = H5Tget_member_name(type.get(), static_cast<unsigned>(k));
    out.emplace_back(name ? name : "");
    H5free_memory(name);
  }
  return out;
}

std::vector<double> H5File::read_table_column(const std::string& path, const std::string& name) const {
  const auto names = table_columns(path);
  if (std::find(names.begin(), names.end(), name) == names.end())
    throw InputError("table " + path + " in '" + path_ + "' has no column '" + name + "'");
  Handle ds(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  Handle space(H5Dget_space(ds.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<double> out(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  // A memory type with the one member: HDF5 picks the field by name.
  Handle mem(H5Tcreate(H5T_COMPOUND, sizeof(double)));
  H5Tinsert(mem.get(), name.c_str(), 0, H5T_NATIVE_DOUBLE);
  if (!out.empty() && H5Dread(ds.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw InputError("cannot read column '" + name + "' of " + path + " from '" + path_ + "'");
  return out;
}

void H5File::append_rows(const std::string& path, const std::vector<double>& rows, std::size_t ncols) {
  if (ncols == 0 || rows.size() % ncols != 0)
    throw OutputError("internal: append_rows to " + path + " with a partial row");
  hsize_t add = rows.size() / ncols;
  if (!exists(path)) {
    create_group(parent_of(path));
    hsize_t dims[2] = {0, ncols};
    hsize_t maxd[2] = {H5S_UNLIMITED, ncols};
    Handle space(H5Screate_simple(2, dims, maxd));
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
    hsize_t chunk[2] = {std::max<hsize_t>(1, 8192 / ncols), ncols};
    H5Pset_chunk(dcpl.get(), 2, chunk);
    Handle ds(
        H5Dcreate2(id_, path.c_str(), H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
    if (!ds.ok())
      throw OutputError("cannot create table " + path + " in '" + published_path(path_) +
                        "' (disk full or no permission?)");
  }
  if (add == 0) return;
  Handle ds(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  Handle space0(H5Dget_space(ds.get()));
  hsize_t cur[2];
  H5Sget_simple_extent_dims(space0.get(), cur, nullptr);
  if (cur[1] != ncols)
    throw OutputError("table " + path + " has " + std::to_string(cur[1]) + " columns, not " +
                      std::to_string(ncols));
  hsize_t next[2] = {cur[0] + add, ncols};
  H5Dset_extent(ds.get(), next);
  Handle space(H5Dget_space(ds.get()));
  hsize_t start[2] = {cur[0], 0};
  hsize_t count[2] = {add, ncols};
  H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Handle mem(H5Screate_simple(2, count, nullptr));
  if (H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, mem.get(), space.get(), H5P_DEFAULT, rows.data()) < 0)
    throw OutputError("cannot append to table " + path + " in '" + published_path(path_) +
                      "' (disk full or no permission?)");
}

namespace {

void write_attr(hid_t file, const std::string& file_path, const std::string& obj, const std::string& name,
                hid_t type, hid_t space, const void* buf) {
  if (H5Aexists_by_name(file, obj.c_str(), name.c_str(), H5P_DEFAULT) > 0)
    H5Adelete_by_name(file, obj.c_str(), name.c_str(), H5P_DEFAULT);
  Handle a(
      H5Acreate_by_name(file, obj.c_str(), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!a.ok() || H5Awrite(a.get(), type, buf) < 0)
    throw OutputError("cannot write attribute " + obj + "@" + name + " to '" + published_path(file_path) +
                      "' (disk full or no permission?)");
}

}  // namespace

void H5File::set_attr(const std::string& obj, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR));
  const char* p = value.c_str();
  write_attr(id_, path_, obj, name, type.get(), space.get(), &p);
}

void H5File::set_attr(const std::string& obj, const std::string& name, const char* value) {
  set_attr(obj, name, std::string(value));
}

void H5File::set_attr(const std::string& obj, const std::string& name, double value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attr(id_, path_, obj, name, H5T_NATIVE_DOUBLE, space.get(), &value);
}

void H5File::set_attr(const std::string& obj, const std::string& name, std::int64_t value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attr(id_, path_, obj, name, H5T_NATIVE_INT64, space.get(), &value);
}

void H5File::set_attr(const std::string& obj, const std::string& name, int value) {
  set_attr(obj, name, static_cast<std::int64_t>(value));
}

void H5File::set_attr(const std::string& obj, const std::string& name, const std::vector<double>& value) {
  hsize_t n = value.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  write_attr(id_, path_, obj, name, H5T_NATIVE_DOUBLE, space.get(), value.data());
}

void H5File::set_attr(const std::string& obj, const std::string& name,
                      const std::vector<std::string>& value) {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  hsize_t n = value.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  std::vector<const char*> ptrs;
  for (const auto& v : value) ptrs.push_back(v.c_str());
  write_attr(id_, path_, obj, name, type.get(), space.get(), ptrs.data());
}

bool H5File::has_attr(const std::string& obj, const std::string& name) const {
  return exists(obj) && H5Aexists_by_name(id_, obj.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

namespace {

Handle open_attr(hid_t file, const std::string& file_path, const std::string& obj, const std::string& name) {
  hid_t a = H5Aopen_by_name(file, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) throw InputError("'" + file_path + "' has no attribute " + obj + "@" + name);
  return Handle(a);
}

}  // namespace

std::string H5File::attr_string(const std::string& obj, const std::string& name) const {
  Handle a = open_attr(id_, path_, obj, name);
  Handle ftype(H5Aget_type(a.get()));
  if (H5Tget_class(ftype.get()) != H5T_STRING)
    throw InputError("attribute " + obj + "@" + name + " in '" + path_ + "' is not a string");
  if (H5Tis_variable_str(ftype.get()) > 0) {
    Handle type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5Tget_cset(ftype.get()));  // no conversion between character sets
    char* p = nullptr;
    H5Aread(a.get(), type.get(), &p);
    std::string out = p ? p : "";
    H5free_memory(p);
    return out;
  }
  std::size_t n = H5Tget_size(ftype.get());
  std::string out(n, '\0');
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), n);
  H5Tset_cset(type.get(), H5Tget_cset(ftype.get()));
  H5Aread(a.get(), type.get(), out.data());
  out.erase(std::find(out.begin(), out.end(), '\0'), out.end());
  return out;
}

double H5File::attr_double(const std::string& obj, const std::string& name) const {
  Handle a = open_attr(id_, path_, obj, name);
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0)
    throw InputError("attribute " + obj + "@" + name + " in '" + path_ + "' is not a number");
  return v;
}

std::int64_t H5File::attr_int(const std::string& obj, const std::string& name) const {
  Handle a = open_attr(id_, path_, obj, name);
  std::int64_t v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0)
    throw InputError("attribute " + obj + "@" + name + " in '" + path_ + "' is not an integer");
  return v;
}

std::vector<double> H5File::attr_doubles(const std::string& obj, const std::string& name) const {
  Handle a = open_attr(id_, path_, obj, name);
  Handle space(H5Aget_space(a.get()));
  hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<double> v(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  if (!v.empty() && H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()) < 0)
    throw InputError("attribute " + obj + "@" + name + " in '" + path_ + "' is not numeric");
  return v;
}

void H5File::stamp_root(const std::string& schema, int schema_version, const std::string& config_json) {
  set_attr("/", "schema", schema);
  set_attr("/", "schema_version", schema_version);
  set_attr("/", "code_version", code_version());
  std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  set_attr("/", "created_utc", std::string(buf));
  set_attr("/", "config_json", config_json);
}

void H5File::require_schema(const std::string& expected, int max_version) const {
  if (!has_attr("/", "schema"))
    throw InputError("'" + path_ + "' is not a shearlab file (no /@schema attribute)");
  std::string s = attr_string("/", "schema");
  if (s != expected)
    throw InputError("'" + path_ + "' holds a '" + s + "' file, expected '" + expected + "'");
  auto v = attr_int("/", "schema_version");
  if (v > max_version)
    throw InputError("'" + path_ + "' has schema version " + std::to_string(v) + ", this build reads up to " +
                     std::to_string(max_version) + ": update shearlab");
}

}  // namespace shearlab::core
