#!/usr/bin/env bash
# DEM throughput: shearlab against LAMMPS and LIGGGHTS (Debian: apt-get install -y lammps liggghts) on
# the anchor scene of ../shared/anchors/dem.md, in one invocation:
#   1. Hookean + tangential history, 10,000 beads, settle (30,000 steps) then dense (20,000 steps),
#      1 and 2 threads/ranks;
#   2. the same with rolling resistance (shearlab mu_r = 0.1 type C; LAMMPS granular rolling sds;
#      LIGGGHTS rolling_friction epsd2);
#   3. 1,000 chains of 10 beads (shearlab I-links + bending; LAMMPS table bond + table angle) against the
#      same beads unlinked.
# usage: bench/dem/run.sh [--quick]      (--quick or QUICK=1: 3,000 + 2,000 steps)
# env: BUILD_DIR (default build-bench), TIMEIT_MAXWAIT (s to wait for an idle machine, default 90),
#      TIMEIT_TRIES (default 2), KEEP=1 keeps the temporary folder, SKIP_ANCHORS=1 runs shearlab only.
# The anchor scripts are used in place from ../shared/anchors/dem (copied to a temporary folder, since they
# write beside themselves); the initial states come from their generators (gen_packing.py, gen_chains.py).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${BUILD_DIR:-$root/build-bench}"
# The script changes directory below: a relative BUILD_DIR is taken from where it was called.
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
anchors="$root/../shared/anchors/dem"
# The anchor scene's generators and scripts live beside the repository, not in it.
if [ ! -d "$anchors" ]; then
  echo "bench/dem: skipped: the anchor scene and its LAMMPS/LIGGGHTS scripts ($anchors) are not here" >&2
  exit 0
fi
NSET=30000
NRUN=20000
if [ "${1:-}" = --quick ] || [ "${QUICK:-0}" = 1 ]; then NSET=3000; NRUN=2000; fi
export TIMEIT_MAXWAIT="${TIMEIT_MAXWAIT:-90}" TIMEIT_TRIES="${TIMEIT_TRIES:-2}"

if [ ! -f "$build/build.ninja" ] && [ ! -f "$build/Makefile" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build "$build" --target bench_dem -j "${JOBS:-2}" >/dev/null
B="$build/bench/dem/bench_dem"
# The anchors run from Debian's packages; install them when missing (SKIP_ANCHORS=1 runs shearlab only).
if [ "${SKIP_ANCHORS:-0}" != 1 ]; then
  missing=()
  command -v lmp >/dev/null 2>&1 || missing+=(lammps)
  command -v liggghts >/dev/null 2>&1 || missing+=(liggghts)
  command -v mpirun >/dev/null 2>&1 || missing+=(openmpi-bin)
  if [ ${#missing[@]} -gt 0 ]; then
    echo "bench/dem: installing the anchors' Debian packages: ${missing[*]}" >&2
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
    $SUDO apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q "${missing[@]}" >/dev/null
  fi
fi

tmp="$(mktemp -d /tmp/shearlab-dem-bench.XXXXXX)"
[ "${KEEP:-0}" = 1 ] || trap 'rm -rf "$tmp"' EXIT
cp -r "$anchors"/. "$tmp"/
chmod -R u+w "$tmp"
cd "$tmp"
mkdir -p logs
python3 gen_packing.py >/dev/null
T=(python3 "$tmp/timeit.py")
MPI=(mpirun --allow-run-as-root --bind-to core -np 2)
have() { [ "${SKIP_ANCHORS:-0}" = 1 ] && return 1; command -v "$1" >/dev/null 2>&1; }
run() { local tag="$1"; shift; echo "  running $tag" >&2; "${T[@]}" "$tag" "logs/$tag.out" -- "$@" >/dev/null || true; }
V=(-var NSET "$NSET" -var NRUN "$NRUN")

echo "bench/dem: settle $NSET + dense $NRUN steps, logs in $tmp/logs" >&2
# 1. Hookean
run shearlab_hooke_t1 "$B" --spheres spheres.txt --threads 1 --settle "$NSET" --dense "$NRUN"
run shearlab_hooke_t2 "$B" --spheres spheres.txt --threads 2 --settle "$NSET" --dense "$NRUN"
if have lmp; then
  run lammps_hooke_np1 lmp -in in.lammps_hooke "${V[@]}" -var PAIR hh -log none
  run lammps_hooke_np2 "${MPI[@]}" lmp -in in.lammps_hooke "${V[@]}" -var PAIR hh -log none
fi
if have liggghts; then
  run liggghts_hooke_np1 liggghts -in in.liggghts_hooke "${V[@]}" -var ROLL 0 -log none
  run liggghts_hooke_np2 "${MPI[@]}" liggghts -in in.liggghts_hooke "${V[@]}" -var ROLL 0 -log none
fi
# 1b. features configured but zero (rolling spring with mu_r = 0, a servo lid out of reach): must cost nothing
run shearlab_hooke_configured_zero_t1 "$B" --spheres spheres.txt --threads 1 --settle "$NSET" --dense "$NRUN" \
  --configured-zero
# 2. rolling resistance
run shearlab_roll_t1 "$B" --spheres spheres.txt --threads 1 --settle "$NSET" --dense "$NRUN" --mu-r 0.1
run shearlab_roll_t2 "$B" --spheres spheres.txt --threads 2 --settle "$NSET" --dense "$NRUN" --mu-r 0.1
have lmp && run lammps_roll_np1 lmp -in in.lammps_hooke "${V[@]}" -var PAIR granroll -log none
have liggghts && run liggghts_roll_np1 liggghts -in in.liggghts_hooke "${V[@]}" -var ROLL 1 -log none
# 3. chains
(cd chains && python3 gen_chains.py 1000 10 >/dev/null)
run shearlab_chains_t1 "$B" --chains chains/data.chains --threads 1 --settle "$NSET" --dense "$NRUN"
run shearlab_unlinked_t1 "$B" --chains chains/data.chains --unlinked --threads 1 --settle "$NSET" --dense "$NRUN"
run shearlab_chains_t2 "$B" --chains chains/data.chains --threads 2 --settle "$NSET" --dense "$NRUN"
run shearlab_unlinked_t2 "$B" --chains chains/data.chains --unlinked --threads 2 --settle "$NSET" --dense "$NRUN"
if have lmp; then
  (cd chains && "${T[@]}" lammps_chains_np1 ../logs/lammps_chains_np1.out -- lmp -in in.lammps_chains "${V[@]}" \
    -log none >/dev/null || true)
  (cd chains && "${T[@]}" lammps_chains_np2 ../logs/lammps_chains_np2.out -- "${MPI[@]}" lmp -in in.lammps_chains \
    "${V[@]}" -log none >/dev/null || true)
fi

python3 - logs <<'PY'
import glob, os, re, sys
N = 10000
rows = {}
for out in sorted(glob.glob(os.path.join(sys.argv[1], '*.out'))):
    tag = os.path.basename(out)[:-4]
    txt = open(out).read()
    m = re.search(r'other_procs_cpu=\S+ s \(= (\S+) cores', txt)
    other = m.group(1) if m else '?'
    ph = []
    for m in re.finditer(r'Loop time of (\S+) on (\d+) procs for (\d+) steps', txt):
        ph.append(N * int(m.group(3)) / float(m.group(1)))
    for m in re.finditer(r'SHEARLAB \S+ threads=\d+ phase=\S+ steps=(\d+) wall=(\S+) s', txt):
        ph.append(N * int(m.group(1)) / float(m.group(2)))
    z = re.findall(r'Z=(\S+)', txt)
    rows[tag] = (ph[:2] + [None, None])[:2], other, (z[-1] if z else '')
def f(v): return '%.3g' % v if v else 'n/a'
print('| run | cores | settle, particle-steps/s | dense, particle-steps/s | Z (shearlab) | other procs, cores |')
print('|---|---|---|---|---|---|')
for tag in sorted(rows):
    (s, d), other, z = rows[tag]
    cores = 2 if tag.endswith(('t2', 'np2')) else 1
    print('| %s | %d | %s | %s | %s | %s |' % (tag, cores, f(s), f(d), z, other))
def dense(t): return rows.get(t, ((None, None), 0, 0))[0][1]
for c, (a, b) in (('1 core', ('shearlab_chains_t1', 'shearlab_unlinked_t1')), ('2 cores', ('shearlab_chains_t2', 'shearlab_unlinked_t2'))):
    if dense(a) and dense(b):
        print('chains cost vs unlinked (dense, %s): %.2fx' % (c, dense(b) / dense(a)))
if dense('shearlab_hooke_t1') and dense('shearlab_hooke_configured_zero_t1'):
    print('features configured but zero vs plain spheres (dense, 1 core): %.3fx the plain rate'
          % (dense('shearlab_hooke_configured_zero_t1') / dense('shearlab_hooke_t1')))
best = max([v for v in (dense('lammps_hooke_np2'), dense('liggghts_hooke_np2')) if v] or [0])
if best and dense('shearlab_hooke_t2'):
    print('dense, 2 cores: shearlab / best anchor = %.2f' % (dense('shearlab_hooke_t2') / best))
PY
