"""The protocol: the module's runs equal the command line's bitwise; the in-memory run; the
GIL; Ctrl-C (SIGINT) as the command handles it."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import grainpile
from conftest import COMPARE_RUNS, SMALL, cli_error, python


def test_run_equals_the_command_line_bitwise(cli_run, tmp_path):
    out = tmp_path / "module"
    summary = grainpile.run(grainpile.Config(preset="quick", **SMALL), out=out)
    assert summary["status"] == "completed" and summary["avalanche"]
    assert "avalanche at" in summary["result_line"]
    r = subprocess.run([python(), COMPARE_RUNS, str(cli_run), str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_a_different_configuration_differs(cli_run, tmp_path):
    """The comparison above can fail: another seed gives other outputs."""
    out = tmp_path / "seed2"
    grainpile.run(grainpile.Config(seed=2, **SMALL), out=out)
    r = subprocess.run([python(), COMPARE_RUNS, str(cli_run), str(out)], capture_output=True, text=True)
    assert r.returncode == 1


def test_in_memory_results_equal_the_directory(cli_run):
    res = grainpile.run_in_memory(grainpile.Config(**SMALL))
    summary = json.load(open(cli_run / "summary.json"))
    strip = lambda d: {k: v for k, v in d.items() if k != "wall_s"}  # noqa: E731
    assert [strip(t) for t in res["tilts"]] == [strip(t) for t in summary["tilts"]]
    assert strip(res["settle"]) == strip(summary["settle"])
    for k in ("avalanche", "theta_aval_deg", "t_aval_s", "t_W_at_aval_s", "work", "config"):
        assert res[k] == summary[k], k
    # the samples, as displacements.csv writes them (12 significant digits)
    run = grainpile.read_run(cli_run)
    d = res["displacements"]
    assert len(d["s_m"]) == len(run["displacements"]["s_m"]) > 0
    text = lambda a: ["%.12g" % x for x in a]  # noqa: E731
    csv_lines = [line.split(",") for line in open(cli_run / "displacements.csv") if line[0].isdigit()]
    assert text(d["s_m"]) == [row[3].strip() for row in csv_lines]
    assert np.array_equal(d["grain"], run["displacements"]["grain"])
    ev = res["displacement_events"]
    assert ev["tag"].tolist() == run["displacement_events"]["tag"].tolist()
    assert set(ev["tag"].tolist()) >= {"onset", "end"}
    assert len(res["energies"]["kinetic_J"]) == len(run["energies"]["kinetic_J"])
    # states: the onset and the end of the last tilt
    assert res["onset_state"] is not None and res["final_state"].grain_count == 74


def test_a_bad_out_is_refused_as_the_command_refuses_it(grainpile_bin, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(grainpile.ConfigError) as e:
        grainpile.run(grainpile.Config(**SMALL), out=f)
    sets = []
    for k, v in SMALL.items():
        sets += ["--set", "%s=%s" % (k, grainpile._toml(k, v))]
    r = subprocess.run([grainpile_bin, "run", "--quiet"] + sets + ["--out", str(f)], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip() == "error: " + str(e.value)


def test_the_long_call_releases_the_gil():
    ticks = []
    done = threading.Event()
    # 15 tilts of 0.03 s from 10 degrees, none ended by arrest: long enough on any machine
    # for the tick count to tell a held GIL (one or two ticks) from a released one
    cfg = grainpile.Config(**dict(SMALL, **{"protocol.tilt_start": 10.0, "protocol.t_max": 0.03,
                                            "protocol.arrest_speed": 0.0}))

    def work():
        grainpile.run_in_memory(cfg)
        done.set()

    t = threading.Thread(target=work)
    start = time.monotonic()
    t.start()
    while not done.is_set():
        ticks.append(time.monotonic())
        time.sleep(0.005)
    t.join()
    elapsed = time.monotonic() - start
    # With the GIL held the main thread would stay asleep until the run ended.
    assert elapsed > 0.2 and len(ticks) > 0.3 * elapsed / 0.005, (elapsed, len(ticks))


CHILD = textwrap.dedent("""
    import sys, grainpile
    sys.path.insert(0, %(tests)r)
    from conftest import SMALL
    # 15 tilts of 0.1 s from 10 degrees, none ended early by arrest: a few seconds
    cfg = grainpile.Config(**dict(SMALL, **{"protocol.tilt_start": 10.0, "protocol.t_max": 0.1,
                                            "protocol.arrest_speed": 0.0}))
    print("started", flush=True)
    try:
        if sys.argv[1] == "memory":
            grainpile.run_in_memory(cfg)
        else:
            grainpile.run(cfg, out=sys.argv[2])
    except KeyboardInterrupt as e:
        print("KeyboardInterrupt:", e, flush=True)
        if sys.argv[1] == "memory":
            print("tilts so far:", len(e.results["tilts"]), "settled:", e.results["settled_state"] is not None)
        sys.exit(130)
    print("not interrupted")
""")


def interrupt_child(mode, out, ready):
    code = CHILD % {"tests": os.path.dirname(__file__)}
    p = subprocess.Popen([python(), "-c", code, mode, str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    assert p.stdout.readline().strip() == "started"
    started = time.monotonic()
    while not ready(started) and time.monotonic() < started + 60:
        time.sleep(0.01)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    return p.returncode, stdout, stderr


def test_ctrl_c_stops_a_run_with_a_checkpoint(tmp_path):
    out = tmp_path / "run"
    code, stdout, stderr = interrupt_child("dir", out, lambda started: (out / "checkpoint.bin").exists())
    assert code == 130, (stdout, stderr)
    assert "KeyboardInterrupt: interrupted by SIGINT; checkpoint written" in stdout
    assert "resume with: grainpile run --resume " + str(out) in stdout
    summary = json.load(open(out / "summary.json"))
    assert summary["status"] == "interrupted" and summary["interrupted_by"] == "SIGINT"
    # and it continues from there, in the module as on the command line
    resumed = grainpile.resume(out)
    assert resumed["status"] == "completed"


def test_ctrl_c_stops_an_in_memory_run(tmp_path):
    code, stdout, stderr = interrupt_child("memory", None, lambda started: time.monotonic() > started + 0.5)
    assert code == 130, (stdout, stderr)
    assert "KeyboardInterrupt: interrupted by SIGINT at " in stdout
    assert "tilts so far: " in stdout  # the partial results came with the exception
