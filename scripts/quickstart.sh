#!/usr/bin/env bash
# The README's first command: installs what is missing, builds in Release and
# runs the main job on the bundled data_samples/:
#   bead images -> PIV displacement fields (HDF5 + quiver/contour PNGs)
#   -> incremental Green-Lagrange strain, ZELs and shear-zone maps;
#   a reduced DEM direct shear test (chains poured, tapped, consolidated,
#   sheared; data_samples/dem/quick.json) -> HDF5 + CSV + the paper's
#   stress-ratio figures.
# Results go to out/ (override with SHEARLAB_OUT). Running it again resumes:
# finished PIV pairs are skipped, derived maps are redrawn.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
BIN=${SHEARLAB_BUILD_DIR:-build}/app/shearlab
OUT=${SHEARLAB_OUT:-out}
mkdir -p "$OUT"

echo "== PIV: data_samples/beads_shear -> $OUT/piv.h5" >&2
"$BIN" piv data_samples/beads_shear --preset beads -o "$OUT/piv.h5" --png "$OUT/piv_png"

echo "== strain: $OUT/piv.h5 -> $OUT/strain.h5" >&2
"$BIN" strain "$OUT/piv.h5" -o "$OUT/strain.h5" --png "$OUT/strain_png" --force

echo "== DEM direct shear (reduced box, N = 1 and 4): $OUT/dem/" >&2
# The sweep skips finished runs and continues interrupted ones, so a second
# call only redraws the figures.
"$BIN" dem sweep data_samples/dem/quick.json -o "$OUT/dem" --N 1,4 --sigma-kpa 30 --threads 1 --analyze

echo "shearlab: results in $OUT/ (piv.h5, strain.h5, piv_png/, strain_png/, dem/)" >&2
