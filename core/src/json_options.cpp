#include "shearlab/core/json_options.hpp"

#include <fstream>
#include <sstream>

namespace shearlab::core {

Json load_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open config file '" + path + "': check the path");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Convert the byte offset into line:column for the user.
    std::size_t line = 1, col = 1;
    for (std::size_t k = 0; k < e.byte && k < text.size(); ++k) {
      if (text[k] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw ConfigError("invalid JSON in '" + path + "' at line " + std::to_string(line) +
                      ", column " + std::to_string(col) + ": fix the syntax (" + e.what() + ")");
  }
}

void apply_override(Json& j, const std::string& assignment) {
  auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "' must have the form key.path=value");
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  Json* node = &j;
  std::string walked;
  std::size_t start = 0;
  while (true) {
    auto dot = path.find('.', start);
    std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    walked += (walked.empty() ? "" : ".") + key;
    if (!node->is_object() || !node->contains(key))
      throw ConfigError("--set " + path + ": key '" + walked +
                        "' does not exist in the configuration (see 'shearlab config --defaults')");
    node = &(*node)[key];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  Json value;
  try {
    value = Json::parse(text);
  } catch (const std::exception&) {
    value = text;
  }
  *node = value;
}

std::string to_message(const Json& value) { return value.dump(); }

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
