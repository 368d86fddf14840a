#!/usr/bin/env bash
# What `run --resume` reads, and what it says when it cannot (issue 18 item 8):
# - checkpoint.bin that is a directory, a symbolic link to /dev/zero, a FIFO, or a regular
#   file larger than the cap (4 GiB): exit 2 at once, naming the file and what it is;
# - a run directory with its marker but without summary.json (killed before it wrote it):
#   exit 2 saying the run stopped before summary.json and how to start it again;
# - a run killed inside a tilt before any checkpoint there, resumed from the checkpoint
#   between the tilts: log.txt says each "tilt N deg:" once, and the outputs are those of an
#   uninterrupted run.
# Usage: test_checkpoint_files_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_checkpoint_files_cli.sh /path/to/grainpile}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
pid=
cleanup() {
  [[ -n $pid ]] && { kill -CONT "$pid" 2>/dev/null || true; kill -KILL "$pid" 2>/dev/null || true; }
  rm -rf "$work"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }

# A small pile, two tilts and more; checkpoints only at the ends of stages (settling, each
# tilt), so that a kill inside a tilt resumes from the checkpoint before the tilt.
args=(--quiet --set "pile.layers=[20, 19, 20, 19]" --set protocol.settle_time=0.03 --set protocol.tilt_start=18.0
      --set protocol.t_max=0.04 --set protocol.min_time=0.02 --set protocol.post_onset_time=0.01
      --set checkpoint.interval=0 --set integrator.dt=5e-7)

"$bin" run "${args[@]}" --out "$work/ref" > /dev/null

# An interrupted run (SIGTERM once its first checkpoint exists) to spoil.
"$bin" run "${args[@]}" --out "$work/base" > /dev/null 2>&1 &
pid=$!
for _ in $(seq 1 3000); do [[ -f $work/base/checkpoint.bin ]] && break; sleep 0.01; done
kill -TERM "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
pid=
[[ -f $work/base/checkpoint.bin ]] || fail "the run wrote no checkpoint"

# expect_resume_refusal NAME MESSAGE: `run --resume` of $work/NAME exits 2 within 20 s with MESSAGE.
# SIGKILL (SIGTERM asks a run to stop at its next chunk) and 2 GB of address space: a reader
# without bounds (/dev/zero) ends as a failure, not as a machine out of memory.
expect_resume_refusal() {
  local code=0
  (ulimit -v 2000000 && exec timeout -s KILL 20 "$bin" run --quiet --resume "$work/$1") > "$work/$1.out" 2>&1 || code=$?
  if [[ $code -eq 2 ]] && grep -qF -- "$2" "$work/$1.out"; then
    ok "$1: exit 2: $(head -n 1 "$work/$1.out")"
  else
    fail "$1: exit $code (137: killed after 20 s), expected 2 with '$2': $(head -c 400 "$work/$1.out")"
  fi
}

cp -r "$work/base" "$work/dir"
rm "$work/dir/checkpoint.bin" && mkdir "$work/dir/checkpoint.bin"
expect_resume_refusal dir "checkpoint $work/dir/checkpoint.bin is not a regular file (a directory)"

cp -r "$work/base" "$work/zero"
rm "$work/zero/checkpoint.bin" && ln -s /dev/zero "$work/zero/checkpoint.bin"
expect_resume_refusal zero "checkpoint $work/zero/checkpoint.bin is not a regular file (a character device)"

cp -r "$work/base" "$work/fifo"
rm "$work/fifo/checkpoint.bin" && mkfifo "$work/fifo/checkpoint.bin"
expect_resume_refusal fifo "checkpoint $work/fifo/checkpoint.bin is not a regular file (a FIFO)"

# A sparse file one byte over the cap: refused by its size, without reading it.
cp -r "$work/base" "$work/huge"
truncate -s $((4 * 1024 * 1024 * 1024 + 1)) "$work/huge/checkpoint.bin"
expect_resume_refusal huge "checkpoint $work/huge/checkpoint.bin is 4294967297 bytes, more than the 4294967296 a checkpoint may have"

# The marker without summary.json: the run was killed before it wrote it.
mkdir "$work/early" && cp "$work/base/.grainpile-run" "$work/early/"
expect_resume_refusal early "--resume $work/early: the run was stopped before it wrote summary.json"
grep -qF -- "--out $work/early --force" "$work/early.out" || fail "early: no way to start again: $(cat "$work/early.out")"
mkdir "$work/none"
expect_resume_refusal none "--resume $work/none: not a grainpile run directory (no .grainpile-run)"

# Killed (SIGKILL) inside the second tilt, after its "tilt N deg:" line and before the tilt's
# end: the checkpoint is the one after the first tilt. The run is held with SIGSTOP while its
# log is read, so that it cannot leave the tilt meanwhile.
"$bin" run "${args[@]}" --out "$work/killed" > /dev/null 2>&1 &
pid=$!
caught=0
for _ in $(seq 1 6000); do
  if [[ -f $work/killed/log.txt ]]; then
    kill -STOP "$pid" 2>/dev/null || break
    starts=$(grep -c '^tilt .* deg: ' "$work/killed/log.txt" || true)
    ends=$(grep -c '^tilt .* deg done: ' "$work/killed/log.txt" || true)
    if ((starts == 2 && ends == 1)); then
      caught=1
      break
    fi
    ((ends >= 2)) && break
    kill -CONT "$pid" 2>/dev/null || break
  fi
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.005
done
kill -KILL "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
pid=
if ((caught == 1)); then
  "$bin" run --quiet --resume "$work/killed" > "$work/killed.out" 2>&1 || fail "resume failed: $(cat "$work/killed.out")"
  grep -q "^resumed from the checkpoint at after the tilt to " "$work/killed/log.txt" ||
    fail "not resumed between the tilts: $(grep resumed "$work/killed/log.txt")"
  repeated=$(grep -E '^(tilt |settled: |onset at tilt |checkpoint: )' "$work/killed/log.txt" | sort | uniq -d)
  [[ -z $repeated ]] && ok "killed inside the second tilt and resumed between the tilts: no log line repeated" ||
    fail "log.txt repeats: $repeated"
  python3 "$here/compare_runs.py" "$work/ref" "$work/killed" || fail "the resumed run differs from the uninterrupted one"
else
  fail "the run was not caught inside its second tilt"
fi

if ((failures > 0)); then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all checkpoint-file checks passed"
