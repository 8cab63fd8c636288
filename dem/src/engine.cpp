// DEM engine: set-up and the step. See engine.hpp for the step loop,
// engine_impl.hpp for the parts the engine is made of, and docs/dem.md for
// the physics and its references.
#include "shearlab/dem/engine.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "engine_impl.hpp"
#include "shearlab/core/error.hpp"

namespace shearlab::dem {

namespace {

constexpr double kPi = 3.14159265358979323846;
using CF = laws::ContactForce;
const laws::ContactHistory kNoHistory{};  // a new contact carries none

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// The force Fc = F_n n + F_t of one contact on its first bead and q = n x F_t,
/// added to that bead's sums: fi += Fc, ti += -r q + M (its torque).
__attribute__((always_inline)) inline void add_contact(const CF& o, const double* n, double r, double* Fc,
                                                       double* q, double* fi, double* ti) {
  laws::contact_force_and_lever(o, n, Fc, q);
  fi[0] += Fc[0];
  fi[1] += Fc[1];
  fi[2] += Fc[2];
  ti[0] += -r * q[0] + o.m[0];
  ti[1] += -r * q[1] + o.m[1];
  ti[2] += -r * q[2] + o.m[2];
}

/// Adds a bead's summed force and torque to its row of a thread's sums.
__attribute__((always_inline)) inline void add_bead(double* F, std::int64_t i, const double* fi,
                                                    const double* ti) {
  double* r = F + ForceRows::kStride * i;
  r[0] += fi[0];
  r[1] += fi[1];
  r[2] += fi[2];
  r[3] += ti[0];
  r[4] += ti[1];
  r[5] += ti[2];
}

/// The pair law on a batch (pair_batch.hpp), for the baseline x86-64 and,
/// where the CPU has them, AVX2 and AVX-512 (the same operations in 4 or 8
/// lanes, no FMA: the same bits).
template <class Law, bool kRoll>
void pair_law_base(const Law& lp, PairBatch& bt, double dth) {
  pair_batch_law<Law, kRoll>(lp, bt, dth);
}
#if defined(__x86_64__)
template <class Law, bool kRoll>
__attribute__((target("avx2"))) void pair_law_avx2(const Law& lp, PairBatch& bt, double dth) {
  pair_batch_law<Law, kRoll>(lp, bt, dth);
}
template <class Law, bool kRoll>
__attribute__((target("avx512f"))) void pair_law_avx512(const Law& lp, PairBatch& bt, double dth) {
  pair_batch_law<Law, kRoll>(lp, bt, dth);
}
/// The widest pair law this CPU runs: doubles per lane group.
int cpu_pair_lanes() {
  return __builtin_cpu_supports("avx512f") ? 8 : __builtin_cpu_supports("avx2") ? 4 : 2;
}
#else  // elsewhere the baseline width only (the compiler's own vectorisation)
template <class Law, bool kRoll>
void pair_law_avx2(const Law& lp, PairBatch& bt, double dth) {
  pair_batch_law<Law, kRoll>(lp, bt, dth);
}
template <class Law, bool kRoll>
void pair_law_avx512(const Law& lp, PairBatch& bt, double dth) {
  pair_batch_law<Law, kRoll>(lp, bt, dth);
}
int cpu_pair_lanes() { return 2; }
#endif

/// Adds a computed batch's forces to the beads in list order: bead by bead,
/// each contact's reaction to its partner j as it comes, the bead's own sum
/// at its end (to the thread's buffer, or kept in pair_sum for the wall pass
/// where near_wall marks it); the new history back to the neighbour list.
template <bool kRoll>
void scatter_pairs(PairBatch& bt, laws::ContactHistory* __restrict hist, double* __restrict F,
                   const std::uint8_t* __restrict near_wall, double* __restrict pair_sum) {
  const double* __restrict fc0 = bt.col(PairBatch::kFc0);
  const double* __restrict fc1 = bt.col(PairBatch::kFc1);
  const double* __restrict fc2 = bt.col(PairBatch::kFc2);
  const double* __restrict ti0 = bt.col(PairBatch::kTi0);
  const double* __restrict ti1 = bt.col(PairBatch::kTi1);
  const double* __restrict ti2 = bt.col(PairBatch::kTi2);
  const double* __restrict tj0 = bt.col(PairBatch::kTj0);
  const double* __restrict tj1 = bt.col(PairBatch::kTj1);
  const double* __restrict tj2 = bt.col(PairBatch::kTj2);
  const double* hc[6];
  for (int q = 0; q < 6; ++q) hc[q] = bt.col(PairBatch::kH0 + q);
  const std::int64_t* __restrict entry = bt.entry.data();
  const std::int32_t* __restrict other = bt.other.data();
  int c = 0;
  for (int u = 0; u < bt.beads; ++u) {
    const std::int64_t i = bt.bead[u];
    const int end = bt.bead_end[u];
    double fi[3] = {0, 0, 0}, ti[3] = {0, 0, 0};
    if (u == 0 && bt.carry_in) {  // a split row: its sums so far
      for (int q = 0; q < 3; ++q) {
        fi[q] = bt.carry[q];
        ti[q] = bt.carry[3 + q];
      }
    }
    for (; c < end; ++c) {
      const std::int32_t j = other[c];
      load_history<kRoll>(hc, c, hist[entry[c]]);
      fi[0] += fc0[c];
      fi[1] += fc1[c];
      fi[2] += fc2[c];
      ti[0] += ti0[c];
      ti[1] += ti1[c];
      ti[2] += ti2[c];
      double* __restrict fj = F + ForceRows::kStride * j;
      fj[0] -= fc0[c];
      fj[1] -= fc1[c];
      fj[2] -= fc2[c];
      fj[3] += tj0[c];
      fj[4] += tj1[c];
      fj[5] += tj2[c];
    }
    if (u == bt.beads - 1 && bt.carry_out) {  // its row goes on in the next batch
      for (int q = 0; q < 3; ++q) {
        bt.carry[q] = fi[q];
        bt.carry[3 + q] = ti[q];
      }
      break;
    }
    if (near_wall && near_wall[i]) {  // the wall pass adds this sum with the wall forces
      double* ps = pair_sum + 6 * i;
      ps[0] = fi[0];
      ps[1] = fi[1];
      ps[2] = fi[2];
      ps[3] = ti[0];
      ps[4] = ti[1];
      ps[5] = ti[2];
      continue;
    }
    add_bead(F, i, fi, ti);
  }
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
    // The bounds the inline beads get from the scene's field table.
    for (std::size_t k = 0; k < pos.size(); ++k) {
      const auto bad = [&](const Vec3& v, double bound) {
        return !(std::abs(v[0]) <= bound && std::abs(v[1]) <= bound && std::abs(v[2]) <= bound);
      };
      if (bad(pos[k], kMaxCoordinate_m) || bad(vel[k], kMaxSpeed_m_s) || !(rr[k] > 0 && rr[k] <= 1.0))
        throw InputError(
            "bead file '" + path + "', bead " + std::to_string(k) +
            ": coordinates must be within 1 km, velocity components within 1 km/s and the radius "
            "in (0, 1] m (docs/dem.md): fix that line of dem.particles.file");
    }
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
  b.allocate(N);
  const double rho = p.density_kg_m3 * p.density_scale;
  for (std::int64_t i = 0; i < N; ++i) {
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(pos[i][a]) || !std::isfinite(vel[i][a]) || !std::isfinite(ang[i][a]))
        throw InputError("bead " + std::to_string(i) + " has a non-finite position or velocity");
    if (!(rr[i] > 0))
      throw InputError("bead " + std::to_string(i) + " has radius " + std::to_string(rr[i]) +
                       " m: radii must be positive");
    b.x[i] = pos[i][0];
    b.y[i] = pos[i][1];
    b.z[i] = pos[i][2];
    b.vx[i] = vel[i][0] + p.initial_velocity_m_s[0];
    b.vy[i] = vel[i][1] + p.initial_velocity_m_s[1];
    b.vz[i] = vel[i][2] + p.initial_velocity_m_s[2];
    b.wx[i] = ang[i][0];
    b.wy[i] = ang[i][1];
    b.wz[i] = ang[i][2];
    b.rad[i] = rr[i];
    b.mass[i] = rho * 4.0 / 3.0 * kPi * rr[i] * rr[i] * rr[i];
    b.imass[i] = 1.0 / b.mass[i];
    b.inert[i] = 0.4 * b.mass[i] * rr[i] * rr[i];
    b.iinert[i] = 1.0 / b.inert[i];
    b.id[i] = static_cast<std::int32_t>(i);
  }
  for (const auto f : p.fixed) {
    if (f < 0 || f >= N)
      throw ConfigError("dem.particles.fixed: bead " + std::to_string(f) + " does not exist (there are " +
                        std::to_string(N) + " beads)");
    // Zero inverse mass and inertia: the kicks leave the bead at rest.
    b.imass[f] = 0;
    b.iinert[f] = 0;
    b.vx[f] = b.vy[f] = b.vz[f] = b.wx[f] = b.wy[f] = b.wz[f] = 0;
  }
}

void Engine::Impl::setup_domain() {
  const auto& d = sc.domain;
  double rmax = 0;
  for (std::int64_t i = 0; i < N; ++i) rmax = std::max(rmax, b.rad[i]);
  const double cut = 2 * rmax + sc.neighbor.skin_m;
  bool given = false;
  for (int a = 0; a < 3; ++a) given = given || d.max_m[a] > d.min_m[a];
  if (given) {
    for (int a = 0; a < 3; ++a) {
      dom.lo[a] = d.min_m[a];
      dom.hi[a] = d.max_m[a];
    }
  } else {
    for (int a = 0; a < 3; ++a) {
      dom.lo[a] = std::numeric_limits<double>::max();
      dom.hi[a] = -dom.lo[a];
    }
    for (std::int64_t i = 0; i < N; ++i) {
      const double p[3] = {b.x[i], b.y[i], b.z[i]};
      for (int a = 0; a < 3; ++a) {
        dom.lo[a] = std::min(dom.lo[a], p[a]);
        dom.hi[a] = std::max(dom.hi[a], p[a]);
      }
    }
  }
  const bool per[3] = {d.periodic_x, d.periodic_y, false};
  dom.periodic = per[0] || per[1];
  for (int a = 0; a < 3; ++a)
    if (per[a]) {
      dom.Lp[a] = dom.hi[a] - dom.lo[a];
      dom.iLp[a] = 1.0 / dom.Lp[a];
    }
  nl.setup(dom, cut, N);
}

void Engine::Impl::compute_dt() {
  double mmin = std::numeric_limits<double>::max(), rmin = mmin, imin = mmin;
  for (std::int64_t i = 0; i < N; ++i) {
    mmin = std::min(mmin, b.mass[i]);
    rmin = std::min(rmin, b.rad[i]);
    imin = std::min(imin, b.inert[i]);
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
  // touching links push with the linear spring (a repeat of the above for the linear law)
  push.add_stiffness_limits(mmin, imin, rmin, false, "dem.contact", c);
  cl.law.add_stiffness_limits(mmin, rmin, !cl.a.empty(), !cl.ba.empty(), c);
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
    for (std::int64_t k = nl.off[i]; k < nl.off[i + 1]; ++k) {
      const std::int32_t j = nl.j[k];
      double dx = b.x[i] - b.x[j], dy = b.y[i] - b.y[j], dz = b.z[i] - b.z[j];
      dom.min_image(dx, dy);
      const double ov = b.rad[i] + b.rad[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (ov > tol) {
        std::ostringstream os;
        os << "beads " << std::min(b.id[i], b.id[j]) << " and " << std::max(b.id[i], b.id[j])
           << " overlap by " << ov << " m at the start, more than dem.particles.overlap_tolerance_m = " << tol
           << " m: move them apart or raise the tolerance";
        throw InputError(os.str());
      }
    }
  }
  for (std::size_t l = 0; l < cl.a.size(); ++l) {
    const auto p = cl.a[l], q = cl.b[l];
    double dx = b.x[p] - b.x[q], dy = b.y[p] - b.y[q], dz = b.z[p] - b.z[q];
    dom.min_image(dx, dy);
    const double ov = b.rad[p] + b.rad[q] - std::sqrt(dx * dx + dy * dy + dz * dz);
    if (ov > tol) {
      std::ostringstream os;
      os << "linked beads " << b.id[p] << " and " << b.id[q] << " overlap by " << ov
         << " m at the start, more than dem.particles.overlap_tolerance_m = " << tol << " m";
      throw InputError(os.str());
    }
  }
  // A bead inside a wall (or behind a one-sided plane) would be shot out by
  // the wall's spring at the first step.
  for (std::int64_t i = 0; i < N; ++i)
    for (std::int64_t c = ws.reach_off[i]; c < ws.reach_off[i + 1]; ++c) {
      const std::int32_t w = ws.reach[static_cast<std::size_t>(c)];
      double n[3];
      const double ov = b.rad[i] - wall_distance_of(i, w, n);
      if (ov > tol) {
        std::ostringstream os;
        os << "bead " << b.id[i] << " overlaps dem.walls[" << w << "] by " << ov
           << " m at the start (its centre is " << b.rad[i] - ov << " m from the wall"
           << (ws.walls[w].type == WallType::Plane ? ", measured along the normal towards the beads" : "")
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
  laws = laws::make_laws(sc.contact, sc.wall_contact);
  push = laws::LinearSpring::from(sc.contact, false);
  cl.law = ChainLinkLaw::from(sc.links, push);
  load_beads();
  setup_domain();
  cl.setup(sc, b, dom);
  ws.setup(sc, N);
  info.chains = cl.chains;
  info.links = cl.a.size();
  info.bends = cl.ba.size();
  info.walls = ws.walls.size();
  info.groups = ws.groups.size();
  compute_dt();
  info.beads = static_cast<std::size_t>(N);
  tbuf.clear();
  tbuf.resize(T);
  pbatch.assign(T, {});
  // The pair law in the widest lanes the CPU has (8 with AVX-512, 4 with
  // AVX2, 2 otherwise); SHEARLAB_DEM_SIMD=base|avx2 caps it (the tests check
  // that every width gives the same bits).
  const char* cap = std::getenv("SHEARLAB_DEM_SIMD");
  const std::string simd_cap = cap ? cap : "";
  if (!simd_cap.empty() && simd_cap != "base" && simd_cap != "avx2" && simd_cap != "avx512")
    throw InputError("SHEARLAB_DEM_SIMD=" + simd_cap +
                     " is not one of base, avx2, avx512: unset it or pick one");
  const int cap_lanes = simd_cap == "base" ? 2 : simd_cap == "avx2" ? 4 : 8;
  info.pair_simd_lanes = std::min(cpu_pair_lanes(), cap_lanes);
  link_buf.assign(T, {});
  for (int t = 0; t < T; ++t) tbuf[t].assign(N);
  gbuf.assign(T, std::vector<double>(ws.groups.size() * 3, 0.0));
  rebuild(true);
  check_initial_overlaps();
  ws.advance(time, dt, false);
  forces(0.0, false);  // initial forces; history does not advance
}

void Engine::Impl::rebuild(bool sort) {
  nl.rebuild(b, dom, sc.neighbor.skin_m, T, sort,
             [this](const std::vector<std::int32_t>& perm, const std::vector<std::int32_t>& inv) {
               ws.permute(perm);
               cl.remap(inv);
             });
  ws.refresh_reach(b, sc.neighbor.skin_m, T);
  balance();
  info.max_neighbor_row = nl.max_row;
  ++rebuilds;
}

template <class Law, bool kRoll, bool kPer>
void Engine::Impl::pair_pass(const Law& lp, double dth, double* F) {
  // Local restrict pointers: the force stores cannot alias the state, so
  // the compiler keeps the array bases in registers.
  const double* __restrict x = b.x.data();
  const double* __restrict y = b.y.data();
  const double* __restrict z = b.z.data();
  const double* __restrict vx = b.vx.data();
  const double* __restrict vy = b.vy.data();
  const double* __restrict vz = b.vz.data();
  const double* __restrict wx = b.wx.data();
  const double* __restrict wy = b.wy.data();
  const double* __restrict wz = b.wz.data();
  const double* __restrict rad = b.rad.data();
  const double* __restrict mass = b.mass.data();
  const double* __restrict inert = b.inert.data();
  const std::int64_t* __restrict nb_off = nl.off.data();
  const std::int32_t* __restrict nb_j = nl.j.data();
  Hist* __restrict hist = nl.hist.data();
  std::uint8_t* __restrict active = nl.active.data();
  const std::uint8_t* __restrict near_wall = ws.near.data();
  double* __restrict pair_sum = ws.pair_sum.data();
  const bool walls = !ws.empty();
  const int t = omp_get_thread_num();
  PairBatch& bt = pbatch[t];
  bt.allocate();
  bt.carry_out = false;
  bt.clear();
  const BatchCols col{bt.data.data()};
  constexpr int kCap = PairBatch::kCap;
  std::int64_t* __restrict entry = bt.entry.data();
  std::int32_t* __restrict other = bt.other.data();
  // The law on the batch, then its forces added bead by bead in list order.
  auto flush = [&]() {
    if (info.pair_simd_lanes == 8)
      pair_law_avx512<Law, kRoll>(lp, bt, dth);
    else if (info.pair_simd_lanes == 4)
      pair_law_avx2<Law, kRoll>(lp, bt, dth);
    else
      pair_law_base<Law, kRoll>(lp, bt, dth);
    scatter_pairs<kRoll>(bt, hist, F, walls ? near_wall : nullptr, pair_sum);
    bt.clear();
  };
  for (std::int64_t i = split.bead[t], i_end = split.bead[t + 1]; i < i_end; ++i) {
    const double xi = x[i], yi = y[i], zi = z[i], ri = rad[i], mi = mass[i];
    const double vxi = vx[i], vyi = vy[i], vzi = vz[i], wxi = wx[i], wyi = wy[i], wzi = wz[i];
    const double ii = kRoll ? inert[i] + mi * ri * ri : 0.0;
    // The root of the reduced mass, once per bead for equal masses (the
    // usual case: m/2, not m^2 / 2m, the bits the law always had).
    const double sqm_equal = std::sqrt(0.5 * mi);
    std::int64_t ka = nb_off[i];
    const std::int64_t k1 = nb_off[i + 1];
    if (bt.n + (k1 - ka) > kCap) flush();
    // A row longer than a batch goes in pieces (pair_batch.hpp: carry); one
    // piece for every row that fits, the usual case.
    do {
      const std::int64_t kb = std::min<std::int64_t>(k1, ka + (kCap - bt.n));
      // First the entries that touch, gathered into the batch without a branch
      // per entry (whether a neighbour touches is a coin flip for the branch
      // predictor): every entry is written, the count advances on contact only.
      // An entry that does not touch loses its history.
      const int m0 = bt.n;
      int m = m0;
      for (std::int64_t k = ka; k < kb; ++k) {
        const std::int32_t j = nb_j[k];
        double dx = xi - x[j], dy = yi - y[j];
        const double dz = zi - z[j];
        if constexpr (kPer) dom.min_image(dx, dy);
        const double rs = ri + rad[j];
        const bool touch = dx * dx + dy * dy + dz * dz < rs * rs;
        entry[m] = k;
        other[m] = j;
        col[PairBatch::kDx][m] = dx;
        col[PairBatch::kDy][m] = dy;
        col[PairBatch::kDz][m] = dz;
        col[PairBatch::kRs][m] = rs;
        m += touch;
        active[k] &= static_cast<std::uint8_t>(touch);
      }
      // Then the rest of each touching pair's columns (the law runs on the
      // batch when it is full, pair_batch.hpp).
      for (int c = m0; c < m; ++c) {
        const std::int64_t k = entry[c];
        const std::int32_t j = other[c];
        const double rj = rad[j], mj = mass[j];
        // The carried history, or none for a new contact (only its width:
        // store_history<kRoll>).
        store_history<kRoll>(BatchCols{col[PairBatch::kH0]}, c, active[k] ? hist[k] : kNoHistory);
        active[k] = 1;
        col[PairBatch::kRi][c] = ri;
        col[PairBatch::kRj][c] = rj;
        col[PairBatch::kSqm][c] = mj == mi ? sqm_equal : std::sqrt(mi * mj / (mi + mj));
        col[PairBatch::kVr0][c] = vxi - vx[j];
        col[PairBatch::kVr1][c] = vyi - vy[j];
        col[PairBatch::kVr2][c] = vzi - vz[j];
        col[PairBatch::kSw0][c] = ri * wxi + rj * wx[j];
        col[PairBatch::kSw1][c] = ri * wyi + rj * wy[j];
        col[PairBatch::kSw2][c] = ri * wzi + rj * wz[j];
        double rstar = 0, ir = 0;
        if constexpr (kRoll) {
          const double rs = col[PairBatch::kRs][c];
          col[PairBatch::kWr0][c] = wxi - wx[j];
          col[PairBatch::kWr1][c] = wyi - wy[j];
          col[PairBatch::kWr2][c] = wzi - wz[j];
          rstar = ri * rj / rs;
          const double ij = inert[j] + mj * rj * rj;
          ir = ii * ij / (ii + ij);
        } else if constexpr (Law::kUsesRstar) {
          rstar = ri * rj / col[PairBatch::kRs][c];
        }
        col[PairBatch::kRstar][c] = rstar;
        col[PairBatch::kIr][c] = ir;
      }
      bt.n = m;
      bt.bead[bt.beads] = i;
      bt.bead_end[bt.beads] = m;
      ++bt.beads;
      ka = kb;
      if (ka < k1) {  // the row goes on in the next batch
        bt.carry_out = true;
        flush();
      } else if (bt.beads == kCap) {
        flush();
      }
    } while (ka < k1);
  }
  if (bt.beads > 0) flush();
}

template <class Law>
void Engine::Impl::wall_pass(const Law& lw, double dth, double* F, double* gb) {
  // The beads near a wall, the walls within reach only. The same split as
  // the pair pass gives each bead to the same thread, so F[i] gets the same
  // sum in the same order as if the walls were part of the pair loop.
  const WallRt* __restrict wl = ws.walls.data();
  const double* __restrict wp = ws.points.data();
  constexpr int S = WallSet::kSlots;
  const int t = omp_get_thread_num();
  for (std::int64_t i = split.bead[t], i_end = split.bead[t + 1]; i < i_end; ++i) {
    if (!ws.near[i]) continue;  // no wall within reach until the next rebuild
    const double xi = b.x[i], yi = b.y[i], zi = b.z[i], ri = b.rad[i], mi = b.mass[i];
    const double vxi = b.vx[i], vyi = b.vy[i], vzi = b.vz[i], wxi = b.wx[i], wyi = b.wy[i], wzi = b.wz[i];
    const double sqrt_mi = std::sqrt(mi);
    const double* ps = ws.pair_sum.data() + 6 * i;
    double fi[3] = {ps[0], ps[1], ps[2]}, ti[3] = {ps[3], ps[4], ps[5]};
    std::int32_t* slots = &ws.slot[static_cast<std::size_t>(i) * S];
    bool any_slot = false;
    for (int q = 0; q < S; ++q) any_slot = any_slot || slots[q] >= 0;
    for (std::int64_t c = ws.reach_off[i]; c < ws.reach_off[i + 1]; ++c) {
      const std::size_t w = static_cast<std::size_t>(ws.reach[static_cast<std::size_t>(c)]);
      double n[3];
      const double d = wall_distance(wl[w], wp + 3 * w, xi, yi, zi, n);
      if (d >= ri && !any_slot) continue;  // the common case: far from every wall
      int s = -1;
      for (int q = 0; q < S; ++q)
        if (slots[q] == static_cast<std::int32_t>(w)) s = q;
      if (d >= ri) {
        if (s >= 0) slots[s] = -1;
        continue;
      }
      Hist tmp;
      Hist* hp = &tmp;
      if (s < 0) {
        for (int q = 0; q < S && s < 0; ++q)
          if (slots[q] < 0) s = q;
        if (s >= 0) {
          slots[s] = static_cast<std::int32_t>(w);
          ws.history[static_cast<std::size_t>(i) * S + s] = Hist{};
        }
      }
      if (s >= 0) hp = &ws.history[static_cast<std::size_t>(i) * S + s];
      const auto& g = ws.groups[wl[w].group];
      const double vr[3] = {vxi - g.vel[0], vyi - g.vel[1], vzi - g.vel[2]};
      const double sw[3] = {ri * wxi, ri * wyi, ri * wzi};
      const double wr[3] = {wxi, wyi, wzi};
      const CF o = lw.roll ? lw.template force<true>(n, ri - d, vr, sw, wr, sqrt_mi, ri,
                                                     b.inert[i] + mi * ri * ri, dth, *hp)
                           : lw.template force<false>(n, ri - d, vr, sw, wr, sqrt_mi, ri, 0, dth, *hp);
      double Fc[3], q[3];
      add_contact(o, n, ri, Fc, q, fi, ti);
      double* gg = gb + 3 * wl[w].group;
      gg[0] -= Fc[0];
      gg[1] -= Fc[1];
      gg[2] -= Fc[2];
    }
    add_bead(F, i, fi, ti);
  }
}

template <bool kLocal>
void Engine::Impl::gather_kick(bool kick) {
  // Deterministic gather (fixed thread order), gravity, local damping, the
  // second half kick.
  // Density scaling multiplies inertia, never the weight: gravity acts on
  // the true mass, mass / density_scale.
  const double ws = 1.0 / sc.particles.density_scale;
  const double gx = sc.gravity_m_s2[0] * ws, gy = sc.gravity_m_s2[1] * ws, gz = sc.gravity_m_s2[2] * ws;
  const double alpha = sc.local_damping;
  const double h = 0.5 * dt;
  const std::int64_t* __restrict wlo = split.write_lo.data();
  const std::int64_t* __restrict whi = split.write_hi.data();
  // The thread's gather share (split.gather, cut at equal gather cost, so
  // not always the pair pass's beads). The region's end is the barrier.
  const int t = omp_get_thread_num();
  for (std::int64_t i = split.gather[t], i_end = split.gather[t + 1]; i < i_end; ++i) {
    double f[6] = {0, 0, 0, 0, 0, 0};
    for (int u = 0; u < T; ++u) {
      // Outside its window a thread's buffer holds zeros: skipping them
      // leaves f's bits unchanged (f starts at +0 and is never -0).
      if (i < wlo[u] || i >= whi[u]) continue;
      double* q = tbuf[u].data() + ForceRows::kStride * i;
      for (int c = 0; c < 6; ++c) {
        f[c] += q[c];
        q[c] = 0.0;  // ready for the next step
      }
    }
    f[0] += b.mass[i] * gx;
    f[1] += b.mass[i] * gy;
    f[2] += b.mass[i] * gz;
    if constexpr (kLocal) {
      // Local non-viscous damping (Cundall; PFC): F -= alpha |F| sign(v).
      const double v[6] = {b.vx[i], b.vy[i], b.vz[i], b.wx[i], b.wy[i], b.wz[i]};
      // sign(v) without a branch (a branch per component mispredicts half
      // the time); for v = 0 the term is +0 and f is unchanged.
      for (int c = 0; c < 6; ++c) {
        const double sgn = v[c] > 0 ? 1.0 : v[c] < 0 ? -1.0 : 0.0;
        f[c] -= alpha * std::abs(f[c]) * sgn;
      }
    }
    b.fx[i] = f[0];
    b.fy[i] = f[1];
    b.fz[i] = f[2];
    b.tx[i] = f[3];
    b.ty[i] = f[4];
    b.tz[i] = f[5];
    if (kick) {
      b.vx[i] += h * f[0] * b.imass[i];
      b.vy[i] += h * f[1] * b.imass[i];
      b.vz[i] += h * f[2] * b.imass[i];
      b.wx[i] += h * f[3] * b.iinert[i];
      b.wy[i] += h * f[4] * b.iinert[i];
      b.wz[i] += h * f[5] * b.iinert[i];
    }
  }
}

template <class Law, bool kRoll, bool kPer, bool kLocal>
double Engine::Impl::forces_t(const Law& lp, const Law& lw, double dth, bool drift_next) {
  const std::size_t G = ws.groups.size();
  const bool kick = dth > 0;
  double t_pair = 0, t_wall = 0, t_link = 0, t_gather = 0, t_drift_start = 0;
  double maxd2 = 0;
  ws.update_points();
#pragma omp parallel num_threads(T) reduction(max : maxd2)
  {
    const int t = omp_get_thread_num();
    // Each thread accumulates into its own buffer (zeroed by the previous
    // gather), so no barrier is needed before the gather.
    double* F = tbuf[t].data();
    double* gb = gbuf[t].data();
    std::fill(gb, gb + 3 * G, 0.0);
    const double t0 = t == 0 ? now_s() : 0;
    pair_pass<Law, kRoll, kPer>(lp, dth, F);
    const double t1 = t == 0 ? now_s() : 0;
    if (!ws.empty()) wall_pass(lw, dth, F, gb);
    const double t2 = t == 0 ? now_s() : 0;
    cl.add_forces<kPer>(b, dom, F, link_buf[t], split.link[t], split.link[t + 1], split.bend[t],
                        split.bend[t + 1]);  // chain links (the paper's I-links) and bending
    const double t3 = t == 0 ? now_s() : 0;
#pragma omp barrier
    gather_kick<kLocal>(kick);
    const double t4 = t == 0 ? now_s() : 0;
    // The next step's drift needs only this thread's beads, whose forces it
    // has just gathered: no barrier.
    if (drift_next) maxd2 = drift_range<kPer>(split.gather[t], split.gather[t + 1]);
    if (t == 0) {
      t_pair = t1 - t0;
      t_wall = t2 - t1;
      t_link = t3 - t2;
      t_gather = t4 - t3;
      t_drift_start = t4;
    }
  }
  // The drift is timed to the join, as its own region was.
  const double t_drift = drift_next ? now_s() - t_drift_start : 0;
  for (std::size_t g = 0; g < G; ++g)
    for (int a = 0; a < 3; ++a) {
      double s = 0;
      for (int u = 0; u < T; ++u) s += gbuf[u][3 * g + a];
      ws.groups[g].force[a] = s;
    }
  times.pair += t_pair;
  times.wall += t_wall;
  times.link += t_link;
  times.gather += t_gather;
  times.integrate += t_drift;
  return maxd2;
}

double Engine::Impl::forces(double dth, bool drift_next) {
  // The contact model is chosen once per step: the kernel is compiled for
  // each law, with no call through a pointer per contact.
  return with_laws([&](const auto& lp, const auto& lw) { return forces_with(lp, lw, dth, drift_next); });
}

template <class Law>
double Engine::Impl::forces_with(const Law& lp, const Law& lw, double dth, bool d) {
  const bool local = sc.local_damping > 0;
  // Features a scene leaves off cost nothing: the kernel is chosen here,
  // outside the loops.
  if (lp.roll) {
    if (dom.periodic)
      return local ? forces_t<Law, true, true, true>(lp, lw, dth, d)
                   : forces_t<Law, true, true, false>(lp, lw, dth, d);
    return local ? forces_t<Law, true, false, true>(lp, lw, dth, d)
                 : forces_t<Law, true, false, false>(lp, lw, dth, d);
  }
  if (dom.periodic)
    return local ? forces_t<Law, false, true, true>(lp, lw, dth, d)
                 : forces_t<Law, false, true, false>(lp, lw, dth, d);
  return local ? forces_t<Law, false, false, true>(lp, lw, dth, d)
               : forces_t<Law, false, false, false>(lp, lw, dth, d);
}

template <bool kPer>
double Engine::Impl::kick_drift() {
  double maxd2 = 0;
  // Each thread moves the beads of its share (split), whose forces it
  // gathered.
#pragma omp parallel num_threads(T) reduction(max : maxd2)
  {
    const int t = omp_get_thread_num();
    maxd2 = drift_range<kPer>(split.gather[t], split.gather[t + 1]);
  }
  return maxd2;
}

template <bool kPer>
double Engine::Impl::drift_range(std::int64_t i0, std::int64_t i1) {
  const double h = 0.5 * dt;
  double maxd2 = 0;
  double* __restrict px = b.x.data();
  double* __restrict py = b.y.data();
  double* __restrict pz = b.z.data();
  double* __restrict pvx = b.vx.data();
  double* __restrict pvy = b.vy.data();
  double* __restrict pvz = b.vz.data();
  double* __restrict pwx = b.wx.data();
  double* __restrict pwy = b.wy.data();
  double* __restrict pwz = b.wz.data();
  const double* __restrict pfx = b.fx.data();
  const double* __restrict pfy = b.fy.data();
  const double* __restrict pfz = b.fz.data();
  const double* __restrict ptx = b.tx.data();
  const double* __restrict pty = b.ty.data();
  const double* __restrict ptz = b.tz.data();
  const double* __restrict im = b.imass.data();
  const double* __restrict ii = b.iinert.data();
  double* __restrict rx = b.rotx.data();
  double* __restrict ry = b.roty.data();
  double* __restrict rz = b.rotz.data();
  const double* __restrict qx = nl.bx.data();
  const double* __restrict qy = nl.by.data();
  const double* __restrict qz = nl.bz.data();
  const Domain& d = dom;
  // simd: every bead is independent (and a maximum does not depend on
  // order).
#pragma omp simd reduction(max : maxd2)
  for (std::int64_t i = i0; i < i1; ++i) {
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
      if (d.Lp[0] > 0) px[i] -= d.Lp[0] * std::floor((px[i] - d.lo[0]) * d.iLp[0]);
      if (d.Lp[1] > 0) py[i] -= d.Lp[1] * std::floor((py[i] - d.lo[1]) * d.iLp[1]);
      dx = px[i] - qx[i];
      dy = py[i] - qy[i];
      d.min_image(dx, dy);
    } else {
      dx = px[i] - qx[i];
      dy = py[i] - qy[i];
    }
    const double dz = pz[i] - qz[i];
    maxd2 = std::max(maxd2, dx * dx + dy * dy + dz * dz);
  }
  return maxd2;
}

void Engine::Impl::after_drift(double maxd2, double t0) {
  ++step;
  time = static_cast<double>(step) * dt;
  ws.advance(time, dt, true);
  double t1 = now_s();
  times.integrate += t1 - t0;
  const double half_skin = 0.5 * sc.neighbor.skin_m;
  const double wall_moved2 = ws.moved2_since_build();
  if (maxd2 > half_skin * half_skin || wall_moved2 > half_skin * half_skin) {
    const int se = sc.neighbor.sort_every_rebuilds;
    rebuild(se > 0 && rebuilds % se == 0);
    times.neighbor += now_s() - t1;
  }
}

void Engine::Impl::run_steps(std::int64_t n, const std::function<void()>& between) {
  if (n <= 0) return;
  // The first drift has its own parallel region (the periodic wrap chosen
  // outside the loop); each later one rides in the previous step's force
  // region. The arithmetic per bead is the same either way, so the bits
  // are too.
  double t0 = now_s();
  double maxd2 = dom.periodic ? kick_drift<true>() : kick_drift<false>();
  for (std::int64_t k = 0; k < n; ++k) {
    after_drift(maxd2, t0);
    const bool more = k + 1 < n;
    maxd2 = forces(dt, more);
    if (more && between) {
      in_between = true;
      try {
        between();
      } catch (...) {
        // Finish the step whose drift is done, so the state is whole.
        in_between = false;
        after_drift(maxd2, now_s());
        forces(dt, false);
        throw;
      }
      in_between = false;
    }
    t0 = now_s();
  }
}

void Engine::Impl::require_step_boundary(const char* what) const {
  if (in_between)
    throw std::logic_error(std::string("Engine::") + what +
                           " called from step()'s between-steps callback, where the beads are half a step"
                           " ahead: read them after step() returns");
}

}  // namespace shearlab::dem
