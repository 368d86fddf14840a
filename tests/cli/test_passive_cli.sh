#!/usr/bin/env bash
# Observation is passive: one small configuration run under three observation settings
# (observe.sample_interval, protocol.check_interval, checkpoint.interval, observe.filter_time)
# must give bitwise the same state files, the same avalanche and tilt outcomes and the same
# step counts. Nothing of SUNDIALS may reach the terminal (stderr stays empty).
# verlet-c, arkode-c: the same with model C (friction mu 0.3 and rotation).
# Usage: test_passive_cli.sh /path/to/grainpile verlet|arkode|verlet-c|arkode-c
set -euo pipefail

bin=${1:?usage: test_passive_cli.sh /path/to/grainpile verlet|arkode|verlet-c|arkode-c}
method=${2:?verlet, arkode, verlet-c or arkode-c}
model=()
if [ "${method%-c}" != "$method" ]; then
  method=${method%-c}
  model=(--set model.type=\"C\" --set model.friction=0.3)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# The pile of tests/cli/test_interrupt_cli.sh: settled briefly, tilted from 26 degrees, it
# slides in the first tilt or two (so the states after the onset and after roughness minima
# are compared too).
args=(--quiet --set "pile.layers=[20, 19, 20, 19]" --set protocol.settle_time=0.03 --set protocol.tilt_start=26.0
      --set protocol.t_max=0.04 --set protocol.min_time=0.02 --set protocol.post_onset_time=0.01 ${model[@]+"${model[@]}"})
if [ "$method" = verlet ]; then
  args+=(--set integrator.dt=5e-7)
else
  # ARKODE restarts every 5 ms (an integrator setting, the same in all three runs); its
  # checkpoints must lie on those restarts.
  args+=(--set protocol.tilt_start=20.0 --set integrator.method=arkode --set integrator.rtol=1e-5
         --set integrator.atol_position=1e-8 --set integrator.atol_velocity=1e-5 --set integrator.restart_interval=0.005)
fi

# Three observation settings: the defaults; finer grids and checkpoints, and three grains'
# trajectories; coarser ones.
settings=(
  ""
  "observe.sample_interval=0.003 protocol.check_interval=0.0005 checkpoint.interval=0.01 observe.filter_time=0.002 observe.trajectory=[0,40,73] observe.trajectory_interval=1e-4"
  "observe.sample_interval=0.02 protocol.check_interval=0.0025 checkpoint.interval=0.02 observe.filter_time=0.01"
)
for k in 0 1 2; do
  extra=()
  for kv in ${settings[$k]}; do extra+=(--set "$kv"); done
  if ! "$bin" run "${args[@]}" "${extra[@]}" --out "$work/run$k" > "$work/run$k.out" 2> "$work/run$k.err"; then
    fail "run $k (${settings[$k]:-defaults}) failed: $(cat "$work/run$k.err")"
    continue
  fi
  [ -s "$work/run$k.err" ] && fail "run $k wrote to stderr: $(head -c 400 "$work/run$k.err")"
  grep -qi "arkode\|sundials" "$work/run$k.out" && fail "run $k printed a SUNDIALS message: $(cat "$work/run$k.out")"
  echo "ok: run $k (${settings[$k]:-defaults}): $(grep -c . "$work/run$k/energies.csv") energy rows, $(ls "$work/run$k" | grep -c '^state_') state files"
done

python3 - "$work/run0" "$work/run1" "$work/run2" <<'PY' || fail "$method: the observation settings changed the trajectory"
import csv, filecmp, json, os, sys
dirs = sys.argv[1:]
states = sorted(f for f in os.listdir(dirs[0]) if f.startswith('state_'))
assert states, 'no state files'
bad = []
for d in dirs[1:]:
    other = sorted(f for f in os.listdir(d) if f.startswith('state_'))
    if other != states:
        bad.append(f'{d}: state files {other}, expected {states}')
        continue
    for f in states:
        if not filecmp.cmp(os.path.join(dirs[0], f), os.path.join(d, f), shallow=False):
            bad.append(f'{d}/{f} differs')

def outcome(d):
    s = json.load(open(os.path.join(d, 'summary.json')))
    rows = [r for r in csv.DictReader(l for l in open(os.path.join(d, 'tilts.csv')) if not l.startswith('#'))]
    tilts = [(r['tilt_deg'], r['duration_s'], r['arrested'], r['onset'], r['t_aval_s'], r['steps']) for r in rows]
    return (s['avalanche'], s['theta_aval_deg'], s['t_aval_s'], s['settle']['duration_s'], s['settle']['work']['steps'], tilts)

ref = outcome(dirs[0])
for d in dirs[1:]:
    if outcome(d) != ref:
        bad.append(f'{d}: outcome {outcome(d)} != {ref}')
for b in bad:
    print('  ' + b)
print(f'{len(states)} state files and the outcomes {ref[:4]} compared across {len(dirs)} runs')
sys.exit(1 if bad else 0)
PY

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all passivity checks passed ($method)"
