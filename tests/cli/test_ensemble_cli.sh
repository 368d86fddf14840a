#!/usr/bin/env bash
# End-to-end test of `grainpile ensemble`: a small ensemble (quick preset, shortened; 2 grid
# points x 4 seeds) must give the same ensemble.json (apart from how it ran: "run" and each
# member's "execution") with --jobs 1, --jobs 2 and under mpirun -np 2; a finished ensemble
# resumes without running anything, an interrupted member is run again alone, a member that
# blows up is reported while the others complete, and configuration errors exit 2 before
# anything is created.
# Usage: test_ensemble_cli.sh /path/to/grainpile [/path/to/mpiexec]
set -euo pipefail

bin=${1:?usage: test_ensemble_cli.sh /path/to/grainpile [/path/to/mpiexec]}
mpiexec=${2:-$(command -v mpirun || true)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }

# Members of about half a CPU second each: the quick pile, settled for 0.1 s only, tilted
# from 26 degrees in 0.05 s tilts up to 36 (most slide at 30).
short=(--set protocol.settle_time=0.1 --set protocol.tilt_start=26.0 --set protocol.t_max=0.05
  --set protocol.post_onset_time=0.01 --set protocol.tilt_max=36.0)
ensemble=(ensemble --seeds 4 --grid model.eta=0.95,0.5 "${short[@]}" --quiet)

# json_field FILE EXPR: EXPR evaluated on the parsed document d.
json_field() { python3 -c "import json, sys; d = json.load(open(sys.argv[1])); print($2)" "$1"; }

# same_results A B: the two ensemble.json agree on everything but how they ran.
same_results() { python3 "$(dirname "${BASH_SOURCE[0]}")/same_ensemble_results.py" "$1" "$2"; }

# 1. Configuration errors: exit 2, the problem named, no directory created.
expect_error() {
  local name=$1 pattern=$2
  shift 2
  local out="$work/bad-$name" code=0
  "$bin" ensemble --out "$out" "$@" >"$work/err.txt" 2>&1 || code=$?
  [[ $code -eq 2 ]] || fail "$name: exit code $code, expected 2 ($(cat "$work/err.txt"))"
  grep -q -- "$pattern" "$work/err.txt" || fail "$name: message lacks '$pattern': $(cat "$work/err.txt")"
  [[ ! -e $out ]] || fail "$name: output directory was created"
  echo "ok: $name -> $(head -c 160 "$work/err.txt")"
}
expect_error grid-seed "use --seeds and --seed0" --seeds 2 --grid seed=1,2
expect_error set-seed "member seeds are --seed0 + k" --seeds 2 --set seed=3
expect_error unknown-grid-key "did you mean model.eta" --seeds 2 --grid model.etta=0.5,0.6
expect_error grid-out-of-range "at grid point model.eta=1.5" --seeds 2 --grid model.eta=0.5,1.5
expect_error repeated-value "given twice" --seeds 2 --grid model.eta=0.5,0.5
expect_error grid-and-set "also given with --set" --seeds 2 --grid model.eta=0.5,0.6 --set model.eta=0.5
expect_error no-seeds "seeds" --seeds 0
mkdir -p "$work/not-ensemble" && echo x >"$work/not-ensemble/file"
code=0
"$bin" ensemble --seeds 1 --out "$work/not-ensemble" >"$work/err.txt" 2>&1 || code=$?
[[ $code -eq 2 ]] && grep -q "not a grainpile ensemble directory" "$work/err.txt" &&
  ok "a non-empty foreign --out is refused" || fail "foreign --out: exit $code, $(cat "$work/err.txt")"

# 2. --jobs 1, then the outputs and the rules.
"$bin" "${ensemble[@]}" --out "$work/j1" --jobs 1
python3 - "$work/j1" <<'PY' || failures=$((failures + 1))
import csv, json, math, os, sys
d = sys.argv[1]
e = json.load(open(os.path.join(d, 'ensemble.json')))
assert e['format'] == 'grainpile-ensemble' and e['version'] == 1
assert e['run']['members_run'] == 8 and e['run']['jobs_per_process'] == 1
members = e['members']
assert [m['index'] for m in members] == list(range(8))
assert [(m['label'], m['seed']) for m in members[:5]] == \
    [('model.eta=0.95', s) for s in (1, 2, 3, 4)] + [('model.eta=0.5', 1)]
def table(name):
    with open(os.path.join(d, name)) as f:
        return list(csv.DictReader(line for line in f if not line.startswith('#')))
assert len(table('members.csv')) == 8 and len(table('aggregate.csv')) == 2
for m in members:
    assert m['status'] == 'completed', m
    s = json.load(open(os.path.join(d, m['directory'], 'summary.json')))
    assert s['seed'] == m['seed'] and s['config']['model']['eta'] == float(m['label'].split('=')[1])
    assert s['theta_aval_deg'] == m['theta_aval_deg'] and s['t_aval_s'] == m['t_aval_s']
    # Below onset: the highest tilt without onset, its last grid sample.
    quiet = [t['tilt_deg'] for t in s['tilts'] if not t['onset']]
    below = m['tau_below_onset']
    assert (below is None) == (not quiet)
    if below:
        assert below['tilt_deg'] == max(quiet)
        if m['theta_aval_deg'] is not None:
            assert below['tilt_deg'] == m['theta_aval_deg'] - 2.0
        rows = [r for r in table(os.path.join(m['directory'], 'displacements.csv'))
                if float(r['tilt_deg']) == below['tilt_deg']]
        last = max(float(r['time_s']) for r in rows)
        assert below['time_s'] == last and below['samples'] == sum(float(r['time_s']) == last for r in rows)
    # After onset: the "end" rows at Theta_aval.
    after = m['tau_after_onset']
    assert (after is None) == (m['theta_aval_deg'] is None)
    if after:
        rows = [r for r in table(os.path.join(m['directory'], 'displacement_events.csv'))
                if r['tag'] == 'end' and float(r['tilt_deg']) == m['theta_aval_deg']]
        assert after['samples'] == len(rows) > 0
for a in e['aggregates']:
    mine = [m for m in members if m['grid_point'] == a['grid_point']]
    th = a['theta_aval_deg']
    assert sum(h['count'] for h in th['histogram']) + th['no_avalanche'] == a['completed'] == 4
    for key in ('tau_below_onset', 'tau_after_onset'):
        taus = [m[key]['fit']['tau'] for m in mine if m[key] and m[key]['fit']]
        agg = a[key]['members']
        assert agg['count'] == len(taus)
        if taus:
            mean = sum(taus) / len(taus)
            assert abs(agg['mean'] - mean) <= 1e-12 * abs(mean)
        if len(taus) > 1:
            sd = math.sqrt(sum((t - mean) ** 2 for t in taus) / (len(taus) - 1))
            assert abs(agg['stderr'] - sd / math.sqrt(len(taus))) <= 1e-12 * sd
        pooled = a[key]['pooled']
        if pooled['fit']:
            used = sum(m[key]['samples_at_least_min_s'] for m in mine if m[key])
            assert pooled['fit']['sample_count'] == used
    pairs = [(m['t_aval_s'], m['t_W_s']) for m in mine if m['t_aval_s'] is not None and m['t_W_s'] is not None]
    assert a['t_aval_ge_t_W']['pairs'] == len(pairs)
    assert a['t_aval_ge_t_W']['at_least'] == sum(x >= y for x, y in pairs)
print('ok: outputs of the --jobs 1 ensemble follow the rules')
PY

# 3. --jobs 2: the same results.
"$bin" "${ensemble[@]}" --out "$work/j2" --jobs 2
same_results "$work/j1/ensemble.json" "$work/j2/ensemble.json" &&
  ok "--jobs 1 and --jobs 2 give the same ensemble.json" || fail "--jobs 1 and --jobs 2 differ"

# 4. MPI: the same results from two ranks.
if [[ $(json_field "$work/j1/ensemble.json" "d['run']['mpi_built']") != True ]]; then
  echo "SKIP: this grainpile was built without MPI; the mpirun comparison is not run"
elif [[ -z $mpiexec ]]; then
  echo "SKIP: no mpirun found; the mpirun comparison is not run"
else
  # Containers often forbid the shared-memory single copy; as root mpirun needs the flag.
  export OMPI_MCA_btl_vader_single_copy_mechanism=none
  "$mpiexec" -np 2 --oversubscribe --allow-run-as-root "$bin" "${ensemble[@]}" --out "$work/mpi"
  [[ $(json_field "$work/mpi/ensemble.json" "d['run']['mode'], d['run']['mpi_ranks']") == "mpi 2" ]] &&
    ok "ran under MPI with 2 ranks" || fail "not run under MPI: $(json_field "$work/mpi/ensemble.json" "d['run']")"
  same_results "$work/j1/ensemble.json" "$work/mpi/ensemble.json" &&
    ok "--jobs 1 and mpirun -np 2 give the same ensemble.json" || fail "--jobs 1 and mpirun -np 2 differ"
fi

# 5. Resuming a finished ensemble runs nothing and changes no member.
stamp=$(stat -c "%y %n" "$work"/j1/members/*/seed-*/summary.json | md5sum)
"$bin" "${ensemble[@]}" --out "$work/j1" --jobs 2
[[ $(json_field "$work/j1/ensemble.json" "d['run']['members_run'], d['run']['members_found_complete']") == "0 8" ]] &&
  ok "resuming a finished ensemble runs nothing" || fail "resume ran members: $(json_field "$work/j1/ensemble.json" "d['run']")"
[[ $(stat -c "%y %n" "$work"/j1/members/*/seed-*/summary.json | md5sum) == "$stamp" ]] ||
  fail "resume touched a member's summary.json"
same_results "$work/j1/ensemble.json" "$work/j2/ensemble.json" || fail "resumed results differ"

# An interrupted member ("running") is run again, alone, to the same numbers.
python3 - "$work/j1/members/model.eta=0.5/seed-3/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); s['status'] = 'running'; json.dump(s, open(sys.argv[1], 'w'))
PY
"$bin" "${ensemble[@]}" --out "$work/j1"
[[ $(json_field "$work/j1/ensemble.json" "[m['index'] for m in d['members'] if m['execution']['ran_now']]") == "[6]" ]] &&
  ok "an interrupted member is run again alone" || fail "rerun of an interrupted member: $(json_field "$work/j1/ensemble.json" "d['run']")"
same_results "$work/j1/ensemble.json" "$work/j2/ensemble.json" || fail "the rerun member gave other numbers"

# Another configuration in the same directory is refused.
code=0
"$bin" "${ensemble[@]}" --out "$work/j1" --set protocol.tilt_step=1.0 >"$work/err.txt" 2>&1 || code=$?
[[ $code -eq 2 ]] && grep -q "protocol.tilt_step differs" "$work/err.txt" &&
  ok "a directory run with another configuration is refused" || fail "config mismatch: exit $code, $(cat "$work/err.txt")"

# 6. A member that blows up (dt = 5e-4 s: overlap within milliseconds) is reported; the
#    members after it complete; a rerun keeps it failed unless --retry-failed.
failing=(ensemble --seeds 2 --grid integrator.dt=5e-4,2e-6 "${short[@]}" --quiet --jobs 1)
code=0
"$bin" "${failing[@]}" --out "$work/fail" 2>"$work/err.txt" || code=$?
[[ $code -eq 1 ]] && grep -q "2 of 4 members failed" "$work/err.txt" && ok "failed members: exit 1, counted" ||
  fail "failing ensemble: exit $code, $(cat "$work/err.txt")"
python3 - "$work/fail" <<'PY' || failures=$((failures + 1))
import json, os, sys
e = json.load(open(os.path.join(sys.argv[1], 'ensemble.json')))
status = [m['status'] for m in e['members']]
assert status == ['failed', 'failed', 'completed', 'completed'], status
for m in e['members'][:2]:
    assert 'overlap' in m['error'] or 'left the box' in m['error'], m['error']
a = e['aggregates'][0]
assert a['failed'] == 2 and a['completed'] == 0 and len(a['failures']) == 2
assert a['failures'][0]['error'] == e['members'][0]['error']
assert e['aggregates'][1]['completed'] == 2
print('ok: the failed members are reported with their errors, the others completed')
PY
code=0
"$bin" "${failing[@]}" --out "$work/fail" 2>/dev/null || code=$?
[[ $code -eq 1 && $(json_field "$work/fail/ensemble.json" "d['run']['members_run'], d['run']['members_found_failed']") == "0 2" ]] &&
  ok "failed members are not rerun without --retry-failed" || fail "rerun without --retry-failed: exit $code"
code=0
"$bin" "${failing[@]}" --out "$work/fail" --retry-failed 2>/dev/null || code=$?
[[ $code -eq 1 && $(json_field "$work/fail/ensemble.json" "d['run']['members_run']") == 2 ]] &&
  ok "--retry-failed runs the failed members again" || fail "--retry-failed: exit $code"

# 7. --plot: a PNG per grid point, or a note when there is no matplotlib.
"$bin" "${ensemble[@]}" --out "$work/j2" --plot >"$work/plot.txt" 2>&1 || fail "--plot failed: $(cat "$work/plot.txt")"
plots=$(json_field "$work/j2/ensemble.json" "d['run']['plots']['status']")
if [[ $plots == written ]]; then
  [[ -s "$work/j2/plots/model.eta=0.95.png" && -s "$work/j2/plots/model.eta=0.5.png" ]] &&
    ok "--plot wrote a PNG per grid point" || fail "--plot: PNG files missing"
else
  grep -q "^note: " "$work/plot.txt" && echo "ok: --plot skipped with a note: $(grep '^note: ' "$work/plot.txt")" ||
    fail "--plot $plots without a note"
fi

if [[ $failures -ne 0 ]]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all ensemble CLI checks passed"
