// See wall_set.hpp.
#include "wall_set.hpp"

#include <omp.h>

namespace shearlab::dem {

void WallSet::setup(const Scene& sc, std::int64_t n) {
  groups.clear();
  walls.clear();
  GroupRt fixed;
  fixed.cfg.name = "fixed";
  groups.push_back(fixed);
  for (const auto& g : sc.groups) {
    GroupRt r;
    r.cfg = g;
    groups.push_back(r);
  }
  for (const auto& w : sc.walls) {
    WallRt r;
    r.type = w.type;
    for (int a = 0; a < 3; ++a) {
      r.p[a] = w.point_m[a];
      r.n[a] = w.normal[a];
    }
    if (w.type == WallType::Rect) {
      const double nu = std::sqrt(w.half_u_m[0] * w.half_u_m[0] + w.half_u_m[1] * w.half_u_m[1] +
                                  w.half_u_m[2] * w.half_u_m[2]);
      const double nv = std::sqrt(w.half_v_m[0] * w.half_v_m[0] + w.half_v_m[1] * w.half_v_m[1] +
                                  w.half_v_m[2] * w.half_v_m[2]);
      r.hu = nu;
      r.hv = nv;
      for (int a = 0; a < 3; ++a) {
        r.u[a] = w.half_u_m[a] / nu;
        r.v[a] = w.half_v_m[a] / nv;
      }
      r.n[0] = r.u[1] * r.v[2] - r.u[2] * r.v[1];
      r.n[1] = r.u[2] * r.v[0] - r.u[0] * r.v[2];
      r.n[2] = r.u[0] * r.v[1] - r.u[1] * r.v[0];
    }
    r.group = 0;
    for (std::size_t g = 0; g < groups.size(); ++g)
      if (groups[g].cfg.name == (w.group.empty() ? "fixed" : w.group)) r.group = static_cast<int>(g);
    walls.push_back(r);
  }
  slot.assign(static_cast<std::size_t>(n) * kSlots, -1);
  history.assign(static_cast<std::size_t>(n) * kSlots, Hist{});
  near.assign(static_cast<std::size_t>(n), 0);
  reach_off.assign(static_cast<std::size_t>(n) + 1, 0);
  reach.clear();
  pair_sum.assign(6 * static_cast<std::size_t>(n), 0.0);
  disp_build_.assign(3 * groups.size(), 0.0);
}

void WallSet::update_points() {
  points.resize(3 * walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w)
    for (int a = 0; a < 3; ++a) points[3 * w + a] = walls[w].p[a] + groups[walls[w].group].disp[a];
}

void WallSet::refresh_reach(const BeadState& b, double skin, int T) {
  // Beads and walls each move less than skin / 2 until the next rebuild.
  const std::int64_t N = b.n;
  disp_build_.assign(3 * groups.size(), 0.0);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (int a = 0; a < 3; ++a) disp_build_[3 * g + a] = groups[g].disp[a];
  near.assign(N, 0);
  const std::int64_t nw = static_cast<std::int64_t>(walls.size());
  const auto in_reach = [&](std::int64_t i, std::int64_t w) {
    double n[3];
    return distance(walls[w], b, i, n) < b.rad[i] + skin;
  };
  reach_off.assign(N + 1, 0);
  pair_sum.resize(6 * static_cast<std::size_t>(N));
  if (nw > 0) {
#pragma omp parallel for num_threads(T) schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      std::int64_t c = 0;
      for (std::int64_t w = 0; w < nw; ++w) c += in_reach(i, w);
      reach_off[i + 1] = c;
      near[i] = c > 0;
      std::int32_t* s = &slot[static_cast<std::size_t>(i) * kSlots];
      for (int q = 0; q < kSlots; ++q)
        if (s[q] >= 0 && !in_reach(i, s[q])) s[q] = -1;
    }
  }
  for (std::int64_t i = 0; i < N; ++i) reach_off[i + 1] += reach_off[i];
  reach.resize(static_cast<std::size_t>(reach_off[N]));
  if (nw > 0) {
#pragma omp parallel for num_threads(T) schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      std::int64_t k = reach_off[i];
      for (std::int64_t w = 0; w < nw && k < reach_off[i + 1]; ++w)
        if (in_reach(i, w)) reach[static_cast<std::size_t>(k++)] = static_cast<std::int32_t>(w);
    }
  }
}

double WallSet::moved2_since_build() const {
  double moved2 = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a)
      d2 += (groups[g].disp[a] - disp_build_[3 * g + a]) * (groups[g].disp[a] - disp_build_[3 * g + a]);
    moved2 = std::max(moved2, d2);
  }
  return moved2;
}

void WallSet::save(core::H5File& f, const std::string& g) const {
  f.write(g + "/beads/wall_slots", slot);
  f.write(g + "/beads/wall_history", flatten(history));
  f.write(g + "/beads/near_wall", near);
  f.write(g + "/walls/reach_offsets", reach_off);
  f.write(g + "/walls/reach", reach);
  f.write(g + "/groups/displacement_at_build_m", disp_build_);
  for (const auto& field : group_fields()) {
    std::vector<double> v(groups.size() * field.width);
    for (std::size_t q = 0; q < groups.size(); ++q) field.get(groups[q], &v[q * field.width]);
    f.write(g + "/groups/" + field.name, v);
  }
}

void WallSet::load(const CheckpointReader& r, std::int64_t n) {
  const std::int64_t slots = n * kSlots, ng = static_cast<std::int64_t>(groups.size());
  slot = r.read<std::int32_t>("beads/wall_slots", slots);
  history = unflatten(r.read<double>("beads/wall_history", slots * 6));
  near = r.read<std::uint8_t>("beads/near_wall", n);
  reach_off = r.read<std::int64_t>("walls/reach_offsets", n + 1);
  reach = r.read<std::int32_t>("walls/reach", reach_off.back());
  pair_sum.resize(6 * static_cast<std::size_t>(n));
  disp_build_ = r.read<double>("groups/displacement_at_build_m", 3 * ng);
  for (const auto& field : group_fields()) {
    const auto v = r.read<double>(std::string("groups/") + field.name, ng * field.width);
    for (std::size_t q = 0; q < groups.size(); ++q) field.set(groups[q], &v[q * field.width]);
  }
}

}  // namespace shearlab::dem
