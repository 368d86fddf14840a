#!/usr/bin/env bash
# End-to-end test of `grainpile fit`: synthetic power-law samples in the accepted input
# forms, the row selection of a run directory, and the exit codes and messages of bad input.
# Usage: test_fit_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_fit_cli.sh /path/to/grainpile}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0

fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# Inverse-CDF power-law samples s = s_min (1 - u)^(-1/(tau - 1)), fixed seed.
# powerlaw SEED TAU N [ZEROS] prints N samples and ZEROS zeros (grains that did not move).
powerlaw() {
  python3 - "$@" <<'PY'
import random, sys
seed, tau, n = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
zeros = int(sys.argv[4]) if len(sys.argv) > 4 else 0
rng = random.Random(seed)
for _ in range(n):
    print(f"{1e-3 * (1.0 - rng.random()) ** (-1.0 / (tau - 1.0)):.10g}")
for _ in range(zeros):
    print("0")
PY
}

# json_field FILE EXPR: evaluates EXPR on the parsed JSON document `d`.
json_field() {
  python3 -c "import json, sys; d = json.load(open(sys.argv[1])); print($2)" "$1"
}

mle_tau() { json_field "$1" "[r for r in d['results'] if r['method'] == 'mle'][0]['tau']"; }

# expect_close NAME VALUE TARGET TOLERANCE
expect_close() {
  if awk -v v="$2" -v t="$3" -v tol="$4" \
    'BEGIN { d = v - t; if (d < 0) d = -d; exit !(d <= tol) }'; then
    echo "ok: $1 = $2 (expected $3 +- $4)"
  else
    fail "$1 = $2, expected $3 +- $4"
  fi
}

# expect_error NAME EXPECTED_CODE MESSAGE_FRAGMENT -- ARGS...
expect_error() {
  local name=$1 code=$2 fragment=$3
  shift 4
  local rc=0
  "$bin" "$@" >"$work/out" 2>"$work/err" || rc=$?
  if [[ $rc -ne $code ]]; then
    fail "$name: exit code $rc, expected $code ($(cat "$work/err"))"
  elif ! grep -qF -- "$fragment" "$work/err"; then
    fail "$name: stderr lacks '$fragment': $(cat "$work/err")"
  else
    echo "ok: $name -> exit $rc, $(head -n1 "$work/err")"
  fi
}

# 1. CSV with header; tau = 2.5, n = 3000 plus 200 zeros. With s_min selected by KS the
#    tail keeps most samples, sigma ~ 1.5 / sqrt(3000) = 0.03: tolerance 0.15 is 5 sigma.
{
  echo "grain,s,comment"
  powerlaw 11 2.5 3000 200 | awk '{ printf "%d,%s,x\n", NR, $1 }'
} >"$work/headed.csv"
"$bin" fit "$work/headed.csv" --method all --bootstrap 10 --json >"$work/headed.json"
expect_close "tau (headed CSV, all methods)" "$(mle_tau "$work/headed.json")" 2.5 0.15
dropped=$(json_field "$work/headed.json" "d['samples']['dropped_below_min_s']")
[[ $dropped == 200 ]] && echo "ok: 200 zeros dropped" || fail "dropped $dropped, expected 200"
methods=$(json_field "$work/headed.json" "','.join(r['method'] for r in d['results'])")
[[ $methods == "paper,loglog,mle" ]] && echo "ok: methods $methods" || fail "methods $methods"
"$bin" fit "$work/headed.csv" --method mle --bootstrap 10 >"$work/headed.txt"
grep -q "dropped 200 of 3200 samples" "$work/headed.txt" && echo "ok: drop count printed" ||
  fail "drop count not printed: $(cat "$work/headed.txt")"
grep -q "^mle " "$work/headed.txt" && echo "ok: table row printed" || fail "no mle row"

# 2. One number per line, no header; tau = 2.0, a given s_min.
powerlaw 12 2.0 2000 >"$work/plain.txt"
"$bin" fit "$work/plain.txt" --method mle --s-min 1e-3 --bootstrap 0 --json >"$work/plain.json"
expect_close "tau (headerless, fixed s_min)" "$(mle_tau "$work/plain.json")" 2.0 0.12

# 3. Run directory: tilt 16 deg has tau = 3.0; tilt 17 deg has tau = 1.5 at t = 0.0125 s
#    and tau = 2.0 at the last time t = 0.025 s. The default is the largest tilt, last time.
mkdir "$work/run"
{
  echo "tilt_deg,time_s,grain,s_m"
  powerlaw 21 3.0 1500 | awk '{ printf "16,0.025,%d,%s\n", NR, $1 }'
  powerlaw 22 1.5 1500 | awk '{ printf "17,0.0125,%d,%s\n", NR, $1 }'
  powerlaw 23 2.0 1500 100 | awk '{ printf "17,0.025,%d,%s\n", NR, $1 }'
} >"$work/run/displacements.csv"
echo '{"config": {"model": {"type": "B"}, "grain": {"radius": 0.001}}}' >"$work/run/summary.json"
"$bin" fit "$work/run" --bootstrap 10 --json >"$work/run.json"
expect_close "tau (run dir, default selection)" "$(mle_tau "$work/run.json")" 2.0 0.15
expect_close "selected tilt" "$(json_field "$work/run.json" "d['selection']['tilt_deg']")" 17 0
expect_close "selected time" "$(json_field "$work/run.json" "d['selection']['time_s']")" 0.025 0
expect_close "bin width from summary.json (2 r, model B)" \
  "$(json_field "$work/run.json" "d['bins']['width_m']")" 0.002 1e-12
"$bin" fit "$work/run" --tilt 16 --method mle --bootstrap 0 --json >"$work/run16.json"
expect_close "tau (run dir, --tilt 16)" "$(mle_tau "$work/run16.json")" 3.0 0.2
"$bin" fit "$work/run" --tilt 17 --time 0.01 --method mle --bootstrap 0 --json \
  >"$work/run17.json"
expect_close "tau (run dir, --tilt 17 --time 0.01 -> 0.0125)" \
  "$(mle_tau "$work/run17.json")" 1.5 0.1
"$bin" fit "$work/run" --method mle --bootstrap 0 >"$work/run.txt"
grep -q "selection: tilt_deg = 17 (largest of 2 tilts), time_s = 0.025 (last of 2 sample times)" \
  "$work/run.txt" && echo "ok: selection printed" ||
  fail "selection not printed: $(cat "$work/run.txt")"

# --spread: the MLE choices include the default one, so their range holds the headline tau.
"$bin" fit "$work/run" --spread --bootstrap 0 --json >"$work/spread.json"
in_range=$(json_field "$work/spread.json" \
  "int(d['spread']['mle']['tau_min'] <= [r for r in d['results'] if r['method'] == 'mle'][0]['tau'] <= d['spread']['mle']['tau_max'])")
[[ $in_range == 1 ]] && echo "ok: --spread range holds the headline tau" ||
  fail "--spread range does not hold the headline tau"

# 3b. A heavy tail (tau = 1.5, n = 5000, s from 1e-3 m): its linear histogram of 1.6e-3 m bins
#     would pass 1e7 bins. --method all still gives the MLE (and the headline), and the
#     least-squares rows say why they are missing.
powerlaw 41 1.5 5000 >"$work/heavy.txt"
"$bin" fit "$work/heavy.txt" --method all --bootstrap 20 --json >"$work/heavy.json" ||
  fail "--method all on a tau = 1.5 sample: exit $?"
expect_close "tau (tau = 1.5, n = 5000, method all)" "$(mle_tau "$work/heavy.json")" 1.5 0.05
json_field "$work/heavy.json" "[r for r in d['results'] if r['method'] == 'paper'][0]['error']" | grep -q "histogram" &&
  echo "ok: paper row: not fitted, histogram named" || fail "paper row of the heavy sample: $(cat "$work/heavy.json")"
json_field "$work/heavy.json" "(d['headline']['interval'], d['headline']['low'] < d['headline']['tau'] < d['headline']['high'])" |
  grep -q "bootstrap 95% percentile interval', True" && echo "ok: headline is the bootstrap interval" ||
  fail "headline: $(json_field "$work/heavy.json" "d['headline']")"
"$bin" fit "$work/heavy.txt" --method all --bootstrap 20 | grep -q "^headline: tau = " &&
  echo "ok: text headline printed" || fail "no text headline"

# 3c. The s_min scan tries every distinct sample (2990 candidates for 3000 samples and a
#     tail of at least 10) unless --max-candidates thins it.
tried=$(json_field "$work/headed.json" "[r for r in d['results'] if r['method'] == 'mle'][0]['details']['candidates_tried']")
[[ $tried == 2991 ]] && echo "ok: exact scan, $tried candidates" || fail "candidates tried $tried, expected 2991"
"$bin" fit "$work/headed.csv" --method mle --bootstrap 0 --max-candidates 50 --json >"$work/thin.json"
tried=$(json_field "$work/thin.json" "d['results'][0]['details']['candidates_tried']")
[[ $tried == 50 ]] && echo "ok: --max-candidates 50" || fail "--max-candidates 50 tried $tried"

# 3d. --discrete: integer samples from a zeta law, tau = 2.5, k >= 1 (Devroye's rejection
#     method), the discrete likelihood; a non-integer sample is refused.
python3 - >"$work/counts.txt" <<'PY'
import random
rng, tau = random.Random(51), 2.5
b = 2.0 ** (tau - 1.0)
n = 0
while n < 3000:
    u, v = 1.0 - rng.random(), rng.random()
    x = int(u ** (-1.0 / (tau - 1.0)))
    t = (1.0 + 1.0 / x) ** (tau - 1.0)
    if v * x * (t - 1.0) / (b - 1.0) <= t / b:
        print(x)
        n += 1
PY
"$bin" fit "$work/counts.txt" --discrete --method all --bootstrap 10 --s-min 1 --json >"$work/counts.json" ||
  fail "--discrete: exit $?"
expect_close "tau (discrete, tau = 2.5, n = 3000)" \
  "$(json_field "$work/counts.json" "[r for r in d['results'] if r['method'] == 'mle-discrete'][0]['tau']")" 2.5 0.1
json_field "$work/counts.json" "d['bins']['width_m']" | grep -qx "1.0" && echo "ok: --discrete bins of 1" ||
  fail "--discrete bins: $(json_field "$work/counts.json" "d['bins']")"
printf "1\n2\n2.5\n" >"$work/frac.txt"
expect_error "--discrete below 1" 2 "discrete power-law samples must be >= 1" -- fit "$work/plain.txt" --discrete --method mle
expect_error "--discrete on non-integers" 2 "integer" -- fit "$work/frac.txt" --discrete --method mle
expect_error "--discrete with --spread" 2 "--spread applies to continuous samples" -- \
  fit "$work/counts.txt" --discrete --spread

# 4. Bad input: exit code 2 and a message naming the problem.
printf 's\n1e-3\n2e-3\nabc\n' >"$work/text.csv"
printf 's\n1e-3\n-2e-3\n' >"$work/negative.csv"
printf 's\n' >"$work/header_only.csv"
: >"$work/empty.csv"
powerlaw 31 2.0 5 >"$work/few.txt"
expect_error "missing file" 2 "error: cannot open" -- fit "$work/nope.csv"
expect_error "non-numeric cell" 2 "text.csv:4: column 's': 'abc' is not a number" -- \
  fit "$work/text.csv"
expect_error "negative s" 2 "negative.csv:3: displacement s must be >= 0 m" -- \
  fit "$work/negative.csv"
expect_error "header only" 2 "no samples" -- fit "$work/header_only.csv"
expect_error "empty file" 2 "no samples" -- fit "$work/empty.csv"
expect_error "too few samples" 2 "too few for a tail of at least 10" -- \
  fit "$work/few.txt" --method mle
expect_error "absent tilt" 2 "no rows with tilt_deg = 12" -- fit "$work/run" --tilt 12
expect_error "--tilt without a tilt column" 2 "--tilt needs a tilt_deg column" -- \
  fit "$work/plain.txt" --tilt 17
expect_error "absent column" 2 "no column 'size'" -- fit "$work/headed.csv" --column size
expect_error "bad bin width" 2 "--bin-width must be > 0 m" -- \
  fit "$work/plain.txt" --bin-width -1
expect_error "unknown method" 2 "foo" -- fit "$work/plain.txt" --method foo

if [[ $failures -gt 0 ]]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all fit CLI checks passed"
