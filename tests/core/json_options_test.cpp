#include <gtest/gtest.h>

#include "shearlab/core/json_options.hpp"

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
