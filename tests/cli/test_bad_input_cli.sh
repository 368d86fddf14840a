#!/usr/bin/env bash
# Bad input: malformed TOML (line and column), initial-state files (line numbers), keys that
# the rest of the configuration ignores, bad checkpoint intervals: exit 2, a clear message,
# no output directory. Blow-ups: exit 1 with the time, the grain, the cause and a hint; the
# summary says "failed" and the last checkpoint is kept.
# Usage: test_bad_input_cli.sh /path/to/grainpile [config|state|blowup|all]
set -euo pipefail

bin=${1:?usage: test_bad_input_cli.sh /path/to/grainpile [config|state|blowup|all]}
part=${2:-all}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

expect_error() {
  local name=$1 pattern=$2
  shift 2
  local out="$work/bad-$name"
  set +e
  "$bin" run --quiet --out "$out" "$@" > "$work/err.txt" 2>&1
  local code=$?
  set -e
  [ "$code" -eq 2 ] || fail "$name: exit code $code, expected 2"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: message lacks '$pattern': $(cat "$work/err.txt")"
  [ ! -e "$out" ] || fail "$name: output directory was created"
  echo "ok: $name -> $(head -n 1 "$work/err.txt" | head -c 230)"
}

# A good state file to spoil: initial-state files must name the line of every defect.
"$bin" run --quiet --out "$work/good" --set "pile.layers=[10, 9]" --set protocol.settle_time=0.0 --set protocol.tilt_max=10.0 --set protocol.tilt_start=10.0 > /dev/null
good=$work/good/state_initial.csv
# Spoiled copies, all made by one python3 (its start-up is slow on a busy machine).
python3 - "$good" "$work" <<'PY'
import sys
good, work = sys.argv[1], sys.argv[2]
edits = {
    'columns': "lines[5] = lines[5] + ',7'",
    'trailing': "lines[4] = lines[4] + ','",
    'number': "c = lines[6].split(','); c[2] = 'fast'; lines[6] = ','.join(c)",
    'nan': "c = lines[3].split(','); c[0] = 'nan'; lines[3] = ','.join(c)",
    'overlap': "a = lines[7].split(','); b = lines[8].split(','); b[0] = str(float(a[0]) + 1e-4); b[1] = a[1]; lines[8] = ','.join(b)",
    'outside': "c = lines[9].split(','); c[0] = '-0.004'; lines[9] = ','.join(c)",
    'below': "c = lines[10].split(','); c[1] = '-0.001'; lines[10] = ','.join(c)",
    'radius': "c = lines[4].split(','); c[4] = '0.01'; lines[4] = ','.join(c)",
    'header': "lines[1] = 'x,y,vx,vy,r,m'",
    'width': "lines[0] = '# grainpile state box_width_m=wide time_s=0'",
    'few': 'del lines[2:]',
}
for name, edit in edits.items():
    lines = open(good).read().splitlines()
    exec(edit)
    open('%s/%s.csv' % (work, name), 'w').write('\n'.join(lines) + '\n')
PY
if [ "$part" = config ] || [ "$part" = all ]; then
# Malformed TOML: the file, line and column.
printf '[model]\ntype = "A"\neta = 0.5.5\n' > "$work/broken.toml"
expect_error toml-value "malformed TOML in $work/broken.toml line 3 column 10" "$work/broken.toml"
printf '[model\ntype = "A"\n' > "$work/broken2.toml"
expect_error toml-table "malformed TOML in $work/broken2.toml line 1 column" "$work/broken2.toml"
printf '[model]\neta = 0.5\n[model]\neta = 0.6\n' > "$work/dup.toml"
expect_error toml-duplicate "malformed TOML in $work/dup.toml line" "$work/dup.toml"
expect_error set-key "malformed key" --set "model..eta=0.5"
# Without gravity there is no sqrt(g sigma) to calibrate model B's dashpot at.
expect_error zero-gravity "model.reference_speed must be > 0 m/s when model.gravity = 0" \
  --set model.type=B --set model.gravity=0
# A trajectory grain that is not in the pile (the quick pile has 150).
expect_error trajectory-grain "observe.trajectory: grain 150 is not in the pile (grains 0 to 149)" \
  --set "observe.trajectory=[0, 150]"
fi

if [ "$part" = state ] || [ "$part" = all ]; then
# Line 1 is the comment, line 2 the header, line 3 + i grain i.
f=$work/columns.csv
expect_error state-columns "$f line 6: expected 6 columns (got 7)" --set "pile.initial_state=\"$f\""
f=$work/trailing.csv
expect_error state-trailing-comma "$f line 5: expected 6 columns" --set "pile.initial_state=\"$f\""
f=$work/number.csv
expect_error state-number "$f line 7: column 3 is not a finite number (\"fast\")" --set "pile.initial_state=\"$f\""
f=$work/nan.csv
expect_error state-nan "$f line 4: column 1 is not a finite number" --set "pile.initial_state=\"$f\""
f=$work/overlap.csv
expect_error state-overlap "$f line 8: overlaps the grain on line 9" --set "pile.initial_state=\"$f\""
f=$work/outside.csv
expect_error state-outside "$f line 10: grain outside the box" --set "pile.initial_state=\"$f\""
f=$work/below.csv
expect_error state-below "$f line 11: grain outside the box" --set "pile.initial_state=\"$f\""
f=$work/radius.csv
expect_error state-radius "$f line 5: radius 0.01 m is not within" --set "pile.initial_state=\"$f\""
f=$work/header.csv
expect_error state-header "$f line 2: expected the header" --set "pile.initial_state=\"$f\""
f=$work/width.csv
expect_error state-box-width "$f line 1: box_width_m must be a number" --set "pile.initial_state=\"$f\""
f=$work/few.csv
expect_error state-too-few "at least 1 grain is needed (got 0)" --set "pile.initial_state=\"$f\""

fi

if [ "$part" = config ] || [ "$part" = all ]; then
# Keys the rest of the configuration ignores, and choices that cannot measure anything.
expect_error fixed-step-verlet "integrator.fixed_step applies to integrator.method = \"arkode\" only" --set integrator.fixed_step=1e-6
expect_error rtol-verlet "integrator.rtol applies to integrator.method = \"arkode\" only" --set integrator.rtol=1e-8
expect_error dt-arkode "integrator.dt applies to integrator.method = \"verlet\" only" --set integrator.method=arkode --set integrator.dt=1e-6
expect_error rtol-fixed "integrator.rtol has no effect with integrator.fixed_step > 0" --set integrator.method=arkode --set integrator.fixed_step=1e-6 --set integrator.rtol=1e-8
expect_error path-net "observe.path_resolution applies to observe.displacement = \"path\" only" --set observe.path_resolution=0.00125
expect_error amplitude-row "base.amplitude applies to base.type = \"cosine\" only" --set base.amplitude=1e-6
expect_error drag-no-settle "model.settling_drag_rate acts during settling and quenches only" --set protocol.settle_time=0.0 --set model.settling_drag_rate=50.0
expect_error quench-no-drag "protocol.quench_time > 0 needs model.settling_drag_rate > 0" --set protocol.quench_time=0.5 --set model.settling_drag_rate=0.0
expect_error friction-threads "integrator.threads = 2 with model.type = \"C\": model C evaluates its forces on one thread (allowed: 1)" --set model.type=C --set integrator.threads=2 --set pile.order=x
expect_error friction-range "model.friction must be in .0, 1e.06. (got -0.1)" --set model.type=C --set model.friction=-0.1
expect_error friction-model-b "model.friction applies to model C only (model.type = \"B\")" --set model.type=B --set model.friction=0.3
expect_error tsuji-speed "model.reference_speed has no effect with model.tsuji = true" --set model.type=B --set model.tsuji=true --set model.reference_speed=0.2
expect_error state-and-lattice "pile.spacing_factor has no effect with pile.initial_state" --set "pile.initial_state=\"$good\"" --set pile.spacing_factor=1.1
expect_error onset-unreachable "observe.onset_distance = 50.* can never be reached" --set observe.onset_distance=50.0
expect_error window-long "observe.roughness_window is longer than protocol.t_max" --set protocol.t_max=0.01 --set protocol.min_time=0.0 --set protocol.check_interval=0.001
expect_error checkpoint-multiple "checkpoint.interval must be 0 or a whole multiple of protocol.check_interval = 0.001 s (got 0.0125 s)" --set checkpoint.interval=0.0125
expect_error checkpoint-negative "checkpoint.interval must be in .0, 10000. s" --set checkpoint.interval=-1.0
expect_error checkpoint-type "checkpoint.interval must be a number" --set checkpoint.interval=often
expect_error threads-range "integrator.threads must be 1 or 2 (got 3)" --set integrator.threads=3
# An old key name is read as the new one, with a note naming both.
expect_error old-name "note: numerics.threads (in the configuration) is the old name of integrator.threads" --set numerics.threads=3
expect_error old-name-range "integrator.threads must be 1 or 2 (got 3)" --set numerics.threads=3
expect_error threads-layers "integrator.threads = 2 needs pile.order = \"x\"" --set integrator.threads=2
expect_error threads-arkode "integrator.threads applies to integrator.method = \"verlet\" only" --set integrator.method=arkode --set integrator.threads=2 --set pile.order=x
expect_error order-value "pile.order must be one of" --set pile.order=columns
expect_error state-and-order "pile.order has no effect with pile.initial_state" --set "pile.initial_state=\"$good\"" --set pile.order=x

fi

# Blow-ups: exit 1, cause, time, grain, hint; summary "failed"; the last checkpoint kept.
blowup() {
  local name=$1 pattern=$2
  shift 2
  local out=$work/blow-$name
  set +e
  # box_width 20.4: the 20-grain rows at the quick preset's spacing 1.02, equal grains (the
  # pile these blow-ups were chosen on).
  "$bin" run --quiet --out "$out" --set "pile.layers=[20, 19, 20, 19]" --set pile.box_width=20.4 --set pile.size_spread=0 \
    --set protocol.settle_time=0.03 --set checkpoint.interval=0.005 "$@" > "$work/err.txt" 2>&1
  local code=$?
  set -e
  [ "$code" -eq 1 ] || fail "blow-up $name: exit $code, expected 1"
  grep -q -- "$pattern" "$work/err.txt" || fail "blow-up $name: '$pattern' not in: $(cat "$work/err.txt")"
  grep -Eq "at t = .* s, grain [0-9]* \(try (a smaller integrator.dt|a tighter integrator.rtol)\)" "$work/err.txt" ||
    fail "blow-up $name: no time, grain or hint: $(cat "$work/err.txt")"
  python3 - "$out" <<'PY' || fail "blow-up $name: summary or kept checkpoint wrong"
import json, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, 'summary.json')))
assert s['status'] == 'failed' and 'grain' in s['error'], s
assert s['last_checkpoint']['file'] == 'checkpoint.bin', s.get('last_checkpoint')
PY
  python3 "$here/checkpoint_tool.py" stage "$out/checkpoint.bin" > /dev/null || fail "blow-up $name: the kept checkpoint is not valid"
  echo "ok: blow-up $name -> $(head -c 230 "$work/err.txt")"
}
if [ "$part" = blowup ] || [ "$part" = all ]; then
  blowup energy "kinetic energy .* exceeds the limit" --set model.type=B --set integrator.dt=1e-3 --set checkpoint.interval=0.002
  # dt = 2.5e-4 s on a step grid that chunk ends no longer shorten (issue 15): a grain leaves
  # the box at 5.5 ms, after the checkpoint at 5 ms (3e-4 s now blows up before it).
  blowup box "grain left the box" --set integrator.dt=2.5e-4
  blowup box-threads "grain left the box" --set integrator.dt=2.5e-4 --set integrator.threads=2 --set pile.order=x
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all bad-input checks passed"
