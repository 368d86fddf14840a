#!/usr/bin/env python3
"""The statistics half of the validation suite: which step the statistics need, the
preparation map, and the paper-reproduction table.

    python3 validation/statistics_study.py run    [--build build] [--work DIR] [--jobs 2] [STUDY ...]
    python3 validation/statistics_study.py report [--build build] [--work DIR] [STUDY ...]

STUDY is any of: map, steps, paper, full, wall (default: all five, in that order).

`run` launches every ensemble of the chosen studies through `grainpile ensemble` (one
directory per study point under WORK, default BUILD/statistics); ensembles resume, so an
interrupted study is continued by running the same command again. `report` reads the
member runs, fits tau with `grainpile fit` (the project's MLE, not a second copy of it) and
writes the tables (CSV and Markdown) and figures into validation/results/statistics/.

Every member is a full `grainpile run` of the tilt protocol on the study pile (below); its
configuration, seed and version are in its summary.json.
"""
import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "statistics"

# ---------------------------------------------------------------------------------------
# The study pile and protocol: the quick preset's 4 layers of 40/39 grains (158 grains,
# the paper's layer structure at about 1/7.5 of its width), tilted from 5 degrees in the
# paper's 1-degree steps, t_max 0.25 s per tilt (the paper: about 1 s).
COMMON = {
    "pile.layers": "[40,39,40,39]",
    "protocol.tilt_start": "5",
    "protocol.tilt_step": "1",
    "protocol.tilt_max": "40",
    "protocol.t_max": "0.25",
    "protocol.post_onset_time": "0.05",
    "protocol.settle_time": "0.3",
    "output.snapshots": "false",
    "integrator.method": "verlet",
    "integrator.dt": "2e-6",
}

# The three models of the paper's table.
MODELS = {
    "A_eta0.95": {"model.type": "A", "model.eta": "0.95", "observe.bin_width": "0.0016"},
    "A_eta0.5": {"model.type": "A", "model.eta": "0.5", "observe.bin_width": "0.0016"},
    "B_e0.75": {"model.type": "B", "model.eta": "0", "model.restitution": "0.75",
                "observe.bin_width": "0.002"},
}

# Preparations. "literal" is the paper read literally: the touching lattice on the immobile
# row, each seed a 1e-6 m (5e-4 sigma) random displacement of it, no settling drag.
LITERAL = {"pile.spacing_factor": "1.0", "pile.size_spread": "0", "pile.displacement_amplitude": "1e-6",
           "model.settling_drag_rate": "0", "base.type": "row"}
DEFAULT_V0 = 5.8e-7  # the cosine base amplitude that gives the immobile row's barrier [J]


def prep(**changes):
    p = dict(LITERAL)
    p.update({k.replace("__", "."): str(v) for k, v in changes.items()})
    return p


# The map: one knob at a time away from the literal reading (drag 100 1/s during settling
# for every loosened pile, so that model A comes to rest before the first tilt).
MAP_POINTS = {
    "literal": prep(),
    "spacing1.02": prep(pile__spacing_factor=1.02, prepare__drag_rate=100),
    "spacing1.05": prep(pile__spacing_factor=1.05, prepare__drag_rate=100),
    "spacing1.10": prep(pile__spacing_factor=1.10, prepare__drag_rate=100),
    "jitter1.5e-5": prep(pile__spacing_factor=1.05, pile__displacement_amplitude=1.5e-5,
                         prepare__drag_rate=100, pile__max_initial_overlap=0.05),
    "jitter5e-5": prep(pile__spacing_factor=1.05, pile__displacement_amplitude=5e-5,
                       prepare__drag_rate=100, pile__max_initial_overlap=0.05),
    "vacancy0.02": prep(pile__vacancy_fraction=0.02, prepare__drag_rate=100),
    "vacancy0.05": prep(pile__vacancy_fraction=0.05, prepare__drag_rate=100),
    "vacancy0.10": prep(pile__vacancy_fraction=0.10, prepare__drag_rate=100),
    "cosine0.25": prep(base__type="cosine", base__amplitude=0.25 * DEFAULT_V0),
    "cosine1": prep(base__type="cosine", base__amplitude=DEFAULT_V0),
    "cosine4": prep(base__type="cosine", base__amplitude=4 * DEFAULT_V0),
    "spread0.02": prep(pile__spacing_factor=1.10, pile__size_spread=0.02, prepare__drag_rate=100),
    "spread0.05": prep(pile__spacing_factor=1.10, pile__size_spread=0.05, prepare__drag_rate=100),
    "spread0.10": prep(pile__spacing_factor=1.10, pile__size_spread=0.10, prepare__drag_rate=100),
    # second round, after the one-knob points showed that vacancies and the size spread
    # are what lowers the angle: more of each, and the two combined
    "vacancy0.20": prep(pile__vacancy_fraction=0.20, prepare__drag_rate=100),
    "spread0.01": prep(pile__spacing_factor=1.10, pile__size_spread=0.01, prepare__drag_rate=100),
    "spread0.03": prep(pile__spacing_factor=1.10, pile__size_spread=0.03, prepare__drag_rate=100),
    "spread0.04": prep(pile__spacing_factor=1.10, pile__size_spread=0.04, prepare__drag_rate=100),
    "spread0.07": prep(pile__spacing_factor=1.10, pile__size_spread=0.07, prepare__drag_rate=100),
    "spread0.02_s1.05": prep(pile__spacing_factor=1.05, pile__size_spread=0.02, prepare__drag_rate=100),
    "spread0.02_vac0.05": prep(pile__spacing_factor=1.10, pile__size_spread=0.02,
                               pile__vacancy_fraction=0.05, prepare__drag_rate=100),
    "spread0.05_vac0.05": prep(pile__spacing_factor=1.10, pile__size_spread=0.05,
                               pile__vacancy_fraction=0.05, prepare__drag_rate=100),
}
MAP_MODELS = ["A_eta0.95", "B_e0.75"]
MAP_SEEDS = 4

# The steps study: Verlet dt and ARKODE rtol on one disordered preparation.
STEP_PREP = "spread0.07"
STEP_SETTINGS = {
    "verlet_dt5e-6": {"integrator.method": "verlet", "integrator.dt": "5e-6"},
    "verlet_dt2e-6": {"integrator.method": "verlet", "integrator.dt": "2e-6"},
    "verlet_dt1e-6": {"integrator.method": "verlet", "integrator.dt": "1e-6"},
    "verlet_dt5e-7": {"integrator.method": "verlet", "integrator.dt": "5e-7"},
    "verlet_dt2e-7": {"integrator.method": "verlet", "integrator.dt": "2e-7"},
    "arkode_rtol1e-4": {"integrator.method": "arkode", "integrator.rtol": "1e-4"},
    "arkode_rtol1e-5": {"integrator.method": "arkode", "integrator.rtol": "1e-5"},
    "arkode_rtol1e-6": {"integrator.method": "arkode", "integrator.rtol": "1e-6"},
}
STEP_MODELS = ["A_eta0.95", "B_e0.75"]
STEP_SEEDS = 6

# The wall study: the literal eta switch (model.wall_switch_speed = 0) against the default
# C2 ramp (docs/physics.md "Walls"), on the steps study's preparation, model A at both of
# the paper's eta, Verlet at the study's step and ARKODE at rtol 1e-5.
WALL_SETTINGS = {
    "verlet_literal": {"integrator.method": "verlet", "integrator.dt": "2e-6", "model.wall_switch_speed": "0"},
    "verlet_smooth": {"integrator.method": "verlet", "integrator.dt": "2e-6"},
    "arkode_literal": {"integrator.method": "arkode", "integrator.rtol": "1e-5", "model.wall_switch_speed": "0"},
    "arkode_smooth": {"integrator.method": "arkode", "integrator.rtol": "1e-5"},
}
WALL_MODELS = ["A_eta0.95", "A_eta0.5"]
WALL_SEEDS = 6

# The paper table: three models x two preparations x two integrators, 8 seeds each.
PAPER_PREPS = ["literal", "closest"]
PAPER_INTEGRATORS = {
    "verlet": {"integrator.method": "verlet", "integrator.dt": "2e-6"},
    "arkode": {"integrator.method": "arkode", "integrator.rtol": "1e-6"},
}
PAPER_SEEDS = 8
# Set from the map's result (see validation/README.md): the preparation whose angles and
# exponents came closest to the paper's.
CLOSEST_PREP = "spread0.07"

# The paper's own pile and protocol (1196 grains, t_max 1 s, 0.5 s settling) for the
# closest preparation: does what the study pile found hold at full size, and at the
# paper's step?
FULL = {**COMMON, "pile.layers": "[300,298,300,298]", "protocol.t_max": "1.0",
        "protocol.post_onset_time": "0.1", "protocol.settle_time": "0.5"}
# (preparation, integrator settings, seeds): the closest preparation of the study pile at
# the study's step, at the paper's and with ARKODE, then smaller size spreads (the full
# pile, with its 1 s tilts, slid at a lower angle than the study pile).
FULL_SETTINGS = {"verlet_dt2e-6": (CLOSEST_PREP, {"integrator.dt": "2e-6"}, 4),
                 "verlet_dt1e-7": (CLOSEST_PREP, {"integrator.dt": "1e-7"}, 2),
                 "arkode_rtol1e-6": (CLOSEST_PREP, {"integrator.method": "arkode",
                                                    "integrator.rtol": "1e-6"}, 4),
                 "spread0.05_verlet_dt2e-6": ("spread0.05", {"integrator.dt": "2e-6"}, 4),
                 "spread0.04_verlet_dt2e-6": ("spread0.04", {"integrator.dt": "2e-6"}, 4),
                 "spread0.03_verlet_dt2e-6": ("spread0.03", {"integrator.dt": "2e-6"}, 4)}
FULL_MODELS = ["A_eta0.95", "B_e0.75", "A_eta0.5"]
# The paper's third case only with the closest full-size preparation, at the study's step.
FULL_ONLY = {"A_eta0.5": ("spread0.05_verlet_dt2e-6",)}


def full_points():
    """(model, setting name, (preparation, settings, seeds)) of the full-size study."""
    return [(model, name, setting) for name, setting in FULL_SETTINGS.items() for model in FULL_MODELS
            if name in FULL_ONLY.get(model, FULL_SETTINGS)]

STUDIES = ["map", "steps", "paper", "full", "wall"]


def legacy_geometry(settings):
    """The settings with the box these studies were measured in: n_max a wide, a = sigma f
    (1 + spread), as the pile was built before pile.box_width existed (validation/README.md,
    "Geometry of these measurements")."""
    if "pile.box_width" in settings:
        return settings
    layers = [int(n) for n in settings["pile.layers"].strip("[]").split(",")]
    f = float(settings.get("pile.spacing_factor", "1.02"))  # the quick preset's
    spread = float(settings.get("pile.size_spread", "0"))
    return {**settings, "pile.box_width": repr(max(layers) * f * (1 + spread))}


def points(study):
    """(directory relative to WORK, settings) of every ensemble of a study."""
    out = []
    if study == "map":
        for model in MAP_MODELS:
            for name, p in MAP_POINTS.items():
                out.append((f"map/{model}/{name}", {**COMMON, **MODELS[model], **p}, MAP_SEEDS))
    elif study == "steps":
        for model in STEP_MODELS:
            for name, s in STEP_SETTINGS.items():
                out.append((f"steps/{model}/{name}",
                            {**COMMON, **MODELS[model], **MAP_POINTS[STEP_PREP], **s}, STEP_SEEDS))
    elif study == "wall":
        for model in WALL_MODELS:
            for name, w in WALL_SETTINGS.items():
                out.append((f"wall/{model}/{name}",
                            {**COMMON, **MODELS[model], **MAP_POINTS[STEP_PREP], **w}, WALL_SEEDS))
    elif study == "paper":
        for model in MODELS:
            for prep_name in PAPER_PREPS:
                p = MAP_POINTS["literal" if prep_name == "literal" else CLOSEST_PREP]
                for integ, s in PAPER_INTEGRATORS.items():
                    out.append((f"paper/{model}/{prep_name}/{integ}",
                                {**COMMON, **MODELS[model], **p, **s}, PAPER_SEEDS))
    elif study == "full":
        for model, name, (prep_name, s, seeds) in full_points():
            out.append((f"full/{model}/{name}",
                        {**FULL, **MODELS[model], **MAP_POINTS[prep_name], **s}, seeds))
    else:
        raise SystemExit(f"error: unknown study {study!r} (one of {', '.join(STUDIES)})")
    for _, settings, _ in out:  # ARKODE's steps follow rtol: grainpile refuses a dt with it
        if settings["integrator.method"] == "arkode":
            settings.pop("integrator.dt", None)
    return [(rel, legacy_geometry(settings), seeds) for rel, settings, seeds in out]


def grainpile(build):
    exe = Path(build) / "grainpile"
    if not exe.is_file():
        raise SystemExit(f"error: {exe} not found: build first (cmake --build {build})")
    return str(exe)


def run(args):
    exe = grainpile(args.build)
    work = Path(args.work)
    log = work / "timings.txt"
    work.mkdir(parents=True, exist_ok=True)
    status = 0
    for study in args.studies:
        for rel, settings, seeds in points(study):
            if args.only and not any(o in rel for o in args.only):
                continue
            out = work / rel
            cmd = [exe, "ensemble", "--preset", "quick", "--seeds", str(seeds), "--out", str(out),
                   "--jobs", str(args.jobs), "--quiet"]
            for k, v in settings.items():
                cmd += ["--set", f"{k}={v}"]
            start = time.time()
            rc = subprocess.call(cmd)
            wall = time.time() - start
            with open(log, "a") as f:
                f.write(f"{rel} seeds={seeds} jobs={args.jobs} wall={wall:.1f}s exit={rc}\n")
            print(f"== {rel}: exit {rc}, {wall:.1f} s wall", flush=True)
            if rc == 130:
                return 130
            status = status or rc
    return status


# ---------------------------------------------------------------------------------------
# Report


def read_csv(path):
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(lines))


class Member:
    """One member run: its summary and the surface-grain displacements at tilt ends and onsets."""

    def __init__(self, directory):
        self.dir = Path(directory)
        self.summary = json.loads((self.dir / "summary.json").read_text())
        self.completed = self.summary.get("status") == "completed"
        self.theta = self.summary.get("theta_aval_deg")
        self.t_aval = self.summary.get("t_aval_s")
        tilts = self.summary.get("tilts", [])
        onset_tilt = [t for t in tilts if t.get("onset")]
        # t_W: the minimum rule on W of Eq. 6-7 (docs/physics.md, Events). Runs written before
        # the rule was used (no t_W_filtered_s) reported the lowest filtered minimum as t_W_s,
        # another quantity: they have no t_W here.
        self.t_w = onset_tilt[0].get("t_W_s") if onset_tilt and "t_W_filtered_s" in onset_tilt[0] else None
        self.tilts = [t["tilt_deg"] for t in tilts]
        self._events = None

    def events(self):
        """{(tilt, tag): [s, ...]} from displacement_events.csv (tags: end, onset)."""
        if self._events is None:
            self._events = {}
            for row in read_csv(self.dir / "displacement_events.csv"):
                key = (float(row["tilt_deg"]), row["tag"])
                self._events.setdefault(key, []).append(float(row["s_m"]))
        return self._events

    def at_end(self, tilt):
        return self.events().get((tilt, "end"), [])

    def at_onset(self, tilt):
        return self.events().get((tilt, "onset"), [])


def members(directory):
    root = Path(directory) / "members"
    if not root.is_dir():
        return []
    out = []
    for summary in sorted(root.glob("*/seed-*/summary.json")):
        m = Member(summary.parent)
        if m.completed:
            out.append(m)
    return out


class Fitter:
    """tau by `grainpile fit --method mle` on a list of s values (cached per sample set)."""

    def __init__(self, exe, min_s):
        self.exe = exe
        self.min_s = min_s
        self.cache = {}

    def fit(self, s, bin_width, spread=False, s_min=None):
        """The MLE of the samples >= the movement threshold; s_min by KS unless given."""
        s = [v for v in s if v >= self.min_s]
        key = (tuple(sorted(s)), bin_width, spread, s_min)
        if key in self.cache:
            return self.cache[key]
        result = None
        if len(s) >= 10:
            with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
                f.write("s\n" + "".join(f"{v:.12g}\n" for v in s))
                name = f.name
            cmd = [self.exe, "fit", name, "--method", "mle", "--json", "--bootstrap", "0",
                   "--bin-width", str(bin_width), "--min-s", str(self.min_s)]
            if spread:
                cmd.append("--spread")
            if s_min is not None:
                cmd += ["--s-min", str(s_min)]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            os.unlink(name)
            if proc.returncode == 0:
                doc = json.loads(proc.stdout)
                r = doc["results"][0]
                if r.get("fitted"):
                    prefer = {c["alternative"]: c["preferred"] for c in r["details"].get("comparisons", [])}
                    result = {"tau": r["tau"], "stderr": r["tau_stderr"], "n": len(s),
                              "tail": r["details"]["tail_count"], "s_min": r["s_min_m"],
                              "ks": r["details"].get("ks_distance"),
                              "vs_exponential": prefer.get("exponential", ""),
                              "vs_lognormal": prefer.get("lognormal", "")}
                    if spread:
                        result["choices"] = [c for c in doc["spread"]["choices"]
                                             if c.get("method") == "mle" and "tau" in c]
        self.cache[key] = result
        return result


def mean_sd(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return None, None, 0
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return statistics.fmean(values), sd, len(values)


def fmt(mean, sd, n, digits=2):
    if mean is None:
        return "-"
    if n <= 1:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {sd:.{digits}f}"


def fmt_fit(r, digits=2):
    if r is None:
        return "-"
    return f"{r['tau']:.{digits}f} ± {r['stderr']:.{digits}f} ({r['tail']}/{r['n']})"


def tau_cells(fits, keys):
    """CSV cells tau, stderr for each key of a {key: fit or None} map."""
    return [num((fits[k] or {}).get(field)) for k in keys for field in ("tau", "stderr")]


def fit_quality(r):
    """KS distance of the power-law fit and what the likelihood-ratio tests prefer."""
    if r is None:
        return "-"
    ks = "-" if r.get("ks") is None else f"{r['ks']:.2f}"
    return f"D = {ks}; vs exponential: {r['vs_exponential'] or '-'}; vs lognormal: {r['vs_lognormal'] or '-'}"


def fmt_tau(st, key):
    """The headline tau (s_min = one bin width), else the KS choice, marked as such."""
    if st.tau_fixed[key] is not None:
        return fmt_fit(st.tau_fixed[key])
    if st.tau_pooled[key] is not None:
        return "KS: " + fmt_fit(st.tau_pooled[key])
    return "-"


def pooled(groups):
    out = []
    for g in groups:
        out.extend(g)
    return out


class PointStats:
    """Everything a table row needs about one ensemble (one study point)."""

    def __init__(self, directory, fitter, bin_width):
        self.members = members(directory)
        self.n = len(self.members)
        thetas = [m.theta for m in self.members]
        self.slid = [t for t in thetas if t is not None]
        self.no_slide = sum(1 for t in thetas if t is None)
        self.theta = mean_sd(self.slid)
        self.t_aval = mean_sd([m.t_aval for m in self.members if m.t_aval is not None])
        self.t_w = mean_sd([m.t_w for m in self.members if m.t_w is not None])
        both = [(m.t_aval, m.t_w) for m in self.members if m.t_aval is not None and m.t_w is not None]
        self.order_held = (sum(1 for a, w in both if a >= w), len(both))
        bw = bin_width
        # tau at 14 degrees (end of the tilt), just below onset (Theta_aval - 1, end of the
        # tilt) and after onset at Theta_aval (end of the tilt); pooled over the members,
        # and per member where a member has a tail of 10 or more.
        def per_member(select):
            fits = [fitter.fit(select(m), bw) for m in self.members]
            return mean_sd([f["tau"] for f in fits if f is not None])

        def below(m):
            return m.at_end(m.theta - 1) if m.theta is not None else []

        def after(m):
            return m.at_end(m.theta) if m.theta is not None else []

        self.sel = {"14": lambda m: m.at_end(14.0), "below": below, "after": after}
        self.tau_pooled = {k: fitter.fit(pooled(f(m) for m in self.members), bw)
                           for k, f in self.sel.items()}
        self.tau_members = {k: per_member(f) for k, f in self.sel.items()}
        # the same pooled samples with s_min fixed at one bin width (no KS choice of the tail)
        self.tau_fixed = {k: fitter.fit(pooled(f(m) for m in self.members), bw, s_min=bw)
                          for k, f in self.sel.items()}
        # moving grains: fraction of surface-grain samples at 14 degrees that moved 2 um
        s14 = pooled(m.at_end(14.0) for m in self.members)
        self.moving14 = (sum(1 for v in s14 if v >= fitter.min_s) / len(s14)) if s14 else None
        self.wall = sum(sum(t.get("wall_s", 0) for t in m.summary.get("tilts", [])) +
                        m.summary.get("settle", {}).get("wall_s", 0) for m in self.members)

    def theta_text(self):
        mean, sd, n = self.theta
        text = fmt(mean, sd, n, 1)
        if self.no_slide:
            text += f" ({self.no_slide} of {self.n}: none up to 40)"
        return text


def write_table(path, header, rows):
    with open(path, "w") as f:
        f.write("| " + " | ".join(header) + " |\n")
        f.write("|" + "---|" * len(header) + "\n")
        for row in rows:
            f.write("| " + " | ".join(str(c) for c in row) + " |\n")


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def num(v, digits=6):
    return "" if v is None else f"{v:.{digits}g}"


def finished_points(work, study, models, names, fitter):
    """(model, name, stats) of every point of a study grid that has completed members."""
    for model in models:
        bw = float(MODELS[model]["observe.bin_width"])
        for name in names:
            st = PointStats(work / study / model / name, fitter, bw)
            if st.n:
                yield model, name, st


def report_map(work, fitter, figures):
    header = ["model", "preparation", "members", "Theta_aval [deg]", "moving at 14 deg",
              "tau 14 deg", "tau below onset", "tau after onset", "tau after onset, s_min by KS",
              "t_W [s]", "t_aval [s]"]
    rows, csv_rows = [], []
    for model, name, st in finished_points(work, "map", MAP_MODELS, MAP_POINTS, fitter):
        rows.append([model, name, st.n, st.theta_text(),
                     "-" if st.moving14 is None else f"{100 * st.moving14:.0f} %",
                     fmt_tau(st, "14"), fmt_tau(st, "below"),
                     fmt_tau(st, "after"), fmt_fit(st.tau_pooled["after"]),
                     fmt(*st.t_w, 3), fmt(*st.t_aval, 3)])
        csv_rows.append([model, name, st.n, st.no_slide, num(st.theta[0]), num(st.theta[1]),
                         num(st.moving14)] +
                        tau_cells(st.tau_fixed, ("14", "below", "after")) +
                        tau_cells(st.tau_pooled, ("14", "below", "after")) +
                        [num(st.t_w[0]), num(st.t_w[1]), num(st.t_aval[0]), num(st.t_aval[1]),
                         f"{st.wall:.1f}"])
    write_table(RESULTS / "map.md", header, rows)
    write_csv(RESULTS / "map.csv",
              ["model", "preparation", "members", "no_slide", "theta_mean", "theta_sd", "moving14",
               "tau14", "tau14_err", "tau_below", "tau_below_err", "tau_after", "tau_after_err",
               "tau14_ks", "tau14_ks_err", "tau_below_ks", "tau_below_ks_err", "tau_after_ks",
               "tau_after_ks_err", "tW_mean", "tW_sd", "taval_mean", "taval_sd", "member_wall_s"], csv_rows)
    figures.append("map")


def report_steps(work, fitter, figures):
    report_settings(work, "steps", STEP_MODELS, STEP_SETTINGS, fitter)
    figures.append("steps")


def report_wall(work, fitter, figures):
    report_settings(work, "wall", WALL_MODELS, WALL_SETTINGS, fitter)


def report_settings(work, study, models, settings, fitter):
    """STUDY.md and STUDY.csv: one row per (model, setting) of a grid of settings."""
    header = ["model", "setting", "members", "Theta_aval [deg]",
              "tau below onset: s_min by KS", "s_min = bin width", "tau after onset: s_min by KS",
              "s_min = bin width", "t_W [s]", "t_aval [s]", "t_aval >= t_W", "wall s per member"]
    rows, csv_rows = [], []
    for model, name, st in finished_points(work, study, models, settings, fitter):
        held, total = st.order_held
        rows.append([model, name, st.n, st.theta_text(), fmt_fit(st.tau_pooled["below"]),
                     fmt_fit(st.tau_fixed["below"]), fmt_fit(st.tau_pooled["after"]),
                     fmt_fit(st.tau_fixed["after"]), fmt(*st.t_w, 3), fmt(*st.t_aval, 3),
                     f"{held} of {total}", f"{st.wall / st.n:.0f}"])
        csv_rows.append([model, name, st.n, st.no_slide, num(st.theta[0]), num(st.theta[1])] +
                        tau_cells(st.tau_pooled, ("below", "after")) +
                        tau_cells(st.tau_fixed, ("below", "after")) +
                        [num(st.t_w[0]), num(st.t_w[1]), num(st.t_aval[0]), num(st.t_aval[1]),
                         held, total, f"{st.wall / st.n:.1f}"])
    write_table(RESULTS / f"{study}.md", header, rows)
    write_csv(RESULTS / f"{study}.csv",
              ["model", "setting", "members", "no_slide", "theta_mean", "theta_sd", "tau_below",
               "tau_below_err", "tau_after", "tau_after_err", "tau_below_fixed", "tau_below_fixed_err",
               "tau_after_fixed", "tau_after_fixed_err", "tW_mean", "tW_sd", "taval_mean",
               "taval_sd", "order_held", "order_total", "member_wall_s"], csv_rows)


PAPER_ROWS = {
    "A_eta0.95": ["17", "2.1 ± 0.2 (6 < Theta <= 17)", "2.1 ± 0.2", "1.45 ± 0.11",
                  "0.05-0.075 s at 17 deg", "-", "-"],
    "A_eta0.5": ["(17)", "1.98 ± 0.06", "1.98 ± 0.06", "1.48 ± 0.08", "-", "-", "-"],
    "B_e0.75": ["18", "3.5 ± 0.2 at 17 deg", "1.96 ± 0.05 (18 deg, before onset)", "1.48 ± 0.06",
                "-", "-", "yes"],
}


def systematic(fitter, st, bw):
    """tau after onset under the analysis choices: threshold x1/x10/x100 and s_min rule
    (grainpile fit --spread), s at the end of the tilt or at the onset, pooled over the
    members or averaged per member. Returns (min, max, list of (choice, tau))."""
    choices = []
    for when, select in (("end", lambda m: m.at_end(m.theta)), ("onset", lambda m: m.at_onset(m.theta))):
        s = pooled(select(m) for m in st.members if m.theta is not None)
        r = fitter.fit(s, bw, spread=True)
        if r is None:
            continue
        for c in r.get("choices", []):
            choices.append((f"s at {when}, pooled, {c['choice']}", c["tau"]))
        fits = [fitter.fit(select(m), bw) for m in st.members if m.theta is not None]
        per = mean_sd([f["tau"] for f in fits if f is not None])
        if per[0] is not None:
            choices.append((f"s at {when}, mean of {per[2]} members' fits", per[0]))
    # s_min fixed at two bin widths, and the onset tilt pooled with the tilt below it (whose
    # partial slides the paper may have counted), both with s at the end of the tilt
    end = pooled(m.at_end(m.theta) for m in st.members if m.theta is not None)
    r = fitter.fit(end, bw, s_min=2 * bw)
    if r is not None:
        choices.append((f"s at end, pooled, s_min = 2 bin widths {2 * bw:g} m", r["tau"]))
    with_below = end + pooled(m.at_end(m.theta - 1) for m in st.members if m.theta is not None)
    for label, s_min in (("s_min = bin width", bw), ("s_min by KS", None)):
        r = fitter.fit(with_below, bw, s_min=s_min)
        if r is not None:
            choices.append((f"s at end, onset tilt pooled with the tilt below, {label}", r["tau"]))
    taus = [t for _, t in choices]
    return (min(taus), max(taus), choices) if taus else (None, None, choices)


def report_paper(work, fitter, figures):
    header = ["case", "preparation", "integrator", "members", "Theta_aval [deg]",
              "tau at 14 deg", "tau just below onset", "tau after onset",
              "after onset: fit quality", "tau after onset, s_min by KS",
              "tau after onset: range over analysis choices", "t_W [s]", "t_aval [s]", "t_aval >= t_W"]
    rows, csv_rows, sys_rows = [], [], []
    for model in MODELS:
        bw = float(MODELS[model]["observe.bin_width"])
        p = PAPER_ROWS[model]
        rows.append([model, "**paper**", "Verlet dt 1e-7", "1", p[0], p[1], p[2], p[3], "-", "-", "-", p[4], p[5], p[6]])
        for prep_name in PAPER_PREPS:
            for integ in PAPER_INTEGRATORS:
                st = PointStats(work / "paper" / model / prep_name / integ, fitter, bw)
                if st.n == 0:
                    continue
                lo, hi, choices = systematic(fitter, st, bw)
                held, total = st.order_held
                label = prep_name if prep_name == "literal" else f"closest ({CLOSEST_PREP})"
                setting = "Verlet dt 2e-6" if integ == "verlet" else "ARKODE DP45 rtol 1e-6"

                rows.append([model, label, setting, st.n, st.theta_text(), fmt_tau(st, "14"),
                             fmt_tau(st, "below"), fmt_tau(st, "after"), fit_quality(st.tau_fixed["after"]),
                             fmt_fit(st.tau_pooled["after"]), "-" if lo is None else f"{lo:.2f} ... {hi:.2f}",
                             fmt(*st.t_w, 3), fmt(*st.t_aval, 3), f"{held} of {total}"])
                csv_rows.append([model, prep_name, integ, st.n, st.no_slide, num(st.theta[0]),
                                 num(st.theta[1])] +
                                sum(([num((st.tau_fixed[k] or {}).get("tau")),
                                      num((st.tau_fixed[k] or {}).get("stderr")),
                                      num((st.tau_pooled[k] or {}).get("tau")),
                                      num((st.tau_pooled[k] or {}).get("stderr")),
                                      num(st.tau_members[k][0]), num(st.tau_members[k][1]),
                                      st.tau_members[k][2]]
                                     for k in ("14", "below", "after")), []) +
                                [num(lo), num(hi), num(st.t_w[0]), num(st.t_w[1]), num(st.t_aval[0]),
                                 num(st.t_aval[1]), held, total, f"{st.wall / max(st.n, 1):.1f}"])
                for choice, tau in choices:
                    sys_rows.append([model, prep_name, integ, choice, num(tau)])
    # The analysis figures for one representative seed of each case: seed 1 of the closest
    # preparation, Verlet.
    for model in MODELS:
        member = work / "paper" / model / "closest" / "verlet" / "members" / "base" / "seed-1"
        if (member / "summary.json").exists():
            target = RESULTS / "figures" / model
            target.mkdir(parents=True, exist_ok=True)
            subprocess.call([fitter.exe, "plot", str(member), "--out", str(target)],
                            stdout=subprocess.DEVNULL)
    write_table(RESULTS / "paper.md", header, rows)
    write_csv(RESULTS / "paper.csv",
              ["model", "preparation", "integrator", "members", "no_slide", "theta_mean", "theta_sd",
               "tau14", "tau14_err", "tau14_ks", "tau14_ks_err", "tau14_members_mean",
               "tau14_members_sd", "tau14_members_n",
               "tau_below", "tau_below_err", "tau_below_ks", "tau_below_ks_err", "tau_below_members_mean",
               "tau_below_members_sd", "tau_below_members_n",
               "tau_after", "tau_after_err", "tau_after_ks", "tau_after_ks_err", "tau_after_members_mean",
               "tau_after_members_sd", "tau_after_members_n", "tau_after_sys_min", "tau_after_sys_max",
               "tW_mean", "tW_sd", "taval_mean", "taval_sd", "order_held", "order_total",
               "member_wall_s"], csv_rows)
    write_csv(RESULTS / "paper_tau_choices.csv",
              ["model", "preparation", "integrator", "choice", "tau_after"], sys_rows)
    figures.append("paper")


def report_full(work, fitter, figures):
    header = ["model", "preparation", "integrator", "members", "Theta_aval [deg]", "moving at 14 deg",
              "tau at 14 deg", "tau just below onset", "below onset: fit quality", "tau after onset",
              "after onset: fit quality", "tau after onset: range over analysis choices", "t_W [s]",
              "t_aval [s]", "t_aval >= t_W", "wall s per member"]
    rows, csv_rows, sys_rows = [], [], []
    for model in FULL_MODELS:
        bw = float(MODELS[model]["observe.bin_width"])
        for _, name, (prep_name, s, _) in [p for p in full_points() if p[0] == model]:
            st = PointStats(work / "full" / model / name, fitter, bw)
            if st.n == 0:
                continue
            held, total = st.order_held
            lo, hi, choices = systematic(fitter, st, bw)
            # The dt column: Verlet's step, or "rtol ..." for ARKODE.
            step = s["integrator.dt"] if "integrator.dt" in s else f"rtol {s['integrator.rtol']}"
            label = (f"Verlet dt {step}" if "integrator.dt" in s
                     else f"ARKODE DP45 rtol {s['integrator.rtol']}")
            for choice, tau in choices:
                sys_rows.append([model, prep_name, step, choice, num(tau)])
            rows.append([model, prep_name, label, st.n, st.theta_text(),
                         "-" if st.moving14 is None else f"{100 * st.moving14:.0f} %",
                         fmt_tau(st, "14"), fmt_tau(st, "below"), fit_quality(st.tau_fixed["below"]),
                         fmt_tau(st, "after"), fit_quality(st.tau_fixed["after"]),
                         "-" if lo is None else f"{lo:.2f} ... {hi:.2f}", fmt(*st.t_w, 3), fmt(*st.t_aval, 3), f"{held} of {total}", f"{st.wall / st.n:.0f}"])
            csv_rows.append([model, prep_name, step, st.n, st.no_slide, num(st.theta[0]),
                             num(st.theta[1]), num(st.moving14)] +
                            tau_cells(st.tau_fixed, ("14", "below", "after")) +
                            [num(st.t_w[0]), num(st.t_w[1]), num(st.t_aval[0]), num(st.t_aval[1]),
                             held, total, f"{st.wall / st.n:.1f}"])
    for model in FULL_MODELS:  # the analysis figures of seed 1 at the study's step
        member = work / "full" / model / "verlet_dt2e-6" / "members" / "base" / "seed-1"
        if (member / "summary.json").exists():
            target = RESULTS / "figures" / f"full_{model}"
            target.mkdir(parents=True, exist_ok=True)
            subprocess.call([fitter.exe, "plot", str(member), "--out", str(target)], stdout=subprocess.DEVNULL)
    write_csv(RESULTS / "full_tau_choices.csv", ["model", "preparation", "dt", "choice", "tau_after"], sys_rows)
    write_table(RESULTS / "full.md", header, rows)
    write_csv(RESULTS / "full.csv",
              ["model", "preparation", "dt", "members", "no_slide", "theta_mean", "theta_sd", "moving14",
               "tau14", "tau14_err", "tau_below", "tau_below_err", "tau_after", "tau_after_err",
               "tW_mean", "tW_sd", "taval_mean", "taval_sd", "order_held", "order_total",
               "member_wall_s"], csv_rows)


def report(args):
    exe = grainpile(args.build)
    work = Path(args.work)
    RESULTS.mkdir(parents=True, exist_ok=True)
    fitter = Fitter(exe, args.min_s)
    figures = []
    for study in args.studies:
        {"map": report_map, "steps": report_steps, "paper": report_paper, "full": report_full,
         "wall": report_wall}[study](work, fitter, figures)
        print(f"== {study}: {RESULTS / (study + '.md')}")
    script = HERE / "plot_statistics.py"
    if script.exists():
        py = args.python
        subprocess.call([py, str(script), str(RESULTS)] + figures)
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("action", choices=["run", "report"])
    parser.add_argument("studies", nargs="*", default=STUDIES)
    parser.add_argument("--build", default="build")
    parser.add_argument("--work", default=None, help="member runs (default BUILD/statistics)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--only", action="append", default=[],
                        help="run: only the points whose directory contains this text (repeatable)")
    parser.add_argument("--min-s", type=float, default=2e-6, help="movement threshold [m]")
    parser.add_argument("--python", default=sys.executable, help="python with matplotlib for the figures")
    args = parser.parse_intermixed_args()
    if args.work is None:
        args.work = str(Path(args.build) / "statistics")
    for s in args.studies:
        if s not in STUDIES:
            parser.error(f"unknown study {s!r}: one of {', '.join(STUDIES)}")
    return run(args) if args.action == "run" else report(args)


if __name__ == "__main__":
    sys.exit(main())
