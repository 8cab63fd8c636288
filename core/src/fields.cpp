#include "shearlab/core/fields.hpp"

namespace shearlab::core {

void Violations::add(const std::string& message) { messages_.push_back(one_line(message)); }

void Violations::append(const Violations& other) {
  messages_.insert(messages_.end(), other.messages_.begin(), other.messages_.end());
}

void Violations::throw_if_any(const std::string& where) const {
  if (messages_.empty()) return;
  if (messages_.size() == 1) throw ConfigError(messages_.front());
  // One line (the CLI's contract), numbered so that messages with their own
  // "; " stay apart; a screenful at most.
  constexpr std::size_t kShown = 20;
  std::string text = std::to_string(messages_.size()) + " invalid values in " + where + ":";
  for (std::size_t k = 0; k < messages_.size() && k < kShown; ++k)
    text += (k ? "; (" : " (") + std::to_string(k + 1) + ") " + messages_[k];
  if (messages_.size() > kShown) text += "; and " + std::to_string(messages_.size() - kShown) + " more";
  throw ConfigError(text);
}

Range Range::or_off(double value, const std::string& meaning) const {
  Range r = *this;
  r.has_off = true;
  r.off_value = value;
  r.off_meaning = meaning;
  return r;
}

Range Range::hint(const std::string& text) const {
  Range r = *this;
  r.why = text;
  return r;
}

bool Range::contains(double v) const {
  return (lo_closed ? v >= lo : v > lo) && (hi_closed ? v <= hi : v < hi);
}

std::string Range::suffix() const {
  std::string s;
  if (!why.empty()) s += "; " + why;
  if (has_off) {
    std::ostringstream os;
    os << "; or " << off_value << " " << off_meaning;
    s += os.str();
  }
  return s;
}

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
Range make(double lo, double hi, bool lo_closed, bool hi_closed) {
  Range r;
  r.lo = lo;
  r.hi = hi;
  r.lo_closed = lo_closed;
  r.hi_closed = hi_closed;
  return r;
}
}  // namespace

Range closed(double lo, double hi) { return make(lo, hi, true, true); }
Range closed_open(double lo, double hi) { return make(lo, hi, true, false); }
Range open_closed(double lo, double hi) { return make(lo, hi, false, true); }
Range open(double lo, double hi) { return make(lo, hi, false, false); }
Range at_least(double lo) { return make(lo, kInf, true, true); }
Range above(double lo) { return make(lo, kInf, false, true); }
Range any_finite() { return make(-kInf, kInf, true, true); }

FieldRef& FieldRef::sizes(std::vector<std::size_t> allowed, std::string must) {
  rule_->sizes = std::move(allowed);
  rule_->size_must = std::move(must);
  return *this;
}

FieldRef& FieldRef::min_size(std::size_t n, std::string must) {
  rule_->min_size = n;
  rule_->size_must = std::move(must);
  return *this;
}

FieldRef& FieldRef::max_size(std::size_t n, std::string must) {
  rule_->max_size = n;
  rule_->size_must = std::move(must);
  return *this;
}

namespace detail {

std::string dotted(const std::string& path, const std::string& key) {
  if (path.empty()) return key;
  if (key.empty()) return path;
  return path + "." + key;
}

std::string join_or(const std::vector<std::string>& words) {
  std::string text;
  for (std::size_t k = 0; k < words.size(); ++k)
    text += (k == 0 ? "" : k + 1 == words.size() ? " or " : ", ") + words[k];
  return text;
}

bool size_allowed(std::size_t size, const ValueRule& rule) {
  if (!rule.sizes.empty()) return std::find(rule.sizes.begin(), rule.sizes.end(), size) != rule.sizes.end();
  return size >= rule.min_size && size <= rule.max_size;
}

namespace {
std::string entries(std::size_t n) { return std::to_string(n) + (n == 1 ? " entry" : " entries"); }

std::string size_phrase(const ValueRule& rule) {
  if (!rule.sizes.empty()) {
    std::vector<std::string> words;
    for (auto n : rule.sizes) words.push_back(std::to_string(n));
    return join_or(words) + " entries";
  }
  if (rule.max_size == std::numeric_limits<std::size_t>::max()) return "at least " + entries(rule.min_size);
  if (rule.min_size == 0) return "at most " + entries(rule.max_size);
  return std::to_string(rule.min_size) + " to " + entries(rule.max_size);
}
}  // namespace

std::string size_violation(const std::string& name, const Json& value, std::size_t size,
                           const ValueRule& rule) {
  (void)size;
  const std::string must = rule.size_must.empty() ? "have " + size_phrase(rule) : rule.size_must;
  return name + " = " + to_message(value) + " is invalid: must " + must;
}

std::string allowed_text(const std::string& kind, const ValueRule& rule, const std::string& bounds) {
  std::string text = kind;
  const bool list = kind.rfind("list", 0) == 0;
  if (!rule.one_of.empty()) {
    std::vector<std::string> words;
    for (long long k : rule.one_of) words.push_back(std::to_string(k));
    text += " " + join_or(words);
  } else if (!bounds.empty()) {
    text += (list ? ", each " : " ") + bounds;
    if (rule.range.has_off) {
      std::ostringstream os;
      os << " or " << rule.range.off_value;
      text += os.str();
    }
  }
  if (list &&
      (!rule.sizes.empty() || rule.min_size > 0 || rule.max_size != std::numeric_limits<std::size_t>::max()))
    text += "; " + size_phrase(rule);
  if (rule.not_empty) text += ", not empty";
  return text;
}

}  // namespace detail
}  // namespace shearlab::core
