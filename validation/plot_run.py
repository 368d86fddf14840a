#!/usr/bin/env python3
"""Draws the paper's figures (Figs. 1-3 of seed/000_b89fa00695ecd640.txt) as PNG files from a
grainpile run directory. Run through `grainpile plot RUNDIR`, which passes --grainpile.

  plot_run.py RUNDIR --grainpile BIN [--out DIR] [--tilt T] [--w-tilts T,T,..]
              [--times K,K,..] [--min-s M] [--fig3]

Inputs (each CSV: one '#' comment line, then a header), all written by `grainpile run`:
  displacements.csv        tilt_deg,time_s,grain,s_m   (grid samples, multiples of tau0)
  displacement_events.csv  tilt_deg,time_s,tag,grain,s_m  (tag onset / end)
  roughness.csv            tilt_deg,time_s,W_m,top_width_m  (W of Eq. 6-7, NaN until the
                           window is full)
  energies.csv             ...,filtered_roughness_m  (the t_W detector's filtered signal)
  tilts.csv                one row per tilt: t_aval_s, t_W_s (the minimum rule on W),
                           t_W_surface_s (on the top-layer width), t_W_filtered_s, W_min_m
                           (the lowest filtered minimum), roughness_minima, ...
  summary.json             configuration, theta_aval_deg, t_aval_s, version

Every tau drawn comes from `grainpile fit ... --method mle --json` (never refitted here).
D(s) counts only grains that moved at least --min-s (the fit's movement threshold).
Prints one line per figure and writes plot_summary.json beside the PNGs.
Exit codes: 0 success, 2 input error (bad run directory or option), 1 failure.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import textwrap
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

TAU0 = 0.0125  # s, the paper's time unit
DEFAULT_MIN_S = 2e-6  # m, the default of `grainpile fit --min-s`
TILT_TOL = 1e-6
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "h"]


class InputError(Exception):
    """A problem with the run directory or the options: exit code 2."""


# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------

def read_table(path):
    """Rows of a grainpile CSV (one '#' line, a header) as dicts of strings; None if absent."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        lines = [line for line in f if line.strip() and not line.startswith("#")]
    if not lines:
        return []
    return list(csv.DictReader(lines))


def fnum(text):
    """Float of a CSV cell; NaN for empty or unparsable cells."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def same(a, b):
    return abs(a - b) <= TILT_TOL * max(1.0, abs(b))


def find_key(mapping, value):
    for k in mapping:
        if same(k, value):
            return k
    return None


class Run:
    def __init__(self, directory):
        self.dir = directory
        path = os.path.join(directory, "summary.json")
        if not os.path.exists(path):
            raise InputError(f"{directory} has no summary.json (not a grainpile run directory)")
        try:
            with open(path) as f:
                self.summary = json.load(f)
        except json.JSONDecodeError as e:
            raise InputError(f"{path}: not valid JSON ({e})")
        cfg = self.summary.get("config", {}) or {}
        self.config = cfg
        self.model = str(cfg.get("model", {}).get("type", "A"))
        self.radius = (cfg.get("grain", {}).get("radius") or cfg.get("pile", {}).get("radius")
                       or 1e-3)
        default_width = (1.6 if self.model == "A" else 2.0) * self.radius
        self.bin_width = cfg.get("observe", {}).get("bin_width") or default_width
        self.bin_radii = self.bin_width / self.radius
        self.detector = cfg.get("observe", {}).get("roughness_signal") or cfg.get("events", {}).get("roughness", "top_layer")
        self.theta_aval = self.summary.get("theta_aval_deg")
        self.t_aval = self.summary.get("t_aval_s")
        self.status = self.summary.get("status", "?")
        self.notes = []

        # Grid samples: tilt -> time -> array of s [m].
        self.grid = defaultdict(lambda: defaultdict(list))
        rows = read_table(os.path.join(directory, "displacements.csv"))
        if rows is None:
            self.notes.append("no displacements.csv")
        for r in rows or []:
            s = fnum(r.get("s_m"))
            if math.isfinite(s):
                self.grid[fnum(r["tilt_deg"])][fnum(r["time_s"])].append(s)
        # Event samples: tilt -> tag -> (time, list of s).
        self.events = defaultdict(dict)
        for r in read_table(os.path.join(directory, "displacement_events.csv")) or []:
            tilt, tag, t, s = fnum(r["tilt_deg"]), r["tag"], fnum(r["time_s"]), fnum(r["s_m"])
            if not math.isfinite(s):
                continue
            entry = self.events[tilt].setdefault(tag, (t, []))
            entry[1].append(s)
        # Roughness: tilt -> (t, W, top) arrays.
        self.roughness = {}
        acc = defaultdict(list)
        for r in read_table(os.path.join(directory, "roughness.csv")) or []:
            acc[fnum(r["tilt_deg"])].append((fnum(r["time_s"]), fnum(r.get("W_m")),
                                             fnum(r.get("top_width_m"))))
        for tilt, v in acc.items():
            a = np.array(sorted(v))
            self.roughness[tilt] = (a[:, 0], a[:, 1], a[:, 2])
        # Filtered detector signal z from energies.csv.
        self.filtered = {}
        acc = defaultdict(list)
        for r in read_table(os.path.join(directory, "energies.csv")) or []:
            acc[fnum(r["tilt_deg"])].append((fnum(r["time_s"]), fnum(r.get("filtered_roughness_m"))))
        for tilt, v in acc.items():
            a = np.array(sorted(v))
            self.filtered[tilt] = (a[:, 0], a[:, 1])
        # Per-tilt results.
        self.tilts = {}
        for r in read_table(os.path.join(directory, "tilts.csv")) or []:
            minima = [fnum(x) for x in (r.get("roughness_minima") or "").split(";") if x.strip()]
            self.tilts[fnum(r["tilt_deg"])] = {
                "t_aval": fnum(r.get("t_aval_s")), "t_W": fnum(r.get("t_W_s")),
                "t_W_surface": fnum(r.get("t_W_surface_s")), "t_W_filtered": fnum(r.get("t_W_filtered_s")),
                "W_min": fnum(r.get("W_min_m")), "minima": minima,
                "onset": r.get("onset") == "1", "duration": fnum(r.get("duration_s")),
                "n_surface": r.get("n_surface"), "n_top": r.get("n_top")}
        if self.theta_aval is None:
            for tilt in sorted(self.tilts):
                if self.tilts[tilt]["onset"]:
                    self.theta_aval, self.t_aval = tilt, self.tilts[tilt]["t_aval"]
                    break

    def all_tilts(self):
        return sorted(set(self.grid) | set(self.tilts) | set(self.roughness))

    def grid_times(self, tilt):
        key = find_key(self.grid, tilt)
        return sorted(self.grid[key]) if key is not None else []

    def grid_sample(self, tilt, time):
        return np.array(self.grid[find_key(self.grid, tilt)][time])

    def event_sample(self, tilt, tag):
        key = find_key(self.events, tilt)
        if key is None or tag not in self.events[key]:
            return None
        t, s = self.events[key][tag]
        return t, np.array(s)

    def footer(self):
        s = self.summary
        return (f"run {os.path.basename(os.path.abspath(self.dir))}: preset {s.get('preset', '?')}, "
                f"seed {s.get('seed', '?')}, model {self.model}, grainpile "
                f"{s.get('grainpile_version', '?')} ({s.get('git_revision', '?')}), "
                f"{s.get('integrator', '?')}, status {self.status}; drawn by validation/plot_run.py")


# ---------------------------------------------------------------------------------------
# grainpile fit
# ---------------------------------------------------------------------------------------

class Fitter:
    def __init__(self, binary, run, min_s):
        self.binary, self.run, self.min_s = binary, run, min_s
        self.tmp = tempfile.mkdtemp(prefix="grainpile-plot-")

    def _call(self, args):
        command = [self.binary, "fit"] + args + ["--method", "mle", "--json",
                                                 "--min-s", repr(self.min_s)]
        p = subprocess.run(command, capture_output=True, text=True)
        shown = " ".join(os.path.basename(c) if i == 0 else c for i, c in enumerate(command))
        if p.returncode != 0:
            message = (p.stderr.strip().splitlines() or ["exit code %d" % p.returncode])[-1]
            return {"fitted": False, "error": message, "command": shown}
        doc = json.loads(p.stdout)
        result = [r for r in doc["results"] if r["method"] == "mle"][0]
        if not result.get("fitted"):
            return {"fitted": False, "error": result.get("error", "not fitted"), "command": shown}
        return {"fitted": True, "tau": result["tau"], "tau_stderr": result["tau_stderr"],
                "s_min_m": result["s_min_m"], "n_tail": result["details"]["tail_count"],
                "n_used": doc["samples"]["used"], "selection": doc.get("selection"),
                "command": shown}

    def grid(self, tilt, time):
        """Fit of the grid sample (tilt, time) straight from the run directory."""
        fit = self._call([self.run.dir, "--tilt", repr(tilt), "--time", repr(time)])
        sel = fit.get("selection") or {}
        if fit["fitted"] and not same(sel.get("time_s", time), time):
            fit["warning"] = f"fit selected time_s = {sel.get('time_s')}, not {time}"
        return fit

    def samples(self, tilt, time, tag, s):
        """Fit of an event sample (onset/end, not in displacements.csv) through a CSV file."""
        path = os.path.join(self.tmp, f"{tag}_{tilt:g}.csv")
        with open(path, "w") as f:
            f.write("tilt_deg,time_s,s\n")
            for v in s:
                f.write(f"{tilt!r},{time!r},{v!r}\n")
        fit = self._call([path, "--bin-width", repr(self.run.bin_width)])
        fit["command"] = fit["command"].replace(path, f"<{tag} sample of displacement_events.csv>")
        return fit


# ---------------------------------------------------------------------------------------
# Drawing helpers
# ---------------------------------------------------------------------------------------

def wrap(text, width):
    return "\n".join(textwrap.fill(p, width) for p in text.split("\n"))


def new_figure(width, axes_height, title, caption, footer):
    """A figure with a title on top, the caption and the footer below; returns (fig, box)
    where box = (left, bottom, right, top) in figure fractions for the axes."""
    chars = int(width * 13.5)
    caption = wrap(caption, chars)
    footer = wrap(footer, int(width * 16))
    cap_lines = caption.count("\n") + 1
    foot_lines = footer.count("\n") + 1
    caption_h = 0.19 * cap_lines + 0.14 * foot_lines + 0.35
    title_h = 0.55
    xlabel_h = 0.6
    height = title_h + axes_height + xlabel_h + caption_h
    fig = plt.figure(figsize=(width, height), dpi=110)
    fig.suptitle(title, y=1 - 0.12 / height, va="top", fontsize=13, fontweight="bold")
    fig.text(0.02, (caption_h - 0.12) / height, caption, va="top", ha="left", fontsize=9.2)
    fig.text(0.02, 0.08 / height, footer, va="bottom", ha="left", fontsize=7, color="0.4")
    box = (0.09, (caption_h + xlabel_h) / height, 0.97, 1 - title_h / height)
    return fig, box


def note(ax, text, blank=False):
    """A boxed message in the middle of the panel; blank also removes the ticks (for a panel
    with nothing else in it; not for axes that share x with others)."""
    if blank:
        ax.set_xticks([])
        ax.set_yticks([])
        ax.minorticks_off()
    ax.text(0.5, 0.5, wrap(text, 48), transform=ax.transAxes, ha="center", va="center",
            fontsize=10, color="0.25", bbox=dict(boxstyle="round", fc="#fff6d5", ec="0.6"))


def fmt_tau(fit):
    if not fit.get("fitted"):
        return "not fitted: " + fit.get("error", "?").replace("error: ", "")
    return f"τ = {fit['tau']:.2f} ± {fit['tau_stderr']:.2f} (MLE, n = {fit['n_tail']})"


def time_label(t):
    k = t / TAU0
    ks = f"{k:.0f}" if abs(k - round(k)) < 1e-6 else f"{k:.2f}"
    return f"t = {ks} τ0 ({t:.4g} s)"


def fmt_len(x):
    """A length [m] in readable units."""
    if x == 0:
        return "0 m"
    for unit, scale in (("m", 1.0), ("mm", 1e-3), ("µm", 1e-6), ("nm", 1e-9)):
        if abs(x) >= scale:
            return f"{x / scale:.3g} {unit}"
    return f"{x:.3g} m"


def moved(s, min_s):
    s = np.asarray(s, dtype=float)
    return s[s >= min_s]


def log_edges(samples, w, per_decade=4):
    """Common logarithmic bin edges (in units of w) covering all samples."""
    values = np.concatenate([x for x in samples if x.size]) / w
    lo = math.floor(math.log10(values.min()) * per_decade) / per_decade
    hi = math.ceil(math.log10(values.max()) * per_decade + 1e-9) / per_decade
    if hi <= lo:
        hi = lo + 1.0 / per_decade
    return 10 ** np.arange(lo, hi + 0.5 / per_decade, 1.0 / per_decade)


def draw_loglog(ax, run, curves, min_s):
    """curves: list of dicts with label, s (array, m), fit, colour. D(s) in logarithmic bins,
    as grains per bin width w; the MLE power law of each fit drawn over its tail."""
    w = run.bin_width
    data = [moved(c["s"], min_s) for c in curves]
    if not any(d.size for d in data):
        labels = "; ".join(c["label"] for c in curves)
        note(ax, f"D(s) is empty: no surface grain moved ≥ {fmt_len(min_s)} in these samples "
                 f"({labels})", blank=True)
        return
    edges = log_edges([d for d in data if d.size], w)
    centres = np.sqrt(edges[1:] * edges[:-1])
    widths = np.diff(edges)
    for i, (c, d) in enumerate(zip(curves, data)):
        c.setdefault("marker", MARKERS[i % len(MARKERS)])
        label = c["label"]
        if not d.size:
            ax.plot([], [], color=c["colour"], label=label + ": D(s) empty (no grain moved)")
            continue
        counts, _ = np.histogram(d / w, bins=edges)
        density = counts / widths
        keep = counts > 0
        fit = c["fit"]
        ax.plot(centres[keep], density[keep], c.get("marker", "o"), color=c["colour"], ms=7,
                mfc=c.get("mfc", c["colour"]), mew=1.4, alpha=0.9, label=f"{label}{c.get('sep', ': ')}{fmt_tau(fit)}")
        if fit.get("fitted"):
            smin = fit["s_min_m"]
            tail = d[d >= smin]
            xs = np.geomspace(smin / w, max(tail.max() / w, smin / w * 1.01), 60)
            # expected grains per bin width: n_tail * p(s) * w, p(s) = (tau-1)/s_min (s/s_min)^-tau
            ys = fit["n_tail"] * (fit["tau"] - 1) / smin * (xs * w / smin) ** (-fit["tau"]) * w
            ax.plot(xs, ys, "-", color=c["colour"], lw=1.6, alpha=0.9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"s / w   (w = {run.bin_radii:g} r = {run.bin_width * 1e3:g} mm)")
    ax.set_ylabel("D(s)  [grains per bin width w]")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8, loc="best", framealpha=0.85)


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------

def default_fig1_tilt(run):
    tilts = [t for t in sorted(run.grid) if run.grid[t]]
    if not tilts:
        return None
    if run.theta_aval is not None:
        below = [t for t in tilts if t < run.theta_aval - TILT_TOL]
        if below:
            return below[-1]
    return tilts[-1]


def choose_times(times, requested):
    if not times:
        return []
    if requested:
        chosen = [min(times, key=lambda t: abs(t - k * TAU0)) for k in requested]
    else:
        chosen, k = [], 1
        while k * TAU0 <= times[-1] * (1 + 1e-9):
            chosen.append(min(times, key=lambda t: abs(t - k * TAU0)))
            k *= 2
        chosen.append(times[-1])
    return sorted(set(chosen))


def fig1ab(run, fitter, args, out, record):
    tilt = args.tilt if args.tilt is not None else default_fig1_tilt(run)
    rule = "requested" if args.tilt is not None else (
        "largest tilt below Θ_aval" if run.theta_aval is not None and tilt is not None
        and tilt < run.theta_aval - TILT_TOL else "last tilt")
    times = run.grid_times(tilt) if tilt is not None else []
    chosen = choose_times(times, args.times)
    w, min_s = run.bin_width, args.min_s
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(1, len(chosen))))
    samples = [run.grid_sample(tilt, t) for t in chosen]
    moved_s = [moved(s, min_s) for s in samples]
    n_total = [s.size for s in samples]
    tilt_text = f"Θ = {tilt:g}°" if tilt is not None else "no tilt"

    # (a) linear axes, bins of w.
    cap_extra = ""
    all_moved = [m for m in moved_s if m.size]
    smax = max((m.max() for m in all_moved), default=0.0)
    caption_a = (
        f"Fig. 1(a) of the paper: D(s), the number of surface grains whose displacement s since "
        f"the tilt began falls in each bin of width w = {run.bin_radii:g} r, vs s in units of w, at "
        f"{tilt_text} ({rule}; model {run.model}), at the sample times shown (τ0 = 0.0125 s). "
        f"Grains with s < {fmt_len(min_s)} count as not moved and are left out (the threshold of "
        f"grainpile fit). Steps: the histogram; markers at the bin centres.")
    if all_moved and smax < w:
        cap_extra = (f" In this run every moved grain has s < w (largest s = {smax / w:.2g} w), so "
                     f"D(s) is a single bin at every time: see Fig. 1(b) for its shape on "
                     f"logarithmic bins.")
    fig, box = new_figure(8.5, 4.3, f"D(s) vs s at {tilt_text}, several times", caption_a
                          + cap_extra, run.footer())
    ax = fig.add_axes([box[0], box[1], box[2] - box[0], box[3] - box[1]])
    entries = []
    if not chosen:
        note(ax, "no displacement samples in this run", blank=True)
    elif not all_moved:
        note(ax, f"D(s) is empty at {tilt_text}: no surface grain moved ≥ {fmt_len(min_s)} at the "
                 f"times sampled")
    for t, s, m, n, c in zip(chosen, samples, moved_s, n_total, colours):
        entry = {"time_s": t, "grains": int(n), "moved": int(m.size)}
        if not m.size:
            ax.plot([], [], color=c, label=f"{time_label(t)}: no grain moved")
        else:
            nb = int(math.floor(m.max() / w)) + 1
            counts, edges = np.histogram(m / w, bins=np.arange(nb + 1))
            ax.stairs(counts, edges, color=c, lw=1.3, alpha=0.8)
            ax.plot(edges[:-1] + 0.5, counts, MARKERS[len(entries) % len(MARKERS)], color=c, ms=7,
                    label=f"{time_label(t)}: {m.size} of {n} moved")
            entry["counts"] = counts.tolist()
        entries.append(entry)
    ax.set_xlabel(f"s / w   (w = {run.bin_radii:g} r = {w * 1e3:g} mm)")
    ax.set_ylabel("D(s)  [grains per bin]")
    ax.set_xlim(0, max(3.0, math.floor(smax / w) + 1.5))
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    if chosen:
        ax.legend(fontsize=8)
    path = os.path.join(out, "fig1a.png")
    fig.savefig(path)
    plt.close(fig)
    record.append({"figure": "fig1a", "file": path, "status": "ok" if all_moved else "empty",
                   "tilt_deg": tilt, "tilt_rule": rule, "samples": entries})

    # (b) log-log with the MLE fits.
    curves, fits = [], []
    for t, s, c in zip(chosen, samples, colours):
        fit = fitter.grid(tilt, t) if moved(s, min_s).size else {
            "fitted": False, "error": "no grain moved"}
        fits.append({"tilt_deg": tilt, "time_s": t, "sample": "grid", **fit})
        curves.append({"label": time_label(t), "s": s, "fit": fit, "colour": c})
    caption_b = (
        f"Fig. 1(b) of the paper: the D(s) of (a) on log-log axes, here in logarithmic bins (4 per "
        f"decade) as grains per bin width w, so that the sub-bin range shows ({tilt_text}, model "
        f"{run.model}; markers: data, one kind per sample). Lines: the power law D ∝ s^-τ fitted by maximum "
        f"likelihood (grainpile fit --method mle, s_min by KS distance, tau ± standard error), "
        f"drawn from its s_min over the n grains it used (the tail s ≥ s_min), normalised to n. The paper "
        f"finds τ = 2.1 ± 0.2 for 6° < Θ ≤ Θ_aval (model A).")
    fig, box = new_figure(8.5, 4.8, f"D(s) on log-log axes at {tilt_text}, with fitted τ",
                          caption_b, run.footer())
    ax = fig.add_axes([box[0], box[1], box[2] - box[0], box[3] - box[1]])
    if curves:
        draw_loglog(ax, run, curves, min_s)
    else:
        note(ax, "no displacement samples in this run", blank=True)
    path = os.path.join(out, "fig1b.png")
    fig.savefig(path)
    plt.close(fig)
    record.append({"figure": "fig1b", "file": path,
                   "status": "ok" if any(f.get("fitted") for f in fits) else "empty",
                   "tilt_deg": tilt, "fits": fits})


def onset_samples(run, min_s):
    """(before, after) samples at Theta_aval: dicts with time, tag, s; or a reason string."""
    if run.theta_aval is None:
        return "no avalanche in this run: Θ_aval and t_aval are undefined"
    tilt, t_aval = run.theta_aval, run.t_aval
    times = run.grid_times(tilt)
    before = [t for t in times if t < t_aval]
    after_grid = [t for t in times if t > t_aval]
    out = []
    if before:
        out.append({"time_s": before[-1], "sample": "grid", "s": run.grid_sample(tilt, before[-1]),
                    "label": f"before onset: {time_label(before[-1])}, grid"})
    end = run.event_sample(tilt, "end")
    if end is not None and end[0] >= t_aval:
        out.append({"time_s": end[0], "sample": "end", "s": end[1],
                    "label": f"after onset: {time_label(end[0])}, end of tilt"})
    elif after_grid:
        out.append({"time_s": after_grid[-1], "sample": "grid",
                    "s": run.grid_sample(tilt, after_grid[-1]),
                    "label": f"after onset: {time_label(after_grid[-1])}, grid"})
    return out


def fit_sample(fitter, tilt, smp, min_s):
    if not moved(smp["s"], min_s).size:
        return {"fitted": False, "error": "no grain moved"}
    if smp["sample"] == "grid":
        return fitter.grid(tilt, smp["time_s"])
    return fitter.samples(tilt, smp["time_s"], smp["sample"], smp["s"])


def draw_onset_panel(ax, run, fitter, min_s):
    """D(s) at Theta_aval before and after onset; returns (fits, reason or None)."""
    smps = onset_samples(run, min_s)
    if isinstance(smps, str):
        note(ax, smps, blank=True)
        return [], smps
    if not smps:
        reason = f"no displacement samples at Θ_aval = {run.theta_aval:g}°"
        note(ax, reason, blank=True)
        return [], reason
    curves, fits = [], []
    styles = [("tab:blue", "tab:blue"), ("tab:red", "white")]
    for smp, (colour, mfc) in zip(smps, styles):
        fit = fit_sample(fitter, run.theta_aval, smp, min_s)
        fits.append({"tilt_deg": run.theta_aval, "time_s": smp["time_s"], "sample": smp["sample"],
                     **fit})
        curves.append({"label": smp["label"], "s": smp["s"], "fit": fit, "colour": colour,
                       "mfc": mfc, "sep": "\n"})
    draw_loglog(ax, run, curves, min_s)
    return fits, None


def fig1c(run, fitter, args, out, record):
    ta = (f"Θ_aval = {run.theta_aval:g}°, t_aval = {run.t_aval:.4g} s" if run.theta_aval is not None
          else "no avalanche")
    caption = (
        f"Fig. 1(c) of the paper: D(s) at the avalanche tilt ({ta}; model {run.model}) before the "
        f"layer-sliding onset (filled: the last grid sample before t_aval) and after it (open: the "
        f"'end' sample of the tilt from displacement_events.csv, else the last grid sample after "
        f"t_aval), log bins as in Fig. 1(b), with the MLE power law and τ of each from grainpile "
        f"fit. The paper finds τ ≈ 2 before and τ = 1.45 ± 0.11 after the onset (model A).")
    fig, box = new_figure(8.5, 4.8, "D(s) at Θ_aval before and after the onset", caption,
                          run.footer())
    ax = fig.add_axes([box[0], box[1], box[2] - box[0], box[3] - box[1]])
    fits, reason = draw_onset_panel(ax, run, fitter, args.min_s)
    path = os.path.join(out, "fig1c.png")
    fig.savefig(path)
    plt.close(fig)
    rec = {"figure": "fig1c", "file": path,
           "status": "ok" if any(f.get("fitted") for f in fits) else "empty",
           "tilt_deg": run.theta_aval, "t_aval_s": run.t_aval, "fits": fits}
    if reason:
        rec["note"] = reason
    record.append(rec)


def default_w_tilts(run):
    tilts = [t for t in run.all_tilts() if find_key(run.roughness, t) is not None]
    if not tilts:
        return []
    chosen = {min(tilts, key=lambda t: abs(t - 8)), min(tilts, key=lambda t: abs(t - 14))}
    chosen.add(run.theta_aval if run.theta_aval is not None else tilts[-1])
    return sorted(chosen)


def draw_roughness(fig, run, tilts, box, letters=("a", "b"), legend_y=None):
    """Rows of panels, one row per tilt: W(t) of Eq. 6-7 and the top-layer width, with the
    detector's filtered signal, its minima (ticks) and the lowest of them (small dot), t_W on W
    (open circle, left), the rule's minimum of the top-layer width (open diamond, right) and
    t_aval (vertical line). One legend for the whole block, centred above it at legend_y (figure fraction).
    Returns the per-tilt record."""
    left, bottom, right, top = box
    n = max(1, len(tilts))
    gs = fig.add_gridspec(n, 2, left=left, right=right, bottom=bottom, top=top, hspace=0.32,
                          wspace=0.22)
    record = []
    axes0 = None
    ends = [table[find_key(table, t)][0] for table in (run.roughness, run.filtered) for t in tilts
            if find_key(table, t) is not None]
    tmax = max([np.nanmax(e) for e in ends if e.size] or [0.25])
    colours = plt.cm.plasma(np.linspace(0.05, 0.72, n))
    handles = {}
    det_name = "filtered top-layer width" if run.detector == "top_layer" else "filtered Eq. 6"
    for i, tilt in enumerate(tilts):
        ax_w = fig.add_subplot(gs[i, 0], sharex=axes0)
        axes0 = axes0 or ax_w
        ax_t = fig.add_subplot(gs[i, 1], sharex=axes0)
        key = find_key(run.roughness, tilt)
        tkey = find_key(run.tilts, tilt)
        info = run.tilts[tkey] if tkey is not None else {}
        rec = {"tilt_deg": tilt, "t_W_s": None, "t_W_surface_s": None, "t_W_filtered_s": None,
               "W_min_m": None, "t_aval_s": None}
        colour = colours[i]
        tag = " = Θ_aval" if run.theta_aval is not None and same(tilt, run.theta_aval) else ""
        facts = []
        if key is None:
            note(ax_w, f"no roughness rows at Θ = {tilt:g}°")
            note(ax_t, f"no roughness rows at Θ = {tilt:g}°")
        else:
            t, W, top_w = run.roughness[key]
            good = np.isfinite(W)
            if good.any():
                ax_w.plot(t[good], W[good] * 1e3, "-", color=colour, lw=1.4)
            else:
                note(ax_w, "W(t) not available (the Eq. 6-7 window never filled)")
            h, = ax_t.plot(t, top_w * 1e6, "-", color=colour, lw=1.4)
            fkey = find_key(run.filtered, tilt)
            det_ax, scale = (ax_t, 1e6) if run.detector == "top_layer" else (ax_w, 1e3)
            if fkey is not None:
                tf, z = run.filtered[fkey]
                ok = np.isfinite(z)
                h, = det_ax.plot(tf[ok], z[ok] * scale, "--", color="0.3", lw=1.0)
                handles.setdefault(f"t_W detector signal ({det_name})", h)
                minima = [m for m in info.get("minima", []) if math.isfinite(m)]
                if minima and ok.any():
                    h, = det_ax.plot(minima, np.interp(minima, tf[ok], z[ok]) * scale, "|",
                                     color="0.2", ms=9, mew=1.3)
                    handles.setdefault("minima of the signal found by the detector", h)
            tf_min, wmin = info.get("t_W_filtered", math.nan), info.get("W_min", math.nan)
            if math.isfinite(tf_min):
                yw = wmin
                if not math.isfinite(yw) and fkey is not None:
                    yw = np.interp(tf_min, run.filtered[fkey][0], run.filtered[fkey][1])
                h, = det_ax.plot([tf_min], [yw * scale], "o", color="0.2", ms=4, zorder=5)
                handles.setdefault("the lowest filtered minimum (not t_W)", h)
                rec["t_W_filtered_s"], rec["W_min_m"] = tf_min, (wmin if math.isfinite(wmin) else None)
            tw = info.get("t_W", math.nan)
            if math.isfinite(tw) and good.any():
                h, = ax_w.plot([tw], [np.interp(tw, t[good], W[good]) * 1e3], "o", mfc="none", mec="black",
                               ms=12, mew=1.8, clip_on=False, zorder=5)
                handles.setdefault("t_W: the prominent minimum of W (docs/physics.md)", h)
                rec["t_W_s"] = tw
                facts.append(f"t_W = {tw:.4g} s")
            else:
                facts.append("no t_W")
            ts = info.get("t_W_surface", math.nan)
            if math.isfinite(ts):
                h, = ax_t.plot([ts], [np.interp(ts, t, top_w) * 1e6], "D", mfc="none", mec="black", ms=10,
                               mew=1.6, clip_on=False, zorder=5)
                handles.setdefault("the prominent minimum of the top-layer width", h)
                rec["t_W_surface_s"] = ts
                facts.append(f"width: {ts:.4g} s")
            ta = info.get("t_aval", math.nan)
            if tag and run.t_aval is not None:
                ta = run.t_aval
            if math.isfinite(ta):
                for ax in (ax_w, ax_t):
                    h = ax.axvline(ta, color="red", lw=1.4)
                handles.setdefault("t_aval: layer-sliding onset", h)
                rec["t_aval_s"] = ta
                facts.append(f"t_aval = {ta:.4g} s")
        for ax, what in ((ax_w, "W [mm]"), (ax_t, "width [µm]")):
            ax.set_ylabel(what, fontsize=8.5)
            ax.ticklabel_format(axis="y", useOffset=False, style="plain")
            ax.tick_params(labelsize=8)
            ax.grid(True, alpha=0.3)
            ax.set_xlim(0, tmax * 1.02)
            if i < n - 1:
                plt.setp(ax.get_xticklabels(), visible=False)
            else:
                ax.set_xlabel("t since the tilt step [s]")
        ax_w.set_title(f"Θ = {tilt:g}°{tag}", loc="right", fontsize=9, fontweight="bold",
                       color=colour)
        ax_t.set_title(f"Θ = {tilt:g}°{tag}: " + ", ".join(facts), loc="right", fontsize=8.5,
                       color=colour, fontweight="bold")
        if i == 0:
            ax_w.set_title(f"({letters[0]}) W(t), Eq. 6-7, top three layers", loc="left",
                           fontsize=9.5)
            ax_t.set_title(f"({letters[1]}) top-layer width", loc="left", fontsize=9.5)
        record.append(rec)
    if handles and legend_y is not None:
        fig.legend(list(handles.values()), list(handles.keys()), loc="center",
                   bbox_to_anchor=(0.5, legend_y), ncol=min(3, len(handles)), fontsize=8,
                   frameon=False)
    return record


def fig2(run, args, out, record):
    tilts = args.w_tilts if args.w_tilts else default_w_tilts(run)
    missing = [t for t in tilts if find_key(run.roughness, t) is None]
    ta = (f"Θ_aval = {run.theta_aval:g}° (t_aval = {run.t_aval:.4g} s)" if run.theta_aval is not None
          else "no avalanche in this run")
    det = ("the filtered top-layer width (dashed, right)" if run.detector == "top_layer"
           else "the filtered one-snapshot Eq. 6 (dashed, left)")
    caption = (
        f"Fig. 2 of the paper: roughness vs time at the tilts shown, one row per tilt (model "
        f"{run.model}; {ta}). Left: W(t) of Eq. 6-7 over the top three layers ({info_top(run)}), "
        f"10 snapshots over the window Δ, undefined until the first window is full. Right: the "
        f"instantaneous width of the top layer. The t_W detector watches {det}: ticks mark every "
        f"minimum it found, the small dot the lowest. t_W (open circle) is the minimum of W that "
        f"stands out of the pile's breathing by the rule of docs/physics.md (Events), the open diamond "
        f"the same rule on the top-layer width; the red line marks t_aval at "
        f"Θ_aval. The paper finds the minimum of W between 0.05 and 0.075 s at Θ_aval = 17° "
        f"with t_W ≤ t_aval.")
    if missing:
        caption += f" No roughness rows at {', '.join(f'{t:g}°' for t in missing)}."
    fig, box = new_figure(10.5, 2.0 * max(1, len(tilts)) + 0.6,
                          "Roughness W(t) at several tilts", caption, run.footer())
    if tilts:
        fig_h = fig.get_figheight()
        rows = draw_roughness(fig, run, tilts, (0.08, box[1], 0.98, box[3] - 0.45 / fig_h),
                              legend_y=box[3] - 0.12 / fig_h)
    else:
        ax = fig.add_axes([box[0], box[1], box[2] - box[0], box[3] - box[1]])
        note(ax, "no roughness rows in this run", blank=True)
        rows = []
    path = os.path.join(out, "fig2.png")
    fig.savefig(path)
    plt.close(fig)
    record.append({"figure": "fig2", "file": path, "status": "ok" if tilts else "empty",
                   "tilts": rows, "detector": run.detector})


def info_top(run):
    n = {v.get("n_top") for v in run.tilts.values() if v.get("n_top")}
    return f"N' = {'/'.join(sorted(n))} grains" if n else "N' grains"


def fig3(run, fitter, args, out, record):
    if run.model != "B" and not args.fig3:
        reason = (f"model {run.model} run: Fig. 3 is the paper's model B figure (use --fig3 to "
                  f"draw it anyway)")
        record.append({"figure": "fig3", "status": "skipped", "note": reason})
        return
    tilts = sorted(set(run.grid) | set(run.roughness))
    # Without an avalanche the last tilt stands in for Theta_aval (said in the caption).
    ref = run.theta_aval if run.theta_aval is not None else (tilts[-1] if tilts else None)
    lower = [t for t in tilts if ref is not None and t < ref - TILT_TOL]
    below = lower[-1] if lower else None
    ta = (f"Θ_aval = {run.theta_aval:g}°, t_aval = {run.t_aval:.4g} s" if run.theta_aval is not None
          else "no avalanche in this run: panel (b) is empty and (c, d) show the last two tilts"
          if ref is not None else "no tilts in this run")
    caption = (
        f"Fig. 3 of the paper (model {run.model}; {ta}). (a) D(s) at the tilt below Θ_aval "
        f"({'Θ = %g°' % below if below is not None else 'none'}; the paper: Θ_aval - 1°) at "
        f"the last grid sample of that tilt (the default sample of grainpile fit); (b) D(s) at Θ_aval before "
        f"(filled) and after (open) the onset, as Fig. 1(c); both in logarithmic bins, per bin "
        f"width w = {run.bin_radii:g} r, with the MLE power law and τ ± standard error from "
        f"grainpile fit. (c, d) W(t) of Eq. 6-7 and the top-layer width at both tilts, t_W "
        f"(open circle) and t_aval (red line) as in Fig. 2. The paper (model B): τ = 3.5 ± 0.2 at "
        f"17°, τ = 1.96 ± 0.05 before and 1.48 ± 0.06 after the onset at Θ_aval = 18°.")
    fig, box = new_figure(11, 4.2 + 0.6 + 2 * 1.9, f"Model {run.model} at and below Θ_aval",
                          caption,
                          run.footer())
    left, bottom, right, top = box
    split = bottom + (top - bottom) * (2 * 1.9) / (4.2 + 0.6 + 2 * 1.9)
    ax_a = fig.add_axes([0.08, split + 0.075, 0.4, top - split - 0.1])
    ax_b = fig.add_axes([0.57, split + 0.075, 0.41, top - split - 0.1])
    fits_a = []
    if below is None:
        note(ax_a, "no tilt below Θ_aval in this run" if run.theta_aval is not None
             else "no avalanche in this run and no tilt below the last", blank=True)
    else:
        times = run.grid_times(below)
        end = run.event_sample(below, "end")
        if times:
            smp = {"time_s": times[-1], "sample": "grid", "s": run.grid_sample(below, times[-1])}
        else:
            smp = {"time_s": end[0], "sample": "end", "s": end[1]}
        fit = fit_sample(fitter, below, smp, args.min_s)
        fits_a.append({"tilt_deg": below, "time_s": smp["time_s"], "sample": smp["sample"], **fit})
        draw_loglog(ax_a, run, [{"label": f"Θ = {below:g}°, {time_label(smp['time_s'])}",
                                 "s": smp["s"], "fit": fit, "colour": "tab:green", "sep": "\n"}],
                    args.min_s)
    ax_a.set_title(f"(a) D(s) below Θ_aval", fontsize=10)
    fits_b, reason = draw_onset_panel(ax_b, run, fitter, args.min_s)
    ax_b.set_title("(b) D(s) at Θ_aval before / after the onset", fontsize=10)
    w_tilts = [t for t in (below, ref) if t is not None]
    rows = draw_roughness(fig, run, w_tilts, (0.08, bottom, 0.98, split - 0.005),
                          letters=("c", "d")) if w_tilts else []
    path = os.path.join(out, "fig3.png")
    fig.savefig(path)
    plt.close(fig)
    fits = fits_a + fits_b
    record.append({"figure": "fig3", "file": path,
                   "status": "ok" if any(f.get("fitted") for f in fits) else "empty",
                   "tilt_below_deg": below, "tilt_deg": run.theta_aval, "fits": fits,
                   "roughness": rows, **({"note": reason} if reason else {})})


# ---------------------------------------------------------------------------------------

def float_list(text):
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a comma-separated list of numbers")


def describe(rec):
    name = rec["figure"]
    if rec["status"] == "skipped":
        return f"{name}: skipped ({rec['note']})"
    head = f"{os.path.basename(rec['file'])}: {rec['status']}"
    parts = []
    for f in rec.get("fits", []):
        t = f"tilt {f['tilt_deg']:g} deg, t = {f['time_s']:.6g} s ({f['sample']})"
        parts.append(f"{t}: tau = {f['tau']:.4f} +- {f['tau_stderr']:.4f}" if f.get("fitted")
                     else f"{t}: not fitted ({f.get('error')})")
    for r in rec.get("tilts", []):
        parts.append(f"tilt {r['tilt_deg']:g} deg: t_W = {r['t_W_s']}, t_aval = {r['t_aval_s']}")
    if "samples" in rec:
        parts.append(f"tilt {rec['tilt_deg']}, {len(rec['samples'])} times")
    if rec.get("note"):
        parts.append(rec["note"])
    return head + ("\n  " + "\n  ".join(parts) if parts else "")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("rundir")
    p.add_argument("--grainpile", required=True, help="path of the grainpile binary")
    p.add_argument("--out", help="output directory (default RUNDIR/plots)")
    p.add_argument("--tilt", type=float, help="tilt of Fig. 1a/1b [deg]")
    p.add_argument("--w-tilts", type=float_list, help="tilts of Fig. 2 [deg], comma-separated")
    p.add_argument("--times", type=float_list, help="times of Fig. 1a/1b [tau0], comma-separated")
    p.add_argument("--min-s", type=float, default=DEFAULT_MIN_S,
                   help="movement threshold [m] (default %(default)g, as grainpile fit)")
    p.add_argument("--fig3", action="store_true", help="draw Fig. 3 for a model A run too")
    try:
        args = p.parse_args(argv)
    except SystemExit as e:
        return 2 if e.code else 0
    try:
        if not os.path.isdir(args.rundir):
            raise InputError(f"run directory '{args.rundir}' does not exist")
        if not (math.isfinite(args.min_s) and args.min_s >= 0):
            raise InputError(f"--min-s must be >= 0 m (got {args.min_s})")
        run = Run(args.rundir)
        if args.tilt is not None:
            key = find_key(run.grid, args.tilt)
            if key is None:
                raise InputError(f"--tilt {args.tilt:g}: no displacement samples at that tilt "
                                 f"(tilts: {', '.join(f'{t:g}' for t in sorted(run.grid))})")
            args.tilt = key
        if args.w_tilts:
            bad = [t for t in args.w_tilts if find_key(run.roughness, t) is None]
            if bad:
                raise InputError(f"--w-tilts: no roughness rows at {', '.join(f'{t:g}' for t in bad)}"
                                 f" (tilts: {', '.join(f'{t:g}' for t in sorted(run.roughness))})")
            args.w_tilts = sorted({find_key(run.roughness, t) for t in args.w_tilts})
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = args.out or os.path.join(args.rundir, "plots")
    os.makedirs(out, exist_ok=True)
    fitter = Fitter(args.grainpile, run, args.min_s)
    record = []
    fig1ab(run, fitter, args, out, record)
    fig1c(run, fitter, args, out, record)
    fig2(run, args, out, record)
    fig3(run, fitter, args, out, record)
    summary = {"run": os.path.abspath(args.rundir), "out": os.path.abspath(out),
               "model": run.model, "bin_width_m": run.bin_width, "min_s_m": args.min_s,
               "theta_aval_deg": run.theta_aval, "t_aval_s": run.t_aval,
               "run_status": run.status, "notes": run.notes, "figures": record}
    with open(os.path.join(out, "plot_summary.json"), "w") as f:
        json.dump(summary, f, indent=2, default=lambda o: None)
    for rec in record:
        print(describe(rec))
    print(f"summary: {os.path.join(out, 'plot_summary.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
