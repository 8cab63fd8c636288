// shearlab: one command line for granular shear experiments.
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"

int main(int argc, char** argv) {
  CLI::App app{"shearlab: granular shear experiments, from images to physics.", "shearlab"};
  app.footer(
      "Start here (bundled bead images, then the strain of the result, then a DEM direct shear test):\n"
      "  shearlab piv data_samples/beads_shear --preset beads -o out/piv.h5 --png out/piv_png\n"
      "  shearlab strain out/piv.h5 -o out/strain.h5 --png out/strain_png\n"
      "  shearlab dem run data_samples/dem/quick.json -o out/quick.h5 --csv out/quick.csv\n"
      "Run 'shearlab <command> --help' for the options of each command.");
  app.require_subcommand(1);
  app.set_version_flag("--version", shearlab::core::code_version());
  // In the order of the work: images, fields, strain, simulation, settings.
  shearlab::app::register_synth(app);
  shearlab::app::register_piv(app);
  shearlab::app::register_strain(app);
  shearlab::app::register_dem(app);
  shearlab::app::register_config(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return shearlab::app::report_parse_error(app, e);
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
