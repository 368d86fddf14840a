#!/usr/bin/env bash
# The run directory's lock (run.lock) and the refusal to replace an existing run directory:
# - a second `run --out d` while a run writes d: exit 2 naming the holder's PID, and the first
#   run ends with the same outputs as an uninterrupted one;
# - a second `run --resume d` while a resume writes d: the same;
# - `run --out d` on a completed run directory: exit 2, d untouched (--force replaces it);
#   on a resumable one: exit 2 pointing at `run --resume d`, d untouched.
# The first writer is held with SIGSTOP while the second one tries: no timing races.
# Usage: test_lock_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_lock_cli.sh /path/to/grainpile}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null || true; kill -KILL "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }

# A run of a few seconds with a checkpoint every 0.01 s of simulated time.
cfg=(--preset quick --set protocol.tilt_start=24 --set protocol.settle_time=0.1 --set checkpoint.interval=0.01)

# wait_for_lock DIR PID: until DIR/run.lock names PID (at most 20 s); 1 if it never does.
wait_for_lock() {
  local i
  for ((i = 0; i < 400; i++)); do
    [[ -f $1/run.lock && $(cat "$1/run.lock" 2>/dev/null) == "$2" ]] && return 0
    kill -0 "$2" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}
# wait_for_file FILE PID: until FILE exists while PID runs (at most 20 s).
wait_for_file() {
  local i
  for ((i = 0; i < 400; i++)); do
    [[ -e $1 ]] && return 0
    kill -0 "$2" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}
# listing DIR: every file but run.lock with its checksum.
listing() { (cd "$1" && find . -type f ! -name 'run.lock*' -print0 | sort -z | xargs -0 sha256sum); }

"$bin" run --quiet --out "$work/ref" "${cfg[@]}" > /dev/null

# 1. Two writers: the second is refused while the first holds the lock.
"$bin" run --quiet --out "$work/a" "${cfg[@]}" > /dev/null 2> "$work/a.err" &
first=$!
pids+=("$first")
if wait_for_lock "$work/a" "$first"; then
  kill -STOP "$first"
  code=0
  "$bin" run --quiet --out "$work/a" "${cfg[@]}" > /dev/null 2> "$work/second.err" || code=$?
  kill -CONT "$first"
  [[ $code -eq 2 ]] || fail "second writer: exit $code, expected 2 ($(cat "$work/second.err"))"
  grep -q "is in use by grainpile process $first (run.lock)" "$work/second.err" ||
    fail "second writer: message lacks the holder's PID $first: $(cat "$work/second.err")"
  code=0
  wait "$first" || code=$?
  [[ $code -eq 0 ]] || fail "first writer: exit $code ($(cat "$work/a.err"))"
  python3 "$here/compare_runs.py" "$work/ref" "$work/a" || fail "first writer's outputs differ from an uninterrupted run"
  ok "a second run on a locked directory is refused with the holder's PID; the first completes intact"
else
  wait "$first" || true
  fail "run.lock never named the running process $first"
fi

# 2. Two resumes after a kill: the second is refused while the first holds the lock.
"$bin" run --quiet --out "$work/k" "${cfg[@]}" > /dev/null 2>&1 &
victim=$!
pids+=("$victim")
if wait_for_file "$work/k/checkpoint.bin" "$victim"; then
  kill -KILL "$victim"
  wait "$victim" 2>/dev/null || true
  # A resumable directory is never replaced by `run --out` without --force.
  before=$(listing "$work/k")
  code=0
  "$bin" run --quiet --out "$work/k" "${cfg[@]}" > /dev/null 2> "$work/resumable.err" || code=$?
  [[ $code -eq 2 ]] || fail "run --out on a resumable directory: exit $code, expected 2"
  grep -q -- "grainpile run --resume $work/k" "$work/resumable.err" ||
    fail "run --out on a resumable directory: message lacks --resume: $(cat "$work/resumable.err")"
  [[ $(listing "$work/k") == "$before" ]] || fail "run --out on a resumable directory changed it"
  ok "run --out on a resumable directory: exit 2, points at --resume, directory untouched"

  "$bin" run --quiet --resume "$work/k" > /dev/null 2> "$work/r1.err" &
  resumer=$!
  pids+=("$resumer")
  if wait_for_lock "$work/k" "$resumer"; then
    kill -STOP "$resumer"
    code=0
    "$bin" run --quiet --resume "$work/k" > /dev/null 2> "$work/r2.err" || code=$?
    kill -CONT "$resumer"
    [[ $code -eq 2 ]] || fail "second resume: exit $code, expected 2 ($(cat "$work/r2.err"))"
    grep -q "is in use by grainpile process $resumer (run.lock)" "$work/r2.err" ||
      fail "second resume: message lacks the holder's PID $resumer: $(cat "$work/r2.err")"
    code=0
    wait "$resumer" || code=$?
    [[ $code -eq 0 ]] || fail "first resume: exit $code ($(cat "$work/r1.err"))"
    python3 "$here/compare_runs.py" "$work/ref" "$work/k" || fail "resumed run differs from an uninterrupted run"
    ok "a second resume on a locked directory is refused with the holder's PID; the first completes intact"
  else
    wait "$resumer" || true
    fail "run.lock never named the resuming process $resumer"
  fi
else
  fail "the run to be killed wrote no checkpoint"
fi

# 3. A completed run directory is not replaced without --force.
before=$(listing "$work/ref")
code=0
"$bin" run --quiet --out "$work/ref" "${cfg[@]}" > /dev/null 2> "$work/completed.err" || code=$?
[[ $code -eq 2 ]] || fail "run --out on a completed directory: exit $code, expected 2"
grep -q -- "--force" "$work/completed.err" || fail "run --out on a completed directory: message lacks --force: $(cat "$work/completed.err")"
[[ $(listing "$work/ref") == "$before" ]] || fail "run --out on a completed directory changed it"
ok "run --out on a completed directory: exit 2, directory untouched"
code=0
"$bin" run --quiet --force --out "$work/ref" --preset quick --set protocol.tilt_max=20 > /dev/null 2>&1 || code=$?
[[ $code -eq 0 ]] || fail "run --force on a completed directory: exit $code"
[[ $(listing "$work/ref") != "$before" ]] || fail "run --force did not replace the run"
ok "run --force replaces a completed run directory"

if ((failures > 0)); then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all lock checks passed"
