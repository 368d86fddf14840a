#!/usr/bin/env bash
# The whole validation study: every case in full mode, then every plot script.
#   bash validation/run_all.sh BUILD_DIR [--force]
# Builds the case executables in BUILD_DIR (configured already, e.g. by `cmake -S . -B build`),
# writes CSV files, logs and figures into validation/results/, and skips a case whose
# output CSV exists unless --force is given (so an interrupted study resumes). Then runs the
# statistics study (statistics_study.py run + report; STUDY_JOBS members at once, default 2),
# which resumes by itself.
# Wall time per case goes to validation/results/timings.txt. JOBS (default 1) sets the
# build parallelism. Exit status: 0 if every case passed, 1 otherwise.
set -uo pipefail
build=${1:?usage: bash validation/run_all.sh BUILD_DIR [--force]}
force=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
out=$here/results
mkdir -p "$out"

cases="energy_drift model_b_damping reference_crosscheck work_precision fit_coverage"
# shellcheck disable=SC2086
cmake --build "$build" -j"${JOBS:-1}" --target $cases || exit 1

status=0
for c in $cases; do
  if [[ -f "$out/$c.csv" && "$force" != "--force" ]]; then
    echo "== $c: $out/$c.csv exists, skipped (--force to rerun)"
    continue
  fi
  echo "== $c (full mode)"
  start=$(date +%s)
  "$build/validation/$c" --out "$out" > "$out/$c.log" 2>&1
  rc=$?
  seconds=$(( $(date +%s) - start ))
  echo "$c ${seconds}s exit=$rc $(date -u +%Y-%m-%dT%H:%MZ)" >> "$out/timings.txt"
  grep -E "^(PASS|FAIL)" "$out/$c.log"
  echo "   exit $rc after ${seconds} s (log: $out/$c.log)"
  [[ $rc -eq 0 ]] || status=1
done

# Plots: the first python3 that has matplotlib (pyenv shims often lack it).
py=""
for candidate in python3 /usr/bin/python3; do
  if command -v "$candidate" > /dev/null && "$candidate" -c "import matplotlib" 2> /dev/null; then
    py=$candidate
    break
  fi
done
if [[ -z "$py" ]]; then
  echo "no python3 with matplotlib: figures not made" >&2
  exit 1
fi
for script in "$here"/plot_*.py; do
  [[ "$(basename "$script")" == plot_common.py ]] && continue
  [[ "$(basename "$script")" == plot_statistics.py ]] && continue  # drawn by statistics_study.py report
  echo "== $(basename "$script")"
  "$py" "$script" "$out" || status=1
done
# The statistics half: ensembles of the tilt protocol (about 2.5 hours on 2 cores; finished
# members are not run again), then its tables and figures in results/statistics/.
echo "== statistics_study.py run (member runs in $build/statistics)"
cmake --build "$build" -j"${JOBS:-1}" --target grainpile_app || exit 1
"$py" "$here/statistics_study.py" run --build "$build" --jobs "${STUDY_JOBS:-2}" || status=1
"$py" "$here/statistics_study.py" report --build "$build" --python "$py" || status=1
exit $status
