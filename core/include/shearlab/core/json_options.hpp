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

#include <array>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "shearlab/core/error.hpp"

namespace shearlab::core {

using Json = nlohmann::ordered_json;

/// Reads a JSON file; throws InputError (missing/unreadable) or ConfigError
/// (syntax, with line and column) naming the file.
Json load_json_file(const std::string& path);

/// Applies a --set assignment "key.path=value" to j, the configuration of
/// the module named root ("piv", "strain", "dem", "direct_shear", "synth").
///
/// The key is spelled as messages, stored configurations and the docs print
/// it: "piv.validation.median_threshold". The module prefix may be left out
/// ("validation.median_threshold", the spelling of 'shearlab config
/// --defaults piv'); both mean the same key. A number in the path indexes a
/// list ("dem.walls.0.normal"). The value is parsed as JSON, else taken as a
/// string.
///
/// Throws ConfigError (one line) if the key does not exist (naming the keys
/// that do), or if the value cannot have the type of the value it replaces
/// (a list, a group of keys, true/false, a number): the message shows the
/// expected form, an example and, where one is obvious, the fix
///   piv.windows_px = "32,16" has the wrong type: expected a list of integers
///   such as [64,32,16] (write --set piv.windows_px=[32,16])
/// Strings are not checked here (some keys take a number or a word such as
/// "centre"); the module's reader checks them.
void apply_override(Json& j, const std::string& assignment, const std::string& root = "");

/// The key of a --set assignment as messages print it, with the module
/// prefix: override_key("validation.median_threshold=3", "piv") and
/// override_key("piv.validation.median_threshold=3", "piv") both give
/// "piv.validation.median_threshold". Throws ConfigError without '='.
std::string override_key(const std::string& assignment, const std::string& root);

/// The expected form of a value, for messages, from an example of it (the
/// default): "a list of integers such as [64,32,16]", "a number such as
/// 0.5", "true or false", "a group of keys (a, b)". kind, if not empty,
/// replaces the kind read off the example ("a list of numbers").
std::string expected_form(const Json& example, const std::string& kind = "");

/// An integer, or a number with no fractional part (1e5).
bool is_whole_number(const Json& value);

/// "<name> = <value> has the wrong type: expected <expected>[ (write <fix>)]".
std::string wrong_type_message(const std::string& name, const Json& value, const std::string& expected,
                               const std::string& fix);

/// Formats a value for messages ("1.2", "\"bicubic\"", "[64,32]").
std::string to_message(const Json& value);

namespace detail {

template <class T>
struct List {
  static constexpr bool is = false;
};
template <class U, class A>
struct List<std::vector<U, A>> {
  static constexpr bool is = true;
  static constexpr std::size_t size = 0;  // any length
  using element = U;
};
template <class U, std::size_t N>
struct List<std::array<U, N>> {
  static constexpr bool is = true;
  static constexpr std::size_t size = N;
  using element = U;
};

/// "an integer", "a list of 3 numbers"; plural: "integers", "lists of ...".
template <class T>
std::string type_name(bool plural = false) {
  if constexpr (std::is_same_v<T, bool>) {
    return plural ? "true/false values" : "true or false";
  } else if constexpr (std::is_integral_v<T>) {
    return plural ? "integers" : "an integer";
  } else if constexpr (std::is_floating_point_v<T>) {
    return plural ? "numbers" : "a number";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return plural ? "strings" : "a string";
  } else if constexpr (List<T>::is) {
    const std::string count = List<T>::size ? std::to_string(List<T>::size) + " " : "";
    return (plural ? "lists of " : "a list of ") + count + type_name<typename List<T>::element>(true);
  } else {
    return "";  // expected_form() reads the kind off the default
  }
}

/// A whole number that T holds without wrapping.
template <class T>
bool fits_integer(const Json& v) {
  if (!is_whole_number(v)) return false;
  if (v.is_number_unsigned()) return v.get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<T>::max());
  if (v.is_number_integer()) {
    const auto i = v.get<std::int64_t>();
    if (i < 0) return std::is_signed_v<T> && i >= std::int64_t(std::numeric_limits<T>::min());
    return std::uint64_t(i) <= std::uint64_t(std::numeric_limits<T>::max());
  }
  // A whole float (1e5): compare in long double, which holds every bound exactly enough.
  const long double d = v.get<double>();
  return d >= static_cast<long double>(std::numeric_limits<T>::min()) &&
         d <= static_cast<long double>(std::numeric_limits<T>::max());
}

/// nlohmann converts true to 1, 2.5 to 2, 1e10 to a wrapped int and a list
/// of any length to a std::array silently; a config never means that. Lists
/// are checked element by element.
template <class T>
bool kind_matches(const Json& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v.is_boolean();
  } else if constexpr (std::is_integral_v<T>) {
    return fits_integer<T>(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    return v.is_number();
  } else if constexpr (std::is_same_v<T, std::string>) {
    return v.is_string();
  } else if constexpr (List<T>::is) {
    if (!v.is_array() || (List<T>::size && v.size() != List<T>::size)) return false;
    for (const Json& e : v)
      if (!kind_matches<typename List<T>::element>(e)) return false;
    return true;
  } else {
    return true;
  }
}

template <class T>
Json example_of(const T& value) {
  if constexpr (std::is_constructible_v<Json, const T&>) {
    return Json(value);
  } else {
    return Json();
  }
}

/// For a string holding a valid value ("0.5", "32,16" for a list of
/// integers), that value as JSON; else "".
template <class T>
std::string fix_for(const Json& v) {
  if (!v.is_string()) return "";
  const std::string text = v.get<std::string>();
  for (const std::string& candidate : {text, "[" + text + "]"}) {
    try {
      const Json c = Json::parse(candidate);
      if (!c.is_string() && kind_matches<T>(c)) {
        (void)c.get<T>();
        return c.dump();
      }
    } catch (const std::exception&) {
      // not this form
    }
  }
  return "";
}

/// Reads v into value if it has T's kind; else the one-line message naming
/// name, the expected form (the current value as example, or expect if not
/// empty) and, for a string that holds the right value, the fix.
template <class T>
std::string read_value(const Json& v, T& value, const std::string& name, const std::string& expect = "") {
  if (kind_matches<T>(v)) {
    try {
      value = v.template get<T>();
      return "";
    } catch (const std::exception&) {
      // reported below
    }
  }
  return wrong_type_message(
      name, v, expect.empty() ? expected_form(example_of(value), type_name<T>()) : expect, fix_for<T>(v));
}

}  // namespace detail

class JsonReader {
 public:
  /// path is the dotted location of this object, used in messages.
  JsonReader(const Json& object, std::string path);

  bool has(const std::string& key) const;

  /// Reads key into value if present; leaves the default otherwise. Throws
  /// ConfigError on a type mismatch (a fraction for an integer, true/false
  /// for a number, a list of another length than a std::array's included),
  /// naming the key, the expected form with the default as example and, for
  /// a string that holds the right value ("32,16" for a list), the fix.
  template <class T>
  void get(const std::string& key, T& value) {
    used_.insert(key);
    auto it = object_.find(key);
    if (it == object_.end()) return;
    const std::string error = detail::read_value(*it, value, qualified(key));
    if (!error.empty()) throw ConfigError(error);
  }

  /// Reads an enum through a parse(string, where) function. A value that is
  /// not a string goes to parse as its JSON text, so the message lists the
  /// names.
  template <class E, class Parse>
  void get_enum(const std::string& key, E& value, Parse parse) {
    used_.insert(key);
    auto it = object_.find(key);
    if (it == object_.end()) return;
    value = parse(it->is_string() ? it->template get<std::string>() : it->dump(), qualified(key));
  }

  /// A nested object; absent gives an empty reader. The parent marks key used.
  JsonReader child(const std::string& key);

  /// Dotted name of key, e.g. "piv.passes".
  std::string qualified(const std::string& key) const;

  /// Throws ConfigError listing unknown keys and the allowed ones.
  void finish() const;

  const Json& object() const { return object_; }
  /// The dotted location of this object ("direct_shear.contact").
  const std::string& path() const { return path_; }

 private:
  Json object_;
  std::string path_;
  std::set<std::string> used_;
};

/// "<name> = <value> is out of range: must be in <lo, hi>" with brackets
/// showing inclusiveness, plus "; <hint>" if hint is not empty.
template <class T>
std::string range_message(const std::string& name, T value, T lo, T hi, bool lo_inclusive = true,
                          bool hi_inclusive = true, const std::string& hint = "") {
  std::ostringstream os;
  os << name << " = " << value << " is out of range: must be in " << (lo_inclusive ? "[" : "(") << lo << ", "
     << hi << (hi_inclusive ? "]" : ")");
  if (!hint.empty()) os << "; " << hint;
  return os.str();
}

/// "<name> = <value> is invalid: must be <constraint>".
template <class T>
std::string invalid_message(const std::string& name, const T& value, const std::string& constraint) {
  std::ostringstream os;
  os << name << " = " << value << " is invalid: must be " << constraint;
  return os.str();
}

/// Throws ConfigError range_message(...) unless value is in the range (NaN never is).
template <class T>
void check_range(const std::string& name, T value, T lo, T hi, bool lo_inclusive = true,
                 bool hi_inclusive = true, const std::string& hint = "") {
  bool ok = (lo_inclusive ? value >= lo : value > lo) && (hi_inclusive ? value <= hi : value < hi);
  if (ok) return;
  throw ConfigError(range_message(name, value, lo, hi, lo_inclusive, hi_inclusive, hint));
}

/// Throws ConfigError "<name> = <value> is invalid: must be <constraint>" unless ok.
template <class T>
void check(bool ok, const std::string& name, const T& value, const std::string& constraint) {
  if (ok) return;
  throw ConfigError(invalid_message(name, value, constraint));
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
