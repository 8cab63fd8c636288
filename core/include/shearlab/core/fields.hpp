// One field table per options struct: every key written once, with its
// member, unit, allowed values, default and a one-line doc. From the table
// come the struct's JSON form (to_json, which `shearlab config --defaults`
// prints and which --set walks), its reader (unknown keys and wrong types
// are errors), its validation (every violation collected, reported in one
// ConfigError) and the rows of `shearlab config --keys`.
//
// How to give an options struct a table (DirectShearOptions, say):
//
//   // direct_shear.hpp
//   const core::Fields<DirectShearOptions>& direct_shear_fields();
//
//   // direct_shear.cpp
//   const core::Fields<DirectShearOptions>& direct_shear_fields() {
//     static const core::Fields<DirectShearOptions> table = [] {
//       using core::closed;
//       using D = DirectShearOptions;
//       core::Fields<D> f;
//       f.constant("scene", "direct_shear", "Marks a direct shear scene");
//       f.group("sample", &D::sample, sample_fields());      // a nested struct, its own table
//       f.add("threads", &D::threads, "", "OpenMP threads, 0 = OpenMP's default").range(closed(0, 4096));
//       f.add("time.dt_s", &D::dt_s, "s", "Time step, 0 = automatic").range(closed(0, 1));  // nested key
//       f.group("contact", &D::contact, contact_law_fields());
//       f.cross_check([](const D& o, const std::string& path, core::Violations& v) {
//         // what one key cannot say: a relation between keys
//         v.check(o.preparation.pour_max_s >= o.preparation.pour_min_s, path + ".preparation.pour_max_s",
//                 o.preparation.pour_max_s, ">= preparation.pour_min_s");
//       });
//       return f;
//     }();
//     return table;
//   }
//   core::Json to_json(const D& o) { return direct_shear_fields().to_json(o); }
//   void D::validate() const { direct_shear_fields().validate(*this, "direct_shear"); }
//   D direct_shear_from_json(const core::Json& j) { return direct_shear_fields().load(j, "direct_shear"); }
//
// Member types: bool, integers, double, std::string, enums (add_enum, by
// name), std::vector / std::array of these (nested too), nested structs
// with their own table (group) and lists of them (list). Ranges (Range):
// closed(0, 1) = [0, 1], closed_open, open_closed, open, at_least, above,
// any_finite(), each with .or_off(0) ("0 = off") and .hint("why"); the range
// of a list applies to every number in it. Every double must be finite.
// More per key: .min_size(n) / .sizes({0, 4}) for lists, .one_of({8, 16}),
// .not_empty() for strings, .expect("a number or \"centre\"") for the type
// error, .label("--N") to name a key by the flag that sets it. A flag can
// also be checked alone: check_key(s, "overlap", "--overlap", violations).
// The JSON keeps the table's order. Messages name keys as path.key
// ("piv.validation.median_threshold", list entries "dem.walls[2].normal").
//
// Then list the module's table in app/cmd_config.cpp (config_keys) and in
// tests/app/fields_test.cpp (modules): FieldTable.SetKnowsEveryKeyOfEveryModule
// then sets every key to another valid value and reads it back.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "shearlab/core/json_options.hpp"

namespace shearlab::core {

/// Every violation of a configuration, so that one ConfigError reports them
/// all instead of the first.
class Violations {
 public:
  void add(const std::string& message);
  /// Adds "<name> = <value> is invalid: must be <constraint>" unless ok.
  template <class T>
  void check(bool ok, const std::string& name, const T& value, const std::string& constraint) {
    if (!ok) add(invalid_message(name, value, constraint));
  }
  /// Adds range_message(...) unless value is in the range.
  template <class T>
  void check_range(const std::string& name, T value, T lo, T hi, bool lo_inclusive = true,
                   bool hi_inclusive = true, const std::string& hint = "") {
    const bool ok = (lo_inclusive ? value >= lo : value > lo) && (hi_inclusive ? value <= hi : value < hi);
    if (!ok) add(range_message(name, value, lo, hi, lo_inclusive, hi_inclusive, hint));
  }
  /// Runs f and keeps the message of the ConfigError it throws: for checks
  /// shared with callers that stop at the first violation.
  template <class F>
  void collect(F&& f) {
    try {
      f();
    } catch (const ConfigError& e) {
      add(e.what());
    }
  }
  void append(const Violations& other);

  bool empty() const { return messages_.empty(); }
  std::size_t size() const { return messages_.size(); }
  const std::vector<std::string>& messages() const { return messages_; }

  /// Throws one ConfigError, one line: the message itself for one violation,
  /// else "N invalid values in <where>: (1) ...; (2) ...".
  void throw_if_any(const std::string& where) const;

 private:
  std::vector<std::string> messages_;
};

/// The numbers a key allows: an interval with closed or open ends (either
/// may be infinite), optionally one value outside it ("0 = off").
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_closed = true, hi_closed = true;
  bool has_off = false;
  double off_value = 0.0;
  std::string off_meaning;  ///< "to switch it off"
  std::string why;          ///< appended to messages after "; "

  /// value is allowed besides the interval; messages add "or <value> <meaning>".
  Range or_off(double value, const std::string& meaning = "to switch it off") const;
  Range hint(const std::string& text) const;
  bool contains(double v) const;  ///< in the interval (NaN never is)
  bool allows(double v) const { return (has_off && v == off_value) || contains(v); }
  bool bounded() const { return std::isfinite(lo) || std::isfinite(hi); }
  /// The text after "must be" ("in [0, 1)", ">= 1") with bounds printed as T.
  template <class T>
  std::string must(bool& interval) const;
  /// "; hint; or 0 to switch it off", or "".
  std::string suffix() const;
};

Range closed(double lo, double hi);       ///< [lo, hi]
Range closed_open(double lo, double hi);  ///< [lo, hi)
Range open_closed(double lo, double hi);  ///< (lo, hi]
Range open(double lo, double hi);         ///< (lo, hi)
Range at_least(double lo);                ///< >= lo
Range above(double lo);                   ///< > lo
Range any_finite();                       ///< every finite number

/// One row of `shearlab config --keys`.
struct FieldInfo {
  std::string key;      ///< dotted, with the module prefix
  std::string value;    ///< the default as JSON
  std::string unit;     ///< "px", "m", "" (dimensionless or none)
  std::string allowed;  ///< "in [0, 1)", "bilinear, bicubic or bspline5", ...
  std::string doc;      ///< one line
};

/// What one key allows beyond its type; set through FieldRef.
struct ValueRule {
  Range range;                    ///< numbers, or every number in a list
  std::vector<long long> one_of;  ///< integers from a set ({8, 16}); empty = any in range
  std::size_t min_size = 0, max_size = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> sizes;  ///< list lengths allowed; empty = min_size..max_size
  std::string size_must;           ///< "have at least 1 entry" (follows "must ")
  bool not_empty = false;          ///< strings
  std::string expect;              ///< replaces the "expected ..." of type errors
  std::string label;               ///< the name in messages instead of path.key (a flag: "--N")
};

/// Refines the key just added to a table.
class FieldRef {
 public:
  explicit FieldRef(std::shared_ptr<ValueRule> rule) : rule_(std::move(rule)) {}
  FieldRef& range(const Range& r) {
    rule_->range = r;
    return *this;
  }
  FieldRef& one_of(std::vector<long long> values) {
    rule_->one_of = std::move(values);
    return *this;
  }
  /// Lists: the lengths allowed; must, the phrase after "must " in messages.
  FieldRef& sizes(std::vector<std::size_t> allowed, std::string must = "");
  FieldRef& min_size(std::size_t n, std::string must = "");
  FieldRef& max_size(std::size_t n, std::string must = "");
  FieldRef& not_empty() {
    rule_->not_empty = true;
    return *this;
  }
  FieldRef& expect(std::string form) {
    rule_->expect = std::move(form);
    return *this;
  }
  FieldRef& label(std::string name) {
    rule_->label = std::move(name);
    return *this;
  }

 private:
  std::shared_ptr<ValueRule> rule_;
};

namespace detail {

std::string dotted(const std::string& path, const std::string& key);
std::string join_or(const std::vector<std::string>& words);  ///< "a, b or c"
/// "list <key>: <n> more entries are invalid" etc. share these.
std::string size_violation(const std::string& name, const Json& value, std::size_t size,
                           const ValueRule& rule);
bool size_allowed(std::size_t size, const ValueRule& rule);
std::string allowed_text(const std::string& kind, const ValueRule& rule, const std::string& bounds);
/// Messages shown per list before "... more entries are invalid".
inline constexpr int kShownPerList = 3;

template <class T>
std::string bound_text(double v) {
  std::ostringstream os;
  if constexpr (std::is_integral_v<T>) {
    // The limits of T as doubles round outwards: print the limits themselves.
    if (v >= static_cast<double>(std::numeric_limits<T>::max()))
      os << +std::numeric_limits<T>::max();
    else if (v <= static_cast<double>(std::numeric_limits<T>::min()))
      os << +std::numeric_limits<T>::min();
    else
      os << static_cast<long long>(v);
  } else {
    os << v;
  }
  return os.str();
}

template <class T>
void check_number(T value, const std::string& name, const ValueRule& rule, Violations& out) {
  const Range& r = rule.range;
  const double v = static_cast<double>(value);
  bool bad = !r.allows(v);
  if constexpr (std::is_floating_point_v<T>) bad = bad || !std::isfinite(value);
  if (bad) {
    bool interval = false;
    const std::string must = r.template must<T>(interval);
    std::ostringstream os;
    os << name << " = " << value << (interval ? " is out of range: must be " : " is invalid: must be ")
       << must << r.suffix();
    out.add(os.str());
    return;
  }
  if (!rule.one_of.empty()) {
    std::vector<std::string> words;
    bool found = false;
    for (long long k : rule.one_of) {
      words.push_back(std::to_string(k));
      found = found || static_cast<double>(k) == v;
    }
    if (!found) out.add(invalid_message(name, value, join_or(words)));
  }
}

/// check_value() finds nothing (without building names: lists of 1e6 beads).
template <class T>
bool entry_ok(const T& value, const ValueRule& rule) {
  if constexpr (std::is_same_v<T, bool>) {
    return true;
  } else if constexpr (std::is_arithmetic_v<T>) {
    const double v = static_cast<double>(value);
    if (!rule.range.allows(v) || !std::isfinite(v)) return false;
    return rule.one_of.empty() || std::find(rule.one_of.begin(), rule.one_of.end(),
                                            static_cast<long long>(value)) != rule.one_of.end();
  } else if constexpr (std::is_same_v<T, std::string>) {
    return !(rule.not_empty && value.empty());
  } else if constexpr (List<T>::is) {
    for (const auto& e : value)
      if (!entry_ok(e, rule)) return false;
    return true;
  } else {
    return true;
  }
}

template <class T>
void check_value(const T& value, const std::string& name, const ValueRule& rule, Violations& out,
                 bool top = true) {
  if constexpr (std::is_same_v<T, bool>) {
    (void)value, (void)name, (void)rule, (void)out, (void)top;
  } else if constexpr (std::is_arithmetic_v<T>) {
    check_number(value, name, rule, out);
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (rule.not_empty && value.empty()) out.add(name + " = \"\" is invalid: must not be empty");
  } else if constexpr (List<T>::is) {
    if (top && !size_allowed(value.size(), rule))
      out.add(size_violation(name, example_of(value), value.size(), rule));
    int shown = 0;
    std::size_t more = 0;
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (entry_ok(value[i], rule)) continue;
      Violations inner;
      // A flag's list ("--N 4,0") is named by the flag alone.
      check_value(value[i], rule.label.empty() ? name + "[" + std::to_string(i) + "]" : name, rule, inner,
                  false);
      if (inner.empty()) continue;
      if (shown++ < kShownPerList)
        out.append(inner);
      else
        ++more;
    }
    if (more) out.add(name + ": " + std::to_string(more) + " more entries are invalid as well");
  }
}

/// A whole number beyond what T holds: the range it must be in.
template <class T>
std::string integer_overflow(const std::string& name, const Json& v, const ValueRule& rule) {
  Range r = rule.range;
  if (!std::isfinite(r.lo)) r.lo = static_cast<double>(std::numeric_limits<T>::min());
  if (!std::isfinite(r.hi)) r.hi = static_cast<double>(std::numeric_limits<T>::max());
  r.why.clear();
  bool interval = false;
  return name + " = " + v.dump() + " is out of range: must be " + r.template must<T>(interval);
}

template <class T>
std::string kind_text(bool plural = false) {
  if constexpr (std::is_same_v<T, bool>) {
    return plural ? "true/false values" : "true or false";
  } else if constexpr (std::is_integral_v<T>) {
    return plural ? "integers" : "integer";
  } else if constexpr (std::is_floating_point_v<T>) {
    return plural ? "numbers" : "number";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return plural ? "texts" : "text";
  } else if constexpr (List<T>::is) {
    return (plural ? "lists of " : "list of ") + (List<T>::size ? std::to_string(List<T>::size) + " " : "") +
           kind_text<typename List<T>::element>(true);
  } else {
    return "value";
  }
}

/// The scalar type inside nested lists (double for std::vector<Vec3>).
template <class T, bool = List<T>::is>
struct Scalar {
  using type = T;
};
template <class T>
struct Scalar<T, true> {
  using type = typename Scalar<typename List<T>::element>::type;
};

}  // namespace detail

template <class S>
class Fields {
 public:
  struct Field {
    std::string key, unit, doc;  ///< key empty: a check across keys
    std::shared_ptr<ValueRule> rule;
    std::function<Json(const S&)> write;
    std::function<void(const Json&, S&, const std::string& name, Violations&)> read;
    /// name: path.key for a key, the table's path for a check across keys.
    std::function<void(const S&, const std::string& name, Violations&)> check;
    std::function<std::string()> allowed;
    /// A list of structs: the rows of its entries' keys under prefix.
    std::function<std::vector<FieldInfo>(const std::string& prefix)> entries;
  };

  /// A member holding a number, bool, string or a list of them.
  template <class T>
  FieldRef add(const std::string& key, T S::*member, const std::string& unit, const std::string& doc) {
    static_assert(!std::is_enum_v<T>, "an enum is read by name: use add_enum");
    Field f = make(key, unit, doc);
    const auto rule = f.rule;
    f.write = [member](const S& s) { return Json(s.*member); };
    f.read = [member, rule](const Json& v, S& s, const std::string& name, Violations& out) {
      using T0 = T;
      if constexpr (std::is_integral_v<T0> && !std::is_same_v<T0, bool>) {
        // Too large for T: say the range (a negative seed is a wrong type, below).
        const bool negative = v.is_number() && v.template get<double>() < 0;
        if (is_whole_number(v) && !detail::fits_integer<T0>(v) && (std::is_signed_v<T0> || !negative)) {
          out.add(detail::integer_overflow<T0>(name, v, *rule));
          return;
        }
      }
      const std::string error = detail::read_value(v, s.*member, name, rule->expect);
      if (!error.empty()) out.add(error);
    };
    f.check = [member, rule](const S& s, const std::string& name, Violations& out) {
      detail::check_value(s.*member, name, *rule, out);
    };
    f.allowed = [rule] {
      using Number = typename detail::Scalar<T>::type;
      bool interval = false;
      std::string bounds;
      if constexpr (std::is_arithmetic_v<Number> && !std::is_same_v<Number, bool>)
        bounds =
            rule->range.bounded() || rule->range.has_off ? rule->range.template must<Number>(interval) : "";
      return detail::allowed_text(detail::kind_text<T>(), *rule, bounds);
    };
    return push(std::move(f));
  }

  /// An enum, written and read by its names (aliases are read, never written).
  template <class E>
  FieldRef add_enum(const std::string& key, E S::*member, const std::vector<std::pair<E, const char*>>& names,
                    const std::string& doc, const std::vector<std::pair<E, const char*>>& aliases = {}) {
    Field f = make(key, "", doc);
    f.write = [member, names](const S& s) { return Json(enum_name(s.*member, names)); };
    f.read = [member, names, aliases](const Json& v, S& s, const std::string& name, Violations& out) {
      const std::string text = v.is_string() ? v.template get<std::string>() : v.dump();
      for (const auto& [e, n] : aliases)
        if (text == n) {
          s.*member = e;
          return;
        }
      out.collect([&] { s.*member = parse_enum(text, name, names); });
    };
    f.check = [](const S&, const std::string&, Violations&) {};
    f.allowed = [names] {
      std::vector<std::string> words;
      for (const auto& [e, n] : names) words.push_back(n);
      return "one of " + detail::join_or(words);
    };
    return push(std::move(f));
  }

  /// A nested struct with its own table, under key (its keys become key.*).
  template <class Sub>
  void group(const std::string& key, Sub S::*member, const Fields<Sub>& table) {
    for (const auto& sub : table.items()) {
      Field f;
      f.key = sub.key.empty() ? "" : key + "." + sub.key;
      f.unit = sub.unit;
      f.doc = sub.doc;
      f.rule = sub.rule;
      f.allowed = sub.allowed;
      f.entries = sub.entries;
      if (sub.write) f.write = [member, sub](const S& s) { return sub.write(s.*member); };
      if (sub.read)
        f.read = [member, sub](const Json& v, S& s, const std::string& name, Violations& out) {
          sub.read(v, s.*member, name, out);
        };
      const bool across = sub.key.empty();
      f.check = [member, sub, key, across](const S& s, const std::string& name, Violations& out) {
        sub.check(s.*member, across ? detail::dotted(name, key) : name, out);
      };
      items_.push_back(std::move(f));
    }
  }

  /// A list of structs, each entry read and checked by table; messages name
  /// entries key[i] ("dem.walls[2].normal").
  template <class E>
  FieldRef list(const std::string& key, std::vector<E> S::*member, const Fields<E>& table,
                const std::string& doc) {
    Field f = make(key, "", doc);
    const auto rule = f.rule;
    f.write = [member, table](const S& s) {
      Json a = Json::array();
      for (const E& e : s.*member) a.push_back(table.to_json(e));
      return a;
    };
    f.read = [member, table](const Json& v, S& s, const std::string& name, Violations& out) {
      if (!v.is_array()) {
        out.add(wrong_type_message(name, v, "a list of groups of keys (" + table.key_text() + ")", ""));
        return;
      }
      std::vector<E> entries;
      for (std::size_t k = 0; k < v.size(); ++k) {
        E e{};
        table.read(v[k], e, name + "[" + std::to_string(k) + "]", out);
        entries.push_back(std::move(e));
      }
      s.*member = std::move(entries);
    };
    f.check = [member, table, rule](const S& s, const std::string& name, Violations& out) {
      const auto& entries = s.*member;
      if (!detail::size_allowed(entries.size(), *rule))
        out.add(detail::size_violation(name, Json(std::to_string(entries.size()) + " entries"),
                                       entries.size(), *rule));
      for (std::size_t k = 0; k < entries.size(); ++k)
        table.check(entries[k], name + "[" + std::to_string(k) + "]", out);
    };
    f.allowed = [rule] { return detail::allowed_text("list of groups of keys", *rule, ""); };
    f.entries = [table](const std::string& prefix) { return table.describe(prefix); };
    return push(std::move(f));
  }

  /// A key with one allowed value, written as it is ("scene": "direct_shear").
  void constant(const std::string& key, const Json& value, const std::string& doc) {
    Field f = make(key, "", doc);
    f.write = [value](const S&) { return value; };
    f.read = [value](const Json& v, S&, const std::string& name, Violations& out) {
      if (v != value) out.add(invalid_message(name, to_message(v), to_message(value)));
    };
    f.check = [](const S&, const std::string&, Violations&) {};
    f.allowed = [value] { return to_message(value); };
    items_.push_back(std::move(f));
  }

  /// A constraint across keys (windows non-increasing, a mode and its
  /// range); it gets the table's path ("piv") and adds to the same list.
  void cross_check(std::function<void(const S&, const std::string& path, Violations&)> f) {
    Field c;
    c.check = std::move(f);
    items_.push_back(std::move(c));
  }

  /// The JSON form: every key, in the table's order.
  Json to_json(const S& s) const {
    Json j = Json::object();
    for (const auto& f : items_) {
      if (f.key.empty()) continue;
      Json* node = &j;
      const auto parts = split(f.key);
      for (std::size_t k = 0; k + 1 < parts.size(); ++k) node = &(*node)[parts[k]];
      (*node)[parts.back()] = f.write(s);
    }
    return j;
  }

  /// Reads the keys present in j onto s; unknown keys (naming the allowed
  /// ones) and wrong types are added to out. Checks no range.
  void read(const Json& j, S& s, const std::string& path, Violations& out) const {
    if (!j.is_object()) {
      out.add((path.empty() ? std::string("configuration") : path) + " must be a JSON object, got " +
              to_message(j));
      return;
    }
    std::vector<std::string> not_objects;
    for (const auto& f : items_) {
      if (f.key.empty()) continue;
      const auto parts = split(f.key);
      const Json* node = &j;
      std::string walked = path;
      bool present = true;
      for (std::size_t k = 0; k + 1 < parts.size() && present; ++k) {
        walked = detail::dotted(walked, parts[k]);
        const auto it = node->find(parts[k]);
        if (it == node->end()) {
          present = false;
        } else if (!it->is_object()) {
          present = false;
          if (std::find(not_objects.begin(), not_objects.end(), walked) == not_objects.end()) {
            not_objects.push_back(walked);
            out.add(walked + " must be a JSON object, got " + to_message(*it));
          }
        } else {
          node = &*it;
        }
      }
      if (!present) continue;
      const auto it = node->find(parts.back());
      if (it != node->end()) f.read(*it, s, name_of(f, path), out);
    }
    report_unknown(j, "", path, out);
  }

  /// Ranges and the checks across keys; every violation is added to out.
  void check(const S& s, const std::string& path, Violations& out) const {
    for (const auto& f : items_) f.check(s, f.key.empty() ? path : name_of(f, path), out);
  }
  /// Checks one key only, naming it name (a command-line flag that sets it).
  void check_key(const S& s, const std::string& key, const std::string& name, Violations& out) const {
    for (const auto& f : items_)
      if (f.key == key) f.check(s, name, out);
  }

  /// Throws one ConfigError reporting every violation.
  void validate(const S& s, const std::string& path) const {
    Violations v;
    check(s, path, v);
    v.throw_if_any(path);
  }
  /// Throws one ConfigError for every unknown key and wrong type.
  void read(const Json& j, S& s, const std::string& path) const {
    Violations v;
    read(j, s, path, v);
    v.throw_if_any(path);
  }
  /// Defaults, then j, then validation; one ConfigError for everything wrong.
  S load(const Json& j, const std::string& path) const {
    S s{};
    Violations v;
    read(j, s, path, v);
    check(s, path, v);
    v.throw_if_any(path);
    return s;
  }

  /// The keys, dotted ("validation.median_threshold"), in order; a list of
  /// structs is one key ("walls").
  std::vector<std::string> keys() const {
    std::vector<std::string> k;
    for (const auto& f : items_)
      if (!f.key.empty()) k.push_back(f.key);
    return k;
  }
  /// "a, b, c": the keys at the top of the table, for messages.
  std::string key_text() const {
    std::string text;
    for (const auto& k : top_keys("")) text += (text.empty() ? "" : ", ") + k;
    return text;
  }

  /// Key, default, unit, allowed values and doc of every key; a list of
  /// structs adds its entries' keys as prefix.key[i].*.
  std::vector<FieldInfo> describe(const std::string& prefix = "") const {
    const S defaults{};
    std::vector<FieldInfo> rows;
    for (const auto& f : items_) {
      if (f.key.empty()) continue;
      const std::string key = detail::dotted(prefix, f.key);
      rows.push_back({key, f.write(defaults).dump(), f.unit, f.allowed(), f.doc});
      if (f.entries)
        for (auto& row : f.entries(key + "[i]")) rows.push_back(std::move(row));
    }
    return rows;
  }

  const std::vector<Field>& items() const { return items_; }

 private:
  Field make(const std::string& key, const std::string& unit, const std::string& doc) {
    Field f;
    f.key = key;
    f.unit = unit;
    f.doc = doc;
    f.rule = std::make_shared<ValueRule>();
    return f;
  }
  FieldRef push(Field f) {
    FieldRef ref(f.rule);
    items_.push_back(std::move(f));
    return ref;
  }
  static std::string name_of(const Field& f, const std::string& path) {
    return f.rule && !f.rule->label.empty() ? f.rule->label : detail::dotted(path, f.key);
  }
  static std::vector<std::string> split(const std::string& key) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (auto dot = key.find('.'); dot != std::string::npos; dot = key.find('.', start)) {
      parts.push_back(key.substr(start, dot - start));
      start = dot + 1;
    }
    parts.push_back(key.substr(start));
    return parts;
  }
  /// The names directly under prefix ("" = the top), in order.
  std::vector<std::string> top_keys(const std::string& prefix) const {
    std::vector<std::string> names;
    for (const auto& f : items_) {
      if (f.key.empty()) continue;
      std::string rest;
      if (prefix.empty())
        rest = f.key;
      else if (f.key.compare(0, prefix.size() + 1, prefix + ".") == 0)
        rest = f.key.substr(prefix.size() + 1);
      else
        continue;
      const std::string name = rest.substr(0, rest.find('.'));
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
    return names;
  }
  bool is_group(const std::string& key) const {
    for (const auto& f : items_)
      if (!f.key.empty() && f.key.compare(0, key.size() + 1, key + ".") == 0) return true;
    return false;
  }
  /// Unknown keys of the object at prefix (and below), one message per object.
  void report_unknown(const Json& node, const std::string& prefix, const std::string& path,
                      Violations& out) const {
    const auto names = top_keys(prefix);
    std::string unknown;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = detail::dotted(prefix, it.key());
      if (std::find(names.begin(), names.end(), it.key()) == names.end())
        unknown += (unknown.empty() ? "" : ", ") + detail::dotted(path, key);
      else if (is_group(key) && it->is_object())
        report_unknown(*it, key, path, out);
    }
    if (unknown.empty()) return;
    auto sorted = names;
    std::sort(sorted.begin(), sorted.end());
    std::string allowed;
    for (const auto& n : sorted) allowed += (allowed.empty() ? "" : ", ") + n;
    out.add("unknown configuration key " + unknown + "; allowed keys here: " + allowed);
  }

  std::vector<Field> items_;
};

template <class T>
std::string Range::must(bool& interval) const {
  const bool l = std::isfinite(lo), h = std::isfinite(hi);
  std::string text;
  interval = l && h;
  if (l && h)
    text = std::string("in ") + (lo_closed ? "[" : "(") + detail::bound_text<T>(lo) + ", " +
           detail::bound_text<T>(hi) + (hi_closed ? "]" : ")");
  else if (l)
    text = (lo_closed ? ">= " : "> ") + detail::bound_text<T>(lo);
  else if (h)
    text = (hi_closed ? "<= " : "< ") + detail::bound_text<T>(hi);
  else
    text = std::is_floating_point_v<T> ? "a finite number" : "a number";
  return text;
}

}  // namespace shearlab::core
