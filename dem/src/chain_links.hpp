// The paper's I-shaped chain links and their bending limit, written once:
// the step, the link records, the energies and the snapshots' bend angles
// all call these functions. Parameters are dem::LinkLaw (scene.hpp); a
// touching link pushes with the bead-bead normal spring and dashpot.
// ChainLinks owns the links and bends of a scene and runs their pass.
//
// Links and bends act on positions only, never on the beads' spins: the
// paper models links as "constraints on both their extensions and bending
// angles" (Methods, "Simulation"), and the real I-link's ends sit loosely in
// the hollow beads, so a bead turns freely about its link. Linked beads that
// touch push without friction: their relative tangential motion is the bend
// itself, which the bending stop already resists (friction there would count
// the bend twice). docs/dem.md, "Links and bends".
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "bead_state.hpp"
#include "checkpoint.hpp"
#include "domain.hpp"
#include "laws/linear_spring.hpp"
#include "shearlab/dem/engine.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::dem {

struct ChainLinkLaw {
  double kn = 0, cn_coef = 0;  ///< touching: the bead-bead normal spring and dashpot
  double k_link = 0, cl_coef = 0, gap = 0;
  double theta_max = 0, cos_theta_max = 1, k_theta = 0;
  double bend_damping_ratio = 0;

  static ChainLinkLaw from(const LinkLaw& l, const laws::LinearSpring& touching) {
    constexpr double kPi = 3.14159265358979323846;
    ChainLinkLaw c;
    c.kn = touching.kn;
    c.cn_coef = touching.cn_coef;
    c.k_link = l.k_link_N_m;
    c.gap = l.gap_max_m;
    c.theta_max = l.theta_max_deg * kPi / 180.0;
    c.cos_theta_max = std::cos(c.theta_max);
    c.k_theta = l.k_theta_Nm_rad;
    c.bend_damping_ratio = l.bend_damping_ratio;
    c.cl_coef = 2.0 * l.link_damping_ratio * std::sqrt(c.k_link);
    return c;
  }

  /// True when a link at centre distance s (radii sum rs) exerts a force:
  /// the beads touch, or the link is taut beyond rs + gap.
  bool loaded(double s, double rs) const { return s < rs || s > rs + gap; }

  /// loaded() from the squared centre distance d2, without a root or a
  /// branch, and a little wider (1e-9): never false where loaded() is true,
  /// so a pass may select links by it and make the exact test on those.
  bool may_be_loaded(double d2, double rs) const {
    constexpr double wide = 1e-9;
    const double rg = rs + gap;
    return (d2 < rs * rs * (1 + wide)) | (d2 > rg * rg * (1 - wide));
  }

  /// Scalar force (> 0 compressive, < 0 tensile) of a loaded link with
  /// centre separation d = x_a - x_b (length s, radii sum rs), relative
  /// velocity dv = v_a - v_b and sqrt_meff, the root of the reduced mass
  /// (fixed per link: the step passes it precomputed); n receives d / s.
  /// The force on a is force * n, on b its opposite.
  double force(const double* d, double s, double rs, const double* dv, double sqrt_meff, double* n) const {
    const double inv = 1.0 / s;
    n[0] = d[0] * inv;
    n[1] = d[1] * inv;
    n[2] = d[2] * inv;
    const double vn = dv[0] * n[0] + dv[1] * n[1] + dv[2] * n[2];
    if (s < rs) return kn * (rs - s) - cn_coef * sqrt_meff * vn;  // touching: compressive link force
    return -k_link * (s - rs - gap) - cl_coef * sqrt_meff * vn;   // taut: tensile spring
  }

  /// The links' and bends' limits on the time step for the lightest bead
  /// (a link pair oscillates with m / 2; a bend's stiffest mode, the end
  /// beads against the middle one, has omega^2 = 6 k_theta / (m l^2) with
  /// the bond l = 2 r_min), when the scene has links or bends. Like the
  /// contacts' limits, one spring at a time: dt_safety covers a bead in
  /// several.
  void add_stiffness_limits(double m_min, double r_min, bool links, bool bends,
                            std::vector<laws::StiffnessLimit>& out) const {
    if (links) out.push_back({2 * k_link / m_min, "dem.links.k_link_N_m"});
    if (bends) out.push_back({6 * k_theta / (m_min * 4 * r_min * r_min), "dem.links.k_theta_Nm_rad"});
  }

  /// Elastic energy of a link at centre distance s, J.
  double energy(double s, double rs) const {
    double e = 0;
    if (s < rs) e += 0.5 * kn * (rs - s) * (rs - s);
    if (s > rs + gap) e += 0.5 * k_link * (s - rs - gap) * (s - rs - gap);
    return e;
  }

  /// Cosine of the bend between consecutive bond vectors u1 = b - a and
  /// u2 = c - b (lengths l1, l2), clamped to [-1, 1].
  static double bend_cosine(const double* u1, const double* u2, double l1, double l2) {
    return std::clamp((u1[0] * u2[0] + u1[1] * u2[1] + u1[2] * u2[2]) / (l1 * l2), -1.0, 1.0);
  }
  static double length(const double* u) { return std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]); }

  /// Elastic energy of a bend of angle theta (rad), J: k_theta (theta -
  /// theta_max)^2 / 2 beyond theta_max, 0 below.
  double bend_energy(double theta) const {
    return theta > theta_max ? 0.5 * k_theta * (theta - theta_max) * (theta - theta_max) : 0.0;
  }

  /// Dashpot of a bend's stop, N m s/rad: bend_damping_ratio of the
  /// critical 2 sqrt(k_theta I) of its stiffest mode, I = m_b l^2 / 6 (m_b
  /// the middle bead's mass, l its touching bond length).
  double bend_dashpot(double m_b, double l) const {
    return 2.0 * bend_damping_ratio * std::sqrt(k_theta * m_b * l * l / 6.0);
  }

  /// Three-body forces of a bend beyond theta_max on a (fa) and c (fc); b
  /// takes -(fa + fc). Returns false (no force) for a free bend. The stop's
  /// moment is M = k_theta (theta - theta_max) + c dtheta/dt, never < 0 (a
  /// stop pushes the bend back, it never pulls it further); F_i = -M
  /// dtheta/dx_i with dtheta/dcos = -1/sin(theta) (as LAMMPS
  /// angle_harmonic). dv1 = v_b - v_a, dv2 = v_c - v_b; c = bend_dashpot().
  /// moment, when given, receives M (N m) of an acting bend.
  bool bend_forces(const double* u1, const double* u2, const double* dv1, const double* dv2, double c,
                   double* fa, double* fc, double* moment = nullptr) const {
    const double l1 = length(u1), l2 = length(u2);
    const double cs = bend_cosine(u1, u2, l1, l2);
    if (cs >= cos_theta_max) return false;  // free bend: no acos needed
    const double th = std::acos(cs);
    if (th <= theta_max) return false;
    // sin theta from the cosine, not sin(acos): theta is in [0, pi], so the
    // root is exact, and (1 - c)(1 + c) keeps its digits near c = +-1. Half
    // the full box's bends act, and sin was a quarter of their cost.
    const double is = 1.0 / std::max(std::sqrt((1.0 - cs) * (1.0 + cs)), 1e-6);
    const double il = 1.0 / (l1 * l2), c1 = cs / (l1 * l1), c2 = cs / (l2 * l2);
    double ga[3], gc[3];  // dtheta/dx_a, dtheta/dx_c
    double rate = 0;
    for (int k = 0; k < 3; ++k) {
      ga[k] = is * (u2[k] * il - c1 * u1[k]);
      gc[k] = -is * (u1[k] * il - c2 * u2[k]);
      rate += gc[k] * dv2[k] - ga[k] * dv1[k];
    }
    const double M = std::max(0.0, k_theta * (th - theta_max) + c * rate);
    if (moment) *moment = M;
    for (int k = 0; k < 3; ++k) {
      fa[k] = -M * ga[k];
      fc[k] = -M * gc[k];
    }
    return true;
  }
};

/// The scene's links (consecutive beads of a chain) and bends (consecutive
/// triples), by internal bead index, with the law they follow.
struct ChainLinks {
  ChainLinkLaw law;
  std::vector<std::int32_t> a, b;        ///< link ends
  std::vector<double> sqrt_meff;         ///< root of each link's reduced mass (masses are fixed)
  std::vector<std::int32_t> ba, bb, bc;  ///< bend triples, bb the middle bead
  std::vector<double> bend_c;            ///< each bend's stop dashpot (ChainLinkLaw::bend_dashpot)
  std::size_t chains = 0;

  /// Reads the scene's chains (dem.chains), checks each link's length and
  /// sets the beads' chain fields (chain id, index, linked neighbours).
  void setup(const Scene& sc, BeadState& beads, const Domain& d);

  /// Follows a re-sort of the beads (inv: old -> new index), then orders
  /// the links and bends by bead (order()).
  void remap(const std::vector<std::int32_t>& inv) {
    for (auto* v : {&a, &b, &ba, &bb, &bc})
      for (auto& e : *v) e = inv[e];
    order();
  }
  /// Links sorted by their first bead and bends by their middle one: the
  /// pass reads the bead arrays in order, and with the static schedule each
  /// thread mostly the beads it integrates itself (in chain order half the
  /// reads on 2 threads went to lines the other core had just written: the
  /// chain benchmark's dense phase ran 1.28e7 particle-steps/s on 2 threads,
  /// 1.53e7 sorted).
  void order();
  /// Each link's root of reduced mass and each bend's dashpot, from the
  /// beads' masses and radii.
  void reduced_masses(const BeadState& s);

  /// Bond vectors of bend k: u1 = b - a, u2 = c - b (kPer: minimum image,
  /// for periodic domains).
  template <bool kPer>
  void bonds(const BeadState& s, const Domain& d, std::size_t k, double* u1, double* u2) const {
    const std::int32_t p = ba[k], q = bb[k], r = bc[k];
    u1[0] = s.x[q] - s.x[p];
    u1[1] = s.y[q] - s.y[p];
    u1[2] = s.z[q] - s.z[p];
    u2[0] = s.x[r] - s.x[q];
    u2[1] = s.y[r] - s.y[q];
    u2[2] = s.z[r] - s.z[q];
    if constexpr (kPer) {
      d.min_image(u1[0], u1[1]);
      d.min_image(u2[0], u2[1]);
    }
  }

  /// Angle of bend k, rad (0 = straight).
  double angle(const BeadState& s, const Domain& d, std::size_t k) const {
    double u1[3], u2[3];
    bonds<true>(s, d, k, u1, u2);
    return std::acos(ChainLinkLaw::bend_cosine(u1, u2, ChainLinkLaw::length(u1), ChainLinkLaw::length(u2)));
  }
  BendStatistics bend_statistics(const BeadState& s, const Domain& d) const;

  /// Three-body forces of bend k from the current state (ChainLinkLaw::
  /// bend_forces with its bond vectors, their rates and its dashpot): the
  /// step's pass and the bend records both call it. kPer: apply the minimum
  /// image (periodic domains).
  template <bool kPer>
  bool forces_of_bend(const BeadState& s, const Domain& d, std::size_t k, double* fa, double* fc,
                      double* moment = nullptr) const {
    const std::int32_t p = ba[k], q = bb[k], r = bc[k];
    double u1[3], u2[3];
    bonds<kPer>(s, d, k, u1, u2);
    const double dv1[3] = {s.vx[q] - s.vx[p], s.vy[q] - s.vy[p], s.vz[q] - s.vz[p]};
    const double dv2[3] = {s.vx[r] - s.vx[q], s.vy[r] - s.vy[q], s.vz[r] - s.vz[q]};
    return law.bend_forces(u1, u2, dv1, dv2, bend_c[k], fa, fc, moment);
  }

  /// The link and bend pass: forces on positions only, added to the force
  /// part of F's rows (this thread's ForceRows, bead_state.hpp), for links
  /// [l0, l1) and bends [k0, k1) (this thread's share, WorkSplit). Called
  /// inside the step's parallel region.
  /// Each loop first gathers the links (bends) that act, without a branch
  /// per entry (slack or taut, free or beyond theta_max is a coin flip for
  /// the branch predictor), into scratch (this thread's), then adds their
  /// forces in the same order as one loop would.
  template <bool kPer>
  void add_forces(const BeadState& s, const Domain& d, double* F, std::vector<std::int32_t>& scratch,
                  std::int64_t l0, std::int64_t l1, std::int64_t k0, std::int64_t k1) const {
    const std::int64_t nl = l1 - l0;
    const std::int64_t nbd = law.k_theta > 0 ? k1 - k0 : 0;
    scratch.resize(static_cast<std::size_t>(std::max(nl, nbd)));
    std::int32_t* __restrict act = scratch.data();
    std::int64_t na = 0;
    // Links gathered by may_be_loaded(), the second loop makes the exact
    // test: the same links act as with loaded() alone (the root's latency
    // and the short-circuit's mispredictions were most of this loop's time).
    for (std::int64_t l = l0; l < l1; ++l) {
      const std::int32_t p = a[l], q = b[l];
      double dx = s.x[p] - s.x[q], dy = s.y[p] - s.y[q];
      const double dz = s.z[p] - s.z[q];
      if constexpr (kPer) d.min_image(dx, dy);
      act[na] = static_cast<std::int32_t>(l);
      na += law.may_be_loaded(dx * dx + dy * dy + dz * dz, s.rad[p] + s.rad[q]);
    }
    for (std::int64_t c = 0; c < na; ++c) {
      const std::int32_t l = act[c], p = a[l], q = b[l];
      double dx = s.x[p] - s.x[q], dy = s.y[p] - s.y[q];
      const double dz = s.z[p] - s.z[q];
      if constexpr (kPer) d.min_image(dx, dy);
      const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double rs = s.rad[p] + s.rad[q];
      if (!law.loaded(len, rs)) continue;
      const double dd[3] = {dx, dy, dz}, dv[3] = {s.vx[p] - s.vx[q], s.vy[p] - s.vy[q], s.vz[p] - s.vz[q]};
      double n[3];
      const double fn = law.force(dd, len, rs, dv, sqrt_meff[l], n);
      double* fp = F + ForceRows::kStride * p;
      double* fq = F + ForceRows::kStride * q;
      fp[0] += fn * n[0];
      fp[1] += fn * n[1];
      fp[2] += fn * n[2];
      fq[0] -= fn * n[0];
      fq[1] -= fn * n[1];
      fq[2] -= fn * n[2];
    }
    // A bend acts beyond theta_max (cos theta < cos theta_max): gathered by
    // a test without roots or division, a little wider than the exact one,
    // which bend_forces() then makes.
    const double c2 = law.cos_theta_max * law.cos_theta_max * (1 + 1e-9);
    const bool test = law.cos_theta_max > 0;
    std::int64_t nb = 0;
    for (std::int64_t k = k0; k < k0 + nbd; ++k) {
      double u1[3], u2[3];
      bonds<kPer>(s, d, static_cast<std::size_t>(k), u1, u2);
      const double dot = u1[0] * u2[0] + u1[1] * u2[1] + u1[2] * u2[2];
      const double l11 = u1[0] * u1[0] + u1[1] * u1[1] + u1[2] * u1[2];
      const double l22 = u2[0] * u2[0] + u2[1] * u2[1] + u2[2] * u2[2];
      act[nb] = static_cast<std::int32_t>(k);
      nb += !test || dot <= 0 || dot * dot < c2 * l11 * l22;
    }
    for (std::int64_t c = 0; c < nb; ++c) {
      const std::int32_t k = act[c], p = ba[k], q = bb[k], r = bc[k];
      double fa[3], fc[3];
      if (!forces_of_bend<kPer>(s, d, static_cast<std::size_t>(k), fa, fc)) continue;
      constexpr std::ptrdiff_t S = ForceRows::kStride;
      for (int m = 0; m < 3; ++m) {
        F[S * p + m] += fa[m];
        F[S * r + m] += fc[m];
        F[S * q + m] -= fa[m] + fc[m];
      }
    }
  }

  void save(core::H5File& f, const std::string& g) const {
    f.write(g + "/links/a", a);
    f.write(g + "/links/b", b);
    f.write(g + "/bends/a", ba);
    f.write(g + "/bends/b", bb);
    f.write(g + "/bends/c", bc);
  }
  void load(const CheckpointReader& r, const BeadState& s) {
    const auto nl = static_cast<std::int64_t>(a.size()), nb = static_cast<std::int64_t>(ba.size());
    a = r.read<std::int32_t>("links/a", nl);
    b = r.read<std::int32_t>("links/b", nl);
    ba = r.read<std::int32_t>("bends/a", nb);
    bb = r.read<std::int32_t>("bends/b", nb);
    bc = r.read<std::int32_t>("bends/c", nb);
    reduced_masses(s);  // the same numbers as at the set-up, in the saved order
  }
};

}  // namespace shearlab::dem
