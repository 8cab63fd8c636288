// Each subcommand registers itself on the root CLI11 app from its own file
// (app/cmd_<name>.cpp), so adding a command is adding a file and one line in
// main.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "shearlab/core/json_options.hpp"

namespace shearlab::app {

void register_config(CLI::App& root);
void register_synth(CLI::App& root);
void register_piv(CLI::App& root);
void register_strain(CLI::App& root);
void register_dem(CLI::App& root);
/// `shearlab dem sweep` (app/cmd_dem_sweep.cpp), added under the dem command.
void register_dem_sweep(CLI::App* dem_cmd);

/// Default configuration of a module as JSON ("piv", "strain", ...), the
/// same form --config accepts. Throws ConfigError for an unknown module.
core::Json default_config(const std::string& module);

/// The module's defaults, then preset (a partial JSON such as a named preset,
/// may be empty), then --config FILE (if given), then the --set overrides; the
/// result is what the module's from_json() maps onto its options.
core::Json load_config(const std::string& config_path, const std::vector<std::string>& overrides,
                       const std::string& module, const core::Json& preset = core::Json());

}  // namespace shearlab::app
