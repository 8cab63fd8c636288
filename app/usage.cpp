// Usage errors (CLI11 parse errors) as shearlab prints every error: one line
// "shearlab: error: <what>; see 'shearlab <command> --help'" and exit code 2.
#include <cctype>
#include <cstdio>

#include "commands.hpp"
#include "shearlab/core/error.hpp"

namespace shearlab::app {

namespace {

/// The subcommand being parsed when the error came: the deepest selected one.
const CLI::App* failing_command(const CLI::App& root) {
  const CLI::App* cmd = &root;
  while (!cmd->get_subcommands().empty()) cmd = cmd->get_subcommands().front();
  return cmd;
}

/// "shearlab dem run".
std::string command_path(const CLI::App* cmd) {
  std::string path = cmd->get_name();
  for (const CLI::App* p = cmd->get_parent(); p != nullptr; p = p->get_parent())
    path = p->get_name() + " " + path;
  return path;
}

std::string subcommand_names(const CLI::App* cmd) {
  std::string names;
  for (const CLI::App* sub : cmd->get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return names;
}

/// CLI11's messages start with a capital ("Could not convert"); ours do not.
std::string lower_first(std::string text) {
  if (!text.empty()) text[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(text[0])));
  return text;
}

/// "an integer" for CLI11's "INT", "a number" for "FLOAT"; "" if unknown.
std::string value_kind(const std::string& type_name) {
  if (type_name.rfind("UINT", 0) == 0) return "a non-negative integer";
  if (type_name.rfind("INT", 0) == 0) return "an integer";
  if (type_name.rfind("FLOAT", 0) == 0) return "a number";
  return "";
}

/// What went wrong, in words a user can act on.
std::string describe(const CLI::App* cmd, const CLI::ParseError& e) {
  // An unknown word or option is the real mistake even when CLI11 first
  // complains about a missing argument ("shearlab piv --foo").
  for (const CLI::App* c = cmd; c != nullptr; c = c->get_parent()) {
    const std::vector<std::string> extra = c->remaining();
    if (extra.empty()) continue;
    const std::string& word = extra.front();
    if (word.rfind('-', 0) == 0) return "unknown option " + word;
    if (!subcommand_names(c).empty() && c->get_subcommands().empty())
      return "unknown command '" + word + "': use one of " + subcommand_names(c);
    return "unexpected argument '" + word + "'";
  }
  const std::string what = one_line(e.what());
  if (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr && what.find("subcommand") != std::string::npos)
    return "a command is required: one of " + subcommand_names(cmd);
  if (dynamic_cast<const CLI::ConversionError*>(&e) != nullptr) {
    // "Could not convert: --threads = abc"
    const std::string prefix = "Could not convert: ";
    const auto eq = what.find(" = ");
    if (what.rfind(prefix, 0) == 0 && eq != std::string::npos) {
      const std::string name = what.substr(prefix.size(), eq - prefix.size());
      const CLI::Option* opt = cmd->get_option_no_throw(name);
      const std::string kind = opt ? value_kind(opt->get_type_name()) : "";
      if (!kind.empty()) return name + " = " + what.substr(eq + 3) + " is not " + kind;
    }
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr) {
    // "inputs is required": say what it is.
    const auto is = what.rfind(" is required");
    const CLI::Option* opt = is == std::string::npos ? nullptr : cmd->get_option_no_throw(what.substr(0, is));
    if (opt != nullptr && !opt->get_description().empty())
      return what + ": " + lower_first(one_line(opt->get_description()));
  }
  return lower_first(what);
}

}  // namespace

int report_parse_error(const CLI::App& root, const CLI::ParseError& e) {
  // --help and --version are "errors" to CLI11 that exit 0 after printing to stdout.
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return root.exit(e);
  const CLI::App* cmd = failing_command(root);
  const std::string path = command_path(cmd);
  std::string what = describe(cmd, e);
  if (cmd != &root) what = path.substr(root.get_name().size() + 1) + ": " + what;
  std::fprintf(stderr, "%s: error: %s; see '%s --help'\n", root.get_name().c_str(), what.c_str(),
               path.c_str());
  return 2;
}

void parse_range(const std::string& text, const std::string& flag, double& lo, double& hi) {
  const auto c = text.find(':');
  try {
    if (c == std::string::npos) throw std::invalid_argument("no colon");
    std::size_t used = 0;
    lo = std::stod(text.substr(0, c), &used);
    if (used != c) throw std::invalid_argument("trailing text");
    const std::string rest = text.substr(c + 1);
    hi = std::stod(rest, &used);
    if (used != rest.size()) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw ConfigError(flag + " '" + text + "' must be LO:HI, two numbers, e.g. 0.15:0.16");
  }
}

}  // namespace shearlab::app
