"""Fixtures of the module's tests: the command line built next to the module, and a small
configuration (the pile of tests/cli/test_interrupt_cli.sh) that runs in about a second."""
import os
import subprocess
import sys

import pytest

import grainpile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
COMPARE_RUNS = os.path.join(SOURCE, "tests", "cli", "compare_runs.py")

# --set overrides of the quick preset: 74 equal grains (no size spread), one settling stage
# and a few short tilts up to the onset.
SMALL = {
    "pile.layers": [20, 19, 20, 19],
    "pile.size_spread": 0.0,
    "protocol.settle_time": 0.03,
    "protocol.tilt_start": 26.0,
    "protocol.t_max": 0.04,
    "protocol.min_time": 0.02,
    "protocol.post_onset_time": 0.01,
    "checkpoint.interval": 0.01,
    "integrator.dt": 5e-7,
}


def set_args(keys):
    """The command line's --set options for keys, with the values as the module writes them."""
    out = []
    for k, v in keys.items():
        out += ["--set", "%s=%s" % (k, grainpile._toml(k, v))]
    return out


@pytest.fixture(scope="session")
def grainpile_bin():
    path = os.environ.get("GRAINPILE_BIN")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("GRAINPILE_BIN must name the grainpile command built with the module (ctest sets it)")
    return path


@pytest.fixture(scope="session")
def cli_run(grainpile_bin, tmp_path_factory):
    """A run of SMALL by the command line: its directory."""
    return run_cli(grainpile_bin, SMALL, tmp_path_factory.mktemp("cli") / "run")


def run_cli(grainpile_bin, keys, out):
    """`grainpile run --preset quick` with keys as --set overrides into out: out."""
    subprocess.run([grainpile_bin, "run", "--quiet", "--preset", "quick"] + set_args(keys) + ["--out", str(out)],
                   check=True, capture_output=True)
    return out


def cli_error(grainpile_bin, args, tmp_path):
    """The message of a refused `grainpile run` (exit 2, "error: MESSAGE" on stderr)."""
    r = subprocess.run([grainpile_bin, "run", "--quiet"] + args + ["--out", str(tmp_path / "refused")],
                       capture_output=True, text=True)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
    assert len(lines) == 1, r.stderr
    return lines[0][len("error: "):]


def python():
    """The interpreter these tests run under (ctest names /usr/bin/python3)."""
    return sys.executable
