// shearlab: one command line for granular shear experiments.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "commands.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"

namespace {

/// OpenMP threads wait for each other at every barrier of a DEM step. libgomp
/// spins for about 300,000 iterations before it sleeps, which costs nothing
/// on idle cores but starves a thread whose core is busy (2.4-3.4x slower with
/// one other busy process on 2 cores). A short spin (1,000) keeps the idle
/// speed (-2 %) and recovers most of the loss (docs/dem.md, "Speed"). libgomp
/// reads its settings before main(), so they are set by starting the program
/// again, once; a user's own OMP_WAIT_POLICY or GOMP_SPINCOUNT is kept.
void restart_with_short_openmp_spin(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  if (setenv("GOMP_SPINCOUNT", "1000", 1) != 0) return;
  execv("/proc/self/exe", argv);  // returns only on failure: then run as we are
}

}  // namespace

int main(int argc, char** argv) {
  restart_with_short_openmp_spin(argv);
  CLI::App app{"shearlab: granular shear experiments, from images to physics.", "shearlab"};
  app.footer(
      "Start here (bundled bead images, their strain, a DEM direct shear test and its wall view):\n"
      "  shearlab piv data_samples/beads_shear --preset beads -o out/piv.h5 --png out/piv_png\n"
      "  shearlab strain out/piv.h5 -o out/strain.h5 --png out/strain_png\n"
      "  shearlab dem run data_samples/dem/quick.json -o out/quick.h5 --csv out/quick.csv\n"
      "  shearlab dem render out/quick.h5 -o out/wall   (the run seen through the lab's camera)\n"
      "  (all of it, up to a DEM-against-experiment report: scripts/quickstart.sh)\n"
      "Run 'shearlab <command> --help' for the options of each command.");
  app.require_subcommand(1);
  app.set_version_flag("--version", shearlab::core::code_version());
  // In the order of the work: images, fields, strain, simulation, settings.
  shearlab::app::register_synth(app);
  shearlab::app::register_piv(app);
  shearlab::app::register_strain(app);
  shearlab::app::register_dem(app);
  shearlab::app::register_compare(app, argc, argv);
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
