#!/usr/bin/env bash
# SIGINT / SIGTERM: the run stops at the next chunk with a checkpoint, a summary "interrupted"
# and a message saying how to resume; exit 130 / 143; the resumed run completes. Refusals
# of --resume: another version, a corrupted checkpoint, a configuration that differs from
# summary.json, --set with --resume; a directory without a checkpoint starts over.
# Usage: test_interrupt_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_interrupt_cli.sh /path/to/grainpile}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
field() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1])).get(sys.argv[2]))' "$1" "$2"; }

args=(--quiet --set "pile.layers=[20, 19, 20, 19]" --set protocol.settle_time=0.03 --set protocol.tilt_start=26.0
      --set protocol.t_max=0.04 --set protocol.min_time=0.02 --set protocol.post_onset_time=0.01
      --set checkpoint.interval=0.01 --set integrator.dt=5e-7)

# Signals: started in the background, signalled once the first checkpoint exists.
for sig in INT TERM; do
  dir=$work/sig$sig
  "$bin" run "${args[@]}" --out "$dir" > /dev/null 2> "$work/$sig.err" &
  pid=$!
  for _ in $(seq 1 3000); do [ -f "$dir/checkpoint.bin" ] && break; sleep 0.01; done
  kill -$sig "$pid"
  set +e
  wait "$pid"
  code=$?
  set -e
  want=$([ $sig = INT ] && echo 130 || echo 143)
  [ "$code" -eq "$want" ] || fail "SIG$sig: exit $code, expected $want ($(cat "$work/$sig.err"))"
  grep -q "interrupted by SIG$sig; checkpoint written (.*); resume with: grainpile run --resume $dir" "$work/$sig.err" ||
    fail "SIG$sig message: $(cat "$work/$sig.err")"
  [ "$(field "$dir/summary.json" status)" = interrupted ] || fail "SIG$sig: summary status $(field "$dir/summary.json" status)"
  echo "ok: SIG$sig -> exit $code, $(cat "$work/$sig.err")"
done
"$bin" run --quiet --resume "$work/sigINT" > "$work/resumed.out" 2>&1 || fail "resume after SIGINT: $(cat "$work/resumed.out")"
[ "$(field "$work/sigINT/summary.json" status)" = completed ] || fail "resumed run did not complete"
grep -q "avalanche at" "$work/resumed.out" || fail "resumed run printed no result line"
# Every table continues without duplicate or missing rows: the energies are one row per
# check interval, in order, within each tilt.
python3 - "$work/sigINT" <<'PY' || fail "tables of the resumed run have gaps or duplicates"
import csv, os, sys
rows = [r for r in csv.DictReader(l for l in open(os.path.join(sys.argv[1], 'energies.csv')) if not l.startswith('#'))]
by_tilt = {}
for r in rows:
    by_tilt.setdefault(r['tilt_deg'], []).append(float(r['time_s']))
for tilt, times in by_tilt.items():
    for k, t in enumerate(times):
        assert abs(t - 0.001 * (k + 1)) < 1e-9 or k == len(times) - 1, (tilt, k, t)
PY
"$bin" run --quiet --resume "$work/sigINT" > "$work/again.out" 2>&1 || fail "resume of a completed run"
grep -q "nothing to resume" "$work/again.out" || fail "completed run: $(cat "$work/again.out")"

# Refusals: exit 2, a clear message, nothing changed. run.lock is left out: the refused
# process takes the lock and writes its PID there, whose number of digits may differ.
listing() { (cd "$1" && find . -type f ! -name run.lock -printf '%p %s\n' | sort && find . -type f ! -name run.lock -exec md5sum {} + | sort) | md5sum; }
expect_refusal() {
  local name=$1 pattern=$2 dir=$3
  shift 3
  local before
  before=$(listing "$dir")
  set +e
  "$bin" run --quiet --resume "$dir" "$@" > "$work/err.txt" 2>&1
  local code=$?
  set -e
  [ "$code" -eq 2 ] || fail "$name: exit code $code, expected 2 ($(cat "$work/err.txt"))"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: message lacks '$pattern': $(cat "$work/err.txt")"
  [ "$before" = "$(listing "$dir")" ] || fail "$name: the directory changed"
  echo "ok: $name -> $(head -c 220 "$work/err.txt")"
}
d=$work/sigTERM
expect_refusal set-with-resume "cannot be combined with --resume" "$d" --set model.eta=0.5
cp "$d/checkpoint.bin" "$work/good.bin"
python3 "$here/checkpoint_tool.py" set-version "$d/checkpoint.bin" "0.0.1 (elsewhere)"
expect_refusal other-version "was written by grainpile 0.0.1 (elsewhere); this is grainpile" "$d"
cp "$work/good.bin" "$d/checkpoint.bin"
python3 - "$d/checkpoint.bin" <<'PY'
import sys
p = sys.argv[1]
b = bytearray(open(p, 'rb').read())
b[len(b) // 2] ^= 0x40
open(p, 'wb').write(b)
PY
expect_refusal corrupted "is corrupted: CRC-32" "$d"
cp "$work/good.bin" "$d/checkpoint.bin"
cp "$d/summary.json" "$work/summary.json"
python3 - "$d/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s['config']['seed'] = 99
json.dump(s, open(sys.argv[1], 'w'))
PY
expect_refusal config-mismatch "belongs to another configuration than" "$d"
cp "$work/summary.json" "$d/summary.json"
mkdir -p "$work/plain" && echo x > "$work/plain/notes.txt"
expect_refusal not-a-run "not a grainpile run directory" "$work/plain"
# A leftover temporary file of a torn write is ignored.
head -c 100 "$work/good.bin" > "$d/checkpoint.bin.tmp"
"$bin" run --quiet --resume "$d" > /dev/null 2>&1 || fail "resume with a torn checkpoint.bin.tmp lying around"

# No checkpoint yet: the run starts over, and says so.
rm -f "$work/sigINT/checkpoint.bin" "$work/sigINT/checkpoint.prev.bin"
python3 - "$work/sigINT/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); s['status'] = 'running'; json.dump(s, open(sys.argv[1], 'w'))
PY
"$bin" run --quiet --resume "$work/sigINT" > /dev/null 2> "$work/over.err" || fail "start over: $(cat "$work/over.err")"
grep -q "has no checkpoint yet: starting the run over" "$work/over.err" || fail "start over message: $(cat "$work/over.err")"
[ "$(field "$work/sigINT/summary.json" status)" = completed ] || fail "started-over run did not complete"
echo "ok: no checkpoint -> $(cat "$work/over.err")"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all interrupt and refusal checks passed"
