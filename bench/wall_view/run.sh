#!/usr/bin/env bash
# PIV on the DEM's own wall renders against the DEM's truth (issue 13, part 2):
# the error of the lab's measurement on bead images whose true motion is
# known, as a function of the final window size: vector rms error (px),
# the error of the mean |dVx/dy| map, and of the shear-zone widths at
# 30/50/70/90 % (px and bead diameters), with the PIV time per pair.
# Default input: the quick scene (data_samples/dem/quick.json, run once and
# reused). RUN=path/to/run.h5 takes a finished direct shear run with a wall
# view instead (a full-size one, say). Frames every EVERY (5) recorded
# frames, shear strain STRAIN (0.05:0.1).
# Environment: BUILD_DIR, OUT, RUN, EVERY, STRAIN, THREADS (2).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${BUILD_DIR:-$root/build-bench}"
cmake --build "$build" --target shearlab >/dev/null
bin="$build/app/shearlab"
out="${OUT:-$root/out/bench_wall_view}"
every="${EVERY:-5}"
strain="${STRAIN:-0.05:0.1}"
threads="${THREADS:-2}"
mkdir -p "$out"
run="${RUN:-$out/quick.h5}"
if [ ! -f "$run" ]; then
  echo "--- quick direct shear run with its wall view -> $run"
  "$bin" dem run "$root/data_samples/dem/quick.json" -o "$run" -q --threads "$threads"
fi
py=/usr/bin/python3
[ -x "$py" ] || py=python3
# label | piv flags | final window | final step (the truth's grid) | render flags
cases=(
  "default (64,32,16 @ 50 %)||16|8|"
  "beads preset (64,48,32 @ 75 %)|--preset beads|32|8|"
  "beads preset, 16-bit images|--preset beads|32|8|--set camera.bit_depth=16"
  "64,24 @ 75 %|--windows 64,24 --overlap 0.75|24|6|"
  "64,32 @ 75 %|--windows 64,32 --overlap 0.75|32|8|"
  "64,48 @ 75 %|--windows 64,48 --overlap 0.75|48|12|"
  "64 @ 75 %|--windows 64 --overlap 0.75|64|16|"
)
results="$out/results.txt"
: >"$results"
for c in "${cases[@]}"; do
  IFS='|' read -r label flags win step rflags <<<"$c"
  dir="$out/w$win-$(echo "$flags$rflags" | tr -dc 'a-z0-9' | head -c 24)"
  rm -rf "$dir"
  # shellcheck disable=SC2086
  "$bin" dem render "$run" -o "$dir/frames" --every "$every" --strain "$strain" -q \
    --set truth.window_px="$win" --set truth.step_px="$step" $rflags >/dev/null
  cal=$("$py" -c "import h5py,sys; f=h5py.File(sys.argv[1]); a=f.attrs; print(a['mm_per_px'], a['frame_interval_s'], a['shear_speed_mm_per_s'])" "$dir/frames/truth.h5")
  read -r mm dt vs <<<"$cal"
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$bin" piv "$dir/frames" -o "$dir/piv.h5" $flags --threads "$threads" -q \
    --mm-per-px "$mm" --frame-interval-s "$dt" --shear-speed-mm-per-s "$vs"
  t1=$(date +%s.%N)
  "$bin" strain "$dir/piv.h5" -o "$dir/strain_piv.h5" -q >/dev/null
  "$bin" strain "$dir/frames/truth.h5" -o "$dir/strain_truth.h5" -q >/dev/null
  "$py" "$here/compare.py" "$label" "$dir" "$t0" "$t1" | tee -a "$results"
done
echo "--- written to $results (run: $run, every $every frames, shear strain $strain, $threads threads)"
