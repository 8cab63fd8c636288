// Throughput of the DEM engine on the anchor scene of ../shared/anchors/dem.md:
// 10,000 beads of 2 mm (rho 2500) in a 60 x 60 mm box with 5 frictional walls,
// Hookean k_n = 1e5 N/m, k_t = 2/7 k_n, e = 0.5 (LAMMPS gamma_n = 5.955e4 1/s),
// mu = 0.5, dt = 2e-6 s, skin 0.2 mm; "settle" then "dense" phases.
//
//   bench_dem --spheres spheres.txt [--threads N] [--settle 30000] [--dense 20000] [--mu-r 0.1]
//   bench_dem --chains data.chains [--unlinked] ...
//   --state FILE  saves the settled state to FILE, or, when FILE exists, reads it
//                 and times only the dense phase (same thread count only)
// spheres.txt / data.chains are written by the anchor generators
// (gen_packing.py, chains/gen_chains.py). Prints one line per phase with
// particle-steps/s, and the coordination number at the end.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/dem/engine.hpp"
#include "shearlab/dem/run.hpp"

using namespace shearlab;
using namespace shearlab::dem;

namespace {

void read_spheres(const std::string& path, Scene& s) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read " + path);
  double x, y, z, r, vz;
  while (in >> x >> y >> z >> r >> vz) {
    s.particles.positions_m.push_back({x, y, z});
    s.particles.radius_m.push_back(r);
    s.particles.velocities_m_s.push_back({0, 0, vz});
  }
}

// LAMMPS data file of gen_chains.py: Atoms "id type x y z diameter density mol",
// Velocities, Bonds "id type a b".
void read_chains(const std::string& path, Scene& s, bool linked) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read " + path);
  std::string line, section;
  std::map<long, std::vector<std::int64_t>> mols;
  std::map<long, std::array<double, 5>> atoms;  // id -> x y z d mol
  std::map<long, double> vz;
  while (std::getline(in, line)) {
    if (line == "Atoms" || line == "Velocities" || line == "Bonds" || line == "Angles") {
      section = line;
      continue;
    }
    std::istringstream is(line);
    if (section == "Atoms") {
      long id, type, mol;
      double x, y, z, d, rho;
      if (is >> id >> type >> x >> y >> z >> d >> rho >> mol) atoms[id] = {x, y, z, d, double(mol)};
    } else if (section == "Velocities") {
      long id;
      double a, b, c;
      if (is >> id >> a >> b >> c) vz[id] = c;
    }
  }
  for (const auto& [id, a] : atoms) {
    s.particles.positions_m.push_back({a[0], a[1], a[2]});
    s.particles.radius_m.push_back(a[3] / 2);
    s.particles.velocities_m_s.push_back({0, 0, vz[id]});
    mols[long(a[4])].push_back(static_cast<std::int64_t>(s.particles.positions_m.size() - 1));
  }
  if (linked)
    for (auto& [m, l] : mols) s.chains.lists.push_back(l);
}

}  // namespace

int main(int argc, char** argv) {
  std::string spheres, chains;
  bool linked = true;
  int threads = 1;
  long nset = 30000, nrun = 20000;
  double mu_r = 0;
  // --configured-zero: the same scene with rolling resistance, local damping
  // and a servo-driven wall group configured but zero or out of reach, to
  // show that a feature a scene does not use costs nothing.
  bool configured_zero = false;
  std::string state;  // --state FILE: reuse a settled state (skips the settle phase when FILE exists)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_dem: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (a == "--spheres")
      spheres = next();
    else if (a == "--chains")
      chains = next();
    else if (a == "--unlinked")
      linked = false;
    else if (a == "--threads")
      threads = std::stoi(next());
    else if (a == "--settle")
      nset = std::stol(next());
    else if (a == "--dense")
      nrun = std::stol(next());
    else if (a == "--mu-r")
      mu_r = std::stod(next());
    else if (a == "--state")
      state = next();
    else if (a == "--configured-zero")
      configured_zero = true;
    else {
      std::fprintf(stderr,
                   "usage: bench_dem --spheres FILE | --chains FILE [--unlinked] [--threads N] "
                   "[--settle N] [--dense N] [--mu-r X] [--configured-zero] [--state FILE]\n");
      return 2;
    }
  }
  try {
    Scene s;
    s.threads = threads;
    s.particles.density_kg_m3 = 2500;
    s.particles.overlap_tolerance_m = 1e-6;
    s.contact.kn_N_m = 1e5;
    s.contact.kt_over_kn = 2.0 / 7.0;
    s.contact.restitution = 0.5;  // = LAMMPS gamma_n 5.955e4 1/s x m_eff for equal beads
    s.contact.tangential_damping_ratio = 0.5;
    s.contact.mu_s = 0.5;
    s.contact.mu_r = mu_r;
    s.wall_contact = s.contact;
    // LAMMPS wall/gran uses the same gamma_n per unit mass with m_eff = m: zeta x sqrt(2)
    s.wall_contact.restitution = 0.366;
    s.links.gap_max_m = 1e-3;
    s.links.k_link_N_m = 1e5;
    s.links.link_damping_ratio = 0.0;  // the LAMMPS table bond has no damping
    s.links.theta_max_deg = 40;
    s.links.k_theta_Nm_rad = 1e5 * 2.5e-3 * 2.5e-3;  // K = k_link b^2 as in gen_chains.py
    s.time.dt_s = 2e-6;
    s.neighbor.skin_m = 2e-4;
    s.domain.min_m = {0, 0, 0};
    s.domain.max_m = {0.06, 0.06, chains.empty() ? 0.045 : 0.065};
    const double L = 0.06;
    auto plane = [&](int axis, double at, double sign) {
      Wall w;
      w.normal = {0, 0, 0};
      w.point_m[axis] = at;
      w.normal[axis] = sign;
      s.walls.push_back(w);
    };
    plane(0, 0, 1);
    plane(0, L, -1);
    plane(1, 0, 1);
    plane(1, L, -1);
    plane(2, 0, 1);
    if (configured_zero) {
      s.contact.kr_Nm_rad = 1e-3;  // a rolling spring, but mu_r = 0: no rolling torque
      s.contact.rolling_damping_ratio = 0.3;
      s.local_damping = 0.0;
      WallGroup g;  // a servo lid 1 m above the box: never within reach, target 0 N
      g.name = "lid";
      g.mode = GroupMode::Servo;
      g.servo_axis = {0, 0, -1};
      g.servo_target_force_N = 0.0;
      s.groups.push_back(g);
      Wall w;
      w.type = WallType::Rect;
      w.point_m = {0.03, 0.03, 1.0};
      w.half_u_m = {0.03, 0, 0};
      w.half_v_m = {0, 0.03, 0};
      w.group = "lid";
      s.walls.push_back(w);
    }
    if (!spheres.empty())
      read_spheres(spheres, s);
    else if (!chains.empty())
      read_chains(chains, s, linked);
    else {
      std::fprintf(stderr, "bench_dem: give --spheres or --chains\n");
      return 2;
    }
    Engine e(s);
    const double N = static_cast<double>(e.size());
    const std::string label = !chains.empty() ? (linked ? "chains" : "unlinked")
                                              : (mu_r > 0          ? "roll"
                                                 : configured_zero ? "hooke_configured_zero"
                                                                   : "hooke");
    auto cpu_s = [] {
      rusage u;
      getrusage(RUSAGE_SELF, &u);
      return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
    };
    auto phase = [&](const char* name, long steps) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = cpu_s();
      e.step(steps);
      const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double c = cpu_s() - c0;
      // cpu = process CPU seconds: wall / cpu * threads < 1 means the run shared its cores
      std::printf(
          "SHEARLAB %s threads=%d phase=%s steps=%ld wall=%.3f s cpu=%.3f s particle_steps_per_s=%.4g "
          "Z=%.3f\n",
          label.c_str(), threads, name, steps, w, c, N * steps / w,
          2.0 * static_cast<double>(e.frictional_contact_count()) / N);
      std::fflush(stdout);
    };
    if (!state.empty() && core::file_exists(state)) {
      e.load_state(core::H5File::open(state), "/state");
      std::printf("SHEARLAB %s threads=%d settled state read from %s (step %lld)\n", label.c_str(), threads,
                  state.c_str(), static_cast<long long>(e.step_count()));
    } else {
      phase("settle", nset);
      if (!state.empty()) {
        auto f = core::H5File::create(state);
        e.save_state(f, "/state");
      }
    }
    const auto st0 = e.stage_times();
    phase("dense", nrun);
    const auto st = e.stage_times();
    StageTimes dense;
    dense.pair = st.pair - st0.pair;
    dense.wall = st.wall - st0.wall;
    dense.link = st.link - st0.link;
    dense.gather = st.gather - st0.gather;
    dense.integrate = st.integrate - st0.integrate;
    dense.neighbor = st.neighbor - st0.neighbor;
    std::printf(
        "SHEARLAB %s threads=%d dense stages: %s; rebuilds %lld; dt %g s (limit %g s); pair law %d lanes\n",
        label.c_str(), threads, describe(dense).c_str(), static_cast<long long>(e.rebuild_count()),
        e.info().dt_s, e.info().dt_limit_s, e.info().pair_simd_lanes);
  } catch (const Error& err) {
    std::fprintf(stderr, "bench_dem: %s\n", err.what());
    return 2;
  }
  return 0;
}
