// DEM engine implementation. See engine.hpp for the step loop and
// docs/dem.md for the physics and its references.
#include "shearlab/dem/engine.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

#include "chain_links.hpp"
#include "laws/hertz_mindlin.hpp"
#include "laws/linear_spring.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"
#include "wall_set.hpp"

namespace shearlab::dem {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kWallSlots = 6;  // simultaneous wall contacts one bead can remember

using Hist = laws::ContactHistory;
using LawRt = laws::LinearSpring;
using CF = laws::ContactForce;

template <class T>
void permute(std::vector<T>& v, const std::vector<std::int32_t>& perm, std::size_t block = 1) {
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < perm.size(); ++k)
    for (std::size_t b = 0; b < block; ++b)
      out[k * block + b] = v[static_cast<std::size_t>(perm[k]) * block + b];
  v.swap(out);
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

void read_bead_file(const std::string& path, std::vector<Vec3>& positions, std::vector<double>& radii,
                    std::vector<Vec3>& velocities) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read bead file '" + path + "': check dem.particles.file");
  std::string line;
  int lineno = 0;
  std::size_t ncols = 0;
  while (std::getline(in, line)) {
    ++lineno;
    auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream is(line);
    std::vector<double> v;
    double d;
    while (is >> d) v.push_back(d);
    if (!is.eof())
      throw InputError("bead file '" + path + "' line " + std::to_string(lineno) + ": not a number");
    if (v.empty()) continue;
    if (v.size() != 4 && v.size() != 7)
      throw InputError("bead file '" + path + "' line " + std::to_string(lineno) + ": " +
                       std::to_string(v.size()) + " columns, expected 4 (x y z r) or 7 (x y z r vx vy vz)");
    if (ncols != 0 && v.size() != ncols)
      throw InputError("bead file '" + path + "' line " + std::to_string(lineno) +
                       ": column count changes; use the same number of columns on every line");
    ncols = v.size();
    positions.push_back({v[0], v[1], v[2]});
    radii.push_back(v[3]);
    velocities.push_back(ncols == 7 ? Vec3{v[4], v[5], v[6]} : Vec3{0, 0, 0});
  }
}

struct Engine::Impl {
  Scene sc;
  EngineInfo info;
  int T = 1;
  std::int64_t N = 0;
  double dt = 0;

  // Bead state, structure of arrays, internal (cell-sorted) order.
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<double> rad, mass, imass, iinert, inert, rotx, roty, rotz, bx, by, bz;
  std::vector<std::int32_t> id, chain, cidx, lprev, lnext;
  std::vector<std::int32_t> where;  // id -> internal index
  /// Every per-bead field by name, for re-sorting and checkpoints: a field
  /// added here is permuted and saved with the others.
  static const std::vector<std::pair<const char*, std::vector<double> Impl::*>>& bead_doubles();
  static const std::vector<std::pair<const char*, std::vector<std::int32_t> Impl::*>>& bead_ints();

  // Half Verlet list (j > i) in CSR form with history per entry.
  std::vector<std::int64_t> nb_off;
  std::vector<std::int32_t> nb_j;
  std::vector<Hist> hist;
  std::vector<std::uint8_t> active;

  std::vector<WallRt> walls;
  std::vector<GroupRt> groups;
  std::vector<std::int32_t> wslot;      // N * kWallSlots wall index or -1
  std::vector<double> wpos;             // current wall points (3 per wall), set per force call
  std::vector<std::uint8_t> near_wall;  // bead within r + skin of a wall at the last rebuild
  /// The walls each bead may touch before the next rebuild (within r + skin
  /// at the last one), ascending, CSR: a bead at a box wall tries one or
  /// two walls instead of all of them.
  std::vector<std::int64_t> wcand_off;
  std::vector<std::int32_t> wcand;
  /// Pair force and torque of the beads near a wall, left for the wall pass
  /// to add (6 per bead), so F[i] receives one sum as if both were one loop.
  std::vector<double> pair_sum;
  std::vector<double> wall_disp_build;  // group displacements at the last rebuild (3 per group)
  std::vector<Hist> whist;

  std::vector<std::int32_t> link_a, link_b;          // internal indices
  std::vector<double> link_sqrt_meff;                // sqrt of each link's reduced mass (masses are fixed)
  std::vector<std::int32_t> bend_a, bend_b, bend_c;  // internal indices
  ChainLinkLaw lk;                                   // links and bends

  // Per-thread force buffers (thread 0 writes into fx.. directly).
  std::vector<std::vector<double>> tbuf;
  std::vector<std::vector<double>> gbuf;

  // Cells.
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, csz[3] = {1, 1, 1};
  int nc[3] = {1, 1, 1};
  double Lp[3] = {0, 0, 0}, iLp[3] = {0, 0, 0};  // periodic lengths (0 = not periodic)
  bool periodic = false;
  std::vector<std::int32_t> cell_start, cell_items;

  LawRt pp, pw;  // the linear law; pp also sets the touching links' push
  laws::HertzMindlin hp, hw;
  bool hertz = false;  // contact.model == hertz_mindlin: hp, hw act instead of pp, pw
  /// Calls f(pair law, wall law) with the scene's contact model: the one
  /// place that names the laws (a new law adds its member and a branch).
  template <class F>
  decltype(auto) with_laws(F&& f) const {
    return hertz ? f(hp, hw) : f(pp, pw);
  }
  bool roll = false;

  std::int64_t step = 0;
  double time = 0;
  std::int64_t rebuilds = 0;
  StageTimes times;

  void init();
  void load_beads();
  void setup_chains();
  void setup_walls();
  void setup_domain();
  void compute_dt();
  void check_initial_overlaps();
  int cell_of(std::int64_t i, int axis) const {
    const double p = axis == 0 ? x[i] : axis == 1 ? y[i] : z[i];
    int c = static_cast<int>(std::floor((p - lo[axis]) / csz[axis]));
    return std::clamp(c, 0, nc[axis] - 1);
  }
  std::int64_t cell_index(std::int64_t i) const {
    return (static_cast<std::int64_t>(cell_of(i, 2)) * nc[1] + cell_of(i, 1)) * nc[0] + cell_of(i, 0);
  }
  void min_image(double& dx, double& dy) const {
    dx -= Lp[0] * std::nearbyint(dx * iLp[0]);
    dy -= Lp[1] * std::nearbyint(dy * iLp[1]);
  }
  void rebuild(bool sort);
  void sort_beads(std::vector<std::int32_t>& inv);
  void bin();
  void update_groups(bool advance);
  void forces(double dth);
  template <class Law, bool kRoll, bool kPer, bool kLocal>
  void forces_t(const Law& lp, const Law& lw, double dth);
  template <class Law>
  void forces_with(const Law& lp, const Law& lw, double dth);
  void do_step();
  template <bool kPer>
  double kick_drift();
  double wall_geometry(const WallRt& w, std::int64_t i, double* n) const;
};

Engine::Engine(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  impl_->sc = scene;
  impl_->init();
}
Engine::~Engine() = default;

void Engine::Impl::load_beads() {
  std::vector<Vec3> pos, vel, ang;
  std::vector<double> rr;
  const auto& p = sc.particles;
  if (!p.file.empty()) {
    std::string path = p.file;
    if (path[0] != '/') path = sc.base_dir + "/" + path;
    read_bead_file(path, pos, rr, vel);
  }
  ang.assign(pos.size(), Vec3{0, 0, 0});
  for (std::size_t k = 0; k < p.positions_m.size(); ++k) {
    pos.push_back(p.positions_m[k]);
    rr.push_back(p.radius_m.empty() ? 1.0e-3 : p.radius_m.size() == 1 ? p.radius_m[0] : p.radius_m[k]);
    vel.push_back(p.velocities_m_s.empty() ? Vec3{0, 0, 0} : p.velocities_m_s[k]);
    ang.push_back(p.angular_velocities_rad_s.empty() ? Vec3{0, 0, 0} : p.angular_velocities_rad_s[k]);
  }
  if (pos.empty())
    throw InputError("the scene has no beads: give dem.particles.file or dem.particles.positions_m");
  if (pos.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 2))
    throw InputError("too many beads (" + std::to_string(pos.size()) + ")");
  N = static_cast<std::int64_t>(pos.size());
  auto alloc = [&](std::vector<double>& v) { v.assign(N, 0.0); };
  for (auto* v : {&x,  &y,  &z,   &vx,   &vy,    &vz,     &wx,    &wy,   &wz,   &fx,   &fy, &fz, &tx,
                  &ty, &tz, &rad, &mass, &imass, &iinert, &inert, &rotx, &roty, &rotz, &bx, &by, &bz})
    alloc(*v);
  id.resize(N);
  chain.assign(N, -1);
  cidx.assign(N, -1);
  lprev.assign(N, -1);
  lnext.assign(N, -1);
  const double rho = p.density_kg_m3 * p.density_scale;
  for (std::int64_t i = 0; i < N; ++i) {
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(pos[i][a]) || !std::isfinite(vel[i][a]) || !std::isfinite(ang[i][a]))
        throw InputError("bead " + std::to_string(i) + " has a non-finite position or velocity");
    if (!(rr[i] > 0))
      throw InputError("bead " + std::to_string(i) + " has radius " + std::to_string(rr[i]) +
                       " m: radii must be positive");
    x[i] = pos[i][0];
    y[i] = pos[i][1];
    z[i] = pos[i][2];
    vx[i] = vel[i][0] + p.initial_velocity_m_s[0];
    vy[i] = vel[i][1] + p.initial_velocity_m_s[1];
    vz[i] = vel[i][2] + p.initial_velocity_m_s[2];
    wx[i] = ang[i][0];
    wy[i] = ang[i][1];
    wz[i] = ang[i][2];
    rad[i] = rr[i];
    mass[i] = rho * 4.0 / 3.0 * kPi * rr[i] * rr[i] * rr[i];
    imass[i] = 1.0 / mass[i];
    inert[i] = 0.4 * mass[i] * rr[i] * rr[i];
    iinert[i] = 1.0 / inert[i];
    id[i] = static_cast<std::int32_t>(i);
  }
  for (const auto f : p.fixed) {
    if (f < 0 || f >= N)
      throw ConfigError("dem.particles.fixed: bead " + std::to_string(f) + " does not exist (there are " +
                        std::to_string(N) + " beads)");
    // Zero inverse mass and inertia: the kicks leave the bead at rest.
    imass[f] = 0;
    iinert[f] = 0;
    vx[f] = vy[f] = vz[f] = wx[f] = wy[f] = wz[f] = 0;
  }
}

void Engine::Impl::setup_chains() {
  std::vector<std::vector<std::int64_t>> lists = sc.chains.lists;
  if (sc.chains.chain_length >= 2) {
    if (N % sc.chains.chain_length != 0)
      throw ConfigError("dem.chains.chain_length = " + std::to_string(sc.chains.chain_length) +
                        " does not divide the number of beads (" + std::to_string(N) +
                        "): use a divisor or explicit dem.chains.lists");
    for (std::int64_t c = 0; c < N / sc.chains.chain_length; ++c) {
      std::vector<std::int64_t> l;
      for (int k = 0; k < sc.chains.chain_length; ++k) l.push_back(c * sc.chains.chain_length + k);
      lists.push_back(l);
    }
  }
  const double tol = sc.particles.overlap_tolerance_m;
  for (std::size_t c = 0; c < lists.size(); ++c) {
    const auto& l = lists[c];
    for (std::size_t k = 0; k < l.size(); ++k) {
      const std::int64_t b = l[k];
      const std::string where = "dem.chains: bead " + std::to_string(b) + " (chain " + std::to_string(c) +
                                ", position " + std::to_string(k) + ")";
      if (b < 0 || b >= N)
        throw ConfigError(where + " does not exist: bead indices must be in [0, " + std::to_string(N) + ")");
      if (chain[b] >= 0)
        throw ConfigError(where + " is already in chain " + std::to_string(chain[b]) +
                          ": a bead belongs to one chain at most");
      chain[b] = static_cast<std::int32_t>(c);
      cidx[b] = static_cast<std::int32_t>(k);
      if (k > 0) {
        const std::int64_t a = l[k - 1];
        double dx = x[b] - x[a], dy = y[b] - y[a], dz = z[b] - z[a];
        min_image(dx, dy);
        const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double rs = rad[a] + rad[b];
        if (dist > rs + lk.gap + tol)
          throw InputError("dem.chains: beads " + std::to_string(a) + " and " + std::to_string(b) +
                           " are consecutive in chain " + std::to_string(c) + " but " + std::to_string(dist) +
                           " m apart, more than r_a + r_b + gap_max = " + std::to_string(rs + lk.gap) +
                           " m: links join only neighbouring beads");
        lprev[b] = static_cast<std::int32_t>(a);
        lnext[a] = static_cast<std::int32_t>(b);
        link_a.push_back(static_cast<std::int32_t>(a));
        link_b.push_back(static_cast<std::int32_t>(b));
      }
      if (k >= 2) {
        bend_a.push_back(static_cast<std::int32_t>(l[k - 2]));
        bend_b.push_back(static_cast<std::int32_t>(l[k - 1]));
        bend_c.push_back(static_cast<std::int32_t>(b));
      }
    }
  }
  link_sqrt_meff.resize(link_a.size());
  for (std::size_t l = 0; l < link_a.size(); ++l) {
    const auto a = link_a[l], b = link_b[l];
    link_sqrt_meff[l] = std::sqrt(mass[a] * mass[b] / (mass[a] + mass[b]));
  }
  info.chains = lists.size();
  info.links = link_a.size();
  info.bends = bend_a.size();
}

void Engine::Impl::setup_walls() {
  groups.clear();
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
  wslot.assign(static_cast<std::size_t>(N) * kWallSlots, -1);
  whist.assign(static_cast<std::size_t>(N) * kWallSlots, Hist{});
  info.walls = walls.size();
  info.groups = groups.size();
}

void Engine::Impl::setup_domain() {
  const auto& d = sc.domain;
  double rmax = 0;
  for (std::int64_t i = 0; i < N; ++i) rmax = std::max(rmax, rad[i]);
  const double cut = 2 * rmax + sc.neighbor.skin_m;
  bool given = false;
  for (int a = 0; a < 3; ++a) given = given || d.max_m[a] > d.min_m[a];
  if (given) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = d.min_m[a];
      hi[a] = d.max_m[a];
    }
  } else {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::numeric_limits<double>::max();
      hi[a] = -lo[a];
    }
    for (std::int64_t i = 0; i < N; ++i) {
      lo[0] = std::min(lo[0], x[i]);
      hi[0] = std::max(hi[0], x[i]);
      lo[1] = std::min(lo[1], y[i]);
      hi[1] = std::max(hi[1], y[i]);
      lo[2] = std::min(lo[2], z[i]);
      hi[2] = std::max(hi[2], z[i]);
    }
  }
  const bool per[3] = {d.periodic_x, d.periodic_y, false};
  periodic = per[0] || per[1];
  double cs = cut;
  for (;;) {
    std::int64_t total = 1;
    for (int a = 0; a < 3; ++a) {
      nc[a] = std::max(1, static_cast<int>(std::floor((hi[a] - lo[a]) / cs)));
      total *= nc[a];
    }
    if (total <= std::max<std::int64_t>(64, 2 * N)) break;
    cs *= 1.25;  // keep the grid memory proportional to the beads
  }
  for (int a = 0; a < 3; ++a) {
    csz[a] = hi[a] > lo[a] ? (hi[a] - lo[a]) / nc[a] : 1.0;
    if (per[a]) {
      Lp[a] = hi[a] - lo[a];
      iLp[a] = 1.0 / Lp[a];
      if (nc[a] < 3)
        throw ConfigError(std::string("dem.domain: the periodic length along ") + (a == 0 ? "x" : "y") +
                          " (" + std::to_string(Lp[a]) + " m) must be at least 3 neighbour cutoffs (3 x " +
                          std::to_string(cut) + " m)");
    }
  }
}

void Engine::Impl::compute_dt() {
  double mmin = std::numeric_limits<double>::max(), rmin = mmin, imin = mmin;
  for (std::int64_t i = 0; i < N; ++i) {
    mmin = std::min(mmin, mass[i]);
    rmin = std::min(rmin, rad[i]);
    imin = std::min(imin, inert[i]);
  }
  info.min_mass_kg = mmin;
  // Highest angular frequency of any spring acting on the lightest bead: a
  // pair oscillates with m_eff = m/2; a tangential spring also turns the
  // beads (1/m + r^2/I = 3.5/m per bead).
  std::vector<laws::StiffnessLimit> c;
  with_laws([&](const auto& lp, const auto& lw) {
    lp.add_stiffness_limits(mmin, imin, rmin, false, "dem.contact", c);
    lw.add_stiffness_limits(mmin, imin, rmin, true, "dem.wall_contact", c);
    return 0;
  });
  if (hertz) pp.add_stiffness_limits(mmin, imin, rmin, false, "dem.contact", c);  // touching links
  lk.add_stiffness_limits(mmin, rmin, !link_a.empty(), !bend_a.empty(), c);
  const laws::StiffnessLimit* best = &c[0];
  for (const auto& k : c)
    if (k.omega2 > best->omega2) best = &k;
  info.dt_limit_s = 2.0 / std::sqrt(best->omega2);
  info.dt_limit_reason = best->why;
  if (sc.time.dt_s > 0) {
    if (sc.time.dt_s > info.dt_limit_s) {
      std::ostringstream os;
      os << "dem.time.dt_s = " << sc.time.dt_s << " s exceeds the stability limit " << info.dt_limit_s
         << " s (2/omega_max, set by " << best->why << " and the lightest bead, " << mmin
         << " kg): use dt_s <= " << info.dt_limit_s << " (typically 0.1 of it) or dt_s = 0 for automatic";
      throw ConfigError(os.str());
    }
    dt = sc.time.dt_s;
  } else {
    dt = sc.time.dt_safety * info.dt_limit_s;
  }
  info.dt_s = dt;
}

void Engine::Impl::check_initial_overlaps() {
  const double tol = sc.particles.overlap_tolerance_m;
  for (std::int64_t i = 0; i < N; ++i) {
    for (std::int64_t k = nb_off[i]; k < nb_off[i + 1]; ++k) {
      const std::int32_t j = nb_j[k];
      double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
      min_image(dx, dy);
      const double ov = rad[i] + rad[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (ov > tol) {
        std::ostringstream os;
        os << "beads " << std::min(id[i], id[j]) << " and " << std::max(id[i], id[j]) << " overlap by " << ov
           << " m at the start, more than dem.particles.overlap_tolerance_m = " << tol
           << " m: move them apart or raise the tolerance";
        throw InputError(os.str());
      }
    }
  }
  for (std::size_t l = 0; l < link_a.size(); ++l) {
    const auto a = link_a[l], b = link_b[l];
    double dx = x[a] - x[b], dy = y[a] - y[b], dz = z[a] - z[b];
    min_image(dx, dy);
    const double ov = rad[a] + rad[b] - std::sqrt(dx * dx + dy * dy + dz * dz);
    if (ov > tol) {
      std::ostringstream os;
      os << "linked beads " << id[a] << " and " << id[b] << " overlap by " << ov
         << " m at the start, more than dem.particles.overlap_tolerance_m = " << tol << " m";
      throw InputError(os.str());
    }
  }
  // A bead inside a wall (or behind a one-sided plane) would be shot out by
  // the wall's spring at the first step.
  for (std::int64_t i = 0; i < N; ++i)
    for (std::int64_t c = wcand_off[i]; c < wcand_off[i + 1]; ++c) {
      const std::int32_t w = wcand[static_cast<std::size_t>(c)];
      double n[3];
      const double ov = rad[i] - wall_geometry(walls[w], i, n);
      if (ov > tol) {
        std::ostringstream os;
        os << "bead " << id[i] << " overlaps dem.walls[" << w << "] by " << ov
           << " m at the start (its centre is " << rad[i] - ov << " m from the wall"
           << (walls[w].type == WallType::Plane ? ", measured along the normal towards the beads" : "")
           << "), more than dem.particles.overlap_tolerance_m = " << tol
           << " m: move the bead or the wall, or check the wall's normal";
        throw InputError(os.str());
      }
    }
}

void Engine::Impl::init() {
  sc.validate();
  T = sc.threads > 0 ? sc.threads : std::max(1, omp_get_max_threads());
  info.threads = T;
  info.density_scale = sc.particles.density_scale;
  pp = LawRt::from(sc.contact);
  pw = LawRt::from(sc.wall_contact);
  hertz = sc.contact.model == ContactModel::HertzMindlin;
  if (hertz) {
    hp = laws::HertzMindlin::from(sc.contact, false);
    hw = laws::HertzMindlin::from(sc.wall_contact, true);
  }
  roll = pp.roll || pw.roll;
  lk = ChainLinkLaw::from(sc.links, pp);
  load_beads();
  setup_domain();
  setup_chains();
  setup_walls();
  compute_dt();
  info.beads = static_cast<std::size_t>(N);
  tbuf.assign(T, {});
  for (int t = 0; t < T; ++t) tbuf[t].assign(static_cast<std::size_t>(N) * 6, 0.0);
  gbuf.assign(T, std::vector<double>(groups.size() * 3, 0.0));
  nb_off.assign(N + 1, 0);
  rebuild(true);
  check_initial_overlaps();
  where.assign(N, 0);
  for (std::int64_t i = 0; i < N; ++i) where[id[i]] = static_cast<std::int32_t>(i);
  update_groups(false);
  forces(0.0);  // initial forces; history does not advance
}

void Engine::Impl::bin() {
  const std::int64_t ncell = static_cast<std::int64_t>(nc[0]) * nc[1] * nc[2];
  cell_start.assign(ncell + 1, 0);
  std::vector<std::int64_t> ci(N);
  for (std::int64_t i = 0; i < N; ++i) {
    ci[i] = cell_index(i);
    ++cell_start[ci[i] + 1];
  }
  for (std::int64_t c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  cell_items.assign(N, 0);
  std::vector<std::int32_t> fill(cell_start.begin(), cell_start.end() - 1);
  for (std::int64_t i = 0; i < N; ++i) cell_items[fill[ci[i]]++] = static_cast<std::int32_t>(i);
}

void Engine::Impl::sort_beads(std::vector<std::int32_t>& inv) {
  bin();  // cell_items is a stable counting sort by cell: the new order
  const std::vector<std::int32_t> perm = cell_items;
  inv.assign(N, 0);
  for (std::int64_t k = 0; k < N; ++k) inv[perm[k]] = static_cast<std::int32_t>(k);
  for (const auto& [name, field] : bead_doubles()) permute(this->*field, perm);
  for (const auto& [name, field] : bead_ints()) permute(this->*field, perm);
  permute(wslot, perm, kWallSlots);
  permute(whist, perm, kWallSlots);
  auto remap = [&](std::vector<std::int32_t>& v) {
    for (auto& e : v)
      if (e >= 0) e = inv[e];
  };
  remap(lprev);
  remap(lnext);
  remap(link_a);
  remap(link_b);
  remap(bend_a);
  remap(bend_b);
  remap(bend_c);
  for (std::int64_t i = 0; i < N; ++i) where[id[i]] = static_cast<std::int32_t>(i);
}

void Engine::Impl::rebuild(bool sort) {
  // The history of touching pairs is carried across the rebuild from a
  // source list in CSR form, sorted by (i, j): without a re-sort that is the
  // old list itself (no copy); after a re-sort, its touching entries renamed
  // to the new order and sorted.
  std::vector<std::int64_t> src_off;
  std::vector<std::int32_t> src_j;
  std::vector<Hist> src_h;
  std::vector<std::uint8_t> src_active;  // empty: every source entry touches
  if (sort) {
    struct Entry {
      std::int32_t a, b;
      Hist h;
    };
    std::vector<Entry> old;
    {
      // collected per thread over contiguous blocks, then joined in order
      const std::int64_t nl = static_cast<std::int64_t>(nb_off.size()) - 1;
      std::vector<std::vector<Entry>> part(T);
#pragma omp parallel num_threads(T)
      {
        auto& mine = part[omp_get_thread_num()];
#pragma omp for schedule(static)
        for (std::int64_t i = 0; i < nl; ++i)
          for (std::int64_t k = nb_off[i]; k < nb_off[i + 1]; ++k)
            if (active[k]) mine.push_back({static_cast<std::int32_t>(i), nb_j[k], hist[k]});
      }
      std::size_t total = 0;
      for (const auto& p : part) total += p.size();
      old.reserve(total);
      for (const auto& p : part) old.insert(old.end(), p.begin(), p.end());
    }
    if (where.size() != static_cast<std::size_t>(N)) where.assign(N, 0);
    std::vector<std::int32_t> inv;
    sort_beads(inv);
    for (auto& e : old) {
      e.a = inv[e.a];
      e.b = inv[e.b];
      if (e.a > e.b) {
        std::swap(e.a, e.b);
        for (int c = 0; c < 3; ++c) {  // both are antisymmetric in the pair
          e.h.s[c] = -e.h.s[c];
          e.h.m[c] = -e.h.m[c];
        }
      }
    }
    std::sort(old.begin(), old.end(),
              [](const Entry& p, const Entry& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; });
    src_off.assign(N + 1, 0);
    for (const auto& e : old) ++src_off[e.a + 1];
    for (std::int64_t i = 0; i < N; ++i) src_off[i + 1] += src_off[i];
    src_j.resize(old.size());
    src_h.resize(old.size());
    for (std::size_t k = 0; k < old.size(); ++k) {
      src_j[k] = old[k].b;
      src_h[k] = old[k].h;
    }
  } else if (static_cast<std::int64_t>(nb_off.size()) == N + 1) {
    src_off.swap(nb_off);
    src_j.swap(nb_j);
    src_h.swap(hist);
    src_active.swap(active);
  } else {
    src_off.assign(N + 1, 0);  // the first build: nothing to carry
  }
  bin();

  const double skin = sc.neighbor.skin_m;
  std::vector<std::vector<std::int32_t>> tj(T);
  std::vector<std::vector<Hist>> th(T);
  std::vector<std::vector<std::uint8_t>> ta(T);
  std::vector<std::int64_t> first_i(T + 1, N);  // the first bead of each thread's block
  nb_off.assign(N + 1, 0);
#pragma omp parallel num_threads(T)
  {
    const int t = omp_get_thread_num();
    std::vector<std::int32_t> cand;
#pragma omp for schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      if (first_i[t] == N) first_i[t] = i;
      cand.clear();
      const int c0 = cell_of(i, 0), c1 = cell_of(i, 1), c2 = cell_of(i, 2);
      for (int dz = -1; dz <= 1; ++dz) {
        const int k2 = c2 + dz;
        if (k2 < 0 || k2 >= nc[2]) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          int k1 = c1 + dy;
          if (Lp[1] > 0)
            k1 = (k1 + nc[1]) % nc[1];
          else if (k1 < 0 || k1 >= nc[1])
            continue;
          for (int dx = -1; dx <= 1; ++dx) {
            int k0 = c0 + dx;
            if (Lp[0] > 0)
              k0 = (k0 + nc[0]) % nc[0];
            else if (k0 < 0 || k0 >= nc[0])
              continue;
            const std::int64_t cell = (static_cast<std::int64_t>(k2) * nc[1] + k1) * nc[0] + k0;
            for (std::int32_t q = cell_start[cell]; q < cell_start[cell + 1]; ++q) {
              const std::int32_t j = cell_items[q];
              if (j <= i || j == lprev[i] || j == lnext[i]) continue;
              double ddx = x[i] - x[j], ddy = y[i] - y[j], ddz = z[i] - z[j];
              if (periodic) min_image(ddx, ddy);
              const double rc = rad[i] + rad[j] + skin;
              if (ddx * ddx + ddy * ddy + ddz * ddz < rc * rc) cand.push_back(j);
            }
          }
        }
      }
      std::sort(cand.begin(), cand.end());
      nb_off[i + 1] = static_cast<std::int64_t>(cand.size());
      std::int64_t e = src_off[i];
      const std::int64_t e_end = src_off[i + 1];
      for (const auto j : cand) {
        while (e < e_end && src_j[e] < j) ++e;
        tj[t].push_back(j);
        if (e < e_end && src_j[e] == j && (src_active.empty() || src_active[e])) {
          th[t].push_back(src_h[e]);
          ta[t].push_back(1);
        } else {
          th[t].push_back(Hist{});
          ta[t].push_back(0);
        }
      }
    }
    // The list in bead order: each thread holds a contiguous, ordered block
    // of beads (static schedule) and copies it to its place.
#pragma omp single
    {
      for (std::int64_t i = 0; i < N; ++i) nb_off[i + 1] += nb_off[i];
      nb_j.resize(static_cast<std::size_t>(nb_off[N]));
      hist.resize(static_cast<std::size_t>(nb_off[N]));
      active.resize(static_cast<std::size_t>(nb_off[N]));
    }
    if (!tj[t].empty()) {
      const std::int64_t at = nb_off[first_i[t]];
      std::copy(tj[t].begin(), tj[t].end(), nb_j.begin() + at);
      std::copy(th[t].begin(), th[t].end(), hist.begin() + at);
      std::copy(ta[t].begin(), ta[t].end(), active.begin() + at);
    }
#pragma omp for schedule(static) nowait
    for (std::int64_t i = 0; i < N; ++i) {
      bx[i] = x[i];
      by[i] = y[i];
      bz[i] = z[i];
    }
  }
  // Walls each bead may touch before the next rebuild (beads and walls
  // each move less than skin / 2 until then). A wall contact slot of a wall
  // out of reach is freed now: that contact has ended.
  wall_disp_build.assign(3 * groups.size(), 0.0);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (int a = 0; a < 3; ++a) wall_disp_build[3 * g + a] = groups[g].disp[a];
  near_wall.assign(N, 0);
  const std::int64_t nw = static_cast<std::int64_t>(walls.size());
  const auto in_reach = [&](std::int64_t i, std::int64_t w) {
    double n[3];
    return wall_geometry(walls[w], i, n) < rad[i] + skin;
  };
  wcand_off.assign(N + 1, 0);
  pair_sum.resize(6 * static_cast<std::size_t>(N));
  if (nw > 0) {
#pragma omp parallel for num_threads(T) schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      std::int64_t c = 0;
      for (std::int64_t w = 0; w < nw; ++w) c += in_reach(i, w);
      wcand_off[i + 1] = c;
      near_wall[i] = c > 0;
      std::int32_t* slots = &wslot[static_cast<std::size_t>(i) * kWallSlots];
      for (int q = 0; q < kWallSlots; ++q)
        if (slots[q] >= 0 && !in_reach(i, slots[q])) slots[q] = -1;
    }
  }
  for (std::int64_t i = 0; i < N; ++i) wcand_off[i + 1] += wcand_off[i];
  wcand.resize(static_cast<std::size_t>(wcand_off[N]));
  if (nw > 0) {
#pragma omp parallel for num_threads(T) schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      std::int64_t k = wcand_off[i];
      for (std::int64_t w = 0; w < nw && k < wcand_off[i + 1]; ++w)
        if (in_reach(i, w)) wcand[static_cast<std::size_t>(k++)] = static_cast<std::int32_t>(w);
    }
  }
  ++rebuilds;
}

void Engine::Impl::update_groups(bool advance) {
  // Moves the wall groups to the time of the coming force evaluation.
  for (auto& g : groups) advance_group(g, time, dt, advance);
}

double Engine::Impl::wall_geometry(const WallRt& w, std::int64_t i, double* n) const {
  const auto& g = groups[w.group];
  const double p[3] = {w.p[0] + g.disp[0], w.p[1] + g.disp[1], w.p[2] + g.disp[2]};
  return wall_distance(w, p, x[i], y[i], z[i], n);
}

template <class Law, bool kRoll, bool kPer, bool kLocal>
void Engine::Impl::forces_t(const Law& lp, const Law& lw, double dth) {
  const std::size_t G = groups.size();
  const std::size_t nw = walls.size();
  const double gx = sc.gravity_m_s2[0], gy = sc.gravity_m_s2[1], gz = sc.gravity_m_s2[2];
  const double alpha = sc.local_damping;
  const double h = 0.5 * dt;
  const bool kick = dth > 0;
  double t_pair = 0, t_wall = 0, t_link = 0, t_gather = 0;
  wpos.resize(3 * nw);
  for (std::size_t w = 0; w < nw; ++w)
    for (int a = 0; a < 3; ++a) wpos[3 * w + a] = walls[w].p[a] + groups[walls[w].group].disp[a];
#pragma omp parallel num_threads(T)
  {
    const int t = omp_get_thread_num();
    // Each thread accumulates into its own buffer (zeroed by the previous
    // gather), so no barrier is needed before the gather.
    double* F[6];
    for (int c = 0; c < 6; ++c) F[c] = tbuf[t].data() + static_cast<std::size_t>(c) * N;
    double* gb = gbuf[t].data();
    std::fill(gb, gb + 3 * G, 0.0);
    const double t0 = t == 0 ? now_s() : 0;
    // --- pair and wall contacts: half list, reaction on j into this thread's buffer
    {
      // Local restrict pointers: the force stores cannot alias the state, so
      // the compiler keeps the array bases in registers.
      const double* __restrict x = this->x.data();
      const double* __restrict y = this->y.data();
      const double* __restrict z = this->z.data();
      const double* __restrict vx = this->vx.data();
      const double* __restrict vy = this->vy.data();
      const double* __restrict vz = this->vz.data();
      const double* __restrict wx = this->wx.data();
      const double* __restrict wy = this->wy.data();
      const double* __restrict wz = this->wz.data();
      const double* __restrict rad = this->rad.data();
      const double* __restrict mass = this->mass.data();
      const double* __restrict inert = this->inert.data();
      const std::int64_t* __restrict nb_off = this->nb_off.data();
      const std::int32_t* __restrict nb_j = this->nb_j.data();
      Hist* __restrict hist = this->hist.data();
      std::uint8_t* __restrict active = this->active.data();
      double* __restrict F0 = F[0];
      double* __restrict F1 = F[1];
      double* __restrict F2 = F[2];
      double* __restrict F3 = F[3];
      double* __restrict F4 = F[4];
      double* __restrict F5 = F[5];
#pragma omp for schedule(static) nowait
      for (std::int64_t i = 0; i < N; ++i) {
        const double xi = x[i], yi = y[i], zi = z[i], ri = rad[i], mi = mass[i];
        const double vxi = vx[i], vyi = vy[i], vzi = vz[i], wxi = wx[i], wyi = wy[i], wzi = wz[i];
        const double ii = kRoll ? inert[i] + mi * ri * ri : 0.0;
        const double sqrt_half_mi = std::sqrt(0.5 * mi);
        double fi[3] = {0, 0, 0}, ti[3] = {0, 0, 0};
        for (std::int64_t k = nb_off[i]; k < nb_off[i + 1]; ++k) {
          const std::int32_t j = nb_j[k];
          double dx = xi - x[j], dy = yi - y[j];
          const double dz = zi - z[j];
          if constexpr (kPer) min_image(dx, dy);
          const double rj = rad[j];
          const double rs = ri + rj;
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= rs * rs) {
            if (active[k]) active[k] = 0;
            continue;
          }
          Hist& hh = hist[k];
          if (!active[k]) {
            hh = Hist{};
            active[k] = 1;
          }
          const double r = std::sqrt(r2), rinv = 1.0 / r;
          const double n[3] = {dx * rinv, dy * rinv, dz * rinv};
          const double mj = mass[j];
          // equal masses (the usual case) need no division and root per contact
          const double sqrt_meff = mj == mi ? sqrt_half_mi : std::sqrt(mi * mj / (mi + mj));
          const double vr[3] = {vxi - vx[j], vyi - vy[j], vzi - vz[j]};
          const double sw[3] = {ri * wxi + rj * wx[j], ri * wyi + rj * wy[j], ri * wzi + rj * wz[j]};
          double wr[3] = {0, 0, 0}, rstar = 0, ir = 0;
          if constexpr (kRoll) {
            wr[0] = wxi - wx[j];
            wr[1] = wyi - wy[j];
            wr[2] = wzi - wz[j];
            rstar = ri * rj / rs;
            const double ij = inert[j] + mj * rj * rj;
            ir = ii * ij / (ii + ij);
          } else if constexpr (!std::is_same_v<Law, LawRt>) {
            rstar = ri * rj / rs;  // the Hertz stiffness needs R* always
          }
          const CF o = lp.template force<kRoll>(n, rs - r, vr, sw, wr, sqrt_meff, rstar, ir, dth, hh);
          const double Fx = o.fn * n[0] + o.ft[0], Fy = o.fn * n[1] + o.ft[1], Fz = o.fn * n[2] + o.ft[2];
          // torques: t_i = -r_i (n x F_t) + M, t_j = -r_j (n x F_t) - M
          const double q0 = n[1] * o.ft[2] - n[2] * o.ft[1], q1 = n[2] * o.ft[0] - n[0] * o.ft[2],
                       q2 = n[0] * o.ft[1] - n[1] * o.ft[0];
          fi[0] += Fx;
          fi[1] += Fy;
          fi[2] += Fz;
          ti[0] += -ri * q0 + o.m[0];
          ti[1] += -ri * q1 + o.m[1];
          ti[2] += -ri * q2 + o.m[2];
          F0[j] -= Fx;
          F1[j] -= Fy;
          F2[j] -= Fz;
          F3[j] += -rj * q0 - o.m[0];
          F4[j] += -rj * q1 - o.m[1];
          F5[j] += -rj * q2 - o.m[2];
        }
        if (near_wall[i]) {  // the wall pass adds this sum with the wall forces
          double* ps = pair_sum.data() + 6 * i;
          ps[0] = fi[0];
          ps[1] = fi[1];
          ps[2] = fi[2];
          ps[3] = ti[0];
          ps[4] = ti[1];
          ps[5] = ti[2];
          continue;
        }
        F0[i] += fi[0];
        F1[i] += fi[1];
        F2[i] += fi[2];
        F3[i] += ti[0];
        F4[i] += ti[1];
        F5[i] += ti[2];
      }
    }
    const double t1 = t == 0 ? now_s() : 0;
    // --- wall contacts of the beads near a wall, the walls within reach
    // only. The same static schedule as the pair pass gives each bead to
    // the same thread, so F[i] gets the same sum in the same order as if
    // the walls were part of the pair loop.
    if (!walls.empty()) {
      double* __restrict F0 = F[0];
      double* __restrict F1 = F[1];
      double* __restrict F2 = F[2];
      double* __restrict F3 = F[3];
      double* __restrict F4 = F[4];
      double* __restrict F5 = F[5];
      const WallRt* __restrict wl = walls.data();
      const double* __restrict wp = wpos.data();
#pragma omp for schedule(static) nowait
      for (std::int64_t i = 0; i < N; ++i) {
        if (!near_wall[i]) continue;  // no wall within reach until the next rebuild
        const double xi = x[i], yi = y[i], zi = z[i], ri = rad[i], mi = mass[i];
        const double vxi = vx[i], vyi = vy[i], vzi = vz[i], wxi = wx[i], wyi = wy[i], wzi = wz[i];
        const double sqrt_mi = std::sqrt(mi);
        const double* ps = pair_sum.data() + 6 * i;
        double fi[3] = {ps[0], ps[1], ps[2]}, ti[3] = {ps[3], ps[4], ps[5]};
        std::int32_t* slots = &wslot[static_cast<std::size_t>(i) * kWallSlots];
        bool any_slot = false;
        for (int q = 0; q < kWallSlots; ++q) any_slot = any_slot || slots[q] >= 0;
        for (std::int64_t c = wcand_off[i]; c < wcand_off[i + 1]; ++c) {
          const std::size_t w = static_cast<std::size_t>(wcand[static_cast<std::size_t>(c)]);
          double n[3];
          const double d = wall_distance(wl[w], wp + 3 * w, xi, yi, zi, n);
          if (d >= ri && !any_slot) continue;  // the common case: far from every wall
          int s = -1;
          for (int q = 0; q < kWallSlots; ++q)
            if (slots[q] == static_cast<std::int32_t>(w)) s = q;
          if (d >= ri) {
            if (s >= 0) slots[s] = -1;
            continue;
          }
          Hist tmp;
          Hist* hp = &tmp;
          if (s < 0) {
            for (int q = 0; q < kWallSlots && s < 0; ++q)
              if (slots[q] < 0) s = q;
            if (s >= 0) {
              slots[s] = static_cast<std::int32_t>(w);
              whist[static_cast<std::size_t>(i) * kWallSlots + s] = Hist{};
            }
          }
          if (s >= 0) hp = &whist[static_cast<std::size_t>(i) * kWallSlots + s];
          const auto& g = groups[walls[w].group];
          const double vr[3] = {vxi - g.vel[0], vyi - g.vel[1], vzi - g.vel[2]};
          const double sw[3] = {ri * wxi, ri * wyi, ri * wzi};
          const double wr[3] = {wxi, wyi, wzi};
          const CF o = lw.roll ? lw.template force<true>(n, ri - d, vr, sw, wr, sqrt_mi, ri,
                                                         inert[i] + mi * ri * ri, dth, *hp)
                               : lw.template force<false>(n, ri - d, vr, sw, wr, sqrt_mi, ri, 0, dth, *hp);
          const double Fx = o.fn * n[0] + o.ft[0], Fy = o.fn * n[1] + o.ft[1], Fz = o.fn * n[2] + o.ft[2];
          const double q0 = n[1] * o.ft[2] - n[2] * o.ft[1], q1 = n[2] * o.ft[0] - n[0] * o.ft[2],
                       q2 = n[0] * o.ft[1] - n[1] * o.ft[0];
          fi[0] += Fx;
          fi[1] += Fy;
          fi[2] += Fz;
          ti[0] += -ri * q0 + o.m[0];
          ti[1] += -ri * q1 + o.m[1];
          ti[2] += -ri * q2 + o.m[2];
          double* gg = gb + 3 * walls[w].group;
          gg[0] -= Fx;
          gg[1] -= Fy;
          gg[2] -= Fz;
        }
        F0[i] += fi[0];
        F1[i] += fi[1];
        F2[i] += fi[2];
        F3[i] += ti[0];
        F4[i] += ti[1];
        F5[i] += ti[2];
      }
    }
    const double t2 = t == 0 ? now_s() : 0;
    // --- chain links (the paper's I-links) and bending, positions only
    const std::int64_t nl = static_cast<std::int64_t>(link_a.size());
#pragma omp for schedule(static) nowait
    for (std::int64_t l = 0; l < nl; ++l) {
      const std::int32_t a = link_a[l], b = link_b[l];
      double dx = x[a] - x[b], dy = y[a] - y[b];
      const double dz = z[a] - z[b];
      if constexpr (kPer) min_image(dx, dy);
      const double s = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double rs = rad[a] + rad[b];
      if (lk.loaded(s, rs)) {
        const double d[3] = {dx, dy, dz}, dv[3] = {vx[a] - vx[b], vy[a] - vy[b], vz[a] - vz[b]};
        double n[3];
        const double fn = lk.force(d, s, rs, dv, link_sqrt_meff[l], n);
        F[0][a] += fn * n[0];
        F[1][a] += fn * n[1];
        F[2][a] += fn * n[2];
        F[0][b] -= fn * n[0];
        F[1][b] -= fn * n[1];
        F[2][b] -= fn * n[2];
      }
    }
    const std::int64_t nbd = lk.k_theta > 0 ? static_cast<std::int64_t>(bend_a.size()) : 0;
#pragma omp for schedule(static) nowait
    for (std::int64_t q = 0; q < nbd; ++q) {
      const std::int32_t a = bend_a[q], b = bend_b[q], c = bend_c[q];
      double u1[3] = {x[b] - x[a], y[b] - y[a], z[b] - z[a]};
      double u2[3] = {x[c] - x[b], y[c] - y[b], z[c] - z[b]};
      if constexpr (kPer) {
        min_image(u1[0], u1[1]);
        min_image(u2[0], u2[1]);
      }
      double fa[3], fc[3];
      if (!lk.bend_forces(u1, u2, fa, fc)) continue;
      for (int k = 0; k < 3; ++k) {
        F[k][a] += fa[k];
        F[k][c] += fc[k];
        F[k][b] -= fa[k] + fc[k];
      }
    }
    const double t3 = t == 0 ? now_s() : 0;
#pragma omp barrier
    // --- deterministic gather (fixed thread order), gravity, local damping, second kick
#pragma omp for schedule(static) nowait  // the region's end is the barrier
    for (std::int64_t i = 0; i < N; ++i) {
      double f[6] = {0, 0, 0, 0, 0, 0};
      for (int u = 0; u < T; ++u) {
        double* b = tbuf[u].data();
        for (int c = 0; c < 6; ++c) {
          f[c] += b[static_cast<std::size_t>(c) * N + i];
          b[static_cast<std::size_t>(c) * N + i] = 0.0;  // ready for the next step
        }
      }
      f[0] += mass[i] * gx;
      f[1] += mass[i] * gy;
      f[2] += mass[i] * gz;
      if constexpr (kLocal) {
        // Local non-viscous damping (Cundall; PFC): F -= alpha |F| sign(v).
        const double v[6] = {vx[i], vy[i], vz[i], wx[i], wy[i], wz[i]};
        for (int c = 0; c < 6; ++c)
          if (v[c] != 0) f[c] -= alpha * std::abs(f[c]) * (v[c] > 0 ? 1.0 : -1.0);
      }
      fx[i] = f[0];
      fy[i] = f[1];
      fz[i] = f[2];
      tx[i] = f[3];
      ty[i] = f[4];
      tz[i] = f[5];
      if (kick) {
        vx[i] += h * f[0] * imass[i];
        vy[i] += h * f[1] * imass[i];
        vz[i] += h * f[2] * imass[i];
        wx[i] += h * f[3] * iinert[i];
        wy[i] += h * f[4] * iinert[i];
        wz[i] += h * f[5] * iinert[i];
      }
    }
    if (t == 0) {
      t_pair = t1 - t0;
      t_wall = t2 - t1;
      t_link = t3 - t2;
      t_gather = now_s() - t3;
    }
  }
  for (std::size_t g = 0; g < G; ++g)
    for (int a = 0; a < 3; ++a) {
      double s = 0;
      for (int u = 0; u < T; ++u) s += gbuf[u][3 * g + a];
      groups[g].force[a] = s;
    }
  times.pair += t_pair;
  times.wall += t_wall;
  times.link += t_link;
  times.gather += t_gather;
}

void Engine::Impl::forces(double dth) {
  // The contact model is chosen once per step: the kernel is compiled for
  // each law, with no call through a pointer per contact.
  with_laws([&](const auto& lp, const auto& lw) {
    forces_with(lp, lw, dth);
    return 0;
  });
}

template <class Law>
void Engine::Impl::forces_with(const Law& lp, const Law& lw, double dth) {
  const bool local = sc.local_damping > 0;
  // Features a scene leaves off cost nothing: the kernel is chosen here,
  // outside the loops.
  if (lp.roll) {
    if (periodic)
      local ? forces_t<Law, true, true, true>(lp, lw, dth) : forces_t<Law, true, true, false>(lp, lw, dth);
    else
      local ? forces_t<Law, true, false, true>(lp, lw, dth) : forces_t<Law, true, false, false>(lp, lw, dth);
  } else {
    if (periodic)
      local ? forces_t<Law, false, true, true>(lp, lw, dth) : forces_t<Law, false, true, false>(lp, lw, dth);
    else
      local ? forces_t<Law, false, false, true>(lp, lw, dth)
            : forces_t<Law, false, false, false>(lp, lw, dth);
  }
}

template <bool kPer>
double Engine::Impl::kick_drift() {
  const double h = 0.5 * dt;
  double maxd2 = 0;
  double* __restrict px = x.data();
  double* __restrict py = y.data();
  double* __restrict pz = z.data();
  double* __restrict pvx = vx.data();
  double* __restrict pvy = vy.data();
  double* __restrict pvz = vz.data();
  double* __restrict pwx = wx.data();
  double* __restrict pwy = wy.data();
  double* __restrict pwz = wz.data();
  const double* __restrict pfx = fx.data();
  const double* __restrict pfy = fy.data();
  const double* __restrict pfz = fz.data();
  const double* __restrict ptx = tx.data();
  const double* __restrict pty = ty.data();
  const double* __restrict ptz = tz.data();
  const double* __restrict im = imass.data();
  const double* __restrict ii = iinert.data();
  double* __restrict rx = rotx.data();
  double* __restrict ry = roty.data();
  double* __restrict rz = rotz.data();
  const double* __restrict qx = bx.data();
  const double* __restrict qy = by.data();
  const double* __restrict qz = bz.data();
#pragma omp parallel for num_threads(T) schedule(static) reduction(max : maxd2)
  for (std::int64_t i = 0; i < N; ++i) {
    pvx[i] += h * pfx[i] * im[i];
    pvy[i] += h * pfy[i] * im[i];
    pvz[i] += h * pfz[i] * im[i];
    pwx[i] += h * ptx[i] * ii[i];
    pwy[i] += h * pty[i] * ii[i];
    pwz[i] += h * ptz[i] * ii[i];
    px[i] += dt * pvx[i];
    py[i] += dt * pvy[i];
    pz[i] += dt * pvz[i];
    rx[i] += dt * pwx[i];
    ry[i] += dt * pwy[i];
    rz[i] += dt * pwz[i];
    double dx, dy;
    if constexpr (kPer) {
      if (Lp[0] > 0) px[i] -= Lp[0] * std::floor((px[i] - lo[0]) * iLp[0]);
      if (Lp[1] > 0) py[i] -= Lp[1] * std::floor((py[i] - lo[1]) * iLp[1]);
      dx = px[i] - qx[i];
      dy = py[i] - qy[i];
      min_image(dx, dy);
    } else {
      dx = px[i] - qx[i];
      dy = py[i] - qy[i];
    }
    const double dz = pz[i] - qz[i];
    maxd2 = std::max(maxd2, dx * dx + dy * dy + dz * dz);
  }
  return maxd2;
}

void Engine::Impl::do_step() {
  double t0 = now_s();
  // One parallel region for kick + drift + the displacement check (each
  // region costs a fork/join; the periodic wrap is chosen outside the loop).
  const double maxd2 = periodic ? kick_drift<true>() : kick_drift<false>();
  ++step;
  time = static_cast<double>(step) * dt;
  update_groups(true);
  double t1 = now_s();
  times.integrate += t1 - t0;
  const double half_skin = 0.5 * sc.neighbor.skin_m;
  double wall_moved2 = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a)
      d2 +=
          (groups[g].disp[a] - wall_disp_build[3 * g + a]) * (groups[g].disp[a] - wall_disp_build[3 * g + a]);
    wall_moved2 = std::max(wall_moved2, d2);
  }
  if (maxd2 > half_skin * half_skin || wall_moved2 > half_skin * half_skin) {
    const int se = sc.neighbor.sort_every_rebuilds;
    rebuild(se > 0 && rebuilds % se == 0);
    times.neighbor += now_s() - t1;
  }
  forces(dt);
}

void Engine::step(std::int64_t n) {
  for (std::int64_t k = 0; k < n; ++k) impl_->do_step();
}

std::int64_t Engine::step_count() const { return impl_->step; }
double Engine::time_s() const { return impl_->time; }
const EngineInfo& Engine::info() const { return impl_->info; }
const Scene& Engine::scene() const { return impl_->sc; }
std::size_t Engine::size() const { return static_cast<std::size_t>(impl_->N); }
StageTimes Engine::stage_times() const { return impl_->times; }
std::int64_t Engine::rebuild_count() const { return impl_->rebuilds; }

Vec3 Engine::position(std::size_t i) const {
  const auto k = impl_->where.at(i);
  return {impl_->x[k], impl_->y[k], impl_->z[k]};
}
Vec3 Engine::velocity(std::size_t i) const {
  const auto k = impl_->where.at(i);
  return {impl_->vx[k], impl_->vy[k], impl_->vz[k]};
}
Vec3 Engine::angular_velocity(std::size_t i) const {
  const auto k = impl_->where.at(i);
  return {impl_->wx[k], impl_->wy[k], impl_->wz[k]};
}
Vec3 Engine::force(std::size_t i) const {
  const auto k = impl_->where.at(i);
  return {impl_->fx[k], impl_->fy[k], impl_->fz[k]};
}
Vec3 Engine::torque(std::size_t i) const {
  const auto k = impl_->where.at(i);
  return {impl_->tx[k], impl_->ty[k], impl_->tz[k]};
}

int Engine::group_index(const std::string& name) const {
  for (std::size_t g = 0; g < impl_->groups.size(); ++g)
    if (impl_->groups[g].cfg.name == name) return static_cast<int>(g);
  throw ConfigError("no wall group named '" + name + "'");
}
std::size_t Engine::group_count() const { return impl_->groups.size(); }
GroupState Engine::group_state(int g) const {
  const auto& r = impl_->groups.at(g);
  GroupState s;
  s.name = r.cfg.name;
  s.mode = r.cfg.mode;
  for (int a = 0; a < 3; ++a) {
    s.displacement_m[a] = r.disp[a];
    s.velocity_m_s[a] = r.vel[a];
    s.force_N[a] = r.force[a];
  }
  return s;
}
void Engine::set_group_velocity(int g, const Vec3& v) { set_group_motion(g, v); }
void Engine::set_servo_target(int g, double f) { impl_->groups.at(g).cfg.servo_target_force_N = f; }
void Engine::set_group_motion(int g, const Vec3& v, const Vec3& amplitude, double frequency_hz) {
  auto& r = impl_->groups.at(g);
  r.cfg.mode = GroupMode::Velocity;
  r.cfg.velocity_m_s = v;
  r.cfg.oscillation_amplitude_m = amplitude;
  r.cfg.oscillation_frequency_hz = frequency_hz;
  r.osc_t0 = impl_->time;
}
void Engine::set_group_servo(int g, const Vec3& axis, double target_force_N, double gain_m_s_N,
                             double max_speed_m_s, double integral_time_s) {
  auto& r = impl_->groups.at(g);
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(n > 0)) throw ConfigError("servo axis must be a non-zero vector");
  r.cfg.mode = GroupMode::Servo;
  for (int a = 0; a < 3; ++a) r.cfg.servo_axis[a] = axis[a] / n;
  r.cfg.servo_target_force_N = target_force_N;
  r.cfg.servo_gain_m_s_N = gain_m_s_N;
  r.cfg.servo_max_speed_m_s = max_speed_m_s;
  r.cfg.servo_integral_time_s = integral_time_s;
  r.integral = 0;
}
void Engine::shift_group(int g, const Vec3& delta) {
  auto& r = impl_->groups.at(g);
  for (int a = 0; a < 3; ++a) r.disp[a] += delta[a];
  // The neighbour test compares against the displacement at the last
  // rebuild, so the next step rebuilds the wall candidates.
}
void Engine::set_local_damping(double alpha) {
  if (!(alpha >= 0 && alpha < 1)) throw ConfigError("local damping must lie in [0, 1)");
  impl_->sc.local_damping = alpha;
}

std::size_t Engine::frictional_contact_count() const {
  std::size_t n = 0;
  for (auto a : impl_->active) n += a;
  return n;
}

Energies Engine::energies() const {
  const auto& m = *impl_;
  Energies e;
  for (std::int64_t i = 0; i < m.N; ++i) {
    e.kinetic_translational_J +=
        0.5 * m.mass[i] * (m.vx[i] * m.vx[i] + m.vy[i] * m.vy[i] + m.vz[i] * m.vz[i]);
    e.kinetic_rotational_J += 0.5 * m.inert[i] * (m.wx[i] * m.wx[i] + m.wy[i] * m.wy[i] + m.wz[i] * m.wz[i]);
    e.potential_gravity_J -= m.mass[i] * (m.sc.gravity_m_s2[0] * m.x[i] + m.sc.gravity_m_s2[1] * m.y[i] +
                                          m.sc.gravity_m_s2[2] * m.z[i]);
  }
  double el = 0;
  for (std::int64_t i = 0; i < m.N; ++i) {
    for (std::int64_t k = m.nb_off[i]; k < m.nb_off[i + 1]; ++k) {
      const auto j = m.nb_j[k];
      double dx = m.x[i] - m.x[j], dy = m.y[i] - m.y[j];
      const double dz = m.z[i] - m.z[j];
      m.min_image(dx, dy);
      const double ov = m.rad[i] + m.rad[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (ov <= 0) continue;
      const double rstar = m.rad[i] * m.rad[j] / (m.rad[i] + m.rad[j]);
      el += m.with_laws([&](const auto& lp, const auto&) { return lp.normal_energy(ov, rstar); });
      if (m.active[k])
        el +=
            m.with_laws([&](const auto& lp, const auto&) { return lp.history_energy(m.hist[k], rstar, ov); });
    }
    for (int q = 0; q < kWallSlots; ++q) {
      const auto w = m.wslot[static_cast<std::size_t>(i) * kWallSlots + q];
      if (w < 0) continue;
      double n[3];
      const double ov = m.rad[i] - m.wall_geometry(m.walls[w], i, n);
      if (ov > 0)
        el += m.with_laws([&](const auto&, const auto& lw) { return lw.normal_energy(ov, m.rad[i]); });
      el += m.with_laws([&](const auto&, const auto& lw) {
        return lw.history_energy(m.whist[static_cast<std::size_t>(i) * kWallSlots + q], m.rad[i], ov);
      });
    }
  }
  for (const auto& l : links()) {
    el += m.lk.energy(l.distance_m, m.rad[m.where[l.a]] + m.rad[m.where[l.b]]);
  }
  if (m.lk.k_theta > 0) {
    // From the snapshot's angles, the ones a user reads.
    const auto s = snapshot();
    for (double th : s.bend_angle_deg) el += m.lk.bend_energy(th * kPi / 180.0);
  }
  e.elastic_J = el;
  return e;
}

std::vector<LinkRecord> Engine::links() const {
  const auto& m = *impl_;
  std::vector<LinkRecord> out;
  for (std::size_t l = 0; l < m.link_a.size(); ++l) {
    const auto a = m.link_a[l], b = m.link_b[l];
    double dx = m.x[a] - m.x[b], dy = m.y[a] - m.y[b];
    const double dz = m.z[a] - m.z[b];
    m.min_image(dx, dy);
    const double s = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double rs = m.rad[a] + m.rad[b];
    LinkRecord r;
    r.a = m.id[a];
    r.b = m.id[b];
    r.distance_m = s;
    if (m.lk.loaded(s, rs)) {
      const double d[3] = {dx, dy, dz}, dv[3] = {m.vx[a] - m.vx[b], m.vy[a] - m.vy[b], m.vz[a] - m.vz[b]};
      double n[3];
      r.force_N = m.lk.force(d, s, rs, dv, m.link_sqrt_meff[l], n);
    }
    out.push_back(r);
  }
  std::sort(out.begin(), out.end(), [](const LinkRecord& p, const LinkRecord& q) { return p.a < q.a; });
  return out;
}

std::vector<ContactRecord> Engine::contacts() const {
  const auto& m = *impl_;
  std::vector<ContactRecord> out;
  auto law_record = [&](const auto& L, const double* n, double ov, const double* vr, const double* sw,
                        double meff, double rstar, Hist h, ContactRecord& r) {
    const double wr[3] = {0, 0, 0};
    const CF o = L.template force<false>(n, ov, vr, sw, wr, std::sqrt(meff), rstar, 0, 0.0, h);
    for (int a = 0; a < 3; ++a) {
      r.normal_force_N[a] = o.fn * n[a];
      r.tangential_force_N[a] = o.ft[a];
    }
  };
  for (std::int64_t i = 0; i < m.N; ++i) {
    for (std::int64_t k = m.nb_off[i]; k < m.nb_off[i + 1]; ++k) {
      if (!m.active[k]) continue;
      const auto j = m.nb_j[k];
      double dx = m.x[i] - m.x[j], dy = m.y[i] - m.y[j];
      const double dz = m.z[i] - m.z[j];
      m.min_image(dx, dy);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double ov = m.rad[i] + m.rad[j] - r;
      if (ov <= 0) continue;
      ContactRecord c;
      // a = the smaller id, so lists are stable whatever the internal order
      const bool flip = m.id[i] > m.id[j];
      const std::int64_t a = flip ? j : i, b = flip ? i : j;
      c.a = m.id[a];
      c.b = m.id[b];
      c.kind = ContactKind::Frictional;
      double n[3] = {dx / r, dy / r, dz / r};
      if (flip)
        for (auto& v : n) v = -v;
      const double vr[3] = {m.vx[a] - m.vx[b], m.vy[a] - m.vy[b], m.vz[a] - m.vz[b]};
      const double sw[3] = {m.rad[a] * m.wx[a] + m.rad[b] * m.wx[b], m.rad[a] * m.wy[a] + m.rad[b] * m.wy[b],
                            m.rad[a] * m.wz[a] + m.rad[b] * m.wz[b]};
      Hist h = m.hist[k];
      if (flip)
        for (int q = 0; q < 3; ++q) h.s[q] = -h.s[q];
      m.with_laws([&](const auto& lp, const auto&) {
        law_record(lp, n, ov, vr, sw, m.mass[a] * m.mass[b] / (m.mass[a] + m.mass[b]),
                   m.rad[a] * m.rad[b] / (m.rad[a] + m.rad[b]), h, c);
        return 0;
      });
      for (int q = 0; q < 3; ++q) c.branch_m[q] = n[q] * r;
      c.overlap_m = ov;
      out.push_back(c);
    }
    for (int q = 0; q < kWallSlots; ++q) {
      const auto w = m.wslot[static_cast<std::size_t>(i) * kWallSlots + q];
      if (w < 0) continue;
      double n[3];
      const double d = m.wall_geometry(m.walls[w], i, n);
      if (d >= m.rad[i]) continue;
      ContactRecord c;
      c.a = m.id[i];
      c.b = w;
      c.kind = ContactKind::Wall;
      const auto& g = m.groups[m.walls[w].group];
      const double vr[3] = {m.vx[i] - g.vel[0], m.vy[i] - g.vel[1], m.vz[i] - g.vel[2]};
      const double sw[3] = {m.rad[i] * m.wx[i], m.rad[i] * m.wy[i], m.rad[i] * m.wz[i]};
      m.with_laws([&](const auto&, const auto& lw) {
        law_record(lw, n, m.rad[i] - d, vr, sw, m.mass[i], m.rad[i],
                   m.whist[static_cast<std::size_t>(i) * kWallSlots + q], c);
        return 0;
      });
      for (int k = 0; k < 3; ++k) c.branch_m[k] = -n[k] * d;  // centre to contact point
      c.overlap_m = m.rad[i] - d;
      out.push_back(c);
    }
  }
  for (const auto& l : links()) {
    const auto a = m.where[l.a], b = m.where[l.b];
    double dx = m.x[a] - m.x[b], dy = m.y[a] - m.y[b];
    const double dz = m.z[a] - m.z[b];
    m.min_image(dx, dy);
    ContactRecord c;
    c.a = l.a;
    c.b = l.b;
    c.kind = ContactKind::Link;
    const double n[3] = {dx / l.distance_m, dy / l.distance_m, dz / l.distance_m};
    for (int q = 0; q < 3; ++q) {
      c.normal_force_N[q] = l.force_N * n[q];
      c.branch_m[q] = n[q] * l.distance_m;
    }
    c.overlap_m = m.rad[a] + m.rad[b] - l.distance_m;
    out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(), [](const ContactRecord& p, const ContactRecord& q) {
    if (p.kind != q.kind) return p.kind < q.kind;
    return p.a != q.a ? p.a < q.a : p.b < q.b;
  });
  return out;
}

Snapshot Engine::snapshot() const {
  const auto& m = *impl_;
  Snapshot s;
  s.step = m.step;
  s.time_s = m.time;
  const std::size_t n = static_cast<std::size_t>(m.N);
  s.position_m.resize(3 * n);
  s.velocity_m_s.resize(3 * n);
  s.angular_velocity_rad_s.resize(3 * n);
  s.rotation_rad.resize(3 * n);
  s.radius_m.resize(n);
  s.chain_id.resize(n);
  s.chain_index.resize(n);
  s.bend_angle_deg.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = m.where[k];
    s.position_m[3 * k] = m.x[i];
    s.position_m[3 * k + 1] = m.y[i];
    s.position_m[3 * k + 2] = m.z[i];
    s.velocity_m_s[3 * k] = m.vx[i];
    s.velocity_m_s[3 * k + 1] = m.vy[i];
    s.velocity_m_s[3 * k + 2] = m.vz[i];
    s.angular_velocity_rad_s[3 * k] = m.wx[i];
    s.angular_velocity_rad_s[3 * k + 1] = m.wy[i];
    s.angular_velocity_rad_s[3 * k + 2] = m.wz[i];
    s.rotation_rad[3 * k] = m.rotx[i];
    s.rotation_rad[3 * k + 1] = m.roty[i];
    s.rotation_rad[3 * k + 2] = m.rotz[i];
    s.radius_m[k] = m.rad[i];
    s.chain_id[k] = m.chain[i];
    s.chain_index[k] = m.cidx[i];
  }
  for (std::size_t q = 0; q < m.bend_a.size(); ++q) {
    const auto a = m.bend_a[q], b = m.bend_b[q], c = m.bend_c[q];
    double u1[3] = {m.x[b] - m.x[a], m.y[b] - m.y[a], m.z[b] - m.z[a]};
    double u2[3] = {m.x[c] - m.x[b], m.y[c] - m.y[b], m.z[c] - m.z[b]};
    m.min_image(u1[0], u1[1]);
    m.min_image(u2[0], u2[1]);
    s.bend_angle_deg[m.id[b]] =
        std::acos(ChainLinkLaw::bend_cosine(u1, u2, ChainLinkLaw::length(u1), ChainLinkLaw::length(u2))) *
        180.0 / kPi;
  }
  return s;
}

// ---- checkpoint state ------------------------------------------------------

namespace {

// 1: positional /d0../d25, /i0../i11, 26-double group records; 2: by name;
// 3: + the walls within each bead's reach (walls/reach_offsets, walls/reach).
constexpr std::int64_t kCheckpointLayout = 3;

std::vector<double> flatten(const std::vector<Hist>& h) {
  std::vector<double> v(h.size() * LawRt::kHistory);
  for (std::size_t k = 0; k < h.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      v[6 * k + c] = h[k].s[c];
      v[6 * k + 3 + c] = h[k].m[c];
    }
  return v;
}
std::vector<Hist> unflatten(const std::vector<double>& v) {
  std::vector<Hist> h(v.size() / LawRt::kHistory);
  for (std::size_t k = 0; k < h.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      h[k].s[c] = v[6 * k + c];
      h[k].m[c] = v[6 * k + 3 + c];
    }
  return h;
}

/// Reads checkpoint datasets by name, each checked for presence and length,
/// so a checkpoint of another layout is a one-line error naming the field,
/// never a wrong restart.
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

}  // namespace

const std::vector<std::pair<const char*, std::vector<double> Engine::Impl::*>>& Engine::Impl::bead_doubles() {
  static const std::vector<std::pair<const char*, std::vector<double> Impl::*>> t = {
      {"x_m", &Impl::x},
      {"y_m", &Impl::y},
      {"z_m", &Impl::z},
      {"vx_m_s", &Impl::vx},
      {"vy_m_s", &Impl::vy},
      {"vz_m_s", &Impl::vz},
      {"wx_rad_s", &Impl::wx},
      {"wy_rad_s", &Impl::wy},
      {"wz_rad_s", &Impl::wz},
      {"fx_N", &Impl::fx},
      {"fy_N", &Impl::fy},
      {"fz_N", &Impl::fz},
      {"tx_Nm", &Impl::tx},
      {"ty_Nm", &Impl::ty},
      {"tz_Nm", &Impl::tz},
      {"radius_m", &Impl::rad},
      {"mass_kg", &Impl::mass},
      {"inverse_mass_1_kg", &Impl::imass},
      {"inverse_inertia_1_kg_m2", &Impl::iinert},
      {"inertia_kg_m2", &Impl::inert},
      {"rotation_x_rad", &Impl::rotx},
      {"rotation_y_rad", &Impl::roty},
      {"rotation_z_rad", &Impl::rotz},
      {"x_at_build_m", &Impl::bx},
      {"y_at_build_m", &Impl::by},
      {"z_at_build_m", &Impl::bz},
  };
  return t;
}

const std::vector<std::pair<const char*, std::vector<std::int32_t> Engine::Impl::*>>&
Engine::Impl::bead_ints() {
  static const std::vector<std::pair<const char*, std::vector<std::int32_t> Impl::*>> t = {
      {"id", &Impl::id},
      {"chain_id", &Impl::chain},
      {"chain_index", &Impl::cidx},
      {"link_previous", &Impl::lprev},
      {"link_next", &Impl::lnext},
  };
  return t;
}

void Engine::save_state(core::H5File& f, const std::string& g) const {
  const auto& m = *impl_;
  f.create_group(g);
  f.set_attr(g, "layout", "shearlab.dem.checkpoint");
  f.set_attr(g, "layout_version", kCheckpointLayout);
  for (const auto& [name, field] : Impl::bead_doubles()) f.write(g + "/beads/" + name, m.*field);
  for (const auto& [name, field] : Impl::bead_ints()) f.write(g + "/beads/" + name, m.*field);
  f.write(g + "/beads/wall_slots", m.wslot);
  f.write(g + "/beads/wall_history", flatten(m.whist));
  f.write(g + "/beads/near_wall", m.near_wall);
  f.write(g + "/walls/reach_offsets", m.wcand_off);
  f.write(g + "/walls/reach", m.wcand);
  f.write(g + "/neighbors/offsets", m.nb_off);
  f.write(g + "/neighbors/j", m.nb_j);
  f.write(g + "/neighbors/active", m.active);
  f.write(g + "/neighbors/history", flatten(m.hist));
  f.write(g + "/links/a", m.link_a);
  f.write(g + "/links/b", m.link_b);
  f.write(g + "/bends/a", m.bend_a);
  f.write(g + "/bends/b", m.bend_b);
  f.write(g + "/bends/c", m.bend_c);
  f.write(g + "/groups/displacement_at_build_m", m.wall_disp_build);
  for (const auto& field : group_fields()) {
    std::vector<double> v(m.groups.size() * field.width);
    for (std::size_t q = 0; q < m.groups.size(); ++q) field.get(m.groups[q], &v[q * field.width]);
    f.write(g + "/groups/" + field.name, v);
  }
  f.write(g + "/state/step", std::vector<std::int64_t>{m.step});
  f.write(g + "/state/rebuilds", std::vector<std::int64_t>{m.rebuilds});
  f.write(g + "/state/beads", std::vector<std::int64_t>{m.N});
  f.write(g + "/state/threads", std::vector<std::int64_t>{static_cast<std::int64_t>(m.T)});
  f.write(g + "/state/time_s", std::vector<double>{m.time});
  f.write(g + "/state/dt_s", std::vector<double>{m.dt});
  f.write(g + "/state/local_damping", std::vector<double>{m.sc.local_damping});
}

void Engine::load_state(const core::H5File& f, const std::string& g) {
  auto& m = *impl_;
  const CheckpointReader r(f, g);
  const std::int64_t layout = f.has_attr(g, "layout_version") ? f.attr_int(g, "layout_version") : 1;
  if (layout != kCheckpointLayout)
    throw InputError("checkpoint '" + f.path() + "' has layout version " + std::to_string(layout) +
                     ", this build reads version " + std::to_string(kCheckpointLayout) +
                     ": it was written by another version of shearlab; start the run again without --resume");
  const std::int64_t beads = r.read<std::int64_t>("state/beads", 1)[0];
  if (beads != m.N)
    throw InputError("checkpoint '" + f.path() + "' holds " + std::to_string(beads) + " beads, the scene " +
                     std::to_string(m.N) + ": it belongs to another scene");
  const std::int64_t threads = r.read<std::int64_t>("state/threads", 1)[0];
  if (threads != m.T)
    throw InputError("checkpoint '" + f.path() + "' was written with " + std::to_string(threads) +
                     " threads, this run uses " + std::to_string(m.T) +
                     ": use the same thread count (--threads) to continue bit for bit");
  const std::int64_t slots = m.N * kWallSlots, ng = static_cast<std::int64_t>(m.groups.size());
  for (const auto& [name, field] : Impl::bead_doubles())
    m.*field = r.read<double>(std::string("beads/") + name, m.N);
  for (const auto& [name, field] : Impl::bead_ints())
    m.*field = r.read<std::int32_t>(std::string("beads/") + name, m.N);
  m.wslot = r.read<std::int32_t>("beads/wall_slots", slots);
  m.whist = unflatten(r.read<double>("beads/wall_history", slots * LawRt::kHistory));
  m.near_wall = r.read<std::uint8_t>("beads/near_wall", m.N);
  m.wcand_off = r.read<std::int64_t>("walls/reach_offsets", m.N + 1);
  m.wcand = r.read<std::int32_t>("walls/reach", m.wcand_off.back());
  m.pair_sum.resize(6 * static_cast<std::size_t>(m.N));
  m.nb_off = r.read<std::int64_t>("neighbors/offsets", m.N + 1);
  const std::int64_t pairs = m.nb_off.back();
  m.nb_j = r.read<std::int32_t>("neighbors/j", pairs);
  m.active = r.read<std::uint8_t>("neighbors/active", pairs);
  m.hist = unflatten(r.read<double>("neighbors/history", pairs * LawRt::kHistory));
  const auto nl = static_cast<std::int64_t>(m.link_a.size()), nb = static_cast<std::int64_t>(m.bend_a.size());
  m.link_a = r.read<std::int32_t>("links/a", nl);
  m.link_b = r.read<std::int32_t>("links/b", nl);
  m.bend_a = r.read<std::int32_t>("bends/a", nb);
  m.bend_b = r.read<std::int32_t>("bends/b", nb);
  m.bend_c = r.read<std::int32_t>("bends/c", nb);
  m.wall_disp_build = r.read<double>("groups/displacement_at_build_m", 3 * ng);
  for (const auto& field : group_fields()) {
    const auto v = r.read<double>(std::string("groups/") + field.name, ng * field.width);
    for (std::size_t q = 0; q < m.groups.size(); ++q) field.set(m.groups[q], &v[q * field.width]);
  }
  m.step = r.read<std::int64_t>("state/step", 1)[0];
  m.rebuilds = r.read<std::int64_t>("state/rebuilds", 1)[0];
  m.time = r.read<double>("state/time_s", 1)[0];
  m.dt = r.read<double>("state/dt_s", 1)[0];
  m.sc.local_damping = r.read<double>("state/local_damping", 1)[0];
  m.info.dt_s = m.dt;
  for (std::int64_t i = 0; i < m.N; ++i) m.where[m.id[i]] = static_cast<std::int32_t>(i);
}

}  // namespace shearlab::dem
