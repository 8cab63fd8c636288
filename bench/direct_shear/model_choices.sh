#!/usr/bin/env bash
# Which model choice moves the paper's finding (e), maximum dilatancy growing with N (docs/dem.md,
# "Which model choice moves finding (e)?"): the half-size box at SIGMA_KPA, SEEDS grown samples per case,
# the reference and one choice at a time (rolling friction, preparation packing, bending limit), each a
# `shearlab dem sweep` on one thread, JOBS sweeps at a time. Finished runs are skipped (the sweep
# resumes), so the script can be stopped and run again; then bench/direct_shear/model_choices.py OUT
# prints the table. About 3 h of runs on one core.
# usage: bench/direct_shear/model_choices.sh [OUT]     (default OUT: model_choices)
# env: BUILD_DIR (default build), SIGMA_KPA (100), SEEDS (3), JOBS (2)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
out="${1:-model_choices}"
SIGMA="${SIGMA_KPA:-100}" SEEDS="${SEEDS:-3}" JOBS="${JOBS:-2}"
# shellcheck source=half_box.sh
source "$here/half_box.sh"
# folder | chain lengths | settings over the reference
variants=(
  "ref|1,12|"
  "mu_r0|1,12|--set contact.mu_r=0"
  "mu_r0.2|1,4,12,24|--set contact.mu_r=0.2"
  "mu_r0.4|1,12|--set contact.mu_r=0.4"
  "taps40|1,12|--set preparation.taps=40"
  "fs0|1,12|--set preparation.friction_scale=0"
  "theta30|12|--set links.theta_max_deg=30"
)
mkdir -p "$out"
run_one() {
  IFS='|' read -r name ns extra <<<"$1"
  # shellcheck disable=SC2086
  OMP_WAIT_POLICY=passive "$S" dem sweep "$cfg" -o "$out/$name" --N "$ns" --sigma-kpa "$SIGMA" \
    --seeds "$SEEDS" --threads 1 $half $extra -q >"$out/$name.log" 2>&1 &&
    echo "model_choices: $name done" >&2 || echo "model_choices: $name failed (see $out/$name.log)" >&2
}
export -f run_one
export S cfg half out SIGMA SEEDS
printf '%s\n' "${variants[@]}" | xargs -P "$JOBS" -I{} bash -c 'run_one "$@"' _ {}
python3 "$here/model_choices.py" "$out"
