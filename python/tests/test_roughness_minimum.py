"""t_W in a run's outputs is the minimum rule (grainpile.prominent_minimum, docs/physics.md
"Events") applied to that run's own roughness.csv, tilt by tilt, on W of Eq. 6-7 (t_W_s) and
on the top-layer width (t_W_surface_s); a run stopped inside a tilt and resumed reports the
same."""
import json
import math
import os
import signal
import struct
import subprocess
import sys
import time

import numpy as np
import pytest

import grainpile
from conftest import COMPARE_RUNS, SMALL, run_cli, set_args

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                "tests", "cli"))
import checkpoint_tool  # noqa: E402

# Two quiet tilts of 0.25 s (none ends by arrest) on the small pile: long enough for the
# rule's candidates to be judged; a checkpoint every 10 ms.
LONG = dict(SMALL, **{"protocol.tilt_start": 10.0, "protocol.tilt_max": 14.0, "protocol.t_max": 0.25,
                      "protocol.min_time": 0.25, "integrator.dt": 1e-6})
PREFIX = {"W_m": "t_W", "top_width_m": "t_W_surface"}


@pytest.fixture(scope="module")
def long_run(grainpile_bin, tmp_path_factory):
    return run_cli(grainpile_bin, LONG, tmp_path_factory.mktemp("tw") / "run")


def csv_value(text):
    return None if text == "" else float(text)


def test_t_w_is_the_rule_on_the_runs_roughness_csv(long_run):
    run = grainpile.read_run(long_run)
    summary, rough = run["summary"], run["roughness"]
    rows = list(zip(*[run["tilts"][k] for k in ("tilt_deg",) + tuple(
        p + suffix for p in PREFIX.values() for suffix in ("_s", "_prominence_m", "_breathing_m"))]))
    assert len(summary["tilts"]) == len(rows) == 2
    found = 0
    for tilt, row in zip(summary["tilts"], rows):
        at = rough["tilt_deg"] == tilt["tilt_deg"]
        assert at.sum() == 200  # 0.25 s of rows every 1.25 ms
        columns = dict(zip((p + suffix for p in PREFIX.values() for suffix in ("_s", "_prominence_m", "_breathing_m")),
                           row[1:]))
        for column, prefix in PREFIX.items():
            m = grainpile.prominent_minimum(rough["time_s"][at], rough[column][at])
            assert m["judged"] > 0, (tilt["tilt_deg"], column)
            if not m["found"]:
                assert tilt[prefix + "_s"] is None and math.isnan(columns[prefix + "_s"])
                continue
            found += 1
            # roughness.csv holds 12 significant digits: the same sample, prominence to that
            assert tilt[prefix + "_s"] == pytest.approx(m["time"], rel=1e-11)
            assert tilt[prefix + "_prominence_m"] == pytest.approx(m["prominence"], rel=1e-6)
            assert tilt[prefix + "_breathing_m"] == pytest.approx(m["breathing"], rel=1e-6)
            assert columns[prefix + "_s"] == pytest.approx(m["time"], rel=1e-9)
            assert columns[prefix + "_prominence_m"] == pytest.approx(m["prominence"], rel=1e-6)
        # The filtered minimum is kept under its own name: the lowest of the listed minima.
        if tilt["roughness_minima_s"]:
            assert tilt["t_W_filtered_s"] in tilt["roughness_minima_s"] and tilt["W_min_m"] > 0
    assert found > 0  # else the equality above would only compare two empty results
    assert summary["t_W_at_aval_s"] is None  # no avalanche in these two tilts


def test_a_resumed_run_reports_the_same_t_w(grainpile_bin, long_run, tmp_path):
    out = tmp_path / "stopped"
    p = subprocess.Popen([grainpile_bin, "run", "--quiet", "--preset", "quick"] + set_args(LONG) + ["--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    ckpt = out / "checkpoint.bin"
    deadline = time.monotonic() + 120
    while p.poll() is None and time.monotonic() < deadline:  # until a checkpoint inside a tilt
        try:
            if checkpoint_tool.stage(checkpoint_tool.read(ckpt)) == "in_tilt":
                break
        except (OSError, AssertionError, IndexError, struct.error):
            pass  # not written yet, or being replaced
        time.sleep(0.005)
    p.send_signal(signal.SIGINT)
    p.communicate(timeout=120)
    summary = json.load(open(out / "summary.json"))
    assert summary["status"] == "interrupted", "the run ended before it was stopped"
    # stopped at a check time inside a tilt (the record of that tilt up to there is in the checkpoint)
    assert checkpoint_tool.stage(checkpoint_tool.read(ckpt)) == "in_tilt"
    resumed = grainpile.resume(out)
    assert resumed["status"] == "completed"
    ref = json.load(open(long_run / "summary.json"))
    keys = [p + s for p in PREFIX.values() for s in ("_s", "_prominence_m", "_breathing_m")] + ["t_W_filtered_s"]
    assert [[t[k] for k in keys] for t in resumed["tilts"]] == [[t[k] for k in keys] for t in ref["tilts"]]
    subprocess.run([sys.executable, COMPARE_RUNS, str(long_run), str(out)], check=True)
