#!/usr/bin/env bash
# Install test: `cmake --install` into a temporary prefix, which is then moved elsewhere;
# the moved prefix's `grainpile run` and `grainpile plot` work from a directory outside the
# source tree and plot with the prefix's own script, and the downstream project
# (tests/install/downstream) builds against the moved prefix with find_package(grainpile)
# and passes its physical check.
# Usage: test_install.sh SOURCE_DIR BUILD_DIR CMAKE CXX_COMPILER [CXX_COMPILER_LAUNCHER]
set -euo pipefail

src=${1:?usage: test_install.sh SOURCE_DIR BUILD_DIR CMAKE CXX_COMPILER [LAUNCHER]}
build=${2:?build directory}
cmake=${3:?cmake command}
cxx=${4:?C++ compiler}
launcher=${5:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# --- install, then move the prefix ------------------------------------------------------
"$cmake" --install "$build" --prefix "$work/staged" >"$work/install.log"
mv "$work/staged" "$work/moved"
prefix=$work/moved
echo "ok: installed into a temporary prefix, moved to $prefix"
for f in bin/grainpile share/grainpile/plot_run.py share/grainpile/plot_ensemble.py \
  share/grainpile/plot_common.py include/grainpile/version.hpp \
  include/grainpile/model/system.hpp include/grainpile/core/state.hpp; do
  [[ -f "$prefix/$f" ]] || fail "$f not installed"
done
libdir=$(cd "$prefix" && ls -d lib*/cmake/grainpile 2>/dev/null | head -n 1)
if [[ -z "$libdir" ]]; then
  fail "no lib*/cmake/grainpile in the prefix"
else
  for f in grainpileConfig.cmake grainpileConfigVersion.cmake grainpileTargets.cmake; do
    [[ -f "$prefix/$libdir/$f" ]] || fail "$libdir/$f not installed"
  done
  [[ -f "$prefix/${libdir%/cmake/grainpile}/libgrainpile.a" ]] || fail "libgrainpile.a not installed"
fi
# Nothing installed may name the staging prefix (it no longer exists).
if grep -rl "$work/staged" "$prefix" >/dev/null 2>&1; then
  fail "installed files name the staging prefix: $(grep -rl "$work/staged" "$prefix" | tr '\n' ' ')"
fi

# --- the installed command, away from the source tree ------------------------------------
mkdir "$work/elsewhere"
cd "$work/elsewhere"
unset GRAINPILE_PLOT_SCRIPT
grainpile=$prefix/bin/grainpile
script=$prefix/share/grainpile/plot_run.py
if "$grainpile" plot --help | grep -qxF "Plot script: $script"; then
  echo "ok: grainpile plot --help names $script"
else
  fail "grainpile plot --help does not name $script: $("$grainpile" plot --help | grep 'Plot script' || true)"
fi
if "$grainpile" ensemble --help | grep -qF "$prefix/share/grainpile/plot_ensemble.py"; then
  echo "ok: grainpile ensemble --plot-script defaults to the prefix's plot_ensemble.py"
else
  fail "grainpile ensemble --help: the --plot-script default is not in the prefix"
fi

"$grainpile" run --quiet --preset quick --out run --set protocol.tilt_max=12 \
  --set protocol.t_max=0.05 --set prepare.settle_time=0.05 >run.log 2>&1 ||
  fail "installed grainpile run failed: $(tail -n 5 run.log)"
[[ -f run/summary.json ]] || fail "run/summary.json missing"

have_matplotlib=0
for py in "${GRAINPILE_PYTHON:-}" python3 /usr/bin/python3; do
  if [[ -n "$py" ]] && "$py" -c "import matplotlib" 2>/dev/null; then have_matplotlib=1; fi
done
if [[ $have_matplotlib == 1 ]]; then
  rc=0
  "$grainpile" plot run --out plots >plot.out 2>plot.err || rc=$?
  if [[ $rc != 0 ]]; then
    fail "installed grainpile plot exit code $rc: $(cat plot.err)"
  elif ! ls plots/*.png >/dev/null 2>&1 || [[ ! -f plots/plot_summary.json ]]; then
    fail "installed grainpile plot wrote no PNG or no plot_summary.json"
  else
    echo "ok: installed grainpile plot wrote $(ls plots/*.png | wc -l) PNGs"
  fi
else
  # .ci/packages.txt installs python3-matplotlib: CI always plots.
  echo "note: no python3 with matplotlib; the installed plot is not run"
fi

# --- the Python module from the moved prefix (when built: GRAINPILE_MODULE_PYTHON names its
# interpreter), with PYTHONPATH the prefix's site directory -----------------------------------
if [[ -n "${GRAINPILE_MODULE_PYTHON:-}" ]]; then
  site=$(cd "$prefix" && ls -d lib/python3*/*-packages 2>/dev/null | head -n 1)
  if [[ -z "$site" || ! -f "$prefix/$site/grainpile/__init__.py" ]]; then
    fail "the Python package is not installed in lib/python3*/*-packages/grainpile"
  elif PYTHONPATH="$prefix/$site" PYTHONDONTWRITEBYTECODE=1 "$GRAINPILE_MODULE_PYTHON" - "$prefix" >py.log 2>&1 <<'PY'
import os, sys
import grainpile
assert grainpile.__file__.startswith(sys.argv[1] + "/"), grainpile.__file__
cfg = grainpile.Config(**{"pile.layers": [10, 9, 10], "protocol.settle_time": 0.02, "protocol.tilt_start": 30.0,
                          "protocol.t_max": 0.02, "protocol.min_time": 0.01, "protocol.post_onset_time": 0.01})
summary = grainpile.run(cfg, out="pyrun")
assert summary["status"] == "completed", summary["status"]
assert grainpile.read_run("pyrun")["summary"]["grains"] == 26  # rows of 9, 8, 9 in a box of 10 sigma at spacing 1.02
print("import grainpile from", os.path.dirname(grainpile.__file__), "ran", summary["result_line"])
PY
  then
    echo "ok: $(tail -n 1 py.log)"
  else
    fail "import grainpile from the moved prefix ($site): $(tail -n 5 py.log)"
  fi
fi

# --- a downstream project against the moved prefix ---------------------------------------
configure=("$cmake" -S "$src/tests/install/downstream" -B "$work/downstream"
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx")
[[ -n "$launcher" ]] && configure+=(-DCMAKE_CXX_COMPILER_LAUNCHER="$launcher")
if ! "${configure[@]}" >"$work/downstream-configure.log" 2>&1; then
  fail "downstream configure failed: $(tail -n 20 "$work/downstream-configure.log")"
elif ! "$cmake" --build "$work/downstream" >"$work/downstream-build.log" 2>&1; then
  fail "downstream build failed: $(tail -n 20 "$work/downstream-build.log")"
elif ! "$work/downstream/downstream"; then
  fail "the downstream program's check failed"
else
  echo "ok: downstream project built with find_package(grainpile) and passed"
fi

if [[ $failures != 0 ]]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all install checks passed"
