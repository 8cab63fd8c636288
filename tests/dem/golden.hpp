// Golden regression files (tests/dem/golden/*.json), after LAMMPS's
// unittest/force-styles YAML files: each file holds its input (a scene, the
// steps, the steps at which to record) and the reference results, which a
// run must reproduce bit for bit on one thread. Regenerate deliberately, with
// the reason in the commit, by running the tests with SHEARLAB_GOLDEN_UPDATE=1
// (the files in the source tree are rewritten).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "shearlab/core/fs.hpp"
#include "shearlab/core/json_options.hpp"
#include "test_util.hpp"

namespace shearlab::dem::golden {

inline std::string path(const std::string& name) {
  return test::source_dir() + "/tests/dem/golden/" + name + ".json";
}

inline bool updating() {
  const char* e = std::getenv("SHEARLAB_GOLDEN_UPDATE");
  return e && std::string(e) == "1";
}

/// NaN is stored as null (JSON has no NaN).
inline core::Json number(double v) { return std::isnan(v) ? core::Json() : core::Json(v); }
inline core::Json numbers(const std::vector<double>& v) {
  core::Json a = core::Json::array();
  for (double x : v) a.push_back(number(x));
  return a;
}

/// Compares got with the golden array bit for bit (NaN matches null) and
/// reports the first difference and the largest one.
inline void expect_identical(const core::Json& golden, const std::vector<double>& got,
                             const std::string& what) {
  ASSERT_TRUE(golden.is_array()) << what << ": not in the golden file";
  ASSERT_EQ(golden.size(), got.size()) << what << ": length differs";
  std::size_t first = got.size(), count = 0;
  double worst = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    const bool gold_nan = golden[k].is_null();
    const double g = gold_nan ? NAN : golden[k].get<double>();
    const bool same =
        gold_nan ? std::isnan(got[k]) : (g == got[k] && std::signbit(g) == std::signbit(got[k]));
    if (same) continue;
    if (first == got.size()) first = k;
    ++count;
    worst = std::max(worst, std::abs(g - got[k]));
  }
  if (count)
    ADD_FAILURE() << what << ": " << count << " of " << got.size() << " values differ; first at [" << first
                  << "]: golden " << golden[first].dump() << ", got " << number(got[first]).dump()
                  << "; largest difference " << worst;
}

}  // namespace shearlab::dem::golden
