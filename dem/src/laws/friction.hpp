// What the contact laws share: the history a contact carries, the force it
// returns, and the two frictional parts that are the same whatever the
// normal force law: the tangential spring with its Coulomb limit (history
// rotated into the tangent plane, magnitude kept, as LAMMPS
// gran/hooke/history) and rolling resistance type C (Ai et al., Powder
// Technol. 206 (2011) 269, Eqs. 18-22: incremental spring torque with plastic
// limit mu_r R* F_n, viscous part switched off at the limit).
#pragma once

#include <cmath>
#include <string>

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

/// The force Fc = F_n n + F_t a contact exerts on its first body and q = n x F_t
/// (the contact's torque on a body of radius r is -r q + M, on the second
/// one -r_b q - M): the pair pass, the wall pass and the records all take
/// them from here.
__attribute__((always_inline)) inline void contact_force_and_lever(const ContactForce& o, const double* n,
                                                                   double* Fc, double* q) {
  Fc[0] = o.fn * n[0] + o.ft[0];
  Fc[1] = o.fn * n[1] + o.ft[1];
  Fc[2] = o.fn * n[2] + o.ft[2];
  q[0] = n[1] * o.ft[2] - n[2] * o.ft[1];
  q[1] = n[2] * o.ft[0] - n[0] * o.ft[2];
  q[2] = n[0] * o.ft[1] - n[1] * o.ft[0];
}

/// Rotates v into the plane normal to n keeping its length (LAMMPS
/// gran/hooke/history does the same with the shear history). Written with
/// selects, not branches, so the pair pass runs it in SIMD lanes; the values
/// are those of the branching form bit for bit (v untouched when v.n = 0, the
/// length kept unless the relative change is below 5e-11 per step, i.e. a
/// rotation below 1e-5 rad, where the division and root are not worth it).
__attribute__((always_inline)) inline void project_keep_length(double* v, const double* n) {
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  const double old2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  const bool moved = vn != 0.0;
  const double p0 = moved ? v[0] - vn * n[0] : v[0];
  const double p1 = moved ? v[1] - vn * n[1] : v[1];
  const double p2 = moved ? v[2] - vn * n[2] : v[2];
  const double new2 = p0 * p0 + p1 * p1 + p2 * p2;
  const bool rescale = (vn * vn > 1e-10 * old2) & (new2 > 0);
  const double s = rescale ? std::sqrt(old2 / new2) : 1.0;
  v[0] = rescale ? p0 * s : p0;
  v[1] = rescale ? p1 * s : p1;
  v[2] = rescale ? p2 * s : p2;
}

/// The tangential force ft on a: spring kt on the history h.s plus damping
/// ct on the tangential velocity of the contact point, vr - vn n - (sw x n),
/// limited to fmax (mu F_n), the history reset to the limit when sliding.
__attribute__((always_inline)) inline void coulomb_tangential(const double* n, double vn, const double* vr,
                                                              const double* sw, double kt, double ct,
                                                              double fmax, double dth, ContactHistory& h,
                                                              double* ft) {
  const double c0 = sw[1] * n[2] - sw[2] * n[1], c1 = sw[2] * n[0] - sw[0] * n[2],
               c2 = sw[0] * n[1] - sw[1] * n[0];
  const double vt0 = vr[0] - vn * n[0] - c0, vt1 = vr[1] - vn * n[1] - c1, vt2 = vr[2] - vn * n[2] - c2;
  project_keep_length(h.s, n);
  h.s[0] += vt0 * dth;
  h.s[1] += vt1 * dth;
  h.s[2] += vt2 * dth;
  ft[0] = -kt * h.s[0] - ct * vt0;
  ft[1] = -kt * h.s[1] - ct * vt1;
  ft[2] = -kt * h.s[2] - ct * vt2;
  // Sliding: the force scaled to the limit and the spring reset to it
  // (selects, as above; the division of a lane that does not slide is unused).
  const double ft2 = ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2];
  const bool slide = ft2 > fmax * fmax;
  const double sc = fmax / std::sqrt(ft2);
  const double g0 = ft[0] * sc, g1 = ft[1] * sc, g2 = ft[2] * sc;
  const bool spring = kt > 0;
  const double r0 = spring ? -(g0 + ct * vt0) / kt : 0.0;
  const double r1 = spring ? -(g1 + ct * vt1) / kt : 0.0;
  const double r2 = spring ? -(g2 + ct * vt2) / kt : 0.0;
  h.s[0] = slide ? r0 : h.s[0];
  h.s[1] = slide ? r1 : h.s[1];
  h.s[2] = slide ? r2 : h.s[2];
  ft[0] = slide ? g0 : ft[0];
  ft[1] = slide ? g1 : ft[1];
  ft[2] = slide ? g2 : ft[2];
}

/// The rolling torque m on a (the reaction acts on b): spring k_r on the
/// history h.m driven by the relative spin wr in the tangent plane (no
/// twisting), limited to mmax (mu_r R* F_n); below the limit plus the
/// damping eta_r 2 sqrt(I_r k_r) (ir = I_r, the reduced rolling inertia).
__attribute__((always_inline)) inline void rolling_type_c(const double* n, const double* wr, double k_r,
                                                          double mmax, double eta_r, double ir, double dth,
                                                          ContactHistory& h, double* m) {
  const double wn = wr[0] * n[0] + wr[1] * n[1] + wr[2] * n[2];
  const double w0 = wr[0] - wn * n[0], w1 = wr[1] - wn * n[1], w2 = wr[2] - wn * n[2];
  project_keep_length(h.m, n);
  h.m[0] -= k_r * w0 * dth;
  h.m[1] -= k_r * w1 * dth;
  h.m[2] -= k_r * w2 * dth;
  // At the limit (m2 > mmax^2, so m2 > 0) the spring is scaled to it and the
  // damping is off; selects, as above.
  const double m2 = h.m[0] * h.m[0] + h.m[1] * h.m[1] + h.m[2] * h.m[2];
  const bool limit = m2 > mmax * mmax;
  const double sc = mmax / std::sqrt(m2);
  const double cr = eta_r * 2.0 * std::sqrt(ir * k_r);
  h.m[0] = limit ? h.m[0] * sc : h.m[0];
  h.m[1] = limit ? h.m[1] * sc : h.m[1];
  h.m[2] = limit ? h.m[2] * sc : h.m[2];
  m[0] = limit ? h.m[0] : h.m[0] - cr * w0;
  m[1] = limit ? h.m[1] : h.m[1] - cr * w1;
  m[2] = limit ? h.m[2] : h.m[2] - cr * w2;
}

}  // namespace shearlab::dem::laws
