// shearlab config: print default configurations.
#include <iostream>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/dem/direct_shear.hpp"
#include "shearlab/dem/scene.hpp"
#include "shearlab/piv/options.hpp"
#include "shearlab/strain/options.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::app {

// Each module adds its branch here (module name -> its defaults as JSON).
core::Json default_config(const std::string& module) {
  if (module == "synth") return synth::default_synth_config_json();
  if (module == "piv") return piv::to_json(piv::PivOptions{});
  if (module == "strain") return strain::to_json(strain::StrainOptions{});
  if (module == "dem") return dem::to_json(dem::Scene{});
  if (module == "direct_shear") return dem::to_json(dem::DirectShearOptions{});
  throw ConfigError("unknown module '" + module + "' for --defaults");
}

core::Json load_config(const std::string& config_path, const std::vector<std::string>& overrides,
                       const std::string& module, const core::Json& preset) {
  core::Json j = default_config(module);
  if (!preset.is_null()) j.merge_patch(preset);
  if (!config_path.empty()) {
    core::Json user = core::load_json_file(config_path);
    if (!user.is_object()) throw ConfigError("config file '" + config_path + "' must hold a JSON object");
    // merge_patch keeps unknown keys, so the module's reader still rejects them.
    j.merge_patch(user);
  }
  for (const auto& o : overrides) core::apply_override(j, o);
  return j;
}

void register_config(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "config", "Print a module's default configuration as JSON (edit it, pass it back with --config)");
  auto module = std::make_shared<std::string>();
  cmd->add_option("--defaults", *module,
                  "Module whose defaults to print: piv, synth, strain, dem, direct_shear")
      ->required();
  cmd->callback([module] { std::cout << default_config(*module).dump(2) << "\n"; });
}

}  // namespace shearlab::app
