"""Configurations: the command line's keys, defaults and messages."""
import subprocess

import pytest

import grainpile
from conftest import cli_error


def test_default_preset_is_the_commands():
    cfg = grainpile.Config()
    assert cfg.preset == "quick"
    assert cfg["preset"] == "quick"
    # the quick preset's step and layers, not the built-in defaults
    assert cfg["integrator.dt"] == 2e-6
    assert cfg["pile.layers"] == [40, 39, 40, 39]


def test_keywords_are_set_overrides():
    cfg = grainpile.Config(preset="paper-B", **{"model.eta": 0.5})
    same = grainpile.Config(preset="paper-B", sets=["model.eta=0.5"])
    assert cfg.resolved == same.resolved
    assert cfg["model.type"] == "B"
    assert cfg["model.eta"] == 0.5
    assert grainpile.Config(seed=7)["seed"] == 7
    lists = grainpile.Config(**{"pile.layers": [6, 5, 6]}, **{"integrator.method": "arkode"})
    assert lists["pile.layers"] == [6, 5, 6]
    assert lists["integrator.method"] == "arkode"
    assert cfg.replace(**{"model.eta": 0.25})["model.eta"] == 0.25
    assert cfg["model.eta"] == 0.5


def test_config_file_layer(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[protocol]\nt_max = 0.5\n")
    cfg = grainpile.Config(file=f, **{"protocol.tilt_max": 30.0})
    assert cfg["protocol.t_max"] == 0.5
    assert cfg["protocol.tilt_max"] == 30.0
    assert cfg["config_file"] == str(f)


@pytest.mark.parametrize("keys, cli", [
    ({"model.etaa": 0.5}, ["--set", "model.etaa=0.5"]),
    ({"model.eta": 2.0}, ["--set", "model.eta=2.0"]),
    ({"protocol.t_max": "long"}, ["--set", "protocol.t_max=long"]),
    ({"integrator.method": "rk4"}, ["--set", "integrator.method=rk4"]),
    ({"seed": -1}, ["--set", "seed=-1"]),
    ({"integrator.rtol": 1e-8}, ["--set", "integrator.rtol=1e-8"]),
])
def test_errors_carry_the_commands_message(grainpile_bin, tmp_path, keys, cli):
    with pytest.raises(grainpile.ConfigError) as e:
        grainpile.Config(**keys)
    assert str(e.value) == cli_error(grainpile_bin, cli, tmp_path)
    assert isinstance(e.value, ValueError) and isinstance(e.value, grainpile.Error)


def test_unknown_preset_message(grainpile_bin, tmp_path):
    with pytest.raises(grainpile.ConfigError) as e:
        grainpile.Config(preset="paper-Z")
    assert str(e.value) == cli_error(grainpile_bin, ["--preset", "paper-Z"], tmp_path)
    assert "paper-B" in str(e.value)


def test_a_value_python_cannot_write_is_a_type_error():
    with pytest.raises(TypeError, match="model.eta"):
        grainpile.Config(**{"model.eta": object()})


def test_keys_are_the_schema(grainpile_bin):
    text = subprocess.run([grainpile_bin, "keys"], check=True, capture_output=True, text=True).stdout
    assert grainpile.keys_text() == text
    names = [k["key"] for k in grainpile.keys()]
    listed = [line.split()[0] for line in text.split("\n\n")[0].splitlines() if line and not line.startswith(" ")]
    assert names == listed
    eta = next(k for k in grainpile.keys() if k["key"] == "model.eta")
    assert eta["type"] == "float" and eta["default"] != eta["default_model_b"]


def test_from_resolved_round_trip():
    cfg = grainpile.Config(preset="paper-A", **{"model.eta": 0.5, "seed": 3})
    again = grainpile.Config.from_resolved(cfg.resolved)
    assert again.resolved == cfg.resolved
    assert again.replace(seed=4)["seed"] == 4


def test_budget_names_the_python_flag(tmp_path):
    cfg = grainpile.Config(**{"pile.layers": [3000] * 40})
    with pytest.raises(grainpile.ConfigError, match="allow_large=True"):
        grainpile.run_in_memory(cfg)
    assert not (tmp_path / "x").exists()
