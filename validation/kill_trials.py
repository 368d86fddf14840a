#!/usr/bin/python3
"""Kill trials: `grainpile run` killed with SIGKILL at random moments, resumed, sometimes
killed again while resuming (a double kill), and resumed to the end; each finished run must
equal the uninterrupted one (tests/cli/compare_runs.py: every output bit for bit, wall times
aside). Then the `grainpile ensemble` parent killed at random moments and the same command
run again must give the aggregates of an uninterrupted ensemble
(tests/cli/same_ensemble_results.py).

Cases: Verlet (model A), ARKODE (model A), Verlet model B, Verlet with integrator.threads = 2.
A kill can land before summary.json exists (the resume then exits 2 saying so, and the trial
starts the run again with --force), inside a stage or after the end (nothing to resume).

Usage: kill_trials.py GRAINPILE [--trials N] [--ensemble-trials M] [--double P] [--seed S]
                      [--cases verlet,arkode,model-b,threads-2] [--work DIR]
Defaults: 8 trials per case (32 runs), 3 ensemble trials, double kills with probability 0.5.
Exit 1 if any finished run differs or a resume fails. Prints the counts per case.
"""
import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
CLI = os.path.join(os.path.dirname(HERE), 'tests', 'cli')

BASE = ['--quiet', '--set', 'pile.layers=[20, 19, 20, 19]', '--set', 'protocol.settle_time=0.03',
        '--set', 'protocol.tilt_start=24.0', '--set', 'protocol.t_max=0.04', '--set', 'protocol.min_time=0.02',
        '--set', 'protocol.post_onset_time=0.01', '--set', 'checkpoint.interval=0.01', '--set', 'output.snapshots=true']
CASES = {
    'verlet': BASE + ['--set', 'integrator.dt=5e-7'],
    'arkode': BASE + ['--set', 'protocol.tilt_start=20.0', '--set', 'integrator.method=arkode',
                      '--set', 'integrator.restart_interval=0.01',
                      '--set', 'integrator.rtol=1e-5', '--set', 'integrator.atol_position=1e-8',
                      '--set', 'integrator.atol_velocity=1e-5'],
    'model-b': BASE + ['--set', 'model.type="B"', '--set', 'integrator.dt=5e-7'],
    'threads-2': BASE + ['--set', 'integrator.threads=2', '--set', 'pile.order="x"', '--set', 'integrator.dt=5e-7'],
}
ENSEMBLE = ['ensemble', '--seeds', '2', '--jobs', '2', '--preset', 'quick', '--set', 'protocol.tilt_start=24',
            '--set', 'protocol.settle_time=0.1', '--set', 'checkpoint.interval=0.01', '--quiet']


def run(cmd, **kw):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)


def kill_after(cmd, seconds):
    """Starts cmd, SIGKILLs it after `seconds` unless it ended; returns whether it was killed."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        p.wait(timeout=seconds)
        return False
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGKILL)
        p.wait()
        return True


def same_run(a, b):
    r = run([sys.executable, os.path.join(CLI, 'compare_runs.py'), a, b])
    return r.returncode == 0, r.stdout.strip()


def trial(binary, args, out, wall, rng, p_double, counts):
    """One trial into out; returns (ok, note)."""
    killed = kill_after([binary, 'run'] + args + ['--out', out], rng.uniform(0, wall))
    counts['kills'] += killed
    if not killed:
        counts['finished_before_kill'] += 1
    resumes = 0
    while True:
        if not os.path.exists(os.path.join(out, '.grainpile-run')):
            # Killed before the directory was made: nothing to resume; started again.
            counts['before_marker'] += 1
            if kill_after([binary, 'run'] + args + ['--out', out, '--force'], rng.uniform(0, wall)):
                counts['kills'] += 1
            continue
        if not os.path.exists(os.path.join(out, 'summary.json')):
            # Killed before summary.json: --resume must say so; the run is started again.
            r = run([binary, 'run', '--resume', out])
            if r.returncode != 2 or 'stopped before it wrote summary.json' not in r.stdout:
                return False, 'resume before summary.json: exit %d: %s' % (r.returncode, r.stdout.strip())
            counts['before_summary'] += 1
            if kill_after([binary, 'run'] + args + ['--out', out, '--force'], rng.uniform(0, wall)):
                counts['kills'] += 1
            continue
        if resumes < 3 and rng.random() < p_double:
            # Killed again while resuming.
            if kill_after([binary, 'run', '--quiet', '--resume', out], rng.uniform(0, wall)):
                counts['kills'] += 1
                counts['double_kills'] += 1
                resumes += 1
                continue
        r = run([binary, 'run', '--quiet', '--resume', out])
        if r.returncode != 0:
            return False, 'resume: exit %d: %s' % (r.returncode, r.stdout.strip())
        break
    status = json.load(open(os.path.join(out, 'summary.json')))['status']
    if status != 'completed':
        return False, 'status %s after the resume' % status
    return True, ''


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('binary')
    ap.add_argument('--trials', type=int, default=8)
    ap.add_argument('--ensemble-trials', type=int, default=3)
    ap.add_argument('--double', type=float, default=0.5)
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--cases', default=','.join(CASES))
    ap.add_argument('--work')
    o = ap.parse_args()
    rng = random.Random(o.seed)
    work = o.work or tempfile.mkdtemp(prefix='kill-trials-')
    os.makedirs(work, exist_ok=True)
    failures = []
    totals = {}
    for case in o.cases.split(','):
        args = CASES[case]
        ref = os.path.join(work, case + '-ref')
        shutil.rmtree(ref, ignore_errors=True)
        start = time.monotonic()
        r = run([o.binary, 'run'] + args + ['--out', ref])
        wall = time.monotonic() - start
        if r.returncode != 0:
            print('%s: the uninterrupted run failed: %s' % (case, r.stdout))
            return 1
        counts = {'trials': 0, 'same': 0, 'kills': 0, 'double_kills': 0, 'before_marker': 0,
                  'before_summary': 0, 'finished_before_kill': 0}
        for k in range(o.trials):
            out = os.path.join(work, '%s-%d' % (case, k))
            shutil.rmtree(out, ignore_errors=True)
            counts['trials'] += 1
            ok, note = trial(o.binary, args, out, wall, rng, o.double, counts)
            if ok:
                ok, note = same_run(ref, out)
            if ok:
                counts['same'] += 1
                shutil.rmtree(out, ignore_errors=True)
            else:
                failures.append('%s trial %d (%s): %s' % (case, k, out, note))
        totals[case] = counts
        print('%s: %d s per run; %s' % (case, round(wall), json.dumps(counts)), flush=True)

    if o.ensemble_trials > 0:
        ref = os.path.join(work, 'ensemble-ref')
        shutil.rmtree(ref, ignore_errors=True)
        start = time.monotonic()
        r = run([o.binary] + ENSEMBLE + ['--out', ref])
        wall = time.monotonic() - start
        if r.returncode != 0:
            print('the uninterrupted ensemble failed: %s' % r.stdout)
            return 1
        counts = {'trials': 0, 'same': 0, 'kills': 0}
        for k in range(o.ensemble_trials):
            out = os.path.join(work, 'ensemble-%d' % k)
            shutil.rmtree(out, ignore_errors=True)
            counts['trials'] += 1
            counts['kills'] += kill_after([o.binary] + ENSEMBLE + ['--out', out], rng.uniform(0.2, wall))
            r = run([o.binary] + ENSEMBLE + ['--out', out])
            same = run([sys.executable, os.path.join(CLI, 'same_ensemble_results.py'),
                        os.path.join(ref, 'ensemble.json'), os.path.join(out, 'ensemble.json')])
            if r.returncode == 0 and same.returncode == 0:
                counts['same'] += 1
                shutil.rmtree(out, ignore_errors=True)
            else:
                failures.append('ensemble trial %d (%s): exit %d %s %s' % (k, out, r.returncode, r.stdout.strip(),
                                                                            same.stdout.strip()))
        totals['ensemble'] = counts
        print('ensemble (parent killed): %d s per ensemble; %s' % (round(wall), json.dumps(counts)), flush=True)

    for f in failures:
        print('FAIL: ' + f)
    print('%d failure(s); work directory %s' % (len(failures), work))
    if not failures and not o.work:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
