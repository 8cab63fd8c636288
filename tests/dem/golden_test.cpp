// Replays the engine goldens (tests/dem/golden/*.json, see golden.hpp): two
// beads head-on, oblique with friction, rolling on a fixed bead; a bead on a
// wall; a chain triple bent past theta_max; 1,000 beads settling in a box.
// The quick direct shear scene's series is checked in direct_shear_test.cpp.
#include "golden.hpp"

#include <algorithm>
#include <cstdlib>

#include "shearlab/dem/engine.hpp"

namespace shearlab::dem {
namespace {

std::vector<double> flat(const Engine& e, Vec3 (Engine::*get)(std::size_t) const) {
  std::vector<double> out;
  out.reserve(3 * e.size());
  for (std::size_t i = 0; i < e.size(); ++i)
    for (double c : (e.*get)(i)) out.push_back(c);
  return out;
}

/// Everything recorded at one step, as named arrays of numbers.
std::vector<std::pair<std::string, std::vector<double>>> record(const Engine& e, bool per_bead) {
  std::vector<std::pair<std::string, std::vector<double>>> r;
  r.push_back({"time_s", {e.time_s()}});
  const Energies en = e.energies();
  r.push_back({"energies_J",
               {en.kinetic_translational_J, en.kinetic_rotational_J, en.potential_gravity_J, en.elastic_J}});
  std::vector<double> groups;
  for (std::size_t g = 0; g < e.group_count(); ++g) {
    const GroupState s = e.group_state(int(g));
    groups.insert(groups.end(), s.force_N.begin(), s.force_N.end());
    groups.insert(groups.end(), s.displacement_m.begin(), s.displacement_m.end());
  }
  r.push_back({"groups_force_N_displacement_m", groups});
  r.push_back({"frictional_contacts", {double(e.frictional_contact_count())}});
  std::vector<double> links;
  for (const auto& l : e.links())
    links.insert(links.end(), {double(l.a), double(l.b), l.distance_m, l.force_N});
  r.push_back({"links_a_b_distance_m_force_N", links});
  if (!per_bead) return r;
  r.push_back({"position_m", flat(e, &Engine::position)});
  r.push_back({"velocity_m_s", flat(e, &Engine::velocity)});
  r.push_back({"angular_velocity_rad_s", flat(e, &Engine::angular_velocity)});
  r.push_back({"force_N", flat(e, &Engine::force)});
  r.push_back({"torque_Nm", flat(e, &Engine::torque)});
  if (e.size() <= 16) {
    std::vector<double> c;
    for (const auto& k : e.contacts()) {
      c.insert(c.end(), {double(k.a), double(k.b), double(int(k.kind)), k.overlap_m});
      c.insert(c.end(), k.normal_force_N.begin(), k.normal_force_N.end());
      c.insert(c.end(), k.tangential_force_N.begin(), k.tangential_force_N.end());
      c.insert(c.end(), k.branch_m.begin(), k.branch_m.end());
    }
    r.push_back({"contacts_a_b_kind_overlap_fn_ft_branch", c});
  }
  return r;
}

/// Replays one golden file, or rewrites it with SHEARLAB_GOLDEN_UPDATE=1.
void replay(const std::string& name) {
  const std::string file = golden::path(name);
  core::Json g = core::load_json_file(file);
  Scene scene = scene_from_json(g["scene"]);
  scene.threads = g.contains("threads") ? g["threads"].get<int>() : 1;
  Engine e(scene);
  const auto at = g["record_at_steps"].get<std::vector<std::int64_t>>();
  const auto state_at = g["state_at_steps"].get<std::vector<std::int64_t>>();
  ASSERT_EQ(at.back(), g["steps"].get<std::int64_t>());
  core::Json records = core::Json::array();
  for (std::size_t k = 0; k < at.size(); ++k) {
    e.step(at[k] - e.step_count());
    const bool per_bead = std::find(state_at.begin(), state_at.end(), at[k]) != state_at.end();
    core::Json rec = {{"step", at[k]}};
    const auto got = record(e, per_bead);
    if (golden::updating()) {
      for (const auto& [field, values] : got) rec[field] = golden::numbers(values);
      records.push_back(rec);
      continue;
    }
    ASSERT_GT(g["records"].size(), k)
        << file << " has no record for step " << at[k] << ": regenerate with SHEARLAB_GOLDEN_UPDATE=1";
    const core::Json& want = g["records"][k];
    ASSERT_EQ(want["step"].get<std::int64_t>(), at[k]);
    for (const auto& [field, values] : got)
      golden::expect_identical(want[field], values, name + " step " + std::to_string(at[k]) + " " + field);
  }
  if (golden::updating()) {
    g["records"] = records;
    core::write_text_atomic(file, g.dump(1) + "\n");
  }
}

class EngineGolden : public ::testing::TestWithParam<std::string> {};

// At the file's thread count ("threads", default 1): the force sums are
// gathered in a fixed thread order, so a run is bit for bit at a given count.
TEST_P(EngineGolden, ReproducesTheRecordedStatesBitForBitAtItsThreadCount) { replay(GetParam()); }

// The pair law runs in SIMD lanes as wide as the CPU has (pair_batch.hpp);
// capped at 2 lanes (SSE2) and 4 (AVX2) it must give the same bits.
TEST(EngineGoldenSimd, EveryPairKernelWidthReproducesTheGoldens) {
  if (golden::updating()) GTEST_SKIP() << "goldens are written by the full-width replay";
  for (const char* cap : {"base", "avx2"}) {
    SCOPED_TRACE(std::string("SHEARLAB_DEM_SIMD=") + cap);
    ::setenv("SHEARLAB_DEM_SIMD", cap, 1);
    for (const char* name : {"two_beads_oblique_friction", "bead_tripod_rolling", "settle_1000"})
      replay(name);
    ::unsetenv("SHEARLAB_DEM_SIMD");
  }
}

INSTANTIATE_TEST_SUITE_P(Dem, EngineGolden,
                         ::testing::Values("two_beads_head_on", "two_beads_oblique_friction",
                                           "bead_tripod_rolling", "bead_wall", "chain_triple_bent",
                                           "settle_1000", "settle_1000_two_threads"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace shearlab::dem
