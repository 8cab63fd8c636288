// Mapping JSON configuration onto options structs, key by key.
//
// Every options struct in shearlab has in-class defaults; a JSON object only
// overrides the keys it names. A JsonReader records which keys were read, and
// finish() rejects every key that no field consumed, naming it, its path and
// the keys that are allowed (an unknown key is almost always a typo).
//
//   core::JsonReader r(j, "piv");
//   r.get("overlap", opt.overlap);
//   r.finish();
//
// Range checks (check_range) produce the Ceres-style message
//   "piv.overlap = 1.2 is out of range: must be in [0, 1)".
#pragma once

#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "shearlab/core/error.hpp"

namespace shearlab::core {

using Json = nlohmann::ordered_json;

/// Reads a JSON file; throws InputError (missing/unreadable) or ConfigError
/// (syntax, with line and column) naming the file.
Json load_json_file(const std::string& path);

/// Applies "a.b.c=value" to j (value parsed as JSON, else taken as a string).
/// Throws ConfigError if the path does not exist in j (a typo would otherwise
/// be silently added).
void apply_override(Json& j, const std::string& assignment);

/// Formats a value for messages ("1.2", "\"bicubic\"", "[64,32]").
std::string to_message(const Json& value);

class JsonReader {
 public:
  /// path is the dotted location of this object, used in messages.
  JsonReader(const Json& object, std::string path);

  bool has(const std::string& key) const;

  /// Reads key into value if present; leaves the default otherwise. Throws
  /// ConfigError on a type mismatch, naming the key and the expected type.
  template <class T>
  void get(const std::string& key, T& value) {
    used_.insert(key);
    auto it = object_.find(key);
    if (it == object_.end()) return;
    try {
      value = it->template get<T>();
    } catch (const std::exception&) {
      throw ConfigError(qualified(key) + " = " + to_message(*it) + " has the wrong type: expected " +
                        type_name<T>());
    }
  }

  /// Reads an enum through a parse(string, where) function.
  template <class E, class Parse>
  void get_enum(const std::string& key, E& value, Parse parse) {
    std::string text;
    bool present = has(key);
    get(key, text);
    if (present) value = parse(text, qualified(key));
  }

  /// A nested object; absent gives an empty reader. The parent marks key used.
  JsonReader child(const std::string& key);

  /// Dotted name of key, e.g. "piv.passes".
  std::string qualified(const std::string& key) const;

  /// Throws ConfigError listing unknown keys and the allowed ones.
  void finish() const;

  const Json& object() const { return object_; }

 private:
  template <class T>
  static const char* type_name() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else if constexpr (std::is_same_v<T, std::string>) return "a string";
    else return "a JSON value of the documented form";
  }

  Json object_;
  std::string path_;
  std::set<std::string> used_;
};

/// Throws ConfigError "<name> = <value> is out of range: must be in <lo, hi>"
/// with brackets showing inclusiveness, plus an optional hint.
template <class T>
void check_range(const std::string& name, T value, T lo, T hi, bool lo_inclusive = true,
                 bool hi_inclusive = true, const std::string& hint = "") {
  bool ok = (lo_inclusive ? value >= lo : value > lo) && (hi_inclusive ? value <= hi : value < hi);
  if (ok) return;
  std::ostringstream os;
  os << name << " = " << value << " is out of range: must be in " << (lo_inclusive ? "[" : "(")
     << lo << ", " << hi << (hi_inclusive ? "]" : ")");
  if (!hint.empty()) os << "; " << hint;
  throw ConfigError(os.str());
}

/// Throws ConfigError "<name> = <value>: must be <constraint>" unless ok.
template <class T>
void check(bool ok, const std::string& name, const T& value, const std::string& constraint) {
  if (ok) return;
  std::ostringstream os;
  os << name << " = " << value << " is invalid: must be " << constraint;
  throw ConfigError(os.str());
}

/// Parses the text of an enum against its list of names; the error lists them.
template <class E>
E parse_enum(const std::string& text, const std::string& where,
             const std::vector<std::pair<E, const char*>>& names) {
  for (const auto& [e, n] : names)
    if (text == n) return e;
  std::string allowed;
  for (const auto& [e, n] : names) allowed += (allowed.empty() ? "" : ", ") + std::string(n);
  throw ConfigError(where + " = \"" + text + "\" is not known: use one of " + allowed);
}

template <class E>
const char* enum_name(E value, const std::vector<std::pair<E, const char*>>& names) {
  for (const auto& [e, n] : names)
    if (e == value) return n;
  return "?";
}

}  // namespace shearlab::core
