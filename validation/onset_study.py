#!/usr/bin/env python3
"""The paper's pile and its timing claims (validation/README.md, of that name): which
preparation gives the paper's avalanche angles on the paper's box, and whether the onset
time t_aval and the roughness minimum t_W behave as the paper says.

    /usr/bin/python3 validation/onset_study.py run    [--build build] [--work DIR] [--jobs 2] [STUDY ...]
    /usr/bin/python3 validation/onset_study.py report [--build build] [--work DIR]

STUDY is map (the preparation map), epoch (the chosen preparation at EPOCH_SEEDS seeds), rest
(the same with a quench before every tilt, so that each starts from rest), tolerance (ARKODE
at looser tolerances, for the presets' default), verlet (the chosen preparations with Verlet, dt = 2e-6 s, VERLET_SEEDS seeds, model A at eta 0.95
and 0.5 and model B, for the paper's table) or friction (model C at FRICTIONS on the jittered
lattice and on model B's chosen preparation); default map and epoch, in that order. `run` launches `grainpile ensemble` per point (resumable: run
the same command again to continue); `report` reads the member runs and writes
validation/results/onset/ (tables in Markdown and CSV, figures).

Everything below is fixed before any of these runs was looked at:

- The pile: the paper's 4 layers in the paper's box (pile.box_width 0: the longest layer,
  300 sigma), rows of as many grains as fit at the size spread; each seed draws its radii
  (uniform in r (1 +- spread)) and its lattice jitter. Spacing 1.02 and a settling drag of
  100 1/s (the quick preset's), 0.5 s of settling, tilts of 1 degree from 8 degrees, 1 s
  each at most (the paper: until the motion is arrested), 0.1 s after the onset.
- The integrator: ARKODE (Dormand-Prince 4(5), rtol 1e-6), which the earlier validation
  found to give the Verlet statistics at 1/10 of the cost (validation/README.md).
- The map: size spreads 0 (the jittered lattice), 0.03, 0.05 and 0.08, 4 seeds each, for
  model A (eta 0.95) and model B (e 0.75).
- The chosen preparation, per model: of the map's spreads at which every seed slid by 35
  degrees, the one whose mean Theta_aval is closest to the paper's angle (model A 17
  degrees, model B 18 degrees), the smaller spread on a tie. It is run at EPOCH_SEEDS seeds (the map's 4 and more);
  model A at eta 0.5 on model A's chosen preparation at ETA05_SEEDS seeds (WORK/eta0.5).
- t_aval is the run's commencement time (docs/physics.md, "Events"); the paper's window
  for it is 0.05-0.075 s.
- t_W: the rule of analysis/roughness_minimum.hpp (the run's rule; from the Python module,
  grainpile.prominent_minimum) on the whole tilt's record of W of Eq. 6-7 and, separately,
  of the surface width w (roughness.csv).
- The claim "t_W <= t_aval" is counted per seed as: the rule finds a real minimum in the
  avalanche tilt and it lies at or before t_aval. The null is the same count on the tilt
  before (Theta_aval - 1, the same pile one degree lower, the same tilt-step transient,
  trend and breathing, no slide) with the same seed's t_aval as the reference time; the two
  fractions are compared by Fisher's exact test (one-sided: more in the avalanche tilt).
- Starting from rest (the rest study, fixed after the epoch study had shown that almost no
  avalanche tilt starts from rest, before any rest run): the chosen preparations at
  EPOCH_SEEDS seeds (WORK/rest/{A,B}) with protocol.quench_time = 0.5 s (the settling
  time, with the settling drag of 100 1/s), everything else as the epoch study; reported
  with the same statistics, for the avalanche tilts that started from rest beside all of
  them.
- The tolerance study (issue "Time to answer", fixed before its runs): the chosen
  preparations at VERLET_SEEDS seeds with ARKODE DP45 at rtol 1e-5 and 1e-4 (WORK/tol/
  {A,B}/rtol{R}), beside the epoch study's rtol 1e-6 (its seeds 1-VERLET_SEEDS) and the
  Verlet ensembles. A tolerance reproduces the Verlet statistics of a model when, for
  Theta_aval, t_aval and t_W (seeds where the rule finds one), its ensemble mean lies
  within one Verlet seed sd of Verlet's mean, and it slid in every seed. The presets' default
  per model is the loosest tolerance that does; its cost is the median wall time and the
  mean force evaluations per member. Added after the DP45 runs had shown that the
  tolerance barely changes their cost (the steps sit at integrator.max_step), before any
  run of it: the table BOGACKI_SHAMPINE_4_2_3 (3 force evaluations a step against DP45's 6)
  at rtol 1e-5 and 1e-4 (WORK/tol/{A,B}/bs3-rtol{R}), judged by the same criteria; the
  default is then, of the configurations that reproduce Verlet, the one with the fewest
  force evaluations per member.
- The friction study (issue "Model C", fixed before its runs): model C (model B's normal law,
  e 0.75, plus friction mu and rotation; kappa 2/7, zeta_t 0.5) at mu in FRICTIONS, FRICTION_SEEDS
  seeds each (1-8), on two preparations: the map's spread 0 (the monodisperse lattice at
  spacing 1.02 with the jitter; frictionless, both models slide at 30 degrees) and model B's
  chosen preparation (spread 0.05, paper-C's pile); WORK/friction/{lattice,pile}/mu{mu}.
  ARKODE DP45 at rtol 1e-5 (paper-B's and paper-C's), protocol.tilt_max 45 (friction may
  hold the lattice past 35), everything else as the epoch study. Reported per ensemble: the
  seeds that slid by 45 degrees, Theta_aval (mean +- sd), t_aval (median, in the paper's
  window), and the t_W <= t_aval count against the null of the tilt before (the epoch
  study's rule and test). mu = 0 is model C's own frictionless reference (model B's forces
  bitwise; ARKODE's error norm also counts the rotation and slot components, so the steps
  differ from model B's).
- The superposed epoch: Delta W(t) = (W(t) - W(t_aval)) / N' (per top-layer grain, in
  sigma) against t - t_aval in [-0.15, 0.1] s, averaged over the seeds that have the
  time, with a 95 % bootstrap band over seeds (2000 resamples, seed 1); the control is the
  tilt before at the same times.
"""
import argparse
import csv
import json
import math
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "onset"
sys.path.insert(0, str(HERE))
from statistics_study import grainpile  # noqa: E402  (the build's grainpile command, checked)

PILE = {
    "pile.layers": "[300,298,300,298]",
    "pile.box_width": "0",
    "pile.spacing_factor": "1.02",
    "pile.max_initial_overlap": "0.05",
    "model.settling_drag_rate": "100",
    "protocol.settle_time": "0.5",
    "protocol.tilt_start": "7",
    "protocol.tilt_step": "1",
    "protocol.tilt_max": "35",
    "protocol.t_max": "1.0",
    "protocol.post_onset_time": "0.1",
    "output.snapshots": "false",
    "integrator.method": "arkode",
    "integrator.rtol": "1e-6",
}
MODELS = {
    "B": {"model.type": "B", "model.restitution": "0.75"},
    # the exact exp-6 law, as these runs were measured (before the fitted polynomials became
    # the default: same law to 1e-13, other last bits)
    "A": {"model.type": "A", "model.eta": "0.95", "model.pair_evaluation": "exact"},
}
PAPER_ANGLE = {"A": 17.0, "B": 18.0}
SPREADS = ["0", "0.03", "0.05", "0.08"]
MAP_SEEDS = 4
EPOCH_SEEDS = 16
ETA05_SEEDS = 8
VERLET_SEEDS = 8
VERLET = {"integrator.method": "verlet", "integrator.dt": "2e-6"}
TOLERANCES = ["1e-5", "1e-4"]  # the tolerance study (rtol 1e-6 is the epoch study's)
BS3 = "BOGACKI_SHAMPINE_4_2_3"  # the tolerance study's second table
REST = {"protocol.quench_time": "0.5"}  # the rest study: a quench of at most the settling time
JITTER = "1.5e-5"  # the quick preset's displacement amplitude [m], every spread
FRICTIONS = ["0", "0.1", "0.3", "0.5"]  # the friction study's mu
FRICTION_SEEDS = 8
FRICTION = {"integrator.rtol": "1e-5", "protocol.tilt_max": "45"}
FRICTION_PREPARATIONS = {"lattice": "0", "pile": "0.05"}  # size spread of each
EPOCH_WINDOW = (-0.15, 0.1)
PAPER_T_AVAL = (0.05, 0.075)


MODEL_C = {"model.type": "C", "model.restitution": "0.75"}  # the friction study's (mu per ensemble)


def point_settings(model, spread):
    return {**PILE, **(MODEL_C if model == "C" else MODELS[model]), "pile.size_spread": spread,
            "pile.displacement_amplitude": JITTER}


def point_dir(work, model, spread):
    return Path(work) / "map" / model / f"spread{spread}"


def run_point(exe, work, model, spread, seeds, jobs, log, out=None, extra=None):
    out = out or point_dir(work, model, spread)
    cmd = [exe, "ensemble", "--seeds", str(seeds), "--out", str(out), "--jobs", str(jobs), "--quiet"]
    settings = {**point_settings(model, spread), **(extra or {})}
    if settings["integrator.method"] == "verlet":
        settings.pop("integrator.rtol")
    for k, v in settings.items():
        cmd += ["--set", f"{k}={v}"]
    start = time.time()
    rc = subprocess.call(cmd)
    wall = time.time() - start
    with open(log, "a") as f:
        f.write(f"[{Path(out).relative_to(work) if Path(out).is_relative_to(work) else out}] "
                f"{model} spread {spread} seeds={seeds} jobs={jobs} wall={wall:.1f}s exit={rc}\n")
    print(f"== model {model} spread {spread}: {seeds} seeds, exit {rc}, {wall:.1f} s wall", flush=True)
    return rc


# ---------------------------------------------------------------------------------------
# Reading the member runs


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def number(v):
    if v is None or v == "":
        return None
    x = float(v)
    return x if math.isfinite(x) else None


class Member:
    def __init__(self, directory):
        self.dir = Path(directory)
        self.seed = int(self.dir.name.split("-")[1])
        self.summary = json.loads((self.dir / "summary.json").read_text())
        self.completed = self.summary.get("status") == "completed"
        self.theta = self.summary.get("theta_aval_deg") if self.summary.get("avalanche") else None
        self.tilts = {t["tilt_deg"]: t for t in self.summary.get("tilts", [])}
        self.pile = self.summary.get("settled_pile", {})
        self._roughness = None

    def tilt(self, deg):
        return self.tilts.get(deg)

    def total_mass(self):
        """Sum of the grains' masses [kg] (state_initial.csv)."""
        return sum(float(r["mass_kg"]) for r in read_rows(self.dir / "state_initial.csv"))

    def roughness(self, deg):
        """(t, W, w) of one tilt from roughness.csv (W of Eq. 6-7, NaN before the window is
        full; w the surface width, column top_width_m)."""
        if self._roughness is None:
            self._roughness = {}
            for row in read_rows(self.dir / "roughness.csv"):
                key = float(row["tilt_deg"])
                self._roughness.setdefault(key, ([], [], []))
                t, W, w = self._roughness[key]
                t.append(float(row["time_s"]))
                W.append(float(row["W_m"]) if row["W_m"] not in ("", "nan") else math.nan)
                w.append(float(row["top_width_m"]))
        return self._roughness.get(deg, ([], [], []))


def members(directory):
    root = Path(directory) / "members"
    out = [Member(p.parent) for p in sorted(root.glob("*/seed-*/summary.json"))] if root.is_dir() else []
    return sorted([m for m in out if m.completed], key=lambda m: m.seed)


def seeds_upto(ms, n):
    return [m for m in ms if m.seed <= n]


def chosen_spread(work, model):
    """The map's spread for the epoch study (the rule in the module's docstring)."""
    best = None
    for spread in SPREADS:
        ms = seeds_upto(members(point_dir(work, model, spread)), MAP_SEEDS)
        if len(ms) < MAP_SEEDS:
            raise SystemExit(f"error: the map point model {model}, spread {spread} has {len(ms)} of "
                             f"{MAP_SEEDS} completed members: run the map first")
        thetas = [m.theta for m in ms]
        if any(t is None for t in thetas):
            continue
        key = (abs(statistics.fmean(thetas) - PAPER_ANGLE[model]), float(spread))
        if best is None or key < best[0]:
            best = (key, spread)
    if best is None:
        raise SystemExit(f"error: model {model}: no spread of the map slid in every seed")
    return best[1]


# ---------------------------------------------------------------------------------------
# Statistics


def mean_sd(values):
    values = [v for v in values if v is not None]
    if not values:
        return None, None, 0
    return statistics.fmean(values), (statistics.stdev(values) if len(values) > 1 else 0.0), len(values)


def fmt(m, digits=2):
    mean, sd, n = m
    if mean is None:
        return "-"
    return f"{mean:.{digits}f} ± {sd:.{digits}f} (n = {n})"


def fisher_greater(a, n1, b, n2):
    """One-sided Fisher exact p: P(X >= a) for X the count in group 1 under the null that
    both groups share one rate, given the margins (a of n1 in group 1, b of n2 in group 2)."""
    k = a + b
    total = math.comb(n1 + n2, k)
    return sum(math.comb(n1, x) * math.comb(n2, k - x) for x in range(a, min(n1, k) + 1)) / total


def load_module(build):
    sys.path.insert(0, str(Path(build) / "python"))
    import grainpile  # noqa: E402  (the build tree's module: the run's own rule)
    return grainpile


def minimum(gp, t, signal):
    pairs = [(a, b) for a, b in zip(t, signal) if not math.isnan(b)]
    if len(pairs) < 3:
        return None
    r = gp.prominent_minimum([a for a, _ in pairs], [b for _, b in pairs])
    return r if r["found"] else None


class Seed:
    """One seed's avalanche: Theta_aval, t_aval, t_detect, the tilt start, t_W in the
    avalanche tilt and in the tilt before (both signals), the epoch curves."""

    def __init__(self, m, gp, sigma):
        self.m = m
        self.theta = m.theta
        aval = m.tilt(m.theta)
        self.t_aval = aval["t_aval_s"]
        self.t_detect = aval["t_detect_s"]
        self.from_rest = aval["started_from_rest"]
        self.start_ke = aval["start_kinetic_energy_J"]
        self.quench = aval.get("quench_before_s", 0.0)
        # (1/2) sum m v_arrest^2 from the settled masses (the run's arrest energy)
        self.arrest_energy = 0.5 * m.summary["config"]["protocol"]["arrest_speed"] ** 2 * m.total_mass()
        self.n_top = aval["top_layer_grains"]
        self.control = m.tilt(m.theta - 1.0)
        self.sigma = sigma
        self.tw = {}
        self.duration = aval["duration_s"]
        for which, deg in (("aval", m.theta), ("control", m.theta - 1.0)):
            t, W, w = m.roughness(deg)
            self.tw[(which, "W")] = minimum(gp, t, W) if t else None
            self.tw[(which, "w")] = minimum(gp, t, w) if t else None
        # Added after the first report (a sensitivity check of the null, not part of the
        # rules fixed before the runs): the control's record cut at the avalanche tilt's
        # length, so that both records give the rule the same span to search.
        t, W, w = m.roughness(m.theta - 1.0)
        keep = [k for k, tk in enumerate(t) if tk <= self.duration]
        self.tw[("control_cut", "W")] = minimum(gp, [t[k] for k in keep], [W[k] for k in keep]) if keep else None
        self.tw[("control_cut", "w")] = minimum(gp, [t[k] for k in keep], [w[k] for k in keep]) if keep else None

    def held(self, which, signal):
        """A real minimum in that tilt at or before this seed's t_aval."""
        r = self.tw[(which, signal)]
        return r is not None and r["time"] <= self.t_aval

    def epoch(self, which, signal, offsets):
        import numpy as np
        deg = self.theta if which == "aval" else self.theta - 1.0
        t, W, w = self.m.roughness(deg)
        if not t:
            return None
        t = np.array(t)
        y = np.array(W) / self.n_top if signal == "W" else np.array(w)
        y = y / self.sigma
        ok = ~np.isnan(y)
        t, y = t[ok], y[ok]
        at = self.t_aval + offsets
        out = np.interp(at, t, y, left=np.nan, right=np.nan)
        ref = np.interp(self.t_aval, t, y, left=np.nan, right=np.nan)
        return out - ref


# ---------------------------------------------------------------------------------------
# Report


def write_md(path, lines):
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}")


def sigma_of(m):
    return m.summary["box_width_m"] / m.summary["box_width_sigma"]


def report_map(work):
    lines = ["| model | size spread | grains | top layer occupancy | packing fraction | Theta_aval [deg] per seed | mean ± sd | paper |",
             "|---|---|---|---|---|---|---|---|"]
    rows = []
    for model in MODELS:
        for spread in SPREADS:
            ms = seeds_upto(members(point_dir(work, model, spread)), MAP_SEEDS)
            if not ms:
                continue
            thetas = [m.theta for m in ms]
            slid = [t for t in thetas if t is not None]
            occ = mean_sd([m.pile.get("top_layer_occupancy") for m in ms])
            phi = mean_sd([m.pile.get("packing_fraction") for m in ms])
            grains = sorted({m.pile.get("grains") for m in ms})
            per_seed = ", ".join("-" if t is None else f"{t:g}" for t in thetas)
            lines.append(f"| {model} | {spread} | {'/'.join(map(str, grains))} | {occ[0]:.3f} | {phi[0]:.3f} | "
                         f"{per_seed} | {fmt(mean_sd(slid), 1)} | {PAPER_ANGLE[model]:g} |")
            rows.append([model, spread, len(ms), len(slid), *(f"{v:.4f}" if v is not None else "" for v in mean_sd(slid)[:2])])
    lines.append("")
    for model in MODELS:
        try:
            lines.append(f"Chosen preparation, model {model}: size spread {chosen_spread(work, model)} "
                         f"(rule: the spread whose mean Theta_aval is closest to {PAPER_ANGLE[model]:g} degrees).")
        except SystemExit as e:
            lines.append(f"Chosen preparation, model {model}: none yet ({e}).")
    return lines


def band(curves, rng, resamples=2000):
    """Mean over seeds and the 95 % bootstrap band, per column (NaN: seed has no value there)."""
    import numpy as np
    c = np.array(curves)
    n = np.sum(~np.isnan(c), axis=0)
    mean = np.nanmean(c, axis=0)
    boots = []
    for _ in range(resamples):
        pick = c[rng.integers(0, len(c), len(c))]
        boots.append(np.nanmean(pick, axis=0))
    lo, hi = np.nanpercentile(np.array(boots), [2.5, 97.5], axis=0)
    return mean, lo, hi, n


def seed_lines(title, ms, seeds):
    """The statistics of one ensemble's avalanches (the rules in the module's docstring)."""
    thetas = [s.theta for s in seeds]
    lines = [f"### {title}: {len(ms)} seeds, {len(seeds)} slid", "",
             f"- Theta_aval: {fmt(mean_sd(thetas), 2)} degrees; per seed: {', '.join(f'{t:g}' for t in thetas)}"]
    if not seeds:
        return lines + [""]
    ta = [s.t_aval for s in seeds]
    td = [s.t_detect for s in seeds]
    inside = sum(1 for t in ta if PAPER_T_AVAL[0] <= t <= PAPER_T_AVAL[1])
    lines.append(f"- t_aval (commencement): median {statistics.median(ta):.3f} s, range {min(ta):.3f}-{max(ta):.3f} s, "
                 f"{inside} of {len(ta)} in the paper's 0.05-0.075 s; t_detect median {statistics.median(td):.3f} s")
    before = [s.control for s in seeds if s.control is not None]
    if before:
        lines.append(f"- the tilt before (Theta_aval - 1): arrested in {sum(1 for c in before if c['arrested'])} of "
                     f"{len(before)}; its final kinetic energy median {statistics.median(c['final_kinetic_energy_J'] for c in before):.2g} J "
                     f"(range {min(c['final_kinetic_energy_J'] for c in before):.2g}-{max(c['final_kinetic_energy_J'] for c in before):.2g} J)")
    quenched = [s.quench for s in seeds if s.quench > 0]
    if quenched:
        lines.append(f"- a quench before the avalanche tilt in {len(quenched)} of {len(seeds)} seeds, "
                     f"{min(quenched):.3f}-{max(quenched):.3f} s of drag")
    rest = [s for s in seeds if s.from_rest]
    ke = (f"start kinetic energies {min(s.start_ke for s in seeds):.2g}-{max(s.start_ke for s in seeds):.2g} J, "
          f"arrest energy {seeds[0].arrest_energy:.2g} J")
    if rest:
        rt = [s.t_aval for s in rest]
        lines.append(f"- avalanche tilts that started from rest: {len(rest)} of {len(seeds)} ({ke}); their t_aval median "
                     f"{statistics.median(rt):.3f} s, range {min(rt):.3f}-{max(rt):.3f} s, "
                     f"{sum(1 for t in rt if PAPER_T_AVAL[0] <= t <= PAPER_T_AVAL[1])} in 0.05-0.075 s")
    else:
        lines.append(f"- avalanche tilts that started from rest: 0 of {len(seeds)} ({ke})")
    groups = [("all avalanche tilts", seeds)]
    if len(rest) >= 4 and len(rest) < len(seeds):  # (fewer: their t_aval above says all there is)
        groups.append(("those that started from rest", rest))
    for group, chosen in groups:
        for signal, name in (("W", "W of Eq. 6-7"), ("w", "surface width w")):
            found = sum(1 for s in chosen if s.tw[("aval", signal)] is not None)
            held = sum(1 for s in chosen if s.held("aval", signal))
            with_control = [s for s in chosen if s.control is not None]
            c_found = sum(1 for s in with_control if s.tw[("control", signal)] is not None)
            c_held = sum(1 for s in with_control if s.held("control", signal))
            p = fisher_greater(held, len(chosen), c_held, len(with_control)) if with_control else float("nan")
            cut_found = sum(1 for s in with_control if s.tw[("control_cut", signal)] is not None)
            cut_held = sum(1 for s in with_control if s.held("control_cut", signal))
            p_cut = fisher_greater(held, len(chosen), cut_held, len(with_control)) if with_control else float("nan")
            times = [s.tw[("aval", signal)]["time"] for s in chosen if s.tw[("aval", signal)] is not None]
            tw_text = (f"t_W median {statistics.median(times):.3f} s, "
                       f"{sum(1 for t in times if PAPER_T_AVAL[0] <= t <= PAPER_T_AVAL[1])} in 0.05-0.075 s") if times else "no t_W"
            lines.append(f"- {name}, {group}: a real minimum in {found} of {len(chosen)} avalanche tilts ({tw_text}); "
                         f"t_W <= t_aval in {held} of {len(chosen)}; null (the tilt before, same reference time): "
                         f"real minimum in {c_found}, t_W <= t_aval in {c_held} of {len(with_control)}; "
                         f"Fisher one-sided p = {p:.3f}; sensitivity (added after the first report): the "
                         f"control's record cut at the avalanche tilt's length: real minimum in {cut_found}, "
                         f"t_W <= t_aval in {cut_held}, p = {p_cut:.3f}")
    lines.append("")
    return lines


def report_epoch(work, gp, figures):
    """The epoch study (ARKODE, EPOCH_SEEDS seeds), and beside it the rest study (a quench
    before every tilt) and the Verlet ensembles (VERLET_SEEDS seeds), each with its epoch
    figure."""
    lines = []
    studies = [("", "ARKODE rtol 1e-6", lambda model, spread: point_dir(work, model, spread), "epoch.png"),
               ("rest", "ARKODE rtol 1e-6, a quench of at most 0.5 s before each tilt (the rest study)",
                lambda model, spread: Path(work) / "rest" / model, "epoch_rest.png"),
               ("verlet", "Verlet dt 2e-6 s", lambda model, spread: Path(work) / "verlet" / model, "epoch_verlet.png")]
    for key, what, where, figure in studies:
        all_seeds = {}
        for model in MODELS:
            spread = chosen_spread(work, model)
            ms = members(where(model, spread))
            if not ms:
                continue
            seeds = [Seed(m, gp, sigma_of(m)) for m in ms if m.theta is not None]
            all_seeds[model] = (spread, ms, seeds)
            lines += seed_lines(f"Model {model}, size spread {spread}, {what} (paper: {PAPER_ANGLE[model]:g} degrees)",
                                ms, seeds)
        if figures and all_seeds:
            plot_epoch(all_seeds, figures, figure, what)
            if not key:
                plot_w_tilts(all_seeds, gp, figures)
                plot_t_aval(all_seeds, figures, "t_aval.png", what)
            elif key == "rest":
                plot_t_aval(all_seeds, figures, "t_aval_rest.png", what)
    return lines


def plot_epoch(all_seeds, out, filename, what):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    offsets = np.arange(EPOCH_WINDOW[0], EPOCH_WINDOW[1] + 1e-9, 0.00125)
    rng = np.random.default_rng(1)
    fig, axes = plt.subplots(2, len(all_seeds), figsize=(11, 7), squeeze=False)
    for col, (model, (spread, ms, seeds)) in enumerate(all_seeds.items()):
        for row, (signal, label) in enumerate((("W", r"$\Delta W / N'$ [$\sigma$] (Eq. 6-7)"),
                                               ("w", r"$\Delta w$ [$\sigma$] (surface width)"))):
            ax = axes[row][col]
            for which, colour, name in (("aval", "C3", r"$\Theta_{aval}$"), ("control", "C0", r"$\Theta_{aval}-1$ (control)")):
                curves = [c for c in (s.epoch(which, signal, offsets) for s in seeds) if c is not None]
                if not curves:
                    continue
                mean, lo, hi, n = band(curves, rng)
                ax.plot(offsets, mean, color=colour, label=f"{name}, {len(curves)} seeds")
                ax.fill_between(offsets, lo, hi, color=colour, alpha=0.25, lw=0)
            ax.axvline(0, color="k", lw=0.8)
            ax.set_xlabel(r"$t - t_{aval}$ [s]")
            ax.set_ylabel(label)
            ax.set_title(f"model {model}, spread {spread}")
            ax.legend(fontsize=8)
    fig.suptitle(f"Superposed epoch of the roughness about the commencement t_aval (mean, 95 % bootstrap band over seeds)\n"
                 f"{what}; " + stamp(all_seeds), fontsize=9)
    fig.tight_layout()
    path = out / filename
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def stamp(all_seeds):
    m = next(iter(all_seeds.values()))[1][0]
    return (f"grainpile {m.summary.get('grainpile_version')} ({m.summary.get('git_revision')}), "
            f"validation/onset_study.py, {m.summary['config']['integrator']['method']}")


def plot_w_tilts(all_seeds, gp, out):
    """Fig. 2 (model A: W at 8, 14 and Theta_aval) and Fig. 3(c) (model B: Theta_aval - 1 and
    Theta_aval), for the lowest seed of each model, one panel a tilt (W - W at the first
    full window, so that each tilt's own variation shows), t_W (the rule) and t_aval marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for model, (spread, ms, seeds) in all_seeds.items():
        if not seeds:
            continue
        s = seeds[0]
        tilts = [8.0, 14.0, s.theta] if model == "A" else [s.theta - 1.0, s.theta]
        fig, axes = plt.subplots(len(tilts), 1, figsize=(7, 2.2 * len(tilts) + 1), sharex=True)
        end = max(0.3, s.t_detect + 0.1)
        for ax, deg in zip(axes, tilts):
            t, W, w = s.m.roughness(deg)
            if not t:
                continue
            first = next(v for v in W if not math.isnan(v))
            ax.plot(t, [(v - first) / s.sigma for v in W], color="C0")
            r = minimum(gp, t, W)
            if r is not None:
                ax.plot([r["time"]], [(r["value"] - first) / s.sigma], "o", mfc="none", color="C3", ms=9,
                        label=f"t_W = {r['time']:.3f} s")
            if deg == s.theta:
                ax.axvline(s.t_aval, color="k", ls="--", lw=1, label=f"t_aval = {s.t_aval:.3f} s")
                ax.axvline(s.t_detect, color="k", ls=":", lw=1, label=f"t_detect = {s.t_detect:.3f} s")
            ax.set_ylabel(r"$W - W_0$ [$\sigma$]")
            ax.set_title(f"{deg:g} degrees" + (" (Theta_aval)" if deg == s.theta else ""), fontsize=9)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
        axes[-1].set_xlim(0, end)
        axes[-1].set_xlabel("t [s] (from the tilt step)")
        fig_name = "Fig. 2" if model == "A" else "Fig. 3(c)"
        fig.suptitle(f"{fig_name}: W(t) of Eq. 6-7, model {model}, spread {spread}, seed {s.m.seed}; "
                     f"open circle: t_W by the rule (none: no real minimum)\n" + stamp(all_seeds), fontsize=8)
        fig.tight_layout()
        path = out / f"W_tilts_model{model}.png"
        fig.savefig(path, dpi=110)
        print(f"wrote {path}")


def plot_t_aval(all_seeds, out, name, what):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(all_seeds), figsize=(10, 3.8), squeeze=False)
    for ax, (model, (spread, ms, seeds)) in zip(axes[0], all_seeds.items()):
        ta = [s.t_aval for s in seeds]
        td = [s.t_detect for s in seeds]
        top = max(td + ta + [0.1])
        bins = [i * top / 20 for i in range(21)]
        ax.hist(ta, bins=bins, alpha=0.7, label=r"$t_{aval}$ (commencement)")
        ax.hist(td, bins=bins, alpha=0.5, label=r"$t_{detect}$")
        ax.axvspan(*PAPER_T_AVAL, color="k", alpha=0.15, label="paper: 0.05-0.075 s")
        ax.set_xlabel("time in the avalanche tilt [s]")
        ax.set_ylabel("seeds")
        ax.set_title(f"model {model}, spread {spread}, {len(seeds)} seeds", fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle(f"t_aval and t_detect in the avalanche tilt: {what}\n" + stamp(all_seeds), fontsize=8)
    fig.tight_layout()
    path = out / name
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def report_tolerance(work, gp):
    """The tolerance study: per model the Verlet ensemble, ARKODE at rtol 1e-6 (the epoch
    study's seeds 1-VERLET_SEEDS) and at TOLERANCES, the rule of the docstring, and the
    default it picks."""
    lines = []
    for model in ("A", "B"):
        verlet = members(Path(work) / "verlet" / model)
        if not verlet:
            continue
        spread = chosen_spread(work, model)
        sets = [("Verlet dt 2e-6 s", None, verlet),
                ("ARKODE DP45 rtol 1e-6", "1e-6", seeds_upto(members(point_dir(work, model, spread)), VERLET_SEEDS))]
        sets += [(f"ARKODE DP45 rtol {r}", r, members(Path(work) / "tol" / model / f"rtol{r}")) for r in TOLERANCES]
        sets += [(f"ARKODE BS3 rtol {r}", r, members(Path(work) / "tol" / model / f"bs3-rtol{r}")) for r in TOLERANCES]

        def stats(ms):
            slid = [m for m in ms if m.theta is not None]
            seeds = [Seed(m, gp, sigma_of(m)) for m in slid]
            tw = [s.tw[("aval", "W")]["time"] for s in seeds if s.tw[("aval", "W")] is not None]
            return {"n": len(ms), "slid": len(slid), "theta": mean_sd([s.theta for s in seeds]),
                    "t_aval": mean_sd([s.t_aval for s in seeds]), "t_W": mean_sd(tw),
                    "wall": statistics.median(m.summary["wall_s"] for m in ms) if ms else None,
                    "rhs": statistics.fmean(m.summary["work"]["rhs_evaluations"] for m in ms) if ms else None}
        ref = stats(verlet)
        lines += [f"### Model {model}, size spread {spread}, seeds 1-{VERLET_SEEDS}", "",
                  "| integrator | members | slid | Theta_aval [deg] | t_aval [s] | t_W [s] (seeds with one) | "
                  "force evaluations per member | wall per member, median [s] | reproduces Verlet? |",
                  "|---|---|---|---|---|---|---|---|---|"]
        passing = []
        for name, rtol, ms in sets:
            if not ms:
                lines.append(f"| {name} | 0 | | | | | | | not run |")
                continue
            st = stats(ms)
            verdict = ""
            if rtol is not None:
                checks = []
                for key in ("theta", "t_aval", "t_W"):
                    (m, _, n), (rm, rsd, rn) = st[key], ref[key]
                    ok = m is not None and rm is not None and abs(m - rm) <= rsd
                    checks.append(ok)
                ok = all(checks) and st["slid"] == st["n"] and st["n"] == VERLET_SEEDS
                verdict = "yes" if ok else "no (" + ", ".join(
                    k for k, c in zip(("Theta_aval", "t_aval", "t_W"), checks) if not c) + ")"
                if ok:
                    passing.append((st["rhs"], name))
            lines.append(f"| {name} | {st['n']} | {st['slid']} | {fmt(st['theta'])} | {fmt(st['t_aval'], 3)} | "
                         f"{fmt(st['t_W'], 3)} | {st['rhs']:.3g} | {st['wall']:.0f} | {verdict or '(the reference)'} |")
        lines.append("")
        dp45 = [name for _, name in passing if "DP45" in name]
        lines.append("Rule (docstring): the loosest DP45 tolerance that reproduces Verlet: "
                     + (f"**{max(dp45, key=lambda n: float(n.split()[-1]))}**" if dp45 else "none") + "; "
                     "with the second table (added before its runs): of the configurations that reproduce Verlet, "
                     "the fewest force evaluations per member: " + (f"**{min(passing)[1]}**" if passing else "none") + ".")
        lines.append("")
    return lines


def friction_dir(work, prep, mu):
    return Path(work) / "friction" / prep / f"mu{mu}"


def report_friction(work, gp, figures):
    """The friction study (the rules in the module's docstring): a table per preparation and
    mu, the per-ensemble statistics of seed_lines, and two figures (Theta_aval and tau
    against mu; the superposed epoch of the paper-like pile at each mu)."""
    rows, lines, data = [], [], {}
    for prep, spread in FRICTION_PREPARATIONS.items():
        for mu in FRICTIONS:
            d = friction_dir(work, prep, mu)
            ms = members(d)
            if not ms:
                continue
            seeds = [Seed(m, gp, sigma_of(m)) for m in ms if m.theta is not None]
            agg = read_rows(d / "aggregate.csv")[0] if (d / "aggregate.csv").is_file() else {}
            data[(prep, mu)] = (ms, seeds, agg)
            held = sum(1 for x in seeds if x.held("aval", "W"))
            with_control = [x for x in seeds if x.control is not None]
            c_held = sum(1 for x in with_control if x.held("control", "W"))
            p = fisher_greater(held, len(seeds), c_held, len(with_control)) if with_control else float("nan")
            ta = [x.t_aval for x in seeds]

            def tau(which):
                v, se = number(agg.get(f"tau_{which}_pooled")), number(agg.get(f"tau_{which}_pooled_stderr"))
                tail = agg.get(f"tau_{which}_pooled_tail", "")
                return f"{v:.2f} ± {se:.2f} (tail {tail})" if v is not None and se is not None else "-"
            rows.append(f"| {prep} | {mu} | {len(seeds)} of {len(ms)} | {fmt(mean_sd([x.theta for x in seeds]), 2)} | "
                        + (f"{statistics.median(ta):.3f} ({min(ta):.3f}-{max(ta):.3f}) | "
                           f"{sum(1 for t in ta if PAPER_T_AVAL[0] <= t <= PAPER_T_AVAL[1])} | " if ta else "- | - | ")
                        + f"{held} of {len(seeds)} vs {c_held} of {len(with_control)}, p = {p:.2f} | "
                        f"{tau('below')} | {tau('after')} | {statistics.median(m.summary['wall_s'] for m in ms):.0f} |")
            lines += seed_lines(f"Model C, {prep} (size spread {spread}), mu {mu}", ms, seeds)
    if not rows:
        return []
    out = ["| preparation | mu | slid by 45 deg | Theta_aval [deg] | t_aval median (range) [s] | t_aval in 0.05-0.075 s | "
           "t_W <= t_aval on W: avalanche tilt vs the tilt before (Fisher) | tau below (pooled, ± s.e.) | tau after | "
           "wall per member, median [s] |", "|---|---|---|---|---|---|---|---|---|---|"] + rows + [""] + lines
    if figures:
        plot_friction(data, figures)
        pile = {f"C, mu {mu}": ("0.05", ms, seeds) for (prep, mu), (ms, seeds, _) in data.items() if prep == "pile" and seeds}
        if pile:
            plot_epoch(pile, figures, "epoch_friction.png", "model C on paper-C's pile (spread 0.05), ARKODE rtol 1e-5")
    return out


def plot_friction(data, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for prep, colour in (("lattice", "C0"), ("pile", "C3")):
        mus, thetas, taus = [], [], {"below": [], "after": []}
        for mu in FRICTIONS:
            if (prep, mu) not in data:
                continue
            ms, seeds, agg = data[(prep, mu)]
            x = float(mu)
            for sd in seeds:
                axes[0].plot(x + (0.008 if prep == "pile" else -0.008), sd.theta, ".", color=colour, alpha=0.4)
            m = mean_sd([sd.theta for sd in seeds])
            if m[0] is not None:
                mus.append(x)
                thetas.append(m)
            for which in taus:
                v, se = number(agg.get(f"tau_{which}_pooled")), number(agg.get(f"tau_{which}_pooled_stderr"))
                if v is not None and se is not None:
                    taus[which].append((x, v, se))
        label = "jittered lattice (spread 0)" if prep == "lattice" else "paper-C's pile (spread 0.05)"
        if thetas:
            axes[0].errorbar(mus, [t[0] for t in thetas], yerr=[t[1] for t in thetas], color=colour, marker="o", capsize=3, label=label)
        for which, style in (("below", "o-"), ("after", "s--")):
            if taus[which]:
                axes[1].errorbar([t[0] for t in taus[which]], [t[1] for t in taus[which]], yerr=[t[2] for t in taus[which]],
                                 fmt=style, color=colour, capsize=3, label=f"{label}, {which}")
    axes[0].axhspan(17, 18, color="0.85", label="the paper's 17-18 deg")
    axes[0].set_xlabel(r"friction $\mu$")
    axes[0].set_ylabel(r"$\Theta_{aval}$ [deg] (mean $\pm$ sd; dots: seeds)")
    axes[0].legend(fontsize=8)
    axes[1].axhline(2.0, color="0.6", lw=0.8)
    axes[1].axhline(1.5, color="0.6", lw=0.8, ls="--")
    axes[1].set_xlabel(r"friction $\mu$")
    axes[1].set_ylabel(r"$	au$ (pooled MLE $\pm$ s.e.)")
    axes[1].set_yscale("log")
    axes[1].legend(fontsize=7)
    some = next(iter(data.values()))[0][0]
    fig.suptitle(f"Model C: avalanche angle and tau against friction, 8 seeds a point "
                 f"(grainpile {some.summary.get('grainpile_version')} ({some.summary.get('git_revision')}), validation/onset_study.py)",
                 fontsize=9)
    fig.tight_layout()
    path = out / "friction.png"
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def report(args, work):
    RESULTS.mkdir(parents=True, exist_ok=True)
    lines = ["# Onset study (generated by validation/onset_study.py report; do not edit)", "",
             "## The preparation map on the paper's box", ""]
    lines += report_map(work)
    try:
        gp = load_module(args.build)
        epoch = report_epoch(work, gp, RESULTS)
        lines += ["", "## The chosen preparations: angle, onset time, roughness minimum", ""] + epoch
    except SystemExit as e:
        lines += ["", f"Epoch study not reported: {e}"]
    try:
        gp = load_module(args.build)
        tol = report_tolerance(work, gp)
        if tol:
            lines += ["", "## The tolerance study: which ARKODE tolerance reproduces the Verlet statistics", ""] + tol
    except SystemExit as e:
        lines += ["", f"Tolerance study not reported: {e}"]
    try:
        gp = load_module(args.build)
        fr = report_friction(work, gp, RESULTS)
        if fr:
            lines += ["", "## The friction study: model C at mu 0, 0.1, 0.3, 0.5", ""] + fr
    except SystemExit as e:
        lines += ["", f"Friction study not reported: {e}"]
    eta = members(Path(work) / "eta0.5")
    if eta:
        slid = [m for m in eta if m.theta is not None]
        ta = [m.tilt(m.theta)["t_aval_s"] for m in slid]
        lines += ["", f"## Model A at eta 0.5 (paper-A's preparation): {len(eta)} seeds, {len(slid)} slid", "",
                  f"- Theta_aval: {fmt(mean_sd([m.theta for m in slid]), 2)} degrees (paper: 17); per seed: "
                  f"{', '.join(f'{m.theta:g}' for m in slid)}"]
        if ta:
            lines.append(f"- t_aval: median {statistics.median(ta):.3f} s, range {min(ta):.3f}-{max(ta):.3f} s, "
                         f"{sum(1 for t in ta if PAPER_T_AVAL[0] <= t <= PAPER_T_AVAL[1])} of {len(ta)} in 0.05-0.075 s")
    cmp = []
    for model, sub in (("A", "A"), ("B", "B"), ("A eta 0.5", "A0.5")):
        verlet = members(Path(work) / "verlet" / sub)
        if not verlet:
            continue
        try:
            arkode_dir = Path(work) / "eta0.5" if sub == "A0.5" else point_dir(work, model, chosen_spread(work, model))
            arkode = seeds_upto(members(arkode_dir), VERLET_SEEDS)
        except SystemExit:
            continue
        for name, ms in (("ARKODE rtol 1e-6", arkode), ("Verlet dt 2e-6 s", verlet)):
            slid = [m for m in ms if m.theta is not None]
            ta = [m.tilt(m.theta)["t_aval_s"] for m in slid]
            inside = sum(1 for t in ta if PAPER_T_AVAL[0] <= t <= PAPER_T_AVAL[1])
            cmp.append(f"| {model} | {name} | {len(ms)} | {fmt(mean_sd([m.theta for m in slid]), 2)} | "
                       f"{statistics.median(ta):.3f} ({min(ta):.3f}-{max(ta):.3f}) | {inside} | "
                       f"{statistics.median(m.summary['wall_s'] for m in ms):.0f} |")
    if cmp:
        lines += ["", "## Verlet against ARKODE on the chosen preparations (seeds 1-8)", "",
                  "| model | integrator | seeds | Theta_aval [deg] | t_aval median (range) [s] | t_aval in 0.05-0.075 s | wall per member, median [s] |",
                  "|---|---|---|---|---|---|---|"] + cmp
    timings = Path(work) / "timings.txt"
    if timings.is_file():
        lines += ["", "## Wall time of the ensembles (2 cores shared with builds and other jobs)", "", "```",
                  timings.read_text().strip(), "```"]
    write_md(RESULTS / "onset_study.md", lines)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=["run", "report"])
    ap.add_argument("studies", nargs="*", default=["map", "epoch"])
    ap.add_argument("--build", default=str(HERE.parent / "build"))
    ap.add_argument("--work", default=None, help="ensemble directories (default BUILD/onset)")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    work = Path(args.work or Path(args.build) / "onset")
    if args.action == "run":
        exe = grainpile(args.build)
        work.mkdir(parents=True, exist_ok=True)
        log = work / "timings.txt"
        status = 0
        for study in args.studies:
            if study == "map":
                for model in MODELS:
                    for spread in SPREADS:
                        status = status or run_point(exe, work, model, spread, MAP_SEEDS, args.jobs, log)
            elif study == "epoch":
                for model in MODELS:
                    spread = chosen_spread(work, model)
                    status = status or run_point(exe, work, model, spread, EPOCH_SEEDS, args.jobs, log)
                # The paper's third case, model A at eta 0.5, on model A's chosen preparation.
                status = status or run_point(exe, work, "A", chosen_spread(work, "A"), ETA05_SEEDS, args.jobs, log,
                                             out=Path(work) / "eta0.5", extra={"model.eta": "0.5"})
            elif study == "rest":
                for model in ("B", "A"):
                    status = status or run_point(exe, work, model, chosen_spread(work, model), EPOCH_SEEDS, args.jobs,
                                                 log, out=Path(work) / "rest" / model, extra=REST)
            elif study == "friction":
                for prep, spread in FRICTION_PREPARATIONS.items():
                    for mu in FRICTIONS:
                        status = status or run_point(exe, work, "C", spread, FRICTION_SEEDS, args.jobs, log,
                                                     out=Path(work) / "friction" / prep / f"mu{mu}",
                                                     extra={**FRICTION, "model.friction": mu})
            elif study == "tolerance":
                for table, prefix in (("DORMAND_PRINCE_7_4_5", "rtol"), (BS3, "bs3-rtol")):
                    for rtol in TOLERANCES:
                        for model in ("B", "A"):
                            status = status or run_point(exe, work, model, chosen_spread(work, model), VERLET_SEEDS,
                                                         args.jobs, log, out=Path(work) / "tol" / model / f"{prefix}{rtol}",
                                                         extra={"integrator.rtol": rtol,
                                                                **({"integrator.table": table} if table == BS3 else {})})
            elif study == "verlet":
                # The chosen preparations again with Verlet at the statistics study's step
                # (dt = 2e-6 s, which gave the statistics of 1e-7 s there), for the table's
                # Verlet rows.
                for model in MODELS:
                    status = status or run_point(exe, work, model, chosen_spread(work, model), VERLET_SEEDS,
                                                 args.jobs, log, out=Path(work) / "verlet" / model, extra=VERLET)
                # and the paper's third case, model A at eta 0.5 (WORK/verlet/A0.5)
                status = status or run_point(exe, work, "A", chosen_spread(work, "A"), VERLET_SEEDS, args.jobs, log,
                                             out=Path(work) / "verlet" / "A0.5", extra={**VERLET, "model.eta": "0.5"})
            else:
                raise SystemExit(f"error: unknown study {study!r} (map, epoch, rest, tolerance, verlet)")
        return status
    return report(args, work)


if __name__ == "__main__":
    sys.exit(main())
