// PLACEHOLDER: the synth module's owner replaces this file with the real command.
#include "commands.hpp"

namespace shearlab::app {

void register_synth(CLI::App& root) { (void)root; }

}  // namespace shearlab::app
