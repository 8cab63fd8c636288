#include "shearlab/core/json_options.hpp"

#include <gtest/gtest.h>

#include <array>

using shearlab::ConfigError;
using shearlab::core::Json;
using shearlab::core::JsonReader;

TEST(JsonReader, ReadsKnownKeysAndKeepsDefaults) {
  Json j = Json::parse(R"({"a": 3, "b": "x"})");
  JsonReader r(j, "m");
  int a = 1;
  std::string b;
  double c = 2.5;
  r.get("a", a);
  r.get("b", b);
  r.get("c", c);
  r.finish();
  EXPECT_EQ(a, 3);
  EXPECT_EQ(b, "x");
  EXPECT_EQ(c, 2.5);
}

TEST(JsonReader, UnknownKeyIsAnErrorNamingIt) {
  Json j = Json::parse(R"({"overlpa": 0.5})");
  JsonReader r(j, "piv");
  double overlap = 0.5;
  r.get("overlap", overlap);
  try {
    r.finish();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("piv.overlpa"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
  }
}

TEST(JsonReader, WrongTypeNamesKeyAndExpectedType) {
  Json j = Json::parse(R"({"passes": "three"})");
  JsonReader r(j, "piv");
  int passes = 3;
  try {
    r.get("passes", passes);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("piv.passes"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("integer"), std::string::npos);
  }
}

TEST(CheckRange, MessageShowsValueAndInterval) {
  try {
    shearlab::core::check_range("piv.overlap", 1.2, 0.0, 1.0, true, false);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "piv.overlap = 1.2 is out of range: must be in [0, 1)");
  }
  EXPECT_NO_THROW(shearlab::core::check_range("x", 0.0, 0.0, 1.0, true, false));
}

TEST(ApplyOverride, SetsExistingPathAndRejectsUnknown) {
  Json j = Json::parse(R"({"a": {"b": 1}})");
  shearlab::core::apply_override(j, "a.b=2.5");
  EXPECT_DOUBLE_EQ(j["a"]["b"].get<double>(), 2.5);
  EXPECT_THROW(shearlab::core::apply_override(j, "a.c=1"), ConfigError);
  EXPECT_THROW(shearlab::core::apply_override(j, "nonsense"), ConfigError);
}

/// The message of the ConfigError f() throws, or "accepted".
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

/// The message of apply_override(j, assignment, root), or "accepted".
std::string override_error(Json& j, const std::string& assignment, const std::string& root) {
  return error_of([&] { shearlab::core::apply_override(j, assignment, root); });
}

// --set keys are spelled as messages print them (with the module prefix);
// the prefix may be left out, as in 'shearlab config --defaults <module>'.
TEST(ApplyOverride, TakesTheKeyAsMessagesPrintItAndWithoutTheModulePrefix) {
  Json j = Json::parse(R"({"validation": {"median_threshold": 2.0}, "overlap": 0.5})");
  shearlab::core::apply_override(j, "piv.validation.median_threshold=3", "piv");
  EXPECT_EQ(j["validation"]["median_threshold"], 3);
  shearlab::core::apply_override(j, "validation.median_threshold=4", "piv");
  EXPECT_EQ(j["validation"]["median_threshold"], 4);
  shearlab::core::apply_override(j, "piv.overlap=0.75", "piv");
  EXPECT_EQ(j["overlap"], 0.75);
  EXPECT_EQ(j.size(), 2u);  // nothing added under "piv"
}

TEST(ApplyOverride, UnknownKeyIsOneLineListingTheKeysThatExist) {
  Json j = Json::parse(R"({"validation": {"median_test": true, "median_threshold": 2.0}})");
  EXPECT_EQ(override_error(j, "piv.validation.nope=1", "piv"),
            "--set piv.validation.nope=1: piv.validation.nope is not a configuration key; the keys of "
            "piv.validation are median_test, median_threshold (every key: 'shearlab config --defaults piv')");
  EXPECT_EQ(override_error(j, "nope=1", "piv"),
            "--set nope=1: piv.nope is not a configuration key; the keys of piv are validation (every key: "
            "'shearlab config --defaults piv')");
  EXPECT_EQ(override_error(j, "validation.median_test.x=1", "piv"),
            "--set validation.median_test.x=1: piv.validation.median_test is a single value, not a group of "
            "keys: write --set piv.validation.median_test=...");
}

TEST(ApplyOverride, AnotherModulesPrefixNamesThisCommandsSpelling) {
  Json j = Json::parse(R"({"time": {"steps": 10}})");
  EXPECT_EQ(override_error(j, "dem.time.steps=20", "direct_shear"),
            "--set dem.time.steps=20: this command reads direct_shear keys, not dem keys: write --set "
            "direct_shear.time.steps=...");
}

TEST(ApplyOverride, ListGivenAsCommaTextShowsTheFormAnExampleAndTheFix) {
  Json j = Json::parse(R"({"windows_px": [64, 32, 16]})");
  EXPECT_EQ(override_error(j, "windows_px=32,16", "piv"),
            "piv.windows_px = \"32,16\" has the wrong type: expected a list of integers such as [64,32,16] "
            "(write --set piv.windows_px=[32,16])");
  shearlab::core::apply_override(j, "piv.windows_px=[32,16]", "piv");
  EXPECT_EQ(j["windows_px"], Json::parse("[32,16]"));
}

TEST(ApplyOverride, GroupsBooleansAndNumbersRefuseOtherTypes) {
  Json j = Json::parse(R"({"validation": {"median_test": true}, "deform": true, "overlap": 0.5})");
  EXPECT_EQ(
      override_error(j, "validation=3", "piv"),
      "piv.validation = 3 has the wrong type: expected a group of keys (median_test) (write one key at a "
      "time, e.g. --set piv.validation.median_test=true)");
  EXPECT_EQ(override_error(j, "deform=yes", "piv"),
            "piv.deform = \"yes\" has the wrong type: expected true or false");
  EXPECT_EQ(override_error(j, "deform=1", "piv"),
            "piv.deform = 1 has the wrong type: expected true or false");
  EXPECT_EQ(override_error(j, "overlap=[0.5]", "piv"),
            "piv.overlap = [0.5] has the wrong type: expected a number such as 0.5");
}

// Some keys take a number or a word ("centre"): strings are the reader's to check.
TEST(ApplyOverride, StringsAreLeftToTheModulesReader) {
  Json j = Json::parse(R"({"field": {"x0_px": "centre", "u0_px": 0.0}})");
  shearlab::core::apply_override(j, "synth.field.x0_px=12", "synth");
  EXPECT_EQ(j["field"]["x0_px"], 12);
  shearlab::core::apply_override(j, "synth.field.x0_px=centre", "synth");
  EXPECT_EQ(j["field"]["x0_px"], "centre");
  shearlab::core::apply_override(j, "synth.field.u0_px=abc", "synth");
  EXPECT_EQ(j["field"]["u0_px"], "abc");
}

TEST(ApplyOverride, IndexesListsAsMessagesPrintThem) {
  Json j = Json::parse(R"({"walls": [{"normal": [0, 0, 1]}]})");
  shearlab::core::apply_override(j, "dem.walls.0.normal=[1,0,0]", "dem");
  EXPECT_EQ(j["walls"][0]["normal"], Json::parse("[1,0,0]"));
  shearlab::core::apply_override(j, "dem.walls[0].normal=[0,1,0]", "dem");
  EXPECT_EQ(j["walls"][0]["normal"], Json::parse("[0,1,0]"));
  EXPECT_EQ(override_error(j, "dem.walls.1.normal=[1,0,0]", "dem"),
            "--set dem.walls.1.normal=[1,0,0]: dem.walls is a list of 1 entries, index it 0 to 0");
}

TEST(ApplyOverride, MissingEqualsSignShowsTheForm) {
  Json j = Json::parse(R"({"a": 1})");
  EXPECT_EQ(override_error(j, "piv.overlap", "piv"),
            "--set 'piv.overlap' must have the form key=value, e.g. --set piv.key.path=3");
}

TEST(OverrideKey, GivesTheModulePrefixedSpellingForBothForms) {
  EXPECT_EQ(shearlab::core::override_key("sample.beads_per_chain=4", "direct_shear"),
            "direct_shear.sample.beads_per_chain");
  EXPECT_EQ(shearlab::core::override_key("direct_shear.sample.beads_per_chain=4", "direct_shear"),
            "direct_shear.sample.beads_per_chain");
}

TEST(JsonReader, WrongTypeShowsTheFormWithTheDefaultAsExampleAndTheFix) {
  Json j = Json::parse(R"({"windows_px": "32,16", "overlap": "half", "passes": "3"})");
  JsonReader r(j, "piv");
  std::vector<int> windows{64, 32, 16};
  double overlap = 0.5;
  int passes = 2;
  EXPECT_EQ(error_of([&] { r.get("windows_px", windows); }),
            "piv.windows_px = \"32,16\" has the wrong type: expected a list of integers such as [64,32,16] "
            "(write [32,16])");
  EXPECT_EQ(error_of([&] { r.get("overlap", overlap); }),
            "piv.overlap = \"half\" has the wrong type: expected a number such as 0.5");
  EXPECT_EQ(error_of([&] { r.get("passes", passes); }),
            "piv.passes = \"3\" has the wrong type: expected an integer such as 2 (write 3)");
}

TEST(JsonReader, EmptyDefaultsFallBackToTheElementType) {
  Json j = Json::parse(R"({"range": "100:400", "point_m": 0, "name": 1})");
  JsonReader r(j, "m");
  std::vector<double> range;
  std::array<double, 3> point{};
  std::string name;
  EXPECT_EQ(error_of([&] { r.get("range", range); }),
            "m.range = \"100:400\" has the wrong type: expected a list of numbers");
  EXPECT_EQ(error_of([&] { r.get("point_m", point); }),
            "m.point_m = 0 has the wrong type: expected a list of 3 numbers such as [0.0,0.0,0.0]");
  EXPECT_EQ(error_of([&] { r.get("name", name); }), "m.name = 1 has the wrong type: expected a string");
}

// nlohmann would turn 2.5 into 2 and true into 1 without a word.
TEST(JsonReader, FractionForAnIntegerAndTrueForANumberAreWrongTypes) {
  Json j = Json::parse(R"({"passes": 2.5, "steps": 1e5, "overlap": true, "seed": -1})");
  JsonReader r(j, "m");
  int passes = 1;
  long long steps = 1;
  double overlap = 0.5;
  unsigned seed = 1;
  EXPECT_THROW(r.get("passes", passes), ConfigError);
  r.get("steps", steps);
  EXPECT_EQ(steps, 100000);
  EXPECT_THROW(r.get("overlap", overlap), ConfigError);
  EXPECT_THROW(r.get("seed", seed), ConfigError);
}

enum class Interp { Bilinear, Bicubic };

TEST(JsonReader, EnumGivenANumberListsTheNames) {
  const std::vector<std::pair<Interp, const char*>> names{{Interp::Bilinear, "bilinear"},
                                                          {Interp::Bicubic, "bicubic"}};
  Json j = Json::parse(R"({"interpolation": 3})");
  JsonReader r(j, "piv");
  Interp v = Interp::Bilinear;
  EXPECT_EQ(error_of([&] {
              r.get_enum("interpolation", v, [&](const std::string& t, const std::string& w) {
                return shearlab::core::parse_enum(t, w, names);
              });
            }),
            "piv.interpolation = \"3\" is not known: use one of bilinear, bicubic");
}
