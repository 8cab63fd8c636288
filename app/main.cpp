// shearlab: one command line for granular shear experiments.
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "shearlab: granular shear experiments from images to physics.\n"
      "  synth   write synthetic particle/bead images with a known displacement field\n"
      "  piv     cross-correlate image pairs or folders into displacement fields\n"
      "  strain  Green-Lagrange strain, principal strains, ZELs and shear zones\n"
      "  dem     discrete-element simulation of bead chains\n"
      "  config  print default configurations as JSON\n"
      "Run 'shearlab <command> --help' for the options of each command.",
      "shearlab"};
  app.require_subcommand(1);
  app.set_version_flag("--version", shearlab::core::code_version());
  shearlab::app::register_config(app);
  shearlab::app::register_synth(app);
  shearlab::app::register_piv(app);
  shearlab::app::register_strain(app);
  shearlab::app::register_dem(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const shearlab::Error& e) {
    std::fprintf(stderr, "shearlab: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shearlab: internal error: %s (please report it with the command line)\n",
                 shearlab::one_line(e.what()).c_str());
    return 3;
  }
  return 0;
}
