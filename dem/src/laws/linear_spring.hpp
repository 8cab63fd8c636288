// Contact law "linear": linear spring-dashpot normal force, tangential spring
// with a Coulomb limit, and rolling resistance type C (Ai et al., Powder
// Technol. 206 (2011) 269). Its parameters are dem::ContactLaw (scene.hpp).
//
// A law is a value type with everything the engine asks of a contact: the
// history it carries across steps (History, kHistory doubles), the force on
// the geometry of one contact (force()), the elastic energy it stores
// (normal_energy(), history_energy()) and the stiffness the time-step limit
// is taken from (add_stiffness_limits()). The step, the records and the
// energies all go through these functions, so the physics is written once.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "shearlab/dem/scene.hpp"

namespace shearlab::dem::laws {

/// Per-contact history: tangential spring displacement s (m) and rolling
/// spring torque m (N m), both kept in the current tangent plane.
struct ContactHistory {
  double s[3] = {0, 0, 0};
  double m[3] = {0, 0, 0};
};

/// What one contact exerts on its first body a (the reaction acts on b).
struct ContactForce {
  double fn;     ///< signed normal force on a along n (> 0 repulsive)
  double ft[3];  ///< tangential force on a
  double m[3];   ///< rolling torque on a (the reaction acts on b)
};

/// An angular frequency squared that bounds the time step, and the key that sets it.
struct StiffnessLimit {
  double omega2;
  std::string why;
};

/// Rotates v into the plane normal to n keeping its length (LAMMPS
/// gran/hooke/history does the same with the shear history).
inline void project_keep_length(double* v, const double* n) {
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  if (vn == 0.0) return;
  const double old2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  v[0] -= vn * n[0];
  v[1] -= vn * n[1];
  v[2] -= vn * n[2];
  // Restoring the length costs a division and a root; below a relative
  // change of 5e-11 per step (rotation < 1e-5 rad) it is skipped.
  if (vn * vn <= 1e-10 * old2) return;
  const double new2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  if (new2 > 0) {
    const double s = std::sqrt(old2 / new2);
    v[0] *= s;
    v[1] *= s;
    v[2] *= s;
  }
}

struct LinearSpring {
  using History = ContactHistory;
  static constexpr int kHistory = 6;  ///< doubles of history per contact

  double kn = 0, kt = 0;
  double cn_coef = 0;  ///< c_n = cn_coef * sqrt(m_eff)
  double ct_ratio = 0, mu = 0, mur = 0;
  double kr_fixed = 0;  ///< > 0: given k_r
  double kr_auto = 0;   ///< k_r = kr_auto * R*^2 (Ai et al. 2011: 2.25 k_n mu_r^2)
  double eta_r = 0;
  bool roll = false;  ///< rolling resistance on (mu_r > 0)

  /// The constants derived once from the scene's parameters.
  static LinearSpring from(const ContactLaw& c) {
    constexpr double kPi = 3.14159265358979323846;
    LinearSpring L;
    L.kn = c.kn_N_m;
    L.kt = c.kt_over_kn * c.kn_N_m;
    // Linear spring-dashpot: e = exp(-zeta pi / sqrt(1 - zeta^2)) for
    // c_n = 2 zeta sqrt(m_eff k_n) (e.g. Schaefer, Dippel & Wolf 1996).
    const double le = std::log(c.restitution);
    const double zeta = c.restitution >= 1.0 ? 0.0 : -le / std::sqrt(kPi * kPi + le * le);
    L.cn_coef = 2.0 * zeta * std::sqrt(c.kn_N_m);
    L.ct_ratio = c.tangential_damping_ratio;
    L.mu = c.mu_s;
    L.mur = c.mu_r;
    L.kr_fixed = c.kr_Nm_rad;
    L.kr_auto = 2.25 * c.kn_N_m * c.mu_r * c.mu_r;
    L.eta_r = c.rolling_damping_ratio;
    L.roll = c.mu_r > 0;
    return L;
  }

  /// Rolling spring stiffness for the reduced radius R*, N m/rad.
  double kr(double rstar) const { return kr_fixed > 0 ? kr_fixed : kr_auto * rstar * rstar; }

  /// The law on geometry computed once: normal spring-dashpot, then
  /// tangential spring with Coulomb limit (history rotated into the tangent
  /// plane, magnitude kept, as LAMMPS gran/hooke/history), then rolling
  /// resistance type C (Ai et al. 2011, Eqs. 18-22: incremental spring
  /// torque with plastic limit mu_r R* F_n, viscous part switched off at the
  /// limit). n: unit normal from b to a; delta: overlap; vr = v_a - v_b;
  /// sw = r_a w_a + r_b w_b; wr = w_a - w_b; sqrt_meff = sqrt(m_a m_b /
  /// (m_a + m_b)); ir: reduced rolling inertia; dth: time increment of the
  /// history (0 for a record that must not advance it). Forced inline: as a
  /// member GCC kept it out of line, 5-10 % slower in the dense phase.
  template <bool kRoll>
  __attribute__((always_inline)) inline ContactForce force(const double* n, double delta, const double* vr,
                                                           const double* sw, const double* wr,
                                                           double sqrt_meff, double rstar, double ir,
                                                           double dth, History& h) const {
    ContactForce o;
    const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
    const double cn = cn_coef * sqrt_meff;
    o.fn = kn * delta - cn * vn;
    // relative velocity of the contact point: vr - (sw x n)
    const double c0 = sw[1] * n[2] - sw[2] * n[1], c1 = sw[2] * n[0] - sw[0] * n[2],
                 c2 = sw[0] * n[1] - sw[1] * n[0];
    const double vt0 = vr[0] - vn * n[0] - c0, vt1 = vr[1] - vn * n[1] - c1, vt2 = vr[2] - vn * n[2] - c2;
    project_keep_length(h.s, n);
    h.s[0] += vt0 * dth;
    h.s[1] += vt1 * dth;
    h.s[2] += vt2 * dth;
    const double ct = ct_ratio * cn;
    o.ft[0] = -kt * h.s[0] - ct * vt0;
    o.ft[1] = -kt * h.s[1] - ct * vt1;
    o.ft[2] = -kt * h.s[2] - ct * vt2;
    const double fnp = o.fn > 0 ? o.fn : 0.0;
    const double fmax = mu * fnp;
    const double ft2 = o.ft[0] * o.ft[0] + o.ft[1] * o.ft[1] + o.ft[2] * o.ft[2];
    if (ft2 > fmax * fmax) {
      const double sc = fmax / std::sqrt(ft2);
      o.ft[0] *= sc;
      o.ft[1] *= sc;
      o.ft[2] *= sc;
      if (kt > 0) {
        h.s[0] = -(o.ft[0] + ct * vt0) / kt;
        h.s[1] = -(o.ft[1] + ct * vt1) / kt;
        h.s[2] = -(o.ft[2] + ct * vt2) / kt;
      } else {
        h.s[0] = h.s[1] = h.s[2] = 0;
      }
    }
    if constexpr (kRoll) {
      const double wn = wr[0] * n[0] + wr[1] * n[1] + wr[2] * n[2];
      const double w0 = wr[0] - wn * n[0], w1 = wr[1] - wn * n[1], w2 = wr[2] - wn * n[2];  // no twisting
      const double k_r = kr(rstar);
      project_keep_length(h.m, n);
      h.m[0] -= k_r * w0 * dth;
      h.m[1] -= k_r * w1 * dth;
      h.m[2] -= k_r * w2 * dth;
      const double mmax = mur * rstar * fnp;
      const double m2 = h.m[0] * h.m[0] + h.m[1] * h.m[1] + h.m[2] * h.m[2];
      if (m2 > mmax * mmax) {
        const double sc = m2 > 0 ? mmax / std::sqrt(m2) : 0.0;
        h.m[0] *= sc;
        h.m[1] *= sc;
        h.m[2] *= sc;
        o.m[0] = h.m[0];
        o.m[1] = h.m[1];
        o.m[2] = h.m[2];
      } else {
        const double cr = eta_r * 2.0 * std::sqrt(ir * k_r);
        o.m[0] = h.m[0] - cr * w0;
        o.m[1] = h.m[1] - cr * w1;
        o.m[2] = h.m[2] - cr * w2;
      }
    } else {
      (void)wr;
      (void)rstar;
      (void)ir;
      o.m[0] = o.m[1] = o.m[2] = 0;
    }
    return o;
  }

  /// Energy of the normal spring at overlap delta > 0, J.
  double normal_energy(double delta, double /*rstar*/) const { return 0.5 * kn * delta * delta; }

  /// Energy held in the tangential and rolling springs of a history, J.
  double history_energy(const History& h, double rstar, double /*delta*/) const {
    double s = 0;
    if (kt > 0) s += 0.5 * kt * (h.s[0] * h.s[0] + h.s[1] * h.s[1] + h.s[2] * h.s[2]);
    if (roll) s += 0.5 * (h.m[0] * h.m[0] + h.m[1] * h.m[1] + h.m[2] * h.m[2]) / kr(rstar);
    return s;
  }

  /// The highest angular frequencies its springs give the lightest bead
  /// (mass m_min, inertia i_min, radius r_min), for the stability limit
  /// 2 / omega_max. Between two beads a pair oscillates with m_eff = m / 2
  /// and a tangential spring also turns both beads (1/m + r^2/I = 3.5/m per
  /// bead); against a wall only the bead moves. prefix names the keys
  /// ("dem.contact").
  void add_stiffness_limits(double m_min, double i_min, double r_min, bool wall, const std::string& prefix,
                            std::vector<StiffnessLimit>& out) const {
    if (wall) {
      out.push_back({kn / m_min, prefix + ".kn_N_m"});
      out.push_back({3.5 * kt / m_min, prefix + ".kt_over_kn"});
      if (roll) out.push_back({kr(r_min) / i_min, prefix + ".kr_Nm_rad"});
    } else {
      out.push_back({2 * kn / m_min, prefix + ".kn_N_m"});
      out.push_back({7 * kt / m_min, prefix + ".kt_over_kn"});
      if (roll) out.push_back({2 * kr(r_min / 2) / i_min, prefix + ".kr_Nm_rad"});
    }
  }
};

}  // namespace shearlab::dem::laws
