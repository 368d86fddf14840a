#!/usr/bin/env bash
# A killed ensemble: kill -9 the `grainpile ensemble` parent while its members run. No member
# may survive it (they die with their parent), and running the same command again gives the
# aggregates of an uninterrupted ensemble. The members are held with SIGSTOP before the parent
# is killed, so that none can finish on its own in the meantime (a stopped process still dies
# of SIGKILL): no timing races. A completed member whose table is shorter than its last
# checkpoint recorded, or longer than when it completed, is run again. A bad --out: exit 2.
# Usage: test_ensemble_kill_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_ensemble_kill_cli.sh /path/to/grainpile}
work=$(mktemp -d)
members=()
cleanup() {
  for p in "${members[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }

# Members of a few seconds each, checkpointing often.
ensemble=(ensemble --seeds 2 --jobs 2 --preset quick --set protocol.tilt_start=24 --set protocol.settle_time=0.1
  --set checkpoint.interval=0.01 --quiet)

# same_results A B: the two ensemble.json agree on everything but how they ran.
same_results() { python3 "$(dirname "${BASH_SOURCE[0]}")/same_ensemble_results.py" "$1" "$2"; }
# alive PID: the process exists and is not a zombie.
alive() {
  local state
  state=$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null) || return 1
  [[ -n $state && $state != Z ]]
}

"$bin" "${ensemble[@]}" --out "$work/ref" > /dev/null

"$bin" "${ensemble[@]}" --out "$work/k" > /dev/null 2>&1 &
parent=$!
# Until both members have written a checkpoint (at most 30 s).
started=0
for ((i = 0; i < 600; i++)); do
  if (($(find "$work/k" -name checkpoint.bin 2>/dev/null | wc -l) >= 2)); then
    started=1
    break
  fi
  kill -0 "$parent" 2>/dev/null || break
  sleep 0.05
done
if ((started == 1)); then
  mapfile -t members < <(pgrep -f -- "ensemble-member .*--out $work/k/" || true)
  ((${#members[@]} == 2)) || fail "expected 2 running members, found ${#members[@]}"
  for p in "${members[@]}"; do kill -STOP "$p"; done
  kill -KILL "$parent"
  wait "$parent" 2>/dev/null || true
  survivors=()
  for ((i = 0; i < 100; i++)); do
    survivors=()
    for p in "${members[@]}"; do alive "$p" && survivors+=("$p"); done
    ((${#survivors[@]} == 0)) && break
    sleep 0.05
  done
  if ((${#survivors[@]} == 0)); then
    ok "no member survives a kill -9 of the ensemble"
  else
    fail "members ${survivors[*]} survived the ensemble's kill -9"
    for p in "${members[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
    sleep 0.2
  fi

  code=0
  "$bin" "${ensemble[@]}" --out "$work/k" > "$work/rerun.txt" 2>&1 || code=$?
  [[ $code -eq 0 ]] || fail "rerun after the kill: exit $code ($(cat "$work/rerun.txt"))"
  if same_results "$work/ref/ensemble.json" "$work/k/ensemble.json"; then
    ok "the rerun after the kill gives the aggregates of an uninterrupted ensemble"
  else
    fail "the rerun after the kill differs from an uninterrupted ensemble"
  fi
else
  kill -KILL "$parent" 2>/dev/null || true
  fail "the members never wrote a checkpoint"
fi

# A member that says "completed" but whose table is cut short (here: to its header) is not
# taken as completed: the rerun runs it again, to the uninterrupted aggregates.
cp -r "$work/ref" "$work/cut"
table=$(find "$work/cut" -name displacements.csv | sort | head -n 1)
grep '^#' "$table" > "$work/header.csv" || true
head -n "$(($(wc -l < "$work/header.csv") + 1))" "$table" > "$work/cut.csv"
cp "$work/cut.csv" "$table"
code=0
"$bin" "${ensemble[@]}" --out "$work/cut" > "$work/cut.txt" 2>&1 || code=$?
[[ $code -eq 0 ]] || fail "rerun with a cut table: exit $code ($(cat "$work/cut.txt"))"
if same_results "$work/ref/ensemble.json" "$work/cut/ensemble.json"; then
  ok "a completed member with a table shorter than its checkpoint recorded is run again"
else
  fail "a completed member with a cut table was taken as completed"
fi

# A completed member whose table is longer than when it completed (a row appended) is not
# taken as completed either: summary.json records the tables' exact sizes at completion.
cp -r "$work/ref" "$work/long"
table=$(find "$work/long" -name displacements.csv | sort | head -n 1)
tail -n 1 "$table" >> "$table"
code=0
"$bin" "${ensemble[@]}" --out "$work/long" > "$work/long.txt" 2>&1 || code=$?
[[ $code -eq 0 ]] || fail "rerun with a longer table: exit $code ($(cat "$work/long.txt"))"
grep -qF "it had when the run completed (summary.json)); running it again" "$work/long.txt" ||
  fail "a member with a longer table was not named as run again: $(cat "$work/long.txt")"
if same_results "$work/ref/ensemble.json" "$work/long/ensemble.json"; then
  ok "a completed member with a table longer than summary.json records is run again"
else
  fail "a completed member with a longer table was taken as completed"
fi

# --out is checked as `grainpile run --out` checks it, before anything is run: exit 2.
touch "$work/afile"
for bad in "" /proc/grainpile-x "$work/afile/sub" "$work/afile"; do
  code=0
  "$bin" "${ensemble[@]}" --out "$bad" > "$work/bad.txt" 2>&1 || code=$?
  if [[ $code -eq 2 ]] && grep -q -- "--out" "$work/bad.txt"; then
    ok "ensemble --out '$bad': exit 2: $(head -n 1 "$work/bad.txt")"
  else
    fail "ensemble --out '$bad': exit $code: $(cat "$work/bad.txt")"
  fi
done
[[ ! -e /proc/grainpile-x ]] || fail "/proc/grainpile-x was created"

if ((failures > 0)); then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all ensemble kill checks passed"
