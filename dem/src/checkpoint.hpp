// Reading and writing the engine's checkpoint by field name: each part of the
// engine (beads, neighbour list, walls, chain links) saves its own fields
// under /checkpoint/<part>/<field>, and a field that is missing or of another
// length is a one-line error naming it, never a wrong restart.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "laws/friction.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"

namespace shearlab::dem {

/// Reads checkpoint datasets of one checkpoint group by name, each checked
/// for presence and length.
class CheckpointReader {
 public:
  CheckpointReader(const core::H5File& f, const std::string& g) : f_(f), g_(g) {}
  template <class T>
  std::vector<T> read(const std::string& field, std::int64_t expected_size) const {
    const std::string path = g_ + "/" + field;
    if (!f_.exists(path)) fail(field, "is missing");
    std::vector<T> v;
    if constexpr (std::is_same_v<T, double>) v = f_.read_double(path);
    if constexpr (std::is_same_v<T, std::int32_t>) v = f_.read_int32(path);
    if constexpr (std::is_same_v<T, std::int64_t>) v = f_.read_int64(path);
    if constexpr (std::is_same_v<T, std::uint8_t>) v = f_.read_uint8(path);
    if (expected_size >= 0 && static_cast<std::int64_t>(v.size()) != expected_size)
      fail(field, "holds " + std::to_string(v.size()) + " values where this scene needs " +
                      std::to_string(expected_size));
    return v;
  }
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError("checkpoint '" + f_.path() + "': field '" + g_ + "/" + field + "' " + what +
                     ": it was written for another scene or by another version of shearlab; start the run "
                     "again without --resume");
  }

 private:
  const core::H5File& f_;
  std::string g_;
};

/// Contact histories as a flat array of 6 doubles each (s, then m).
inline std::vector<double> flatten(const std::vector<laws::ContactHistory>& h) {
  std::vector<double> v(h.size() * 6);
  for (std::size_t k = 0; k < h.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      v[6 * k + c] = h[k].s[c];
      v[6 * k + 3 + c] = h[k].m[c];
    }
  return v;
}
inline std::vector<laws::ContactHistory> unflatten(const std::vector<double>& v) {
  std::vector<laws::ContactHistory> h(v.size() / 6);
  for (std::size_t k = 0; k < h.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      h[k].s[c] = v[6 * k + c];
      h[k].m[c] = v[6 * k + 3 + c];
    }
  return h;
}

/// Reorders v (blocks of `block` entries) so entry k becomes old entry perm[k].
template <class T>
void permute(std::vector<T>& v, const std::vector<std::int32_t>& perm, std::size_t block = 1) {
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < perm.size(); ++k)
    for (std::size_t b = 0; b < block; ++b)
      out[k * block + b] = v[static_cast<std::size_t>(perm[k]) * block + b];
  v.swap(out);
}

}  // namespace shearlab::dem
