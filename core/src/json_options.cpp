#include "shearlab/core/json_options.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace shearlab::core {

namespace {

/// Follows the SAX events to the value a parse error stops at, so that a
/// message can name its key ("time.dt_s", "walls[2].normal[0]"); builds no
/// document.
class ErrorLocator {
 public:
  bool null() { return value(); }
  bool boolean(bool) { return value(); }
  bool number_integer(Json::number_integer_t) { return value(); }
  bool number_unsigned(Json::number_unsigned_t) { return value(); }
  bool number_float(Json::number_float_t, const Json::string_t&) { return value(); }
  bool string(Json::string_t&) { return value(); }
  bool binary(Json::binary_t&) { return value(); }
  bool start_object(std::size_t) {
    stack_.push_back({false, "", 0});
    return true;
  }
  bool key(Json::string_t& k) {
    stack_.back().key = k;
    return true;
  }
  bool end_object() {
    stack_.pop_back();
    return value();
  }
  bool start_array(std::size_t) {
    stack_.push_back({true, "", 0});
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return value();
  }
  bool parse_error(std::size_t position, const std::string& token, const nlohmann::json::exception&) {
    position_ = position;
    token_ = token;
    for (const Frame& f : stack_)
      path_ += f.array ? "[" + std::to_string(f.index) + "]" : (path_.empty() ? "" : ".") + f.key;
    return false;
  }

  std::size_t position() const { return position_; }
  const std::string& token() const { return token_; }
  const std::string& path() const { return path_; }

 private:
  struct Frame {
    bool array;
    std::string key;
    std::size_t index;
  };
  bool value() {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().index;
    return true;
  }
  std::vector<Frame> stack_;
  std::size_t position_ = 0;
  std::string token_, path_;
};

/// "line L, column C" of a byte offset.
std::string line_and_column(const std::string& text, std::size_t byte) {
  std::size_t line = 1, col = 1;
  for (std::size_t k = 0; k < byte && k < text.size(); ++k) {
    if (text[k] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

constexpr const char* kBeyondDouble = "is beyond the largest number a double holds (about 1.8e308)";

}  // namespace

Json load_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open config file '" + path + "': check the path");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError("invalid JSON in '" + path + "' at " + line_and_column(text, e.byte) +
                      ": fix the syntax (" + e.what() + ")");
  } catch (const nlohmann::json::out_of_range& e) {
    // A number too large for a double (1e999): the DOM parser's exception
    // has no position, so parse again to find it and its key.
    ErrorLocator where;
    Json::sax_parse(text, &where);
    const std::size_t start =
        where.position() >= where.token().size() ? where.position() - where.token().size() : 0;
    throw ConfigError("number out of range in '" + path + "' at " + line_and_column(text, start) +
                      (where.path().empty() ? "" : " (key " + where.path() + ")") + ": " + where.token() +
                      " " + kBeyondDouble + ": write a smaller number");
  }
}

namespace {

std::string dotted(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

/// "a.b.0" or "a.b[0]" (the spelling of list entries in messages) -> a, b, 0.
std::vector<std::string> split_path(std::string path) {
  for (auto open = path.find('['); open != std::string::npos; open = path.find('[', open)) {
    const auto close = path.find(']', open);
    if (close == std::string::npos || (close + 1 < path.size() && path[close + 1] != '.')) break;
    path = path.substr(0, open) + "." + path.substr(open + 1, close - open - 1) + path.substr(close + 1);
  }
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    parts.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

std::string key_list(const Json& object) {
  std::string keys;
  for (auto it = object.begin(); it != object.end(); ++it) keys += (keys.empty() ? "" : ", ") + it.key();
  return keys;
}

/// The key of "key.path=value" without the module prefix, and the value text.
std::pair<std::string, std::string> split_assignment(const std::string& assignment, const std::string& root) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "' must have the form key=value, e.g. --set " +
                      dotted(root, "key.path") + "=3");
  std::string key = assignment.substr(0, eq);
  if (!root.empty() && key.rfind(root + ".", 0) == 0) key.erase(0, root.size() + 1);
  return {key, assignment.substr(eq + 1)};
}

/// The node at parts, or nullptr if there is none (objects only).
const Json* find_path(const Json& j, std::vector<std::string>::const_iterator first,
                      std::vector<std::string>::const_iterator last) {
  const Json* node = &j;
  for (; first != last; ++first) {
    if (!node->is_object() || !node->contains(*first)) return nullptr;
    node = &(*node)[*first];
  }
  return node;
}

/// "what --set <key> names does not exist": the keys that do, and, if the
/// path is another module's spelling of a key of this one, that spelling.
[[noreturn]] void throw_unknown_key(const std::string& assignment, const Json& j, const Json& parent,
                                    const std::string& parent_name, const std::string& key,
                                    const std::vector<std::string>& parts, const std::string& root) {
  std::string message =
      "--set " + assignment + ": " + dotted(parent_name, key) + " is not a configuration key";
  if (&parent == &j && !root.empty() && parts.size() > 1 && find_path(j, parts.begin() + 1, parts.end())) {
    std::string rest;
    for (auto it = parts.begin() + 1; it != parts.end(); ++it) rest = dotted(rest, *it);
    throw ConfigError("--set " + assignment + ": this command reads " + root + " keys, not " + key +
                      " keys: write --set " + root + "." + rest + "=...");
  }
  message += "; the keys " + (parent_name.empty() ? std::string("are ") : "of " + parent_name + " are ") +
             key_list(parent);
  if (!root.empty()) message += " (every key: 'shearlab config --defaults " + root + "')";
  throw ConfigError(message);
}

/// Refuses a value whose JSON type cannot replace prior's: a group of keys,
/// a list, true/false or a number. Strings (and a string for a number: some
/// keys take "centre") are left to the module's reader.
void check_replacement(const Json& prior, const Json& value, const std::string& name,
                       const std::string& text) {
  bool ok = true;
  std::string fix;
  if (prior.is_object()) {
    ok = value.is_object();
    if (!prior.empty())
      fix = "one key at a time, e.g. --set " + name + "." + prior.begin().key() + "=" + prior.begin()->dump();
  } else if (prior.is_array()) {
    ok = value.is_array();
    try {
      const Json list = Json::parse("[" + text + "]");
      fix = "--set " + name + "=" + list.dump();
    } catch (const std::exception&) {
      // no obvious fix
    }
  } else if (prior.is_boolean()) {
    ok = value.is_boolean();
  } else if (prior.is_number()) {
    ok = value.is_number() || value.is_string();
  }
  if (!ok) throw ConfigError(wrong_type_message(name, value, expected_form(prior), fix));
}

/// "integers", "numbers", ... for the elements of a non-empty list.
std::string element_kinds(const Json& list) {
  auto all = [&](auto pred) { return std::all_of(list.begin(), list.end(), pred); };
  if (all([](const Json& e) { return e.is_number_integer(); })) return "integers";
  if (all([](const Json& e) { return e.is_number(); })) return "numbers";
  if (all([](const Json& e) { return e.is_string(); })) return "strings";
  if (all([](const Json& e) { return e.is_boolean(); })) return "true/false values";
  if (all([](const Json& e) { return e.is_array(); })) return "lists";
  if (all([](const Json& e) { return e.is_object(); })) return "groups of keys";
  return "values";
}

}  // namespace

std::string override_key(const std::string& assignment, const std::string& root) {
  return dotted(root, split_assignment(assignment, root).first);
}

void apply_override(Json& j, const std::string& assignment, const std::string& root) {
  const auto [key, text] = split_assignment(assignment, root);
  const std::vector<std::string> parts = split_path(key);
  Json* node = &j;
  std::string walked = root;
  for (const std::string& part : parts) {
    if (node->is_object()) {
      if (!node->contains(part)) throw_unknown_key(assignment, j, *node, walked, part, parts, root);
      node = &(*node)[part];
    } else if (node->is_array()) {
      const bool digits = !part.empty() && part.find_first_not_of("0123456789") == std::string::npos;
      if (!digits || std::stoull(part) >= node->size())
        throw ConfigError("--set " + assignment + ": " + walked + " is a list of " +
                          std::to_string(node->size()) + " entries" +
                          (node->empty() ? ": set it whole, e.g. --set " + walked + "=[...]"
                                         : ", index it 0 to " + std::to_string(node->size() - 1)));
      node = &(*node)[std::stoull(part)];
    } else {
      throw ConfigError("--set " + assignment + ": " + walked +
                        " is a single value, not a group of keys: write --set " + walked + "=...");
    }
    walked = dotted(walked, part);
  }
  Json value;
  try {
    value = Json::parse(text);
  } catch (const nlohmann::json::out_of_range&) {
    throw ConfigError("--set " + assignment + ": " + text + " " + kBeyondDouble + ": write a smaller number");
  } catch (const std::exception&) {
    value = text;
  }
  check_replacement(*node, value, walked, text);
  *node = value;
}

bool is_whole_number(const Json& value) {
  if (value.is_number_integer()) return true;
  if (!value.is_number_float()) return false;
  const double v = value.get<double>();
  return std::isfinite(v) && std::trunc(v) == v && std::abs(v) < 9.0e18;
}

std::string expected_form(const Json& example, const std::string& kind) {
  std::string form = kind;
  if (form.empty()) {
    if (example.is_boolean())
      form = "true or false";
    else if (example.is_number_integer())
      form = "an integer";
    else if (example.is_number())
      form = "a number";
    else if (example.is_string())
      form = "a string";
    else if (example.is_array())
      form = example.empty() ? "a list" : "a list of " + element_kinds(example);
    else if (example.is_object())
      form = "a group of keys (" + key_list(example) + ")";
    else
      form = "a value of the form 'shearlab config --defaults' shows";
  }
  // An example helps where the form leaves the value open; short ones only.
  const bool shows = example.is_number() || (example.is_string() && !example.get<std::string>().empty()) ||
                     (example.is_array() && !example.empty());
  const std::string text = example.dump();
  if (shows && text.size() <= 60) form += " such as " + text;
  return form;
}

std::string wrong_type_message(const std::string& name, const Json& value, const std::string& expected,
                               const std::string& fix) {
  return name + " = " + to_message(value) + " has the wrong type: expected " + expected +
         (fix.empty() ? "" : " (write " + fix + ")");
}

std::string to_message(const Json& value) {
  // A long list (149 coordinates) would bury the message: its start and its length.
  std::string text = value.dump();
  if (text.size() <= 80) return text;
  if (value.is_array()) return text.substr(0, 60) + "... (" + std::to_string(value.size()) + " entries)";
  return text.substr(0, 77) + "...";
}

JsonReader::JsonReader(const Json& object, std::string path)
    : object_(object.is_null() ? Json::object() : object), path_(std::move(path)) {
  if (!object_.is_object())
    throw ConfigError((path_.empty() ? std::string("configuration") : path_) +
                      " must be a JSON object, got " + to_message(object_));
}

bool JsonReader::has(const std::string& key) const { return object_.contains(key); }

JsonReader JsonReader::child(const std::string& key) {
  used_.insert(key);
  auto it = object_.find(key);
  if (it == object_.end()) return JsonReader(Json::object(), qualified(key));
  return JsonReader(*it, qualified(key));
}

std::string JsonReader::qualified(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void JsonReader::finish() const {
  std::string unknown;
  for (auto it = object_.begin(); it != object_.end(); ++it)
    if (!used_.count(it.key())) unknown += (unknown.empty() ? "" : ", ") + qualified(it.key());
  if (unknown.empty()) return;
  std::string allowed;
  for (const auto& k : used_) allowed += (allowed.empty() ? "" : ", ") + k;
  throw ConfigError("unknown configuration key " + unknown + "; allowed keys here: " + allowed);
}

}  // namespace shearlab::core
