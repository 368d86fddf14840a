#!/usr/bin/env bash
# grainpile against LAMMPS in alternating whole processes (model A: pair_style buck; model B:
# pair_style granular): per round grainpile's Verlet with OLD_TOOL, then with NEW_TOOL, then
# LAMMPS, each one process on one core (a loaded machine slows all three alike within a
# round), and each round's ratios.
#
#   bench/alternate_lammps.sh OLD_TOOL NEW_TOOL [STEPS [PILE [ROUNDS [MODEL]]]]
#     OLD_TOOL, NEW_TOOL  grainpile_lammps_compare binaries (e.g. two builds' bench/ ones;
#                         the same one twice for a single build); both must read the same
#                         settled pile (bench_fixture.hpp caches it in the build directory)
#     STEPS   Verlet steps of dt = 1e-7 s per run (default: 50000)
#     PILE    paper (1196 grains) or wide (11996) (default: paper)
#     ROUNDS  (default: 5)
#     MODEL   A (default) or B
#
# The set-up and the law mapping are compare_lammps.sh's (NEW_TOOL prepares the inputs).
# Times are CPU seconds: grainpile's process CPU time of the run, LAMMPS's loop time x its
# reported CPU use. Needs LAMMPS (Debian: apt-get install -y lammps). Not run by CI.
set -euo pipefail

old=$(realpath "$1")
new=$(realpath "$2")
steps=${3:-50000}
pile=${4:-paper}
rounds=${5:-5}
model=${6:-A}
case $model in
  A) style=buck ;;
  B) style=granular ;;
  *) echo "error: MODEL must be A or B (got $model)" >&2; exit 2 ;;
esac
command -v lmp > /dev/null || { echo "error: LAMMPS (lmp) not found: apt-get install -y lammps" >&2; exit 2; }
work=$(mktemp -d "${TMPDIR:-/tmp}/grainpile-alternate.XXXXXX")
trap 'rm -rf "$work"' EXIT

(cd "$work" && "$new" prepare "$model" "$pile" . > /dev/null)
(cd "$work" && lmp -in "in.check.$style" -log none -screen "check.$style.log" > /dev/null)
echo "force agreement with LAMMPS $style (max relative per grain): old $("$old" check "$model" "$pile" "$work" "$work/forces.dump" | cut -d' ' -f1), new $("$new" check "$model" "$pile" "$work" "$work/forces.dump" | cut -d' ' -f1)"
echo "model $model, steps per run: $steps (dt 1e-7 s), pile $pile, $(nproc) cores, load: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%5s %10s %10s %10s | %8s %8s %8s | %7s %7s | %s\n' round "old cpu s" "new cpu s" "lmp cpu s" "old M/s" "new M/s" "lmp M/s" "new x" "old x" load
for ((r = 1; r <= rounds; ++r)); do
  read -r _ oc _ n < <("$old" run "$model" "$pile" "$steps")
  read -r _ nc _ _ < <("$new" run "$model" "$pile" "$steps")
  (cd "$work" && lmp -in "in.run.$style" -var steps "$steps" -log none -screen "run.$style.log" > /dev/null)
  loop=$(awk '/^Loop time of/ { print $4 }' "$work/run.$style.log")
  pct=$(awk '/% CPU use with/ { sub("%", "", $1); print $1 }' "$work/run.$style.log")
  awk -v r="$r" -v oc="$oc" -v nc="$nc" -v l="$loop" -v p="$pct" -v n="$n" -v s="$steps" \
      -v load="$(cut -d' ' -f1 /proc/loadavg)" 'BEGIN {
    lc = l * p / 100
    printf "%5d %10.4f %10.4f %10.4f | %8.1f %8.1f %8.1f | %7.2f %7.2f | %s\n", r, oc, nc, lc,
      n * s / oc / 1e6, n * s / nc / 1e6, n * s / lc / 1e6, lc / nc, lc / oc, load }'
done
echo "M/s: million particle-steps (mobile grains x steps) per CPU second; x: LAMMPS CPU time / grainpile's"
