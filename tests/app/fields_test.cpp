// The field tables behind `config --defaults`, `config --keys` and --set:
// every key the defaults print can be set and is read back by its module,
// so --set no longer depends on a hand-written list of keys.
#include "shearlab/core/fields.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>

#include "shearlab/compare/curves.hpp"
#include "shearlab/dem/calibrate.hpp"
#include "shearlab/dem/direct_shear.hpp"
#include "shearlab/dem/repose.hpp"
#include "shearlab/dem/scene.hpp"
#include "shearlab/dem/wall_view.hpp"
#include "shearlab/piv/options.hpp"
#include "shearlab/strain/options.hpp"
#include "shearlab/synth/synth.hpp"
#include "test_util.hpp"

using namespace shearlab;
using core::Json;

namespace {

/// Leaf paths of j, dotted; entries of a list of objects by index, other
/// lists (and empty ones) as one leaf: what --set can reach.
void leaves(const Json& j, const std::string& prefix, std::vector<std::string>& out) {
  if (j.is_object() && !j.empty()) {
    for (auto it = j.begin(); it != j.end(); ++it) leaves(*it, core::detail::dotted(prefix, it.key()), out);
  } else if (j.is_array() && !j.empty() && j.front().is_object()) {
    for (std::size_t k = 0; k < j.size(); ++k) leaves(j[k], prefix + "." + std::to_string(k), out);
  } else {
    out.push_back(prefix);
  }
}

Json::json_pointer pointer(std::string key) {
  std::replace(key.begin(), key.end(), '.', '/');
  return Json::json_pointer("/" + key);
}

/// The rule of a key of a table (the key of a list entry: "walls.0.normal"
/// looks up "normal" in the entry's table through the prefix "walls").
template <class S>
const core::ValueRule* rule_of(const core::Fields<S>& table, const std::string& key) {
  for (const auto& f : table.items())
    if (f.key == key) return f.rule.get();
  return nullptr;
}

/// A valid value other than d, if the range has one.
std::vector<double> other_numbers(double d, bool whole, const core::ValueRule* rule) {
  std::vector<double> out;
  for (double c : {d + 1, d * 2, d / 2, d - 1, 0.5, 1.0, 0.0, 8.0, 16.0, rule ? rule->range.lo : 0.0,
                   rule ? rule->range.hi : 0.0}) {
    if (c == d || !std::isfinite(c) || (whole && std::trunc(c) != c)) continue;
    if (rule && !rule->range.allows(c)) continue;
    if (rule && !rule->one_of.empty() &&
        std::find(rule->one_of.begin(), rule->one_of.end(), static_cast<long long>(c)) == rule->one_of.end())
      continue;
    out.push_back(c);
  }
  return out;
}

Json number_like(double c, const Json& d) {
  return d.is_number_integer() ? Json(static_cast<std::int64_t>(c)) : Json(c);
}

/// The default, and a changed valid value where the rule says which.
std::vector<Json> probes(const Json& d, const core::ValueRule* rule, const std::string& allowed) {
  std::vector<Json> p{d};
  if (d.is_boolean()) p.push_back(!d.get<bool>());
  if (d.is_number()) {
    const auto c = other_numbers(d.get<double>(), d.is_number_integer(), rule);
    if (!c.empty()) p.push_back(number_like(c.front(), d));
  }
  if (d.is_string() && allowed.rfind("one of ", 0) == 0) {
    // An enum: another of its names.
    std::string names = allowed.substr(7);
    for (auto pos = names.find(" or "); pos != std::string::npos; pos = names.find(" or "))
      names.replace(pos, 4, ", ");
    std::size_t start = 0;
    while (start < names.size()) {
      const auto end = std::min(names.find(", ", start), names.size());
      const std::string name = names.substr(start, end - start);
      if (name != d.get<std::string>()) {
        p.push_back(name);
        break;
      }
      start = end + 2;
    }
  } else if (d.is_string()) {
    p.push_back("probe");
  }
  if (d.is_array() && !d.empty() && d.front().is_number()) {
    const auto c = other_numbers(d.front().get<double>(), d.front().is_number_integer(), rule);
    if (!c.empty()) {
      Json changed = d;
      changed[0] = number_like(c.front(), d.front());
      p.push_back(changed);
    }
  }
  return p;
}

struct Module {
  std::string name;
  /// The module's reader (no range checks where it has one) and to_json.
  std::function<Json(const Json&)> read_back;
  /// The rule and allowed text of a key (none for a module without a table).
  std::function<std::pair<const core::ValueRule*, std::string>(const std::string&)> rule;
  /// The keys of its table; empty for a module without one.
  std::vector<std::string> table_keys;
};

template <class S>
std::function<std::pair<const core::ValueRule*, std::string>(const std::string&)> rules(
    const core::Fields<S>& table) {
  return [&table](const std::string& key) -> std::pair<const core::ValueRule*, std::string> {
    for (const auto& f : table.items())
      if (f.key == key) return {f.rule.get(), f.allowed()};
    return {nullptr, ""};
  };
}

std::vector<Module> modules() {
  std::vector<Module> m;
  m.push_back({"piv",
               [](const Json& j) {
                 piv::PivOptions o;
                 piv::from_json(j, o);
                 return piv::to_json(o);
               },
               rules(piv::piv_fields()), piv::piv_fields().keys()});
  m.push_back({"strain", [](const Json& j) { return strain::to_json(strain::strain_options_from_json(j)); },
               rules(strain::strain_fields()), strain::strain_fields().keys()});
  m.push_back({"synth",
               [](const Json& j) {
                 Json r = j;
                 r["field"] =
                     synth::resolve_centre(r["field"], r["image"]["width_px"], r["image"]["height_px"]);
                 synth::SynthConfig c;
                 synth::synth_config_fields().read(r, c, "synth");
                 return synth::to_json(c);
               },
               rules(synth::synth_config_fields()), synth::synth_config_fields().keys()});
  m.push_back({"dem",
               [](const Json& j) {
                 dem::Scene s;
                 dem::scene_fields().read(j, s, "dem");
                 return dem::to_json(s);
               },
               rules(dem::scene_fields()), dem::scene_fields().keys()});
  m.push_back({"direct_shear",
               [](const Json& j) {
                 dem::DirectShearOptions o;
                 dem::direct_shear_fields().read(j, o, "direct_shear");
                 return dem::to_json(o);
               },
               rules(dem::direct_shear_fields()), dem::direct_shear_fields().keys()});
  m.push_back({"repose",
               [](const Json& j) {
                 dem::ReposeOptions o;
                 dem::repose_fields().read(j, o, "repose");
                 return dem::to_json(o);
               },
               rules(dem::repose_fields()), dem::repose_fields().keys()});
  m.push_back({"calibrate",
               [](const Json& j) {
                 dem::CalibrationOptions o;
                 dem::calibration_fields().read(j, o, "calibrate");
                 return dem::to_json(o);
               },
               rules(dem::calibration_fields()), dem::calibration_fields().keys()});
  m.push_back({"render", [](const Json& j) { return dem::to_json(dem::render_options_from_json(j)); },
               rules(dem::render_fields()), dem::render_fields().keys()});
  m.push_back({"experiment",
               [](const Json& j) {
                 compare::ExperimentOptions o;
                 compare::experiment_fields().read(j, o, "experiment");
                 return compare::to_json(o);
               },
               rules(compare::experiment_fields()), compare::experiment_fields().keys()});
  return m;
}

}  // namespace

TEST(FieldTable, SetKnowsEveryKeyOfEveryModule) {
  for (const Module& m : modules()) {
    const auto printed = test::run_cli("config --defaults " + m.name);
    ASSERT_EQ(printed.exit_code, 0) << m.name << ": " << printed.err;
    const Json defaults = Json::parse(printed.out);
    std::vector<std::string> keys;
    leaves(defaults, "", keys);
    // The defaults print exactly the table's keys (the JSON form is the table's).
    if (!m.table_keys.empty()) {
      EXPECT_EQ(std::set<std::string>(keys.begin(), keys.end()),
                std::set<std::string>(m.table_keys.begin(), m.table_keys.end()))
          << m.name;
    }
    int changed = 0;
    for (const std::string& key : keys) {
      if (key == "scene") continue;  // a constant: what kind of configuration this is
      const auto [rule, allowed] = m.rule(key);
      Json d = defaults[pointer(key)];
      if (d == "centre") d = 12.5;  // synth's reference points: "centre" or a number
      for (const Json& value : m.table_keys.empty() ? std::vector<Json>{d} : probes(d, rule, allowed)) {
        Json j = defaults;
        const std::string set =
            m.name + "." + key + "=" + (value.is_string() ? value.get<std::string>() : value.dump());
        try {
          core::apply_override(j, set, m.name);
          const Json back = m.read_back(j);
          EXPECT_EQ(back[pointer(key)], value) << "--set " << set;
          changed += value != d;
        } catch (const ConfigError& e) {
          ADD_FAILURE() << "--set " << set << ": " << e.what();
        }
      }
    }
    // Most keys were set to a value other than the default, and read back.
    if (!m.table_keys.empty()) {
      EXPECT_GE(changed, static_cast<int>(keys.size()) * 3 / 4) << m.name;
    }
  }
}

// The entries of walls[] and groups[] are keys too once a scene has them.
TEST(FieldTable, SetKnowsEveryKeyOfAWallAndAGroup) {
  dem::Scene s;
  s.walls.resize(1);
  s.groups.resize(1);
  s.groups[0].name = "lid";
  const Json base = dem::to_json(s);
  std::vector<std::string> keys;
  leaves(base, "", keys);
  int entry_keys = 0;
  for (const std::string& key : keys) {
    if (key.rfind("walls.0.", 0) != 0 && key.rfind("groups.0.", 0) != 0) continue;
    ++entry_keys;
    const Json d = base[pointer(key)];
    Json value = d.is_boolean() ? Json(!d.get<bool>()) : d;
    if (d.is_array()) value = Json{0.5, 0.0, 0.0};
    if (d.is_string())
      value = key.find("type") != std::string::npos   ? "rect"
              : key.find("mode") != std::string::npos ? "servo"
                                                      : "probe";
    if (d.is_number()) value = 0.5;
    Json j = base;
    core::apply_override(
        j, "dem." + key + "=" + (value.is_string() ? value.get<std::string>() : value.dump()), "dem");
    dem::Scene r;
    dem::scene_fields().read(j, r, "dem");
    EXPECT_EQ(dem::to_json(r)[pointer(key)], value) << key;
  }
  EXPECT_EQ(entry_keys, 6 + 12);  // every key of a wall and of a group
}

TEST(CliConfig, KeysListsEveryKeyOfEveryModuleWithDefaultUnitAllowedValuesAndDoc) {
  for (const Module& m : modules()) {
    const auto listed = test::run_cli("config --keys " + m.name);
    ASSERT_EQ(listed.exit_code, 0) << m.name << ": " << listed.err;
    const auto defaults = Json::parse(test::run_cli("config --defaults " + m.name).out);
    std::vector<std::string> keys;
    leaves(defaults, "", keys);
    for (const std::string& key : keys) {
      const std::string line_start = "\n" + m.name + "." + key + " ";
      const auto at = listed.out.find(line_start);
      ASSERT_NE(at, std::string::npos) << m.name << "." << key << " missing from --keys";
      const std::string line = listed.out.substr(at + 1, listed.out.find('\n', at + 1) - at - 1);
      EXPECT_NE(line.find(defaults[pointer(key)].dump()), std::string::npos) << line;
    }
  }
  const auto piv = test::run_cli("config --keys piv").out;
  EXPECT_EQ(piv.rfind("key ", 0), 0u) << piv;
  EXPECT_NE(piv.find("number in [0, 1)"), std::string::npos) << piv;
  EXPECT_NE(piv.find("Window overlap of every pass"), std::string::npos) << piv;
  const auto bad = test::run_cli("config --keys nope");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--keys nope: unknown module"), std::string::npos) << bad.err;
}

TEST(CliConfig, ANumberBeyondADoubleInAConfigFileIsAOneLineErrorWithItsLineAndKey) {
  test::TempDir tmp;
  std::ofstream(tmp / "big.json") << "{\n  \"validation\": {\"median_threshold\": 1e999}\n}\n";
  const auto r = test::run_cli("piv a.png b.png -o x.csv --config '" + (tmp / "big.json") + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("number out of range in '" + (tmp / "big.json") +
                       "' at line 2, column 38 (key validation.median_threshold): 1e999 is beyond"),
            std::string::npos)
      << r.err;
  const auto s = test::run_cli("piv a.png b.png -o x.csv --set piv.overlap=1e999");
  EXPECT_EQ(s.exit_code, 2) << s.err;
  EXPECT_NE(s.err.find("--set piv.overlap=1e999: 1e999 is beyond the largest number a double holds"),
            std::string::npos)
      << s.err;
}

TEST(CliFlags, DemThreadsIsValidatedAsTheKeyItSets) {
  for (const char* scene : {"dem/chains_pour.json", "dem/quick.json"}) {
    const auto r =
        test::run_cli("dem check '" + test::source_dir() + "/data_samples/" + scene + "' --threads -1");
    EXPECT_EQ(r.exit_code, 2) << scene << ": " << r.err;
    EXPECT_NE(r.err.find(".threads = -1 is out of range: must be in [0, 4096]"), std::string::npos) << r.err;
  }
}
