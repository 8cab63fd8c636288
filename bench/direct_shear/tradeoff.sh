#!/usr/bin/env bash
# The direct shear test's speed-accuracy trade (docs/dem.md, "Speed against accuracy"): the reference
# settings with K seeds (their scatter is the yardstick), then one knob at a time with seed 1, each a
# `shearlab dem sweep` of one (N, sigma_n) in the half-size box, one thread per run, JOBS runs at a time.
# Finished runs are skipped (the sweep resumes), so the script can be stopped and run again; then
# bench/direct_shear/tradeoff.py prints the table.
# usage: bench/direct_shear/tradeoff.sh [OUT]     (default OUT: tradeoff)
# env: BUILD_DIR (default build), N (12), SIGMA_KPA (100), SEEDS (3), JOBS (2)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
out="${1:-tradeoff}"
N="${N:-12}" SIGMA="${SIGMA_KPA:-100}" SEEDS="${SEEDS:-3}" JOBS="${JOBS:-2}"
# shellcheck source=half_box.sh
source "$here/half_box.sh"
# The platen as a dead load: the lightest the step resolves, and a real dead weight's mass sigma_n L W / g.
dead_weight_kg=$(awk -v s="$SIGMA" 'BEGIN { printf "%.6g", s * 1000 * 0.03 * 0.03 / 9.81 }')
# name | settings over the reference | seeds (dt_safety 0.3, in docs/dem.md's table of 2026-12-22, is
# refused since 2026-12-24: the direct shear test allows at most 0.2)
variants=(
  "reference||$SEEDS"
  "dt_safety_0.2|--set time.dt_safety=0.2|1"
  "dt_safety_0.075|--set time.dt_safety=0.075|1"
  "kn_3e4|--set contact.kn_N_m=3e4 --set wall_contact.kn_N_m=3e4|1"
  "kn_3e5|--set contact.kn_N_m=3e5 --set wall_contact.kn_N_m=3e5|1"
  "speed_0.02|--set shear.speed_m_s=0.02|1"
  "speed_0.005|--set shear.speed_m_s=0.005|1"
  "density_scale_10|--set particles.density_scale=10|1"
  "density_scale_100|--set particles.density_scale=100|1"
  "platen_dead_load|--set shear.platen=dead_load|1"
  "platen_dead_weight|--set shear.platen=dead_load --set shear.platen_mass_kg=$dead_weight_kg|1"
)
mkdir -p "$out"
for v in "${variants[@]}"; do
  IFS='|' read -r name sets seeds <<<"$v"
  echo "$S dem sweep $cfg -o $out/$name --N $N --sigma-kpa $SIGMA --seeds $seeds --threads 1 -q $half $sets"
done | xargs -P "$JOBS" -I{} sh -c '{} >/dev/null 2>>"'"$out"'/errors.log" || echo "failed: {}" >&2'
/usr/bin/python3 "$here/tradeoff.py" "$out"
