// Bad input is a clear ConfigError/InputError before any step runs.
#include <gtest/gtest.h>

#include <functional>

#include "shearlab/core/error.hpp"
#include "shearlab/dem/engine.hpp"

namespace shearlab::dem {
namespace {

Scene two_beads() {
  Scene s;
  s.threads = 1;
  s.particles.positions_m = {{0, 0, 0}, {2.5e-3, 0, 0}};
  s.particles.radius_m = {1e-3};
  return s;
}

template <class E>
void expect_error(const std::function<void(Scene&)>& edit, const std::string& needle) {
  Scene s = two_beads();
  edit(s);
  try {
    Engine e(s);
    FAIL() << "no error for " << needle;
  } catch (const E& err) {
    const std::string m = err.what();
    EXPECT_NE(m.find(needle), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
  }
}

TEST(DemInput, NonPositiveStiffnessIsAConfigError) {
  expect_error<ConfigError>([](Scene& s) { s.contact.kn_N_m = 0; }, "dem.contact.kn_N_m = 0");
  expect_error<ConfigError>([](Scene& s) { s.wall_contact.kn_N_m = -5; }, "dem.wall_contact.kn_N_m = -5");
  expect_error<ConfigError>([](Scene& s) { s.links.k_link_N_m = 0; }, "dem.links.k_link_N_m");
}

TEST(DemInput, NonPositiveMassOrRadiusIsAnError) {
  expect_error<ConfigError>([](Scene& s) { s.particles.density_kg_m3 = 0; }, "dem.particles.density_kg_m3");
  expect_error<ConfigError>([](Scene& s) { s.particles.radius_m = {-1e-3}; }, "dem.particles.radius_m.0");
  expect_error<ConfigError>([](Scene& s) { s.particles.radius_m = {1e-3, 0.0}; }, "radii must be positive");
}

TEST(DemInput, OverlappingInitialBeadsBeyondTheToleranceAreAnInputError) {
  expect_error<InputError>(
      [](Scene& s) {
        s.particles.positions_m[1] = {1.5e-3, 0, 0};
      },
      "beads 0 and 1 overlap by 0.0005 m");
  Scene s = two_beads();
  s.particles.positions_m[1] = {2e-3 - 1e-7, 0, 0};  // within the 1 um tolerance
  EXPECT_NO_THROW(Engine{s});
}

TEST(DemInput, BeadInsideAWallOrBehindAPlaneAtTheStartIsAnInputError) {
  auto floor_at = [](double z) {
    Wall w;
    w.point_m = {0, 0, z};
    w.normal = {0, 0, 1};
    return w;
  };
  // bead 0 (centre z = 0, r = 1 mm) sunk 0.5 mm into a floor at z = -0.5 mm
  expect_error<InputError>([&](Scene& s) { s.walls = {floor_at(-0.5e-3)}; },
                           "bead 0 overlaps dem.walls[0] by 0.0005 m");
  // both beads behind the floor: the first one found is named
  expect_error<InputError>([&](Scene& s) { s.walls = {floor_at(0.01)}; }, "overlaps dem.walls[0]");
  Scene s = two_beads();
  s.walls = {floor_at(-1e-3 + 1e-7)};  // touching within the 1 um tolerance
  EXPECT_NO_THROW(Engine{s});
}

TEST(DemInput, BadLinksAreErrors) {
  expect_error<ConfigError>(
      [](Scene& s) {
        s.chains.lists = {{0, 2}};
      },
      "bead 2 (chain 0, position 1) does not exist");
  expect_error<ConfigError>([](Scene& s) { s.chains.lists = {{0, 1}, {1, 0}}; }, "already in chain 0");
  expect_error<InputError>(
      [](Scene& s) {
        s.particles.positions_m[1] = {4e-3, 0, 0};
        s.chains.lists = {{0, 1}};
      },
      "links join only neighbouring beads");
  expect_error<ConfigError>(
      [](Scene& s) {
        s.particles.positions_m.push_back({5e-3, 0, 0});
        s.chains.chain_length = 2;
      },
      "does not divide");
}

TEST(DemInput, UnknownKeysAndBadValuesInJsonAreConfigErrors) {
  core::Json j = to_json(two_beads());
  j["contact"]["mu"] = 0.3;
  try {
    scene_from_json(j);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown configuration key dem.contact.mu"), std::string::npos)
        << e.what();
  }
  j = to_json(two_beads());
  j["walls"] = core::Json::array({core::Json{{"type", "sphere"}}});
  EXPECT_THROW(scene_from_json(j), ConfigError);
  j = to_json(two_beads());
  j["walls"] = core::Json::array({core::Json{{"type", "plane"}, {"group", "lid"}}});
  try {
    scene_from_json(j);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dem.walls.0.group"), std::string::npos) << e.what();
  }
  j = to_json(two_beads());
  j["time"]["dt_safety"] = 0;
  EXPECT_THROW(scene_from_json(j), ConfigError);
}

TEST(DemInput, JsonRoundTripKeepsTheScene) {
  Scene s = two_beads();
  Wall w;
  w.type = WallType::Rect;
  w.point_m = {0, 0, -1e-3};
  w.half_u_m = {0.01, 0, 0};
  w.half_v_m = {0, 0.01, 0};
  w.group = "lid";
  s.walls.push_back(w);
  WallGroup g;
  g.name = "lid";
  g.mode = GroupMode::Servo;
  g.servo_target_force_N = 3;
  s.groups.push_back(g);
  s.chains.lists = {{0, 1}};
  const core::Json j = to_json(s);
  const Scene r = scene_from_json(j);
  EXPECT_EQ(to_json(r).dump(), j.dump());
}

TEST(DemInput, NoBeadsIsAnInputError) {
  Scene s;
  EXPECT_THROW(Engine{s}, InputError);
}

}  // namespace
}  // namespace shearlab::dem
