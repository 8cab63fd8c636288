// PLACEHOLDER: the strain module's owner replaces this file with the real command.
#include "commands.hpp"

namespace shearlab::app {

void register_strain(CLI::App& root) { (void)root; }

}  // namespace shearlab::app
