#!/usr/bin/env bash
# Kill-and-resume: a short run is SIGKILLed inside a tilt after a checkpoint there, resumed
# with `grainpile run --resume`, and must end with exactly the outputs (wall times aside) of
# an uninterrupted run with the same checkpoint positions. Then a torn checkpoint is refused
# and the previous one, moved into place, resumes the run to the same outputs.
# quench: Verlet with a quench after every tilt (protocol.quench_time), killed inside a quench.
# verlet-c, arkode-c: the same with model C (friction mu 0.3 and rotation): the angles, spins
# and contact table are in the checkpoint too.
# Usage: test_resume_cli.sh /path/to/grainpile verlet|arkode|quench|verlet-c|arkode-c
set -euo pipefail

bin=${1:?usage: test_resume_cli.sh /path/to/grainpile verlet|arkode|quench|verlet-c|arkode-c}
method=${2:?verlet, arkode, quench, verlet-c or arkode-c}
model=()
if [ "${method%-c}" != "$method" ]; then
  method=${method%-c}
  model=(--set model.type=\"C\" --set model.friction=0.3)
fi
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# A small quick pile, settled briefly and tilted from 28 degrees to its slide, with
# checkpoints every 10 ms of simulated time, and the trajectory of three grains.
args=(--quiet --set "pile.layers=[20, 19, 20, 19]" --set protocol.settle_time=0.03 --set protocol.tilt_start=26.0
      --set protocol.t_max=0.04 --set protocol.min_time=0.02 --set protocol.post_onset_time=0.01
      --set checkpoint.interval=0.01 --set output.snapshots=true
      --set "observe.trajectory=[0, 40, 73]" --set observe.trajectory_interval=1e-3 ${model[@]+"${model[@]}"})  # samples at the checkpoints too
# ARKODE cannot save its step state: it restarts every 10 ms, where its checkpoints lie.
target=in_tilt
if [ "$method" = verlet ]; then
  args+=(--set integrator.dt=5e-7)  # long enough in wall time to be caught inside a tilt
elif [ "$method" = quench ]; then
  # Tilts of 0.04 s end moving, so each is followed by a quench of up to 0.05 s.
  args+=(--set integrator.dt=5e-7 --set protocol.tilt_start=20.0 --set protocol.quench_time=0.05)
  target=quench
else
  args+=(--set protocol.tilt_start=20.0 --set integrator.method=arkode --set integrator.rtol=1e-5 --set integrator.atol_position=1e-8
         --set integrator.atol_velocity=1e-5 --set integrator.restart_interval=0.01)
fi

"$bin" run "${args[@]}" --out "$work/ref" > /dev/null
rows=$(grep -vc '^#' "$work/ref/trajectory.csv")
[ "$rows" -gt 100 ] || fail "the reference run's trajectory.csv has $rows lines"

# Kill the second run as soon as its checkpoint is one inside a tilt (or a quench).
"$bin" run "${args[@]}" --out "$work/killed" > /dev/null 2>&1 &
pid=$!
stage=none
# The run is stopped (SIGSTOP) while its checkpoint is read, so the reading's own latency
# (a python3 start-up) cannot let a fast run finish before it is caught inside a tilt.
for _ in $(seq 1 3000); do
  if [ -f "$work/killed/checkpoint.bin" ]; then
    kill -STOP "$pid" 2>/dev/null || break
    stage=$(python3 "$here/checkpoint_tool.py" stage "$work/killed/checkpoint.bin" 2>/dev/null || echo unreadable)
    [ "$stage" = "$target" ] && break
    kill -CONT "$pid" 2>/dev/null || break
  fi
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.002
done
kill -KILL "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
[ "$stage" = "$target" ] || fail "no checkpoint at $target was seen before the run ended (last: $stage)"
status=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["status"])' "$work/killed/summary.json")
[ "$status" = running ] || fail "a killed run's summary says $status"

"$bin" run --quiet --resume "$work/killed" > "$work/resume.out" 2> "$work/resume.err" || fail "resume failed: $(cat "$work/resume.err")"
grep -q "resuming .* from its checkpoint (" "$work/resume.err" || fail "resume did not say where it resumed: $(cat "$work/resume.err")"
echo "ok: killed at a checkpoint at $target; $(cat "$work/resume.err")"
python3 "$here/compare_runs.py" "$work/ref" "$work/killed" || fail "$method: resumed run differs from the uninterrupted one"

# A torn checkpoint (cut short, as by a crash while writing it in place) is refused, exit 2,
# nothing changed; the previous checkpoint, moved into place, resumes to the same outputs.
"$bin" run "${args[@]}" --out "$work/torn" > /dev/null
cp "$work/torn/checkpoint.prev.bin" "$work/prev.bin"
python3 - "$work/torn" <<'PY'
import json, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, 'summary.json')))
s['status'] = 'running'   # as if it had died after its last checkpoint
json.dump(s, open(os.path.join(d, 'summary.json'), 'w'))
p = os.path.join(d, 'checkpoint.bin')
os.truncate(p, os.path.getsize(p) // 2)
PY
before=$(cd "$work/torn" && ls -l --time-style=+ *.csv | md5sum)
set +e
"$bin" run --quiet --resume "$work/torn" > /dev/null 2> "$work/torn.err"
code=$?
set -e
[ "$code" -eq 2 ] || fail "torn checkpoint: exit $code, expected 2"
grep -q "is truncated or damaged" "$work/torn.err" || fail "torn checkpoint: $(cat "$work/torn.err")"
grep -q "checkpoint.prev.bin .* is intact: move it to" "$work/torn.err" || fail "torn checkpoint: no word of the previous one: $(cat "$work/torn.err")"
[ "$before" = "$(cd "$work/torn" && ls -l --time-style=+ *.csv | md5sum)" ] || fail "a refused resume changed the tables"
cmp -s "$work/prev.bin" "$work/torn/checkpoint.prev.bin" || fail "the previous checkpoint was not kept"
echo "ok: torn checkpoint -> $(head -c 200 "$work/torn.err")"
mv "$work/torn/checkpoint.prev.bin" "$work/torn/checkpoint.bin"
"$bin" run --quiet --resume "$work/torn" > /dev/null 2>&1 || fail "resume from the previous checkpoint failed"
python3 "$here/compare_runs.py" "$work/ref" "$work/torn" || fail "$method: run resumed from the previous checkpoint differs"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all resume checks passed ($method)"
