#!/usr/bin/env bash
# Write failures and checkpoint recovery (issue 18, items 3-5). The test hook
# GRAINPILE_FAIL_WRITE=<file-name-substring>:<n>[+] makes the n-th write(2) to a matching file
# fail with ENOSPC (with "+", every later one too):
#  - a failed write of a table, a state file, a checkpoint or log.txt ends the run with exit 1
#    and summary.json "failed" naming the file and the error; the last checkpoint is kept and
#    --resume finishes the run as if nothing had happened;
#  - a failed write of summary.json leaves the previous summary.json intact (stderr names the
#    file), and --resume then works;
#  - a crash between the checkpoint's two renames (checkpoint.prev.bin and a valid
#    checkpoint.bin.tmp, no checkpoint.bin) resumes from checkpoint.bin.tmp;
#  - alloc: memory that runs out after start-up (std::bad_alloc, under ulimit -v) ends the run
#    with exit 1 and summary.json "failed" with the message.
# Usage: test_write_failures_cli.sh /path/to/grainpile tables|files|summary|torn|alloc
set -euo pipefail

bin=${1:?usage: test_write_failures_cli.sh /path/to/grainpile tables|files|summary|torn|alloc}
part=${2:?tables, files, summary, torn or alloc}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
field() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1])).get(sys.argv[2]))' "$1" "$2"; }

args=(--quiet --set "pile.layers=[20, 19, 20, 19]" --set protocol.settle_time=0.03 --set protocol.tilt_start=26.0
      --set protocol.t_max=0.04 --set protocol.min_time=0.02 --set protocol.post_onset_time=0.01
      --set checkpoint.interval=0.01)

if [ "$part" != torn ] && [ "$part" != alloc ]; then
"$bin" run "${args[@]}" --out "$work/ref" > /dev/null
fi

# A failed write: exit 1, "failed" naming the file and the error, the last checkpoint kept,
# and --resume (the disk freed) ends identical to the uninterrupted run.
expect_failure() {
  local name=$1 spec=$2 file=$3
  local dir=$work/$name code=0
  GRAINPILE_FAIL_WRITE=$spec "$bin" run "${args[@]}" --out "$dir" > /dev/null 2> "$work/$name.err" || code=$?
  [ "$code" -eq 1 ] || { fail "$name ($spec): exit $code, expected 1 ($(cat "$work/$name.err"))"; return; }
  [ "$(field "$dir/summary.json" status)" = failed ] ||
    { fail "$name: summary status $(field "$dir/summary.json" status)"; return; }
  local error
  error=$(field "$dir/summary.json" error)
  case "$error" in
    *"$file"*"No space left on device"*) ;;
    *) fail "$name: summary.json error does not name $file and the error: $error" ;;
  esac
  grep -q "$file.*No space left on device" "$work/$name.err" || fail "$name: stderr: $(cat "$work/$name.err")"
  if [ "$name" != state_initial ]; then
    [ -f "$dir/checkpoint.bin" ] || fail "$name: the last checkpoint is gone"
    "$bin" run --quiet --resume "$dir" > /dev/null 2> "$work/$name.resume.err" ||
      fail "$name: resume failed: $(cat "$work/$name.resume.err")"
    python3 "$here/compare_runs.py" "$work/ref" "$dir" > "$work/$name.cmp" 2>&1 ||
      fail "$name: the resumed run differs from the uninterrupted one: $(head -5 "$work/$name.cmp")"
  fi
  echo "ok: $name ($spec) -> exit 1, $error"
}
if [ "$part" = tables ]; then
  expect_failure displacements displacements.csv:2 displacements.csv
  expect_failure energies energies.csv:2 energies.csv
  expect_failure log log.txt:4 log.txt
fi
if [ "$part" = files ]; then
  expect_failure state_tilt state_tilt_:1 state_tilt_
  expect_failure state_initial state_initial.csv:1 state_initial.csv
  expect_failure checkpoint checkpoint.bin:2 checkpoint.bin
fi

if [ "$part" = summary ]; then
# summary.json cannot be written at the end of the run (nor after): the previous one stays.
dir=$work/summary
code=0
GRAINPILE_FAIL_WRITE=summary.json:2+ "$bin" run "${args[@]}" --out "$dir" > /dev/null 2> "$work/summary.err" || code=$?
[ "$code" -eq 1 ] || fail "summary.json: exit $code, expected 1 ($(cat "$work/summary.err"))"
grep -q "summary.json.*No space left on device" "$work/summary.err" || fail "summary.json: stderr: $(cat "$work/summary.err")"
[ -s "$dir/summary.json" ] || fail "summary.json: destroyed ($(wc -c < "$dir/summary.json") bytes)"
[ "$(field "$dir/summary.json" status)" = running ] || fail "summary.json: not the previous one"
"$bin" run --quiet --resume "$dir" > /dev/null 2> "$work/summary.resume.err" ||
  fail "summary.json: resume failed: $(cat "$work/summary.resume.err")"
[ "$(field "$dir/summary.json" status)" = completed ] || fail "summary.json: the resumed run did not complete"
python3 "$here/compare_runs.py" "$work/ref" "$dir" > "$work/summary.cmp" 2>&1 ||
  fail "summary.json: the resumed run differs: $(head -5 "$work/summary.cmp")"
echo "ok: summary.json write failed -> exit 1, previous summary.json intact, resumed"
fi

if [ "$part" = torn ]; then

# A crash between the checkpoint's two renames: checkpoint.prev.bin and a valid
# checkpoint.bin.tmp are left. The run is killed once two checkpoints exist (stopped with
# SIGSTOP first, so that it cannot run on while the files are arranged).
slow=("${args[@]}" --set integrator.dt=5e-7)
"$bin" run "${slow[@]}" --out "$work/slowref" > /dev/null
dir=$work/torn
"$bin" run "${slow[@]}" --out "$dir" > /dev/null 2>&1 &
pid=$!
caught=no
for _ in $(seq 1 5000); do
  if [ -f "$dir/checkpoint.prev.bin" ]; then
    kill -STOP "$pid" 2>/dev/null && caught=yes
    break
  fi
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.002
done
kill -KILL "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
[ "$caught" = yes ] || fail "torn: the run ended before it had two checkpoints"
if [ -f "$dir/checkpoint.bin" ]; then
  cp "$dir/checkpoint.bin" "$dir/checkpoint.bin.tmp"
  rm "$dir/checkpoint.bin"
fi
cp "$dir/checkpoint.bin.tmp" "$work/tmp.bin"
"$bin" run --quiet --resume "$dir" > /dev/null 2> "$work/torn.err" || fail "torn: resume failed: $(cat "$work/torn.err")"
grep -q "from checkpoint.bin.tmp, the newest valid checkpoint" "$work/torn.err" ||
  fail "torn: did not resume from checkpoint.bin.tmp: $(cat "$work/torn.err")"
grep -q "resumed from the checkpoint at" "$dir/log.txt" || fail "torn: the run was started over"
python3 "$here/compare_runs.py" "$work/slowref" "$dir" > "$work/torn.cmp" 2>&1 ||
  fail "torn: the resumed run differs from the uninterrupted one: $(head -5 "$work/torn.cmp")"
echo "ok: torn between renames -> $(cat "$work/torn.err")"
fi

# Memory runs out after start-up: a pile of 120000 grains (past the size budget: --allow-large)
# needs about 100 MB; its first tilt's roughness snapshot ring, 1000 snapshots of the ~120000
# grains of the top three layers, 960 MB more, which ulimit -v refuses. The run has written
# summary.json ("running") by then; the std::bad_alloc must end it as "failed", exit 1.
if [ "$part" = alloc ]; then
  dir=$work/alloc
  code=0
  (ulimit -v 700000 && exec "$bin" run --quiet --allow-large --set "pile.layers=[40000, 39999, 40000]" \
     --set protocol.settle_time=0 --set observe.roughness_snapshots=1000 --set output.snapshots=false \
     --out "$dir") > /dev/null 2> "$work/alloc.err" || code=$?
  [ "$code" -eq 1 ] || fail "alloc: exit $code, expected 1 ($(cat "$work/alloc.err"))"
  if [ -f "$dir/summary.json" ]; then
    [ "$(field "$dir/summary.json" status)" = failed ] || fail "alloc: summary status $(field "$dir/summary.json" status)"
    error=$(field "$dir/summary.json" error)
    [[ $error == *bad_alloc* ]] || fail "alloc: summary.json error: $error"
    grep -q "^failed: .*bad_alloc" "$dir/log.txt" || fail "alloc: log.txt: $(tail -n 2 "$dir/log.txt")"
    echo "ok: alloc -> exit $code, summary.json error \"$error\""
  else
    fail "alloc: no summary.json (the memory ran out before start-up): $(cat "$work/alloc.err")"
  fi
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all write-failure checks passed"
