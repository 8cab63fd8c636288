// The split box: its geometry and the scene (walls, groups, grown chains)
// the protocol starts from.
#include "geometry.hpp"

#include <algorithm>
#include <cmath>

#include "../protocol_keys.hpp"
#include "shearlab/dem/chain_growth.hpp"

namespace shearlab::dem {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

namespace ds {

Geometry geometry(const DirectShearOptions& o) {
  Geometry G;
  G.L = o.box.length_m;
  G.W = o.box.width_m;
  G.H = o.box.depth_m;
  G.g = o.gap();
  G.r = o.sample.radius_m;
  G.z_gap_lo = 0.5 * G.H;
  G.z_gap_hi = 0.5 * G.H + G.g;
  G.n_per_chain = o.sample.beads_per_chain;
  G.bead_volume = 4.0 / 3.0 * kPi * G.r * G.r * G.r;
  if (o.sample.chains > 0) {
    G.n_chains = o.sample.chains;
  } else {
    const double phi =
        o.sample.expected_packing > 0 ? o.sample.expected_packing : expected_packing_for(G.n_per_chain);
    const double beads = phi * G.L * G.W * (G.H + G.g) / G.bead_volume;
    G.n_chains = std::max(1, static_cast<int>(std::ceil(beads / G.n_per_chain)));
  }
  const double nb = static_cast<double>(G.n_chains) * G.n_per_chain;
  G.growth_top = std::max(G.H, nb * G.bead_volume / (o.sample.growth_packing * G.L * G.W));
  G.z_top = G.growth_top + 2 * G.r;
  G.flange = o.target_displacement() + 2 * G.r;
  return G;
}

}  // namespace ds

namespace {

using ds::Geometry;

Wall rect(const Vec3& c, const Vec3& hu, const Vec3& hv, const std::string& group) {
  Wall w;
  w.type = WallType::Rect;
  w.point_m = c;
  w.half_u_m = hu;
  w.half_v_m = hv;
  w.group = group;
  return w;
}

/// Walls of one half's four sides between z0 and z1.
void side_walls(std::vector<Wall>& w, const Geometry& G, double z0, double z1, const std::string& group) {
  const double zc = 0.5 * (z0 + z1), hz = 0.5 * (z1 - z0);
  w.push_back(rect({0, G.W / 2, zc}, {0, G.W / 2, 0}, {0, 0, hz}, group));    // x_min
  w.push_back(rect({G.L, G.W / 2, zc}, {0, G.W / 2, 0}, {0, 0, hz}, group));  // x_max
  w.push_back(rect({G.L / 2, 0, zc}, {G.L / 2, 0, 0}, {0, 0, hz}, group));    // y_min
  w.push_back(rect({G.L / 2, G.W, zc}, {G.L / 2, 0, 0}, {0, 0, hz}, group));  // y_max
}

}  // namespace

Scene direct_shear_scene(const DirectShearOptions& o) {
  o.validate();
  const Geometry G = ds::geometry(o);
  const ChainSample sample =
      grow_chains(detail::protocol_chain_growth(o, G.n_chains, {0, 0, 0}, {G.L, G.W, G.growth_top}));

  Scene s = detail::protocol_scene(o, o.preparation.local_damping);
  s.links.k_theta_Nm_rad = o.k_theta_Nm_rad();
  s.particles.positions_m = sample.positions();
  s.particles.radius_m = {G.r};
  s.chains.chain_length = G.n_per_chain > 1 ? G.n_per_chain : 0;

  auto& w = s.walls;
  // Lower half (moves along +x): bottom, four sides, and the flange that
  // closes the opening left behind it as it moves.
  w.push_back(rect({G.L / 2, G.W / 2, 0}, {G.L / 2, 0, 0}, {0, G.W / 2, 0}, "lower"));
  side_walls(w, G, 0, G.z_gap_lo, "lower");
  w.push_back(rect({-G.flange / 2, G.W / 2, G.z_gap_lo}, {G.flange / 2, 0, 0}, {0, G.W / 2, 0}, "lower"));
  // Upper half (held): four sides up to the top, and the flange over the
  // opening ahead of the lower half.
  side_walls(w, G, G.z_gap_hi, G.z_top, "upper");
  w.push_back(
      rect({G.L + G.flange / 2, G.W / 2, G.z_gap_hi}, {G.flange / 2, 0, 0}, {0, G.W / 2, 0}, "upper"));
  // Platen, parked at the top until consolidation.
  w.push_back(rect({G.L / 2, G.W / 2, G.z_top}, {G.L / 2, 0, 0}, {0, G.W / 2, 0}, "platen"));
  for (const char* name : {"lower", "upper", "platen"}) {
    WallGroup g;
    g.name = name;
    g.mode = GroupMode::Velocity;
    s.groups.push_back(g);
  }
  const double m = 2 * G.r + s.neighbor.skin_m;
  s.domain.min_m = {-G.flange - m, -m, -m};
  s.domain.max_m = {G.L + G.flange + m, G.W + m, G.z_top + m};
  s.validate();
  return s;
}

}  // namespace shearlab::dem
