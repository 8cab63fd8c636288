#!/usr/bin/env bash
# The full-size direct shear matrix (docs/dem.md, "Full-size matrix ..."): N = 1, 4, 8, 10, 12 and 24 at
# 30, 60 and 100 kPa in the 60 x 60 x 40 mm box, one grown sample per case and SEEDS_100 samples for
# N = 1, 8, 10 and 12 at 100 kPa. LANES sweeps run at a time, one thread each. Each case is its own sweep
# in OUT/cases/N<N>_<s>kPa, so two lanes never write one folder. Finished cases are skipped and
# interrupted ones resume from their checkpoints: stop the script (or lose the machine) and run it again.
# At the end every finished series is gathered into OUT/all and drawn there (dem sweep --plot-only:
# summary.csv, ensemble.csv with mean and std over the seeds, the stress-ratio figures).
# One case takes 25-60 min on one thread beside another lane (2026-12-25), so the whole matrix, 26 runs,
# is about 11 h on two lanes.
# usage: bench/direct_shear/full_matrix.sh [OUT]     (default OUT: full_matrix)
# env: BUILD_DIR (default build), LANES (2), SEEDS_100 (3), NS ("1 4 8 10 12 24"),
#      SIGMAS_KPA ("30 60 100"), BASE (the base JSON, default data_samples/dem/direct_shear_N1_100kPa.json)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
out="${1:-full_matrix}"
LANES="${LANES:-2}" SEEDS_100="${SEEDS_100:-3}"
NS="${NS:-1 4 8 10 12 24}" SIGMAS="${SIGMAS_KPA:-30 60 100}"
# shellcheck source=half_box.sh
source "$here/half_box.sh"
base="${BASE:-$cfg}"
# Checked once here, not in every lane's log.
if [ ! -f "$base" ]; then
  echo "full_matrix: base configuration '$base' not found: set BASE to a direct_shear JSON" >&2
  exit 1
fi
case "$LANES" in '' | *[!0-9]* | 0) echo "full_matrix: LANES=$LANES is not a positive integer" >&2; exit 1 ;; esac
mkdir -p "$out/cases" "$out/all"
out="$(cd "$out" && pwd)"
# One line per case: N, sigma_n (kPa), seeds.
cases=()
for s in $SIGMAS; do
  for n in $NS; do
    k=1
    case "$s:$n" in 100:1 | 100:8 | 100:10 | 100:12) k="$SEEDS_100" ;; esac
    cases+=("$n $s $k")
  done
done
run_case() {
  read -r n s k <<<"$1"
  local dir="$out/cases/N${n}_${s}kPa"
  echo "full_matrix: N = $n at $s kPa, $k seed(s): started $(date -u +%H:%M) (log: $dir.log)" >&2
  # A preparation that times out shears regardless (its summary.json lists the warning), as in the
  # lanes of docs/dem.md; one thread per lane, OpenMP sleeping at once (the lanes share the cores).
  if OMP_WAIT_POLICY=passive "$S" dem sweep "$base" -o "$dir" --N "$n" --sigma-kpa "$s" --seeds "$k" \
    --threads 1 --set preparation.on_timeout=continue >"$dir.log" 2>&1; then
    echo "full_matrix: N = $n at $s kPa: done $(date -u +%H:%M)" >&2
  else
    echo "full_matrix: N = $n at $s kPa: failed, see $dir.log" >&2
    return 1
  fi
}
export -f run_case
export out S base
status=0
printf '%s\n' "${cases[@]}" | xargs -P "$LANES" -I{} bash -c 'run_case "$@"' _ {} || status=$?
# Gather what has finished (a case's .csv and .summary.json appear together when it ends) and draw it.
for f in "$out"/cases/*/N*kPa*.csv; do
  [ -e "$f" ] || continue
  stem="${f%.csv}"
  [ -e "$stem.summary.json" ] || continue
  cp "$f" "$stem.summary.json" "$out/all/"
done
if ls "$out"/all/N*kPa*.csv >/dev/null 2>&1; then
  "$S" dem sweep --plot-only -o "$out/all" -q
  echo "full_matrix: $out/all/summary.csv, ensemble.csv and the figures" >&2
fi
exit "$status"
