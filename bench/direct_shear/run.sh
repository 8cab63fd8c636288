#!/usr/bin/env bash
# Direct shear benchmark (issue 5): the wall time of full-size runs from
# preparation to gamma = 0.2, and the box-size effect on the curves, from the
# same scenes in a full-size (60 x 60 x 40 mm) and a half-size (30 x 30 x 20 mm)
# box. Runs go through `shearlab dem sweep`, so finished runs are reused: set
# FORCE=1 for fresh timings. Takes about 45 min on 2 idle cores the first time.
# Environment: BUILD_DIR, THREADS (2), NS (1,12), SIGMAS_KPA (30), OUT.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${BUILD_DIR:-$root/build-bench}"
cmake --build "$build" --target shearlab >/dev/null
bin="$build/app/shearlab"
out="${OUT:-$root/out/bench_direct_shear}"
threads="${THREADS:-2}"
ns="${NS:-1,12}"
sigmas="${SIGMAS_KPA:-30}"
force=()
if [ "${FORCE:-0}" = 1 ]; then force=(--force); fi
base="$root/data_samples/dem/direct_shear_N1_30kPa.json"
mkdir -p "$out"
echo "--- full size 60 x 60 x 40 mm, N = $ns, sigma_n = $sigmas kPa, $threads threads"
"$bin" dem sweep "$base" -o "$out/full" --N "$ns" --sigma-kpa "$sigmas" --threads "$threads" -q "${force[@]}"
echo "--- half size 30 x 30 x 20 mm"
"$bin" dem sweep "$base" -o "$out/half" --N "$ns" --sigma-kpa "$sigmas" --threads "$threads" -q "${force[@]}" \
  --set box.length_m=0.03 --set box.width_m=0.03 --set box.depth_m=0.02
echo "--- size effect (rows: full, then half; wall_s = preparation + shearing to gamma = 0.2)"
for size in full half; do
  awk -F, -v size="$size" 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
    { printf "%-5s N=%-3s sigma=%-4s kPa  beads %6d  packing %.3f  peak eta %.3f at gamma %.3f  eta(0.2) %.3f  hardening %+.3f  final dilatancy %+.3f  I_max %.2e  wall %.0f s\n",
        size, $c["N"], $c["normal_stress_kPa"], $c["beads"], $c["packing_fraction"], $c["peak_stress_ratio"],
        $c["strain_at_peak"], $c["final_stress_ratio"], $c["hardening"], $c["final_dilatancy"],
        $c["max_inertial_number"], $c["wall_s"] }' "$out/$size/summary.csv"
done
echo "--- rate by stage (particle-steps/s = beads x steps / wall s of the stage; the target for the shear stage"
echo "    of the full-size production sample is >= 1.5e7 on 2 threads, issue 10)"
# Debian's python3 has python3-h5py (scripts/deps.sh); a python3 earlier on PATH (pyenv) may not.
py=/usr/bin/python3
[ -x "$py" ] || py=python3
"$py" - "$out" <<'PY'
import glob, os, sys
import h5py
for path in sorted(glob.glob(os.path.join(sys.argv[1], "*", "*.h5"))):
    with h5py.File(path, "r") as f:
        g = f["direct_shear"].attrs
        dt = float(f["info"].attrs["dt_s"])
        beads = int(g["beads"])
        wall = list(g["wall_s_by_stage_this_invocation"])
        series = f["direct_shear/series"]
        sim = [float(g["pour_s"]), float(g["tap_s"]), float(g["consolidation_s"]),
               float(series["time_s"][-1] - series["time_s"][0])]
        parts = []
        for name, s, w in zip(("pour", "tap", "consolidate", "shear"), sim, wall):
            rate = beads * s / dt / w if w > 0 else float("nan")
            parts.append(f"{name} {w:6.0f} s {rate:8.3g}")
        print(f"{os.path.relpath(path, sys.argv[1]):28s} beads {beads:6d}  " + "  ".join(parts) +
              f"  total {sum(wall) / 60:5.1f} min")
PY
echo "figures: $out/{full,half}/stress_ratio_strain.png, stress_ratio_dilatancy.png"
