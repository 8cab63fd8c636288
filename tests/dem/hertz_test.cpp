// The second contact law, "hertz_mindlin" (dem/src/laws/hertz_mindlin.hpp),
// against the closed forms of Hertz's impact (Johnson, Contact Mechanics,
// 1985, sec. 11.4): the maximum overlap, the contact time, energy
// conservation without damping, and the set restitution with Tsuji's damping.
#include <gtest/gtest.h>

#include <cmath>

#include "../test_util.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/dem/direct_shear.hpp"
#include "shearlab/dem/engine.hpp"

namespace shearlab::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 1e-3;
constexpr double kE = 1e9, kNu = 0.3;
const double kMass = 8500.0 * 4.0 / 3.0 * kPi * kR * kR * kR;

Scene hertz_pair(double v_rel, double e_set, double dt_safety) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.particles.positions_m = {{0, 0, 0}, {2 * kR + 1e-6, 0, 0}};
  s.particles.radius_m = {kR};
  s.particles.velocities_m_s = {{v_rel / 2, 0, 0}, {-v_rel / 2, 0, 0}};
  for (ContactLaw* c : {&s.contact, &s.wall_contact}) {
    c->model = ContactModel::HertzMindlin;
    c->youngs_modulus_Pa = kE;
    c->poisson_ratio = kNu;
    c->restitution = e_set;
    c->mu_s = 0.0;
  }
  s.time.dt_safety = dt_safety;
  return s;
}

struct Impact {
  double max_overlap = 0, contact_time = 0, restitution = 0, worst_energy_error = 0;
};

Impact run_impact(double v_rel, double e_set, double dt_safety = 0.005) {
  Engine e(hertz_pair(v_rel, e_set, dt_safety));
  const double dt = e.info().dt_s;
  const double e0 = e.energies().total();
  Impact r;
  std::int64_t touching = 0;
  bool started = false;
  for (std::int64_t k = 0; k < 2000000; ++k) {
    e.step(1);
    const double ov = 2 * kR - (e.position(1)[0] - e.position(0)[0]);
    if (ov > 0) {
      started = true;
      ++touching;
      r.max_overlap = std::max(r.max_overlap, ov);
      if (e_set == 1.0)
        r.worst_energy_error = std::max(r.worst_energy_error, std::abs(e.energies().total() / e0 - 1));
    } else if (started) {
      break;
    }
  }
  r.contact_time = touching * dt;
  r.restitution = (e.velocity(1)[0] - e.velocity(0)[0]) / v_rel;
  return r;
}

// Hertz: delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), t_c = 2.9432 delta_max / v.
TEST(DemHertz, ElasticImpactHasHertzsOverlapContactTimeAndKeepsItsEnergy) {
  const double m_star = kMass / 2, r_star = kR / 2, e_star = kE / (2 * (1 - kNu * kNu));
  for (double v : {0.1, 1.0}) {
    const Impact r = run_impact(v, 1.0);
    const double d_max = std::pow(15 * m_star * v * v / (16 * e_star * std::sqrt(r_star)), 0.4);
    const double t_c = 2.9432 * d_max / v;
    RecordProperty("overlap_ratio_v" + std::to_string(v), std::to_string(r.max_overlap / d_max));
    RecordProperty("contact_time_ratio_v" + std::to_string(v), std::to_string(r.contact_time / t_c));
    EXPECT_NEAR(r.max_overlap, d_max, 1e-3 * d_max) << "v = " << v;
    EXPECT_NEAR(r.contact_time, t_c, 2e-3 * t_c) << "v = " << v;
    EXPECT_NEAR(r.restitution, 1.0, 1e-3) << "v = " << v;
    EXPECT_LT(r.worst_energy_error, 1e-3) << "v = " << v;
  }
}

// Tsuji's damping keeps e independent of the impact speed (the Hertz
// stiffness grows with the overlap, the damping with its square root).
// Measured: 0.49995 / 0.49985 (set 0.5) and 0.79999 / 0.80000 (set 0.8) at
// 0.1 / 2 m/s.
TEST(DemHertz, DampedImpactReturnsTheSetRestitutionAtAnySpeed) {
  for (double es : {0.5, 0.8}) {
    const double slow = run_impact(0.1, es).restitution, fast = run_impact(2.0, es).restitution;
    RecordProperty("restitution_" + std::to_string(es), std::to_string(slow) + " " + std::to_string(fast));
    EXPECT_NEAR(slow, es, 0.005 * es) << "set e = " << es;
    EXPECT_NEAR(fast, slow, 0.002 * es) << "set e = " << es;
  }
}

TEST(DemHertz, ContactAndWallContactMustShareTheModel) {
  Scene s = hertz_pair(0.1, 0.5, 0.1);
  s.wall_contact.model = ContactModel::Linear;
  try {
    Engine e(s);
    FAIL() << "accepted two contact models";
  } catch (const ConfigError& err) {
    EXPECT_NE(std::string(err.what()).find("dem.wall_contact.model"), std::string::npos) << err.what();
  }
  Scene j =
      scene_from_json(core::Json::parse(R"({"contact": {"model": "hertz_mindlin", "youngs_modulus_Pa": 2e9},
                                                   "wall_contact": {"model": "hertz_mindlin"}})"));
  EXPECT_EQ(j.contact.model, ContactModel::HertzMindlin);
  EXPECT_EQ(j.contact.youngs_modulus_Pa, 2e9);
  EXPECT_THROW(scene_from_json(core::Json::parse(R"({"contact": {"model": "hertz"}})")), ConfigError);
}

// The second law runs the whole direct shear protocol (quick scene, sheared
// to gamma = 0.02): the servo holds sigma_n and nothing escapes.
TEST(DemHertz, QuickDirectShearSceneRunsWithHertzMindlin) {
  test::TempDir tmp;
  core::Json config = to_json(DirectShearOptions{});
  config.merge_patch(core::load_json_file(test::source_dir() + "/data_samples/dem/quick.json"));
  config["threads"] = 1;
  config["shear"]["target_strain"] = 0.02;
  config["preparation"]["taps"] = 1;
  for (const char* law : {"contact", "wall_contact"}) {
    config[law]["model"] = "hertz_mindlin";
    config[law]["youngs_modulus_Pa"] = 5e9;
  }
  // The servo's gain takes kn_N_m as the contact stiffness scale: about the
  // Hertz stiffness of these beads at 30 kPa.
  config["wall_contact"]["kn_N_m"] = 4e5;
  const DirectShearOptions o = direct_shear_from_json(config);
  RunOptions r;
  r.progress = false;
  r.output_path = tmp / "h.h5";
  const DirectShearSummary s = run_direct_shear(o, config, r);
  EXPECT_EQ(s.escaped, 0u);
  EXPECT_LT(s.max_stress_error, 0.05);
  EXPECT_NEAR(s.final_strain, 0.02, 1e-3);
  EXPECT_GT(s.final_stress_ratio, 0.1);
  EXPECT_LT(s.final_stress_ratio, 2.0);
  EXPECT_GT(s.packing_fraction, 0.45);
}

}  // namespace
}  // namespace shearlab::dem
