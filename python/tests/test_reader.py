"""Run and ensemble directories read back into dicts of arrays."""
import csv
import json
import subprocess

import numpy as np
import pytest

import grainpile
from conftest import SMALL, set_args


def rows(path):
    return list(csv.DictReader(line for line in open(path) if not line.startswith("#")))


def test_read_run(cli_run):
    run = grainpile.read_run(cli_run)
    assert run["summary"] == json.load(open(cli_run / "summary.json"))
    for table in ("displacements", "displacement_events", "dsd", "roughness", "energies", "tilts", "initial_state"):
        assert table in run, table
    d = run["displacements"]
    ref = rows(cli_run / "displacements.csv")
    assert list(d) == ["tilt_deg", "time_s", "grain", "s_m"]
    assert d["grain"].dtype == np.int64 and d["s_m"].dtype == np.float64
    assert d["s_m"].tolist() == [float(r["s_m"]) for r in ref]
    tilts = run["tilts"]
    assert tilts["onset"].dtype == np.int64
    assert len(tilts["tilt_deg"]) == len(run["summary"]["tilts"])
    # t_aval_s is empty (NaN) for the tilts without onset
    assert np.array_equal(np.isnan(tilts["t_aval_s"]), tilts["onset"] == 0)
    assert tilts["surface_rule"].dtype.kind == "U"
    assert run["displacement_events"]["tag"].dtype.kind == "U"
    assert len(run["initial_state"]["x_m"]) == run["summary"]["grains"]
    assert grainpile.Config.from_run(cli_run).resolved == run["summary"]["config"]


def test_read_run_refuses_what_is_not_a_run(tmp_path):
    with pytest.raises(grainpile.ConfigError, match="not a grainpile run directory"):
        grainpile.read_run(tmp_path)


def test_read_ensemble(grainpile_bin, tmp_path):
    out = tmp_path / "ens"
    small = dict(SMALL, **{"protocol.tilt_start": 30.0})
    subprocess.run([grainpile_bin, "ensemble", "--quiet", "--seeds", "2", "--jobs", "2", "--out", str(out)]
                   + set_args(small), check=True, capture_output=True)
    ens = grainpile.read_ensemble(out)
    assert len(ens["ensemble"]["members"]) == 2
    assert len(ens["members"]["seed"]) == 2 and ens["members"]["seed"].tolist() == [1, 2]
    assert len(ens["runs"]) == 2
    for rel, run in ens["runs"].items():
        assert run["summary"]["status"] == "completed"
        assert run["displacements"]["grain"].dtype == np.int64
    assert "aggregate" in ens
