// Bad input is a clear ConfigError/InputError before any step runs.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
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

TEST(DemInput, ALoadedGroupWithoutAMassIsAConfigError) {
  const auto loaded = [](double mass_kg) {
    return [mass_kg](Scene& s) {
      Wall lid;
      lid.point_m = {0, 0, 2e-3};
      lid.normal = {0, 0, -1};
      lid.group = "lid";
      s.walls.push_back(lid);
      WallGroup g;
      g.name = "lid";
      g.mode = GroupMode::Load;
      g.load_force_N = 1;
      g.mass_kg = mass_kg;
      s.groups.push_back(g);
    };
  };
  expect_error<ConfigError>(loaded(0.0), "dem.groups[0].mass_kg = 0");
  Scene s = two_beads();
  loaded(0.01)(s);
  EXPECT_NO_THROW(Engine{s});
}

TEST(DemInput, NonPositiveMassOrRadiusIsAnError) {
  expect_error<ConfigError>([](Scene& s) { s.particles.density_kg_m3 = 0; }, "dem.particles.density_kg_m3");
  expect_error<ConfigError>([](Scene& s) { s.particles.radius_m = {-1e-3}; }, "dem.particles.radius_m[0]");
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

TEST(DemInput, BeadFileValuesBeyondTheDocumentedBoundsAreRefused) {
  const std::string path = ::testing::TempDir() + "/shearlab_far_beads.txt";
  for (const char* line : {"0 1e308 0 0.001", "0 0 0 0.001 0 9e18 0", "0 0 0 -0.001"}) {
    { std::ofstream(path) << line << "\n"; }
    expect_error<InputError>([&](Scene& s) { s.particles.file = path; }, "bead file '" + path + "', bead 0");
  }
  std::remove(path.c_str());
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
    EXPECT_NE(std::string(e.what()).find("dem.walls[0].group"), std::string::npos) << e.what();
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

std::string scene_error(const core::Json& j) {
  try {
    scene_from_json(j);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(DemInput, EveryViolationIsReportedNotJustTheFirst) {
  expect_error<ConfigError>(
      [](Scene& s) {
        s.contact.kn_N_m = 0;
        s.links.k_link_N_m = -1;
        s.time.dt_safety = 0;
      },
      "3 invalid values in dem: (1) dem.contact.kn_N_m = 0 is out of range: must be in (0, 1e+12]; the "
      "normal "
      "stiffness must be positive; (2) dem.links.k_link_N_m = -1");
  core::Json j = to_json(two_beads());
  j["contact"]["mu_s"] = -1;
  j["contact"]["mu"] = 0.3;
  j["time"]["steps"] = 2.5;
  const std::string m = scene_error(j);
  EXPECT_EQ(m.rfind("3 invalid values in dem: ", 0), 0u) << m;
  EXPECT_NE(m.find("dem.contact.mu_s = -1 is out of range"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown configuration key dem.contact.mu;"), std::string::npos) << m;
  EXPECT_NE(m.find("dem.time.steps = 2.5 has the wrong type"), std::string::npos) << m;
}

TEST(DemInput, VectorsMustHaveExactlyThreeEntries) {
  core::Json j = to_json(two_beads());
  j["domain"]["min_m"] = core::Json(std::vector<double>(149, 0.0));
  const std::string m = scene_error(j);
  EXPECT_NE(m.find("dem.domain.min_m = [0.0,0.0,"), std::string::npos) << m;
  EXPECT_NE(m.find("(149 entries) has the wrong type: expected a list of 3 numbers"), std::string::npos) << m;
  j = to_json(two_beads());
  j["gravity_m_s2"] = {0, -9.81};
  EXPECT_NE(
      scene_error(j).find("dem.gravity_m_s2 = [0,-9.81] has the wrong type: expected a list of 3 numbers"),
      std::string::npos);
  j = to_json(two_beads());
  j["particles"]["positions_m"][1] = {0, 0, 0, 1};
  EXPECT_NE(scene_error(j).find("dem.particles.positions_m = "), std::string::npos);
}

// A bead at 1e308 m or 9e18 m/s is a unit slip: it would run on as NaN.
TEST(DemInput, BeadsBeyondTheDocumentedBoundsAreRefused) {
  expect_error<ConfigError>(
      [](Scene& s) {
        s.particles.positions_m[1] = {0, 1e308, 0};
      },
      "dem.particles.positions_m[1][1] = 1e+308 is out of range: must be in [-1000, 1000]; "
      "positions must lie within 1 km of the origin");
  expect_error<ConfigError>(
      [](Scene& s) {
        s.particles.velocities_m_s = {{0, 0, 0}, {9e18, 0, 0}};
      },
      "dem.particles.velocities_m_s[1][0] = 9e+18 is out of range: must be in [-1000, 1000]");
  expect_error<ConfigError>(
      [](Scene& s) {
        s.particles.initial_velocity_m_s = {0, 0, 2e3};
      },
      "dem.particles.initial_velocity_m_s[2] = 2000 is out of range");
  core::Json j = to_json(two_beads());
  j["particles"]["positions_m"][0][1] = 1e308;
  EXPECT_NE(scene_error(j).find("dem.particles.positions_m[0][1] = 1e+308 is out of range"),
            std::string::npos);
  Scene s = two_beads();
  s.particles.positions_m[1] = {999.0, 0, 0};  // within the bound
  EXPECT_NO_THROW(s.validate());
}

TEST(DemInput, WallAndGroupEntriesAreNamedByTheirIndex) {
  core::Json j = to_json(two_beads());
  j["walls"] = core::Json::array({core::Json{{"type", "plane"}}, core::Json{{"type", "plane"}},
                                  core::Json{{"type", "plane"}, {"normal", {0, 0, 0}}}});
  EXPECT_EQ(scene_error(j), "dem.walls[2].normal = [0.0,0.0,0.0] is invalid: must be a non-zero vector");
  j["walls"][2] = core::Json{{"type", "plane"}, {"colour", "red"}};
  EXPECT_EQ(
      scene_error(j),
      "unknown configuration key dem.walls[2].colour; allowed keys here: group, half_u_m, half_v_m, normal, "
      "point_m, type");
  j = to_json(two_beads());
  j["groups"] = core::Json::array({core::Json{{"name", "lid"}, {"servo_max_speed_m_s", 0}}});
  EXPECT_EQ(scene_error(j), "dem.groups[0].servo_max_speed_m_s = 0 is out of range: must be in (0, 1e+06]");
}

TEST(DemInput, NoBeadsIsAnInputError) {
  Scene s;
  EXPECT_THROW(Engine{s}, InputError);
}

}  // namespace
}  // namespace shearlab::dem
