// The beads' state, structure of arrays in the engine's internal (cell-sorted)
// order, with one named field table that drives re-sorting and the checkpoint:
// a field added to the table is permuted and saved with the others.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "checkpoint.hpp"

namespace shearlab::dem {

/// A thread's force sums in one step: per bead a row of kStride doubles,
/// force (N) in [0, 3), torque (N m) in [3, 6), on one 64-byte cache line,
/// so that adding a contact's reaction to a bead touches one line, not six
/// arrays. The passes add to it; the gather sums the threads' rows in thread
/// order and leaves them zero.
class ForceRows {
 public:
  static constexpr std::ptrdiff_t kStride = 8;  ///< doubles per bead (6 used, one cache line)

  /// n beads' rows, all zero.
  void assign(std::int64_t n) {
    // 64-byte aligned, so that no row straddles two lines.
    store_.reset(new double[static_cast<std::size_t>(n + 1) * kStride]());
    const auto a = reinterpret_cast<std::uintptr_t>(store_.get());
    base_ = store_.get() + (64 - a % 64) % 64 / sizeof(double);
  }
  double* data() const { return base_; }

 private:
  std::unique_ptr<double[]> store_;
  double* base_ = nullptr;
};

struct BeadState {
  std::int64_t n = 0;
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz;  ///< position m, velocity m/s, spin rad/s
  std::vector<double> fx, fy, fz, tx, ty, tz;           ///< force N and torque N m of the last evaluation
  std::vector<double> rad, mass, imass, iinert, inert;  ///< radius, mass, 1/m (0: fixed), 1/I, I
  std::vector<double> rotx, roty, rotz;                 ///< cumulative rotation, rad
  std::vector<std::int32_t> id, chain, cidx;            ///< input index, chain id and index (-1: none)
  std::vector<std::int32_t> lprev, lnext;               ///< linked neighbours in the chain (-1: none)
  std::vector<std::int32_t> where;                      ///< input index -> internal index

  using DoubleField = std::pair<const char*, std::vector<double> BeadState::*>;
  using IntField = std::pair<const char*, std::vector<std::int32_t> BeadState::*>;
  static const std::vector<DoubleField>& doubles() {
    static const std::vector<DoubleField> t = {
        {"x_m", &BeadState::x},
        {"y_m", &BeadState::y},
        {"z_m", &BeadState::z},
        {"vx_m_s", &BeadState::vx},
        {"vy_m_s", &BeadState::vy},
        {"vz_m_s", &BeadState::vz},
        {"wx_rad_s", &BeadState::wx},
        {"wy_rad_s", &BeadState::wy},
        {"wz_rad_s", &BeadState::wz},
        {"fx_N", &BeadState::fx},
        {"fy_N", &BeadState::fy},
        {"fz_N", &BeadState::fz},
        {"tx_Nm", &BeadState::tx},
        {"ty_Nm", &BeadState::ty},
        {"tz_Nm", &BeadState::tz},
        {"radius_m", &BeadState::rad},
        {"mass_kg", &BeadState::mass},
        {"inverse_mass_1_kg", &BeadState::imass},
        {"inverse_inertia_1_kg_m2", &BeadState::iinert},
        {"inertia_kg_m2", &BeadState::inert},
        {"rotation_x_rad", &BeadState::rotx},
        {"rotation_y_rad", &BeadState::roty},
        {"rotation_z_rad", &BeadState::rotz},
    };
    return t;
  }
  static const std::vector<IntField>& ints() {
    static const std::vector<IntField> t = {
        {"id", &BeadState::id},
        {"chain_id", &BeadState::chain},
        {"chain_index", &BeadState::cidx},
        {"link_previous", &BeadState::lprev},
        {"link_next", &BeadState::lnext},
    };
    return t;
  }

  /// n beads, every field zero, no chains.
  void allocate(std::int64_t count) {
    n = count;
    for (const auto& [name, f] : doubles()) (this->*f).assign(static_cast<std::size_t>(n), 0.0);
    for (const auto& [name, f] : ints()) (this->*f).assign(static_cast<std::size_t>(n), -1);
    where.assign(static_cast<std::size_t>(n), 0);
  }

  /// Reorders every field so bead k becomes old bead perm[k]; inv is the
  /// inverse permutation (old index -> new), used for the link fields.
  void permute(const std::vector<std::int32_t>& perm, const std::vector<std::int32_t>& inv) {
    for (const auto& [name, f] : doubles()) dem::permute(this->*f, perm);
    for (const auto& [name, f] : ints()) dem::permute(this->*f, perm);
    for (auto* v : {&lprev, &lnext})
      for (auto& e : *v)
        if (e >= 0) e = inv[e];
    index();
  }

  /// Rebuilds where[] from id[].
  void index() {
    where.assign(static_cast<std::size_t>(n), 0);
    for (std::int64_t i = 0; i < n; ++i) where[id[i]] = static_cast<std::int32_t>(i);
  }

  void save(core::H5File& f, const std::string& g) const {
    for (const auto& [name, field] : doubles()) f.write(g + "/beads/" + name, this->*field);
    for (const auto& [name, field] : ints()) f.write(g + "/beads/" + name, this->*field);
  }
  void load(const CheckpointReader& r) {
    for (const auto& [name, field] : doubles())
      this->*field = r.read<double>(std::string("beads/") + name, n);
    for (const auto& [name, field] : ints())
      this->*field = r.read<std::int32_t>(std::string("beads/") + name, n);
    index();
  }
};

}  // namespace shearlab::dem
