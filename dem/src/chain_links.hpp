// The paper's I-shaped chain links and their bending limit, written once:
// the step, the link records, the energies and the snapshots' bend angles
// all call these functions. Parameters are dem::LinkLaw (scene.hpp); a
// touching link pushes with the bead-bead normal spring and dashpot.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "laws/linear_spring.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::dem {

struct ChainLinkLaw {
  double kn = 0, cn_coef = 0;  ///< touching: the bead-bead normal spring and dashpot
  double k_link = 0, cl_coef = 0, gap = 0;
  double theta_max = 0, cos_theta_max = 1, k_theta = 0;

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
    c.cl_coef = 2.0 * l.link_damping_ratio * std::sqrt(c.k_link);
    return c;
  }

  /// True when a link at centre distance s (radii sum rs) exerts a force:
  /// the beads touch, or the link is taut beyond rs + gap.
  bool loaded(double s, double rs) const { return s < rs || s > rs + gap; }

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
  /// (a link pair oscillates with m / 2; a bend turns a bond of length
  /// about 2 r_min), when the scene has links or bends.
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

  /// Three-body forces of a bend beyond theta_max on a (fa) and c (fc); b
  /// takes -(fa + fc). Returns false (no force) for a free bend.
  /// E = k_theta (theta - theta_max)^2 / 2; F = -dE/dx with dtheta/dcos =
  /// -1/sin(theta) (as LAMMPS angle_harmonic).
  bool bend_forces(const double* u1, const double* u2, double* fa, double* fc) const {
    const double l1 = length(u1), l2 = length(u2);
    const double cs = bend_cosine(u1, u2, l1, l2);
    if (cs >= cos_theta_max) return false;  // free bend: no acos needed
    const double th = std::acos(cs);
    if (th <= theta_max) return false;
    const double A = -k_theta * (th - theta_max) / std::max(std::sin(th), 1e-6);
    const double il = 1.0 / (l1 * l2);
    for (int k = 0; k < 3; ++k) {
      fa[k] = A * (u2[k] * il - cs * u1[k] / (l1 * l1));
      fc[k] = -A * (u1[k] * il - cs * u2[k] / (l2 * l2));
    }
    return true;
  }
};

}  // namespace shearlab::dem
