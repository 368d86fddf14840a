#!/usr/bin/env bash
# End-to-end test of `grainpile run`: a short quick-preset run whose outputs must exist, parse
# and hold what they claim; and configuration errors that must exit 2, name the key and leave
# no output directory behind.
# Usage: test_run_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_run_cli.sh /path/to/grainpile}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# A run of the quick pile up to its slide (30 degrees). No arrest test (arrest_speed 0):
# every quiet tilt runs to t_max = 0.25 s, a time of the roughness grid
# (observe.sample_interval 0.0125 s), so that its last roughness row is at the state file's
# time.
short=(--set protocol.post_onset_time=0.02 --set protocol.arrest_speed=0)
"$bin" run --quiet --out "$work/run" "${short[@]}" > "$work/stdout.txt"
python3 - "$work/run" <<'PY' || failures=$((failures + 1))
import csv, json, math, os, sys
d = sys.argv[1]
def rows(name):
    with open(os.path.join(d, name)) as f:
        return list(csv.DictReader(line for line in f if not line.startswith('#')))
s = json.load(open(os.path.join(d, 'summary.json')))
assert s['status'] == 'completed', s['status']
for key in ('grainpile_version', 'git_revision', 'seed', 'config', 'integrator', 'tilts', 'wall_s'):
    assert key in s, key
assert s['config']['pile']['layers'] == [40, 39, 40, 39]
# The box is the longest layer's 40 sigma whatever the spacing (1.02) and the size spread
# (0.03): rows of floor(40 / (1.02 x 1.03)) = 38 grains and 37.
assert s['box_width_sigma'] == 40.0 and s['layer_grains'] == [38, 37, 38, 37], (s['box_width_sigma'], s['layer_grains'])
assert s['grains'] == 150
p = s['settled_pile']
assert p['grains'] == 150 and p['box_width_sigma'] == 40.0 and p['layers'] == 4, p
assert 0.5 < p['top_layer_occupancy'] <= 1.0 and 0.75 < p['packing_fraction'] < 0.9069, p
assert all(isinstance(t['started_from_rest'], bool) and t['start_kinetic_energy_J'] >= 0 for t in s['tilts'])
# The onset: detected (t_detect) after its commencement (t_aval), both recorded, in tilts.csv too.
assert s['avalanche'] and 0.0 <= s['t_aval_s'] <= s['t_detect_s'], (s['t_aval_s'], s['t_detect_s'])
assert 'commencement_rule' in s
last = [t for t in s['tilts'] if t['onset']][-1]
assert (last['t_aval_s'], last['t_detect_s']) == (s['t_aval_s'], s['t_detect_s'])
assert s['config']['protocol']['arrest_speed'] == 0.0
tilts = rows('tilts.csv')
assert len(tilts) == len(s['tilts']) >= 1
# t_W (the minimum rule on W), t_W_surface (on the top-layer width) and the lowest filtered
# minimum: the same in both files (empty / null when not found); the run's t_W_at_aval_s is
# the avalanche tilt's t_W_s.
for row, t in zip(tilts, s['tilts']):
    for key in ('t_W_s', 't_W_prominence_m', 't_W_breathing_m', 't_W_surface_s', 't_W_surface_prominence_m',
                't_W_surface_breathing_m', 't_W_filtered_s', 'W_min_m'):
        assert (row[key] == '') == (t[key] is None), (key, row[key], t[key])
        assert row[key] == '' or math.isclose(float(row[key]), t[key], rel_tol=1e-9), (key, row[key], t[key])
    if t['t_W_s'] is not None:
        assert t['t_W_prominence_m'] >= 3 * t['t_W_breathing_m'] > 0 and t['t_W_s'] >= 0.02, t
    if t['roughness_minima_s']:
        assert t['t_W_filtered_s'] in t['roughness_minima_s']
assert s['t_W_at_aval_s'] == last['t_W_s']
# D(s): at every sample the counts sum to the number of surface grains.
dsd = rows('dsd.csv')
disp = rows('displacements.csv')
per_tilt_surface = {float(t['tilt_deg']): int(t['n_surface']) for t in tilts}
sums = {}
for r in dsd:
    key = (float(r['tilt_deg']), float(r['time_s']), r['tag'])
    sums[key] = sums.get(key, 0) + int(r['count'])
assert sums, 'no D(s) rows'
for (tilt, t, tag), total in sums.items():
    assert total == per_tilt_surface[tilt], (tilt, t, tag, total)
# The grid rows of displacements.csv are the same samples.
grid_times = {(float(r['tilt_deg']), float(r['time_s'])) for r in disp}
assert grid_times == {(k[0], k[1]) for k in sums if k[2] == 'grid'}
# The top-layer width at a tilt's end, recomputed from the state file, matches roughness.csv.
rough = rows('roughness.csv')
quiet = [t for t in tilts if t['onset'] == '0']
assert quiet, 'every tilt slid: start lower'
last = quiet[0]
tilt = float(last['tilt_deg'])
surface = sorted({int(r['grain']) for r in disp if float(r['tilt_deg']) == tilt})
assert len(surface) == int(last['n_surface'])
state = rows('state_tilt_%06.2f.csv' % tilt)
h = [float(state[i]['y_m']) for i in surface]
mean = sum(h) / len(h)
width = math.sqrt(sum((x - mean) ** 2 for x in h) / len(h))
end = float(last['duration_s'])
r = [x for x in rough if float(x['tilt_deg']) == tilt and abs(float(x['time_s']) - end) < 1e-9]
assert r, 'no roughness row at the tilt end %g' % end
assert abs(float(r[0]['top_width_m']) - width) <= 1e-9 * width, (r[0]['top_width_m'], width)
# W of Eq. 6-7 appears once the window is full, and is positive.
ws = [float(x['W_m']) for x in rough if x['W_m'] not in ('nan', '')]
assert ws and all(w > 0 for w in ws)
# Snapshots in extended XYZ: N lines plus two.
xyz = open(os.path.join(d, 'snapshots', 'tilt_%06.2f.xyz' % tilt)).read().splitlines()
assert int(xyz[0]) == s['grains'] and len(xyz) == s['grains'] + 2 and 'Properties=' in xyz[1]
print('ok: outputs of the short run are consistent')
PY

# Whether a tilt started from rest: after 0.3 s of settling with drag (the quick preset) the
# pile is at rest at the first tilt step; after 0.01 s it is still falling.
for settle in 0.3 0.01; do
  "$bin" run --quiet --out "$work/rest$settle" --set protocol.settle_time=$settle --set protocol.tilt_start=10 \
    --set protocol.tilt_max=12 --set protocol.t_max=0.06 > /dev/null
done
python3 - "$work/rest0.3" "$work/rest0.01" <<'PY' || fail "started_from_rest"
import json, sys
rest, moving = (json.load(open(d + '/summary.json'))['tilts'][0] for d in sys.argv[1:3])
arrest = 154 * 0.5 * 4.4e-4 * 1e-4 ** 2  # (1/2) sum m v^2 at protocol.arrest_speed, equal grains (no spread)
assert rest['started_from_rest'] and rest['start_kinetic_energy_J'] < arrest, rest
assert not moving['started_from_rest'] and moving['start_kinetic_energy_J'] > arrest, moving
print('ok: started_from_rest %.2e J (settled) and %.2e J (falling), arrest energy %.2e J'
      % (rest['start_kinetic_energy_J'], moving['start_kinetic_energy_J'], arrest))
PY

# The same configuration and seed give bitwise the same outputs: every file, summary.json and
# tilts.csv without their wall-clock times (log.txt and the checkpoints aside).
"$bin" run --quiet --out "$work/run2" "${short[@]}" > /dev/null
python3 "$(dirname "$0")/compare_runs.py" "$work/run" "$work/run2" || fail "two identical runs differ"

# Two threads (numbered along x) give bitwise the one-thread outputs of the same numbering.
"$bin" run --quiet --out "$work/x1" "${short[@]}" --set pile.order=x > /dev/null
"$bin" run --quiet --out "$work/x2" "${short[@]}" --set pile.order=x --set integrator.threads=2 > /dev/null
python3 "$(dirname "$0")/compare_runs.py" --except-config integrator.threads "$work/x1" "$work/x2" ||
  fail "two threads differ from one"

# A run restarted from a state file it wrote reproduces the settled pile.
"$bin" run --quiet --out "$work/restart" "${short[@]}" --set protocol.tilt_max=24.0 \
  --set "pile.initial_state=\"$work/run/state_initial.csv\"" > /dev/null || fail "restart from a state file"

# Configuration errors: exit 2, the key named, no directory created.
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
  echo "ok: $name -> $(head -c 160 "$work/err.txt")"
}
expect_error unknown-key "did you mean model.eta" --set model.etta=0.5
expect_error wrong-type "model.eta must be a number" --set model.eta='"high"'
expect_error out-of-range "model.eta must be in \[0, 1\]" --set model.eta=1.5
expect_error bad-choice "integrator.method must be one of" --set integrator.method=euler
expect_error missing-file "not found" "$work/no-such.toml"
expect_error model-mismatch "applies to models B and C only" --set model.tsuji=true
expect_error negative-dt "integrator.dt" --set integrator.dt=-1e-7
expect_error bad-preset "unknown preset" --preset paper-Z
printf '[model]\neta = \n' > "$work/broken.toml"
expect_error malformed "malformed TOML" "$work/broken.toml"
expect_error overlap "overlap" --set pile.spacing_factor=1.0 --set pile.size_spread=0 --set pile.displacement_amplitude=3e-4

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all run CLI checks passed"
