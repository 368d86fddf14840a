#!/usr/bin/env bash
# End-to-end test of `grainpile plot`: a short model B run (to the avalanche, so every figure
# has data) and a perfect-lattice run (no avalanche, empty D(s), W of Eq. 6-7 never defined)
# are plotted; the PNGs must exist and be valid images of a reasonable size, and every tau
# the plot script reports must be the one `grainpile fit` gives for the same sample.
# Usage: test_plot_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_plot_cli.sh /path/to/grainpile}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0

fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# A python3 that has matplotlib (the one `grainpile plot` will pick, too).
py=""
for candidate in "${GRAINPILE_PYTHON:-}" python3 /usr/bin/python3; do
  if [[ -n "$candidate" ]] && "$candidate" -c "import matplotlib" 2>/dev/null; then
    py=$candidate
    break
  fi
done
if [[ -z "$py" ]]; then
  echo "SKIP: no python3 with matplotlib"
  exit 77
fi

# check_pngs DIR NAME...: each DIR/NAME.png is a PNG of at least 600 x 400 pixels and 15 kB.
check_pngs() {
  local dir=$1
  shift
  for name in "$@"; do
    local file="$dir/$name.png"
    if [[ ! -f "$file" ]]; then
      fail "$file missing"
      continue
    fi
    if "$py" - "$file" <<'PY'; then
import os, struct, sys
path = sys.argv[1]
with open(path, "rb") as f:
    head = f.read(33)
assert head[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
assert head[12:16] == b"IHDR", "no IHDR chunk"
w, h = struct.unpack(">II", head[16:24])
size = os.path.getsize(path)
assert w >= 600 and h >= 400, f"{w} x {h} pixels"
assert size >= 15000, f"{size} bytes"
print(f"ok: {os.path.basename(path)} is a {w} x {h} PNG, {size} bytes")
PY
      :
    else
      fail "$file is not a valid PNG of reasonable size"
    fi
  done
}

# compare_fits RUNDIR SUMMARY STDOUT: every fitted tau in plot_summary.json equals the tau of
# an independent `grainpile fit` of the same sample (grid samples straight from the run
# directory, event samples through a CSV cut from displacement_events.csv), and the plot's
# printed summary shows it.
compare_fits() {
  "$py" - "$bin" "$@" <<'PY'
import csv, json, os, subprocess, sys, tempfile
binary, run, summary_path, stdout_path = sys.argv[1:5]
summary = json.load(open(summary_path))
printed = open(stdout_path).read()
failures = checked = 0

def fit(args):
    p = subprocess.run([binary, "fit"] + args + ["--method", "mle", "--json"],
                       capture_output=True, text=True, check=True)
    return [r for r in json.loads(p.stdout)["results"] if r["method"] == "mle"][0]

events = list(csv.DictReader(l for l in open(os.path.join(run, "displacement_events.csv"))
                             if not l.startswith("#")))
for figure in summary["figures"]:
    for f in figure.get("fits", []):
        if not f.get("fitted"):
            continue
        if f["sample"] == "grid":
            ref = fit([run, "--tilt", repr(f["tilt_deg"]), "--time", repr(f["time_s"])])
        else:
            rows = [r for r in events if float(r["tilt_deg"]) == f["tilt_deg"]
                    and r["tag"] == f["sample"]]
            with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as tmp:
                tmp.write("s\n" + "".join(r["s_m"] + "\n" for r in rows))
            ref = fit([tmp.name])
            os.unlink(tmp.name)
        checked += 1
        what = f"{figure['figure']} tilt {f['tilt_deg']:g} t {f['time_s']:.6g} ({f['sample']})"
        if abs(ref["tau"] - f["tau"]) > 1e-9 * abs(ref["tau"]) or \
                abs(ref["tau_stderr"] - f["tau_stderr"]) > 1e-9 * abs(ref["tau_stderr"]):
            print(f"FAIL: {what}: plot tau {f['tau']} +- {f['tau_stderr']}, fit {ref['tau']} "
                  f"+- {ref['tau_stderr']}", file=sys.stderr)
            failures += 1
        elif f"tau = {f['tau']:.4f} +- {f['tau_stderr']:.4f}" not in printed:
            print(f"FAIL: {what}: tau {f['tau']:.4f} not in the printed summary", file=sys.stderr)
            failures += 1
        else:
            print(f"ok: {what}: tau = {f['tau']:.4f} +- {f['tau_stderr']:.4f} as grainpile fit")
if checked == 0:
    print("FAIL: no fitted tau in plot_summary.json", file=sys.stderr)
    failures += 1
sys.exit(1 if failures else 0)
PY
}

# field FILE EXPR: EXPR evaluated on the JSON document d and the figure dict fig(name).
field() {
  "$py" -c "import json, sys; d = json.load(open(sys.argv[1]))
fig = lambda n: [f for f in d['figures'] if f['figure'] == n][0]
print($2)" "$1"
}

expect_equal() {
  if [[ "$2" == "$3" ]]; then echo "ok: $1 = $2"; else fail "$1 = '$2', expected '$3'"; fi
}

# --- a short model B run to the avalanche ----------------------------------------------
"$bin" run --quiet --out "$work/runB" --set model.type=B --set protocol.tilt_start=26.0 \
  --set protocol.t_max=0.2 >"$work/runB.log"
rc=0
"$bin" plot "$work/runB" --out "$work/plotsB" >"$work/plotB.out" 2>"$work/plotB.err" || rc=$?
if [[ $rc -ne 0 ]]; then
  fail "grainpile plot (model B) exit code $rc: $(cat "$work/plotB.err")"
else
  echo "ok: grainpile plot (model B) -> exit 0"
  check_pngs "$work/plotsB" fig1a fig1b fig1c fig2 fig3
  compare_fits "$work/runB" "$work/plotsB/plot_summary.json" "$work/plotB.out" || failures=$((failures + 1))
  expect_equal "fig1b status" "$(field "$work/plotsB/plot_summary.json" "fig('fig1b')['status']")" ok
  aval=$(field "$work/plotsB/plot_summary.json" "d['theta_aval_deg'] is not None")
  if [[ $aval == True ]]; then
    expect_equal "fig1c fits" "$(field "$work/plotsB/plot_summary.json" "len(fig('fig1c')['fits'])")" 2
    expect_equal "fig2 marks t_aval" \
      "$(field "$work/plotsB/plot_summary.json" "any(r['t_aval_s'] == d['t_aval_s'] for r in fig('fig2')['tilts'])")" True
  else
    echo "note: the model B run had no avalanche; fig1c checks skipped"
  fi
fi

# --- a perfect lattice: no grain moves, no avalanche ------------------------------------------
"$bin" run --quiet --out "$work/runL" --set pile.spacing_factor=1.0 --set pile.size_spread=0.0 \
  --set pile.displacement_amplitude=0.0 --set protocol.tilt_start=10.0 \
  --set protocol.tilt_max=12.0 --set protocol.t_max=0.05 \
  >"$work/runL.log"
rc=0
"$bin" plot "$work/runL" >"$work/plotL.out" 2>"$work/plotL.err" || rc=$?
if [[ $rc -ne 0 ]]; then
  fail "grainpile plot (lattice) exit code $rc: $(cat "$work/plotL.err")"
else
  echo "ok: grainpile plot (lattice, default --out RUNDIR/plots) -> exit 0"
  check_pngs "$work/runL/plots" fig1a fig1b fig1c fig2
  s="$work/runL/plots/plot_summary.json"
  expect_equal "lattice fig1b status" "$(field "$s" "fig('fig1b')['status']")" empty
  expect_equal "lattice fig1c note" "$(field "$s" "'no avalanche' in fig('fig1c')['note']")" True
  expect_equal "lattice fig3 (model A)" "$(field "$s" "fig('fig3')['status']")" skipped
  grep -q "fig3: skipped" "$work/plotL.out" || fail "the skipped fig3 is not reported"
fi

# --- errors ------------------------------------------------------------------------------
expect_error() {
  local name=$1 fragment=$2
  shift 2
  local rc=0
  "$@" >"$work/out" 2>"$work/err" || rc=$?
  if [[ $rc -ne 2 ]]; then
    fail "$name: exit code $rc, expected 2 ($(cat "$work/err"))"
  elif ! grep -qF -- "$fragment" "$work/err"; then
    fail "$name: stderr lacks '$fragment': $(cat "$work/err")"
  else
    echo "ok: $name -> exit 2, $(head -n1 "$work/err")"
  fi
}
expect_error "missing run directory" "error: run directory" "$bin" plot "$work/nothing"
expect_error "not a run directory" "error:" "$bin" plot "$work"
expect_error "no python3 with matplotlib" "error: GRAINPILE_PYTHON" \
  env GRAINPILE_PYTHON="$work/no-python3" "$bin" plot "$work/runL"
printf '#!/bin/sh\nexit 1\n' >"$work/python-without-matplotlib"
chmod +x "$work/python-without-matplotlib"
expect_error "python3 without matplotlib" "cannot import matplotlib" \
  env GRAINPILE_PYTHON="$work/python-without-matplotlib" "$bin" plot "$work/runL"
expect_error "missing script" "error: GRAINPILE_PLOT_SCRIPT" \
  env GRAINPILE_PLOT_SCRIPT="$work/no-script.py" "$bin" plot "$work/runL"
expect_error "tilt not in the run" "error: --tilt 5" "$bin" plot "$work/runL" --tilt 5 --out "$work/x"

if [[ $failures -ne 0 ]]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all plot CLI checks passed"
