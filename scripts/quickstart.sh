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
# call only redraws the figures. A run that another version wrote with other
# defaults stops it with a one-line error naming the key: delete $OUT/dem then.
"$BIN" dem sweep data_samples/dem/quick.json -o "$OUT/dem" --N 1,4 --sigma-kpa 30 --threads 1 --analyze

echo "== DEM wall view: the N = 4 run seen through the camera -> $OUT/wall/, PIV of it, strain" >&2
# Every 5th recorded frame (0.005 shear strain apart, ~0.6 px at the moving
# half), over gamma 0.05-0.1; the truth (the beads' own displacement as the
# camera sees it) is written beside the frames on the beads preset's grid.
"$BIN" dem render "$OUT/dem/N4_30kPa.h5" -o "$OUT/wall" --every 5 --strain 0.05:0.1 --force -q \
  --set truth.window_px=32 --set truth.step_px=8 >/dev/null
"$BIN" piv "$OUT/wall" -o "$OUT/wall_piv.h5" --preset beads --calibration-from "$OUT/wall/truth.h5" --force -q
"$BIN" strain "$OUT/wall_piv.h5" -o "$OUT/wall_strain.h5" --png "$OUT/wall_strain_png" --force -q
"$BIN" strain "$OUT/wall/truth.h5" -o "$OUT/wall_truth_strain.h5" --png "$OUT/wall_truth_strain_png" --force -q

echo "== compare: DEM seed 2, rendered and measured by PIV, plays the experiment against the N = 4 run" >&2
# There is no lab data in the repository: a second seed of the same scene,
# seen through the camera and measured as the lab would, stands in for one
# (its series CSV read as a sensor log through the column mapping of
# data_samples/compare/dem_as_experiment.json). Labelled so in the report.
mkdir -p "$OUT/compare"
if [ ! -f "$OUT/compare/seed2.h5" ]; then
  "$BIN" dem run data_samples/dem/quick.json -o "$OUT/compare/seed2.h5" --csv "$OUT/compare/seed2_series.csv" \
    --set sample.seed=2 --threads 1 --resume -q
fi
"$BIN" dem render "$OUT/compare/seed2.h5" -o "$OUT/compare/seed2_frames" --every 5 --force -q \
  --set truth.window_px=32 --set truth.step_px=8 >/dev/null
"$BIN" piv "$OUT/compare/seed2_frames" -o "$OUT/compare/seed2_piv.h5" --preset beads --force -q \
  --calibration-from "$OUT/compare/seed2_frames/truth.h5"
cp data_samples/compare/dem_as_experiment.json "$OUT/compare/experiment.json"
"$BIN" compare --exp "$OUT/compare/experiment.json" --dem "$OUT/dem/N4_30kPa.h5" -o "$OUT/report" \
  --profile-strain 0.05:0.1 --zone-strain 0.05:0.1 --force >/dev/null

echo "shearlab: results in $OUT/ (piv.h5, strain.h5, piv_png/, strain_png/, dem/, wall/, wall_piv.h5," >&2
echo "  wall_strain.h5 and wall_truth_strain.h5 with their maps, compare/, and the report: $OUT/report/index.html)" >&2
