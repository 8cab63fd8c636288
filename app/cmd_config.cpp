// shearlab config: print default configurations.
#include <algorithm>
#include <iostream>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/dem/direct_shear.hpp"
#include "shearlab/dem/scene.hpp"
#include "shearlab/piv/options.hpp"
#include "shearlab/strain/options.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::app {

std::vector<std::string> config_modules() { return {"synth", "piv", "strain", "dem", "direct_shear"}; }

namespace {

std::string module_list() {
  std::string names;
  for (const auto& m : config_modules()) names += (names.empty() ? "" : ", ") + m;
  return names;
}

}  // namespace

// Each module adds its branch here (module name -> its defaults as JSON) and
// its name to config_modules().
core::Json default_config(const std::string& module) {
  if (module == "synth") return synth::default_synth_config_json();
  if (module == "piv") return piv::to_json(piv::PivOptions{});
  if (module == "strain") return strain::to_json(strain::StrainOptions{});
  if (module == "dem") return dem::to_json(dem::Scene{});
  if (module == "direct_shear") return dem::to_json(dem::DirectShearOptions{});
  throw ConfigError("unknown module '" + module + "': use one of " + module_list());
}

core::Json load_config(const std::string& config_path, const std::vector<std::string>& overrides,
                       const std::string& module, const core::Json& preset) {
  core::Json j = default_config(module);
  if (!preset.is_null()) j.merge_patch(preset);
  if (!config_path.empty()) {
    core::require_input_file(config_path, "a JSON config file");
    core::Json user = core::load_json_file(config_path);
    if (!user.is_object()) throw ConfigError("config file '" + config_path + "' must hold a JSON object");
    // merge_patch keeps unknown keys, so the module's reader still rejects them.
    j.merge_patch(user);
  }
  for (const auto& o : overrides) core::apply_override(j, o, module);
  return j;
}

void register_config(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "config", "Print a module's default configuration as JSON, to edit and pass back with --config");
  cmd->footer("Modules: " + module_list() +
              ".\nExample: shearlab config --defaults piv > piv.json; shearlab piv frames/ -o f.h5 --config "
              "piv.json\nEvery key is also a --set key, spelled as errors print it: --set piv.overlap=0.75.");
  auto module = std::make_shared<std::string>();
  cmd->add_option("--defaults", *module, "Module whose defaults to print: " + module_list())
      ->type_name("MODULE");
  cmd->callback([module] {
    // Usage errors (CLI11's), so they end with "see 'shearlab config --help'".
    if (module->empty())
      throw CLI::RequiredError("--defaults MODULE is required, MODULE one of " + module_list() +
                                   " (e.g. shearlab config --defaults piv)",
                               CLI::ExitCodes::RequiredError);
    const auto names = config_modules();
    if (std::find(names.begin(), names.end(), *module) == names.end())
      throw CLI::ValidationError("--defaults " + *module, "unknown module, use one of " + module_list());
    std::cout << default_config(*module).dump(2) << "\n";
  });
}

}  // namespace shearlab::app
