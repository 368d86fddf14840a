#!/usr/bin/env bash
# Ranges that cannot wrap and extremes that cannot run away (issue 18, items 6-8): integers
# past their range or past 64 bits, floating keys outside physical bounds, configurations
# over the size budget, bad --out and configuration paths, ensemble seed options. Each is
# refused before any work: exit 2, a message naming the key (or option) and its range, and
# no output directory. All refusals, so each case takes well under a second.
# Usage: test_ranges_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_ranges_cli.sh /path/to/grainpile}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# expect NAME PATTERN ARGS...: `grainpile ARGS` exits 2 within 20 s with PATTERN in its message.
expect() {
  local name=$1 pattern=$2
  shift 2
  set +e
  timeout 20 "$bin" "$@" > "$work/err.txt" 2>&1
  local code=$?
  set -e
  [ "$code" -eq 2 ] || fail "$name: exit code $code, expected 2: $(head -c 300 "$work/err.txt")"
  grep -qF -- "$pattern" "$work/err.txt" || fail "$name: message lacks '$pattern': $(head -c 300 "$work/err.txt")"
  echo "ok: $name -> $(head -n 1 "$work/err.txt" | head -c 200)"
}
# run_set NAME PATTERN KEY=VALUE: `grainpile run --set KEY=VALUE` is refused, no directory made.
run_set() {
  local name=$1 pattern=$2 set=$3
  expect "$name" "$pattern" run --quiet --out "$work/out-$name" --set "$set"
  [ ! -e "$work/out-$name" ] || fail "$name: output directory was created"
}

# Item 6: integers never wrap and are never capped.
run_set layers-wrap 'pile.layers must be at least 1 layer, each in [3, 100000] grains (got 4294967336)' 'pile.layers=[4294967336,39,40,39]'
run_set threads-wrap 'integrator.threads must be 1 or 2 (got 4294967297)' 'integrator.threads=4294967297'
run_set threads-old-name 'integrator.threads must be 1 or 2 (got 4294967297)' 'numerics.threads=4294967297'
run_set snapshots-wrap 'observe.roughness_snapshots must be in [2, 1000] (got 4294967297)' 'observe.roughness_snapshots=4294967297'
run_set seed-2-70 'seed must be in [0, 9223372036854775807] (got 1180591620717411303424, past 64 bits)' 'seed=1180591620717411303424'
run_set seed-2-64 'seed must be in [0, 9223372036854775807] (got 18446744073709551615, past 64 bits)' 'seed=18446744073709551615'
run_set seed-2-63 'seed must be in [0, 9223372036854775807] (got 9223372036854775808, past 64 bits)' 'seed=9223372036854775808'
run_set seed-negative 'seed must be in [0, 9223372036854775807] (got -1)' 'seed=-1'
run_set seed-hex 'seed must be in [0, 9223372036854775807] (got 0xffffffffffffffff, past 64 bits)' 'seed=0xffffffffffffffff'
# The same from a file: the line is named.
printf 'seed = 18446744073709551615\n' > "$work/seed.toml"
expect seed-file "seed must be in [0, 9223372036854775807] ($work/seed.toml line 1)" run --quiet --out "$work/out-seed-file" "$work/seed.toml"

ens() { expect "$1" "$2" ensemble --quiet --out "$work/ens-$1" "${@:3}"; [ ! -e "$work/ens-$1" ] || fail "$1: ensemble directory was created"; }
ens seed0-last 'must be <= 9223372036854775807' --seeds 2 --seed0 9223372036854775807
ens seed0-negative '--seed0 must be an integer in [0, 9223372036854775807] (got -1)' --seeds 2 --seed0 -1
ens seed0-2-64 '--seed0 must be an integer in [0, 9223372036854775807] (got 18446744073709551616)' --seeds 1 --seed0 18446744073709551616
ens seeds-negative '--seeds must be an integer in [1, 100000] (got -1)' --seeds -1
ens seeds-zero '--seeds must be an integer in [1, 100000] (got 0)' --seeds 0
ens seeds-huge '--seeds must be an integer in [1, 100000] (got 99999999999)' --seeds 99999999999
ens seeds-text '--seeds must be an integer in [1, 100000] (got two)' --seeds two

# Item 7: floating keys within physical ranges, and the size budget.
run_set check-interval-tiny 'protocol.check_interval must be in [1e-09, protocol.t_max] s (got 1e-300)' 'protocol.check_interval=1e-300'
run_set sample-interval-tiny 'observe.sample_interval must be in [1e-09, 10000] s (got 1e-12)' 'observe.sample_interval=1e-12'
run_set tilt-step-tiny 'protocol.tilt_step must be in [0.001, 45] deg (got 1e-300)' 'protocol.tilt_step=1e-300'
run_set layers-huge 'pile.layers must be at least 1 layer, each in [3, 100000] grains (got 100000000)' 'pile.layers=[100000000]'
run_set mass-huge 'grain.mass must be in [1e-18, 10000] kg (got 1e+300)' 'grain.mass=1e300'
run_set gravity-huge 'model.gravity must be in [0, 1000] m/s^2 (got 1e+300)' 'model.gravity=1e300'
run_set epsilon-huge 'model.epsilon must be in [1e-30, 1e+09] J (got 1e+300)' 'model.epsilon=1e300'
run_set alpha-huge 'model.alpha must be in (6, 1000] (got 1e+300)' 'model.alpha=1e300'
run_set radius-huge 'grain.radius must be in [1e-06, 1] m (got 1e+300)' 'grain.radius=1e300'
run_set budget-energy-rows 'energy rows per tilt (protocol.t_max / protocol.check_interval), over the budget of 1e+06: change protocol.check_interval or protocol.t_max, or pass --allow-large' 'protocol.check_interval=1e-8'
run_set budget-samples 'D(s) samples per tilt x surface grains' 'observe.sample_interval=1e-8'
run_set budget-grains '180000 grains (the sum of pile.layers), over the budget of 100000' 'pile.layers=[90000,90000]'
expect budget-tilts 'tilts ((protocol.tilt_max - protocol.tilt_start) / protocol.tilt_step + 1), over the budget of 10000' \
  run --quiet --out "$work/out-tilts" --set protocol.tilt_start=0 --set protocol.tilt_max=88 --set protocol.tilt_step=0.001
ens budget-member 'over the budget of 100000: change pile.layers, or pass --allow-large' --seeds 1 --set 'pile.layers=[90000,90000]'

# Item 8: the message names the right key or file.
for v in 0 -1 nan; do run_set "radius-$v" "grain.radius must be in [1e-06, 1] m (got $v)" "grain.radius=$v"; done
run_set t-max-negative 'protocol.t_max must be in (0, 10000] s (got -1)' 'protocol.t_max=-1'
expect out-empty '--out must name a directory (got "")' run --quiet --out ''
expect out-proc '--out /proc/x/y cannot be created' run --quiet --out /proc/x/y
touch "$work/afile"
expect out-file-parent "--out $work/afile/sub cannot be created: $work/afile is not a directory" run --quiet --out "$work/afile/sub"
mkdir "$work/adir"
expect config-directory "configuration file $work/adir is a directory" run --quiet --out "$work/out-dir" "$work/adir"
[ ! -e "$work/out-dir" ] || fail "config-directory: output directory was created"

# A run inside the ranges still runs (and --out with a new parent path is made).
"$bin" run --quiet --out "$work/new/parent/run" --set 'pile.layers=[10, 9]' --set protocol.settle_time=0.0 \
  --set protocol.tilt_start=10.0 --set protocol.tilt_max=10.0 --set seed=9223372036854775807 > /dev/null \
  || fail "a run inside the ranges failed"
grep -q '"seed": 9223372036854775807' "$work/new/parent/run/summary.json" || fail "seed 2^63-1 not recorded as given"

if [ "$failures" -ne 0 ]; then echo "$failures failure(s)" >&2; exit 1; fi
echo "all range checks passed"
