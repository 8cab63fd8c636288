// core::Fields: one table per options struct gives its JSON form, its reader
// and its validation; every violation is reported, in one ConfigError.
#include "shearlab/core/fields.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <limits>

#include "test_util.hpp"

using namespace shearlab;
using core::Fields;
using core::Json;

namespace {

enum class Mode { Fast, Exact };
const std::vector<std::pair<Mode, const char*>> kModes = {{Mode::Fast, "fast"}, {Mode::Exact, "exact"}};

struct Inner {
  double gain = 0.5;
  bool on = true;
};

struct Item {
  std::string name = "a";
  std::array<double, 3> normal{0, 0, 1};
};

struct Toy {
  std::vector<int> windows{64, 32};
  double overlap = 0.5;
  double smoothing = 0.0;  // 0 = off, else [0.3, 10]
  int threads = 0;
  std::int64_t steps = 10;
  Mode mode = Mode::Fast;
  std::array<double, 3> corner{0, 0, 0};
  double nested_value = 1.0;  // key "deep.value"
  Inner inner;
  std::vector<Item> items;
};

const Fields<Inner>& inner_fields() {
  static const Fields<Inner> t = [] {
    Fields<Inner> f;
    f.add("gain", &Inner::gain, "", "Gain").range(core::open_closed(0, 1));
    f.add("on", &Inner::on, "", "Switch");
    return f;
  }();
  return t;
}

const Fields<Item>& item_fields() {
  static const Fields<Item> t = [] {
    Fields<Item> f;
    f.add("name", &Item::name, "", "Name").not_empty();
    f.add("normal", &Item::normal, "", "Direction").range(core::closed(-1, 1));
    return f;
  }();
  return t;
}

const Fields<Toy>& toy_fields() {
  static const Fields<Toy> t = [] {
    Fields<Toy> f;
    f.add("windows", &Toy::windows, "px", "Window sizes").range(core::closed(8, 512)).min_size(1);
    f.add("overlap", &Toy::overlap, "", "Overlap").range(core::closed_open(0, 1));
    f.add("smoothing", &Toy::smoothing, "", "Smoothing, 0 = off").range(core::closed(0.3, 10).or_off(0));
    f.add("threads", &Toy::threads, "", "Threads").range(core::closed(0, 1024));
    f.add("steps", &Toy::steps, "", "Steps").range(core::at_least(0));
    f.add_enum("mode", &Toy::mode, kModes, "Mode");
    f.add("corner", &Toy::corner, "m", "Corner").range(core::closed(-1e3, 1e3));
    f.add("deep.value", &Toy::nested_value, "", "A key two levels down").range(core::any_finite());
    f.group("inner", &Toy::inner, inner_fields());
    f.list("items", &Toy::items, item_fields(), "Items");
    f.cross_check([](const Toy& o, const std::string& path, core::Violations& v) {
      v.check(o.windows.empty() || o.windows.front() >= o.windows.back(), path + ".windows",
              core::to_message(Json(o.windows)), "non-increasing");
    });
    return f;
  }();
  return t;
}

std::string load_error(const Json& j) {
  try {
    toy_fields().load(j, "toy");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

std::string check_error(const Toy& t) {
  try {
    toy_fields().validate(t, "toy");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace

TEST(FieldTable, DefaultsRoundTripThroughJson) {
  const Json j = toy_fields().to_json(Toy{});
  EXPECT_EQ(j.dump(),
            R"({"windows":[64,32],"overlap":0.5,"smoothing":0.0,"threads":0,"steps":10,"mode":"fast",)"
            R"("corner":[0.0,0.0,0.0],"deep":{"value":1.0},"inner":{"gain":0.5,"on":true},"items":[]})");
  Toy t;
  t.mode = Mode::Exact;
  t.inner.gain = 0.25;
  t.items = {Item{"x", {1, 0, 0}}, Item{"y", {0, 1, 0}}};
  t.nested_value = -3;
  const Toy back = toy_fields().load(toy_fields().to_json(t), "toy");
  EXPECT_EQ(toy_fields().to_json(back), toy_fields().to_json(t));
  EXPECT_EQ(back.items.at(1).name, "y");
  EXPECT_EQ(back.mode, Mode::Exact);
}

TEST(FieldTable, EveryViolationIsCollectedInOneErrorOnOneLine) {
  const std::string m = load_error(
      {{"overlap", 1.5}, {"threads", -1}, {"inner", {{"gain", 0}}}, {"windows", {16, 32}}, {"nope", 1}});
  EXPECT_EQ(m.rfind("5 invalid values in toy: (1) ", 0), 0u) << m;
  for (const char* part :
       {"toy.overlap = 1.5 is out of range: must be in [0, 1)",
        "toy.threads = -1 is out of range: must be in [0, 1024]",
        "toy.inner.gain = 0 is out of range: must be in (0, 1]",
        "toy.windows = [16,32] is invalid: must be non-increasing",
        "unknown configuration key toy.nope; allowed keys here: corner, deep, inner, items, "
        "mode, overlap, smoothing, steps, threads, windows"})
    EXPECT_NE(m.find(part), std::string::npos) << part << "\n" << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
  // One violation is its message alone.
  EXPECT_EQ(load_error({{"overlap", 1.5}}), "toy.overlap = 1.5 is out of range: must be in [0, 1)");
}

TEST(FieldTable, UnknownKeysAreNamedAtEveryLevelWithTheAllowedOnes) {
  EXPECT_EQ(load_error({{"inner", {{"gian", 1}}}}),
            "unknown configuration key toy.inner.gian; allowed keys here: gain, on");
  EXPECT_EQ(load_error({{"deep", {{"valu", 1}}}}),
            "unknown configuration key toy.deep.valu; allowed keys here: value");
  EXPECT_EQ(load_error({{"items", {{{"name", "a"}, {"colour", 1}}}}}),
            "unknown configuration key toy.items[0].colour; allowed keys here: name, normal");
  EXPECT_EQ(load_error({{"inner", 3}}), "toy.inner must be a JSON object, got 3");
}

TEST(FieldTable, NumbersMustBeFiniteAndInRangeAndOffIsAllowed) {
  Toy t;
  t.overlap = std::nan("");
  EXPECT_EQ(check_error(t), "toy.overlap = nan is out of range: must be in [0, 1)");
  t = Toy{};
  t.nested_value = std::numeric_limits<double>::infinity();
  EXPECT_EQ(check_error(t), "toy.deep.value = inf is invalid: must be a finite number");
  t = Toy{};
  t.smoothing = 0.1;
  EXPECT_EQ(check_error(t),
            "toy.smoothing = 0.1 is out of range: must be in [0.3, 10]; or 0 to switch it off");
  t.smoothing = 0;
  EXPECT_EQ(check_error(t), "accepted");
  t.steps = -2;
  EXPECT_EQ(check_error(t), "toy.steps = -2 is invalid: must be >= 0");
}

// nlohmann would truncate 32.5 to 32, take true as 1 and wrap 1e10 into an int.
TEST(FieldTable, IntegersMustBeWholeAndFitTheirType) {
  EXPECT_EQ(load_error({{"windows", {32.5}}}),
            "toy.windows = [32.5] has the wrong type: expected a list of integers such as [64,32]");
  EXPECT_EQ(load_error({{"threads", true}}),
            "toy.threads = true has the wrong type: expected an integer such as 0");
  EXPECT_EQ(load_error({{"threads", 3.7}}),
            "toy.threads = 3.7 has the wrong type: expected an integer such as 0");
  EXPECT_EQ(load_error({{"threads", 1e10}}),
            "toy.threads = 10000000000.0 is out of range: must be in [0, 1024]");
  EXPECT_EQ(load_error({{"overlap", true}}),
            "toy.overlap = true has the wrong type: expected a number such as 0.5");
  EXPECT_EQ(load_error({{"threads", 1e2}}), "accepted");  // a whole number written as a float
}

TEST(FieldTable, FixedSizeListsMustHaveTheirLength) {
  Json corner = Json::array();
  for (int k = 0; k < 149; ++k) corner.push_back(0.5);
  const std::string m = load_error({{"corner", corner}});
  EXPECT_NE(m.find("toy.corner = [0.5,0.5,"), std::string::npos) << m;
  EXPECT_NE(m.find("(149 entries) has the wrong type: expected a list of 3 numbers"), std::string::npos) << m;
  EXPECT_LT(m.size(), 200u) << "a long list is shortened: " << m;
  EXPECT_NE(load_error({{"corner", {1, 2}}}).find("expected a list of 3 numbers"), std::string::npos);
  EXPECT_EQ(load_error({{"windows", Json::array()}}),
            "toy.windows = [] is invalid: must have at least 1 entry");
}

TEST(FieldTable, ListEntriesAreNamedByIndexAndEachNumberIsChecked) {
  Toy t;
  t.items = {Item{}, Item{}, Item{"", {0, 2, 0}}};
  EXPECT_EQ(check_error(t),
            "2 invalid values in toy: (1) toy.items[2].name = \"\" is invalid: must not be empty; (2) "
            "toy.items[2].normal[1] = 2 is out of range: must be in [-1, 1]");
  t = Toy{};
  t.windows = {4, 4, 4, 4, 4, 4};
  const std::string m = check_error(t);
  EXPECT_NE(m.find("toy.windows[2] = 4"), std::string::npos) << m;
  EXPECT_NE(m.find("toy.windows: 3 more entries are invalid as well"), std::string::npos) << m;
}

TEST(FieldTable, DescribeGivesKeyDefaultUnitAllowedValuesAndDocOfEveryKey) {
  const auto rows = toy_fields().describe("toy");
  std::vector<std::string> keys;
  for (const auto& r : rows) keys.push_back(r.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"toy.windows", "toy.overlap", "toy.smoothing", "toy.threads",
                                            "toy.steps", "toy.mode", "toy.corner", "toy.deep.value",
                                            "toy.inner.gain", "toy.inner.on", "toy.items",
                                            "toy.items[i].name", "toy.items[i].normal"}));
  EXPECT_EQ(rows[0].value, "[64,32]");
  EXPECT_EQ(rows[0].unit, "px");
  EXPECT_EQ(rows[0].allowed, "list of integers, each in [8, 512]; at least 1 entry");
  EXPECT_EQ(rows[2].allowed, "number in [0.3, 10] or 0");
  EXPECT_EQ(rows[5].allowed, "one of fast or exact");
  EXPECT_EQ(rows[1].doc, "Overlap");
}

TEST(FieldTable, ChecksOneKeyUnderTheNameOfTheFlagThatSetsIt) {
  Toy t;
  t.overlap = -0.5;
  core::Violations v;
  toy_fields().check_key(t, "overlap", "--overlap", v);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v.messages()[0], "--overlap = -0.5 is out of range: must be in [0, 1)");
}

TEST(JsonFile, NumberBeyondADoubleIsAConfigErrorNamingFileLineAndKey) {
  test::TempDir tmp;
  const std::string path = tmp / "big.json";
  std::ofstream(path) << "{\n  \"time\": {\"steps\": 10,\n    \"dt_s\": 1e999}\n}\n";
  try {
    core::load_json_file(path);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "number out of range in '" + path +
                  "' at line 3, column 13 (key time.dt_s): 1e999 is beyond the largest "
                  "number a double holds (about 1.8e308): write a smaller number");
  }
  std::ofstream(path) << "{\"walls\": [{\"normal\": [0, -1e400, 0]}]}";
  try {
    core::load_json_file(path);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("(key walls[0].normal[1]): -1e400 is beyond"), std::string::npos)
        << e.what();
  }
}

TEST(ApplyOverride, NumberBeyondADoubleIsAConfigError) {
  Json j = Json::parse(R"({"overlap": 0.5})");
  try {
    core::apply_override(j, "overlap=1e999", "piv");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(
        e.what(),
        "--set overlap=1e999: 1e999 is beyond the largest number a double holds (about 1.8e308): write a "
        "smaller number");
  }
}
