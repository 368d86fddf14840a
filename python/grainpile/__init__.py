"""grainpile: the tilted 2-D grain pile simulator, from Python (docs/python.md).

A thin layer over the C++ library (the extension ``grainpile._grainpile``): one
configuration schema, one force engine, one protocol; nothing is computed twice.

    import grainpile
    cfg = grainpile.Config(preset="paper-B", **{"model.eta": 0.5})   # as grainpile run --set
    summary = grainpile.run(cfg, out="runs/b")                         # as grainpile run --out
    res = grainpile.run_in_memory(cfg)                                 # results and D(s) samples
    run = grainpile.read_run("runs/b")                                 # dicts of arrays
"""
import math
import numbers
import os

import numpy as _np

from . import _grainpile as _native
from ._grainpile import (  # noqa: F401  (the public names)
    ConfigError,
    Error,
    IntegrationError,
    Integrator,
    NumericalError,
    Pile,
    State,
    __version__,
    arkode_tables,
    fit_log_log,
    fit_log_log_samples,
    fit_paper_form,
    fit_paper_form_samples,
    fit_power_law_mle,
    git_revision,
    histogram,
    keys,
    keys_text,
    preset_names,
    preset_text,
    prominent_minimum,
    read_table,
    renamed_keys,
)

__all__ = [
    "Config", "ConfigError", "Error", "IntegrationError", "Integrator", "NumericalError", "Pile", "State",
    "System", "arkode", "arkode_tables", "build_pile", "fit_log_log", "fit_log_log_samples", "fit_paper_form",
    "fit_paper_form_samples", "fit_power_law_mle", "histogram", "integrator", "keys", "keys_text", "make_pile",
    "preset_names", "preset_text", "prominent_minimum", "read_ensemble", "read_run", "read_state_csv", "read_table",
    "renamed_keys", "resume", "run", "run_in_memory", "verlet",
]


def _toml(key, value):
    """A Python value as the TOML text of a --set override (the command line's syntax)."""
    if isinstance(value, (bool, _np.bool_)):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(value, str):
        out = ['"']
        for ch in value:
            if ch in '"\\':
                out.append("\\" + ch)
            elif ord(ch) < 0x20 or ord(ch) == 0x7F:
                out.append("\\u%04x" % ord(ch))
            else:
                out.append(ch)
        out.append('"')
        return "".join(out)
    if isinstance(value, (list, tuple, _np.ndarray)):
        return "[" + ", ".join(_toml(key, v) for v in value) + "]"
    raise TypeError("%s: cannot be set from a value of type %s (give a bool, a number, a string or a list)"
                    % (key, type(value).__name__))


def _flatten(resolved, prefix=""):
    out = {}
    for k, v in resolved.items():
        if not prefix and k in ("preset", "config_file", "deprecated_keys"):
            continue
        key = prefix + k
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


class Config:
    """A validated run configuration, built as ``grainpile run`` builds it: the built-in
    defaults, overlaid by the preset (default: the command's, ``quick``), by the TOML file
    (if any), by each ``sets`` entry ("key=value", TOML syntax) and by each keyword
    (``**{"model.eta": 0.5}``, ``seed=3``), in that order. A bad key or value raises
    ConfigError with the command line's message (the key, the allowed range)."""

    def __init__(self, preset=None, file=None, *, sets=(), **keys):
        self.preset = _native.default_preset() if preset is None else preset
        self.file = None if file is None else os.fspath(file)
        self.sets = list(sets) + ["%s=%s" % (k, _toml(k, v)) for k, v in keys.items()]
        self._native = _native.load_config(self.preset, self.file, self.sets)

    @classmethod
    def from_resolved(cls, resolved):
        """The configuration of a resolved configuration (summary.json's "config")."""
        self = cls.__new__(cls)
        self._native = _native.config_from_resolved(resolved)
        self.preset = self._native.preset
        self.file = resolved.get("config_file")
        self.sets = None  # replace() changes the resolved keys instead
        return self

    @classmethod
    def from_run(cls, dir):
        """The configuration a run directory was run with."""
        return cls.from_resolved(read_run(dir)["summary"]["config"])

    def replace(self, **keys):
        """A new configuration: this one with more overrides (for one from_resolved: the
        resolved configuration with these keys changed)."""
        if self.sets is None:
            resolved = self._native.resolved
            for key, value in keys.items():
                node = resolved
                *sections, name = key.split(".")
                for part in sections:
                    node = node.setdefault(part, {})
                node[name] = value
            return Config.from_resolved(resolved)
        return Config(self.preset, self.file, sets=self.sets + ["%s=%s" % (k, _toml(k, v)) for k, v in keys.items()])

    @property
    def resolved(self):
        """Every key with the value used (a new dict), as summary.json records it."""
        return self._native.resolved

    def __getitem__(self, key):
        node = self._native.resolved
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise KeyError(key)
            node = node[part]
        return node

    def get(self, key, default=None):
        try:
            return self[key]
        except KeyError:
            return default

    def keys(self):
        """The keys this configuration sets, "section.name"."""
        return list(_flatten(self._native.resolved))

    def budget(self):
        """The run's size against the budget a run may use without allow_large=True."""
        return self._native.budget()

    def __repr__(self):
        return "grainpile.Config(preset=%r%s%s)" % (
            self.preset, "" if self.file is None else ", file=%r" % self.file,
            "".join(", %r" % s for s in self.sets or ()))


def _native_config(config):
    if isinstance(config, Config):
        return config._native
    if isinstance(config, _native.NativeConfig):
        return config
    raise TypeError("expected a grainpile.Config, got %s" % type(config).__name__)


def build_pile(config):
    """The pile a run of config starts from: the lattice of [pile], or pile.initial_state."""
    return _native.build_pile(_native_config(config))


def make_pile(config, box_width, positions, velocities, radii, masses, max_overlap=None):
    """A pile of explicit grains ((N, 2) positions and velocities), checked for overlaps."""
    return _native.make_pile(_native_config(config), box_width, positions, velocities, radii, masses, max_overlap)


def read_state_csv(config, path):
    """A pile from a state CSV (state_initial.csv, or a file for pile.initial_state)."""
    return _native.read_state_csv(_native_config(config), os.fspath(path))


class System(_native.NativeSystem):
    """The model of config over a pile (default: build_pile(config)), with a force engine of
    its own: accelerations(state), forces(state), energies(state). Tilt in rad (``tilt``) or
    degrees (``tilt_deg``), 0 to start with. ``drag_rate`` [1/s] starts at
    model.settling_drag_rate, as the protocol's settling stage has it; the protocol sets it
    to 0 for the tilts (set ``system.drag_rate = 0`` for the tilt dynamics)."""

    def __init__(self, config, pile=None):
        self.pile = build_pile(config) if pile is None else pile
        super().__init__(_native_config(config), self.pile)

    @property
    def tilt_deg(self):
        return math.degrees(self.tilt)

    @tilt_deg.setter
    def tilt_deg(self, degrees):
        self.tilt = math.radians(degrees)


def verlet(system, state, **params):
    """Velocity Verlet over system, advancing state in place: dt [s] (default 1e-7), threads."""
    return _native.verlet(system, state, **params)


def arkode(system, state, **params):
    """ARKODE ERKStep over system: table (a name of arkode_tables(), "ARKODE_" optional), rtol,
    atol_position, atol_velocity, max_step, fixed_step (> 0: error control off)."""
    return _native.arkode(system, state, **params)


def integrator(config, system, state):
    """The integrator the configuration's [integrator] section describes."""
    return _native.integrator_from_config(_native_config(config), system, state)


def run(config, out, *, force=False, progress=False, allow_large=False):
    """``grainpile run``: the tilt protocol into the run directory out; returns its summary.
    Releases the GIL. Ctrl-C (SIGINT) stops it at the next chunk with a checkpoint and raises
    KeyboardInterrupt saying how to resume (grainpile.resume(out))."""
    return _native.run(_native_config(config), os.fspath(out), force, progress, allow_large)


def resume(dir, *, progress=False):
    """``grainpile run --resume DIR``: continues the stopped run from its last checkpoint."""
    return _native.resume(os.fspath(dir), progress)


def run_in_memory(config, *, allow_large=False):
    """The tilt protocol without a directory: the results summary.json would hold (settle,
    tilts, avalanche, theta_aval_deg, t_aval_s, ...), the tables displacements,
    displacement_events, roughness and energies as dicts of arrays (the columns of the CSV
    files), and settled_state, onset_state, final_state. Releases the GIL; Ctrl-C raises
    KeyboardInterrupt with the results so far in its .results."""
    try:
        out = _native.run_in_memory(_native_config(config), allow_large)
    except KeyboardInterrupt as e:
        if hasattr(e, "results"):
            _text_columns(e.results, ("config", "settle", "work", "tilts"))
        raise
    return _text_columns(out, ("config", "settle", "work", "tilts"))


def read_run(dir):
    """A run directory: summary (summary.json) and each table present (displacements,
    displacement_events, dsd, roughness, energies, tilts, initial_state) as a dict of
    arrays; text columns as arrays of str."""
    return _text_columns(_native.read_run(os.fspath(dir)), ("summary",))


def read_ensemble(dir, *, members=True):
    """An ensemble directory: ensemble (ensemble.json), members (members.csv), aggregate
    (aggregate.csv) as dicts of arrays and, with members=True, runs: each member's read_run,
    by its directory relative to dir."""
    out = _text_columns(_native.read_ensemble(os.fspath(dir), members), ("ensemble", "runs"))
    for run in out.get("runs", {}).values():
        _text_columns(run, ("summary",))
    return out


def _text_columns(tables, skip):
    """The text columns (lists of str) of each table as arrays of str."""
    for name, table in tables.items():
        if isinstance(table, dict) and name not in skip:
            for column, values in table.items():
                if isinstance(values, list):
                    table[column] = _np.array(values, dtype=str)
    return tables
