#!/usr/bin/env python3
"""The paper's table, cell by cell, from finished ensembles (docs/validation.md, "The paper's
table"). It reads member runs; it launches runs only when asked with `run`.

    /usr/bin/python3 validation/paper_table.py report [--build build] [--out DIR]
                     [--ensemble CASE:INTEGRATOR=DIR ...] [--work /work/study/onset]
    /usr/bin/python3 validation/paper_table.py run --dev DIR [--build build] [--seeds 2]

CASE is A0.95 (model A, eta 0.95), A0.5 (model A, eta 0.5) or B (model B, e 0.75);
INTEGRATOR a label (arkode, verlet, ...); DIR an ensemble directory (DIR/members/*/seed-N/).
Any number of ensembles per case. Without --ensemble: the onset study's ensembles under
--work (validation/onset_study.py: model A and B at the spread `chosen_spread` names,
map/{A,B}/spread{S}; model A eta 0.5 at eta0.5/), labelled arkode, and the Verlet
ensembles of `onset_study.py run verlet` (verlet/A, verlet/B, verlet/A0.5), labelled
verlet. A case or an integrator
without an ensemble gets rows that say so. `report` writes OUT/paper_table.md and
OUT/paper_table.csv (default validation/results/paper_table/), the figures OUT/fig1a.png,
fig1b.png, fig1c.png, fig3a.png, fig3b.png, and prints the table. `run --dev DIR` makes the
small development ensembles (the quick pile, 1-degree tilts from 12 degrees, models A and B)
that the ctest validation_paper_table reads; heavy runs are the onset study's.

The rules below were fixed before any result was looked at; they are not tuned to the paper.

Samples. D(s) is the distribution of s, the displacement of a surface grain from the start
of the tilt, on the paper's tau0 = 0.0125 s grid: the rows of displacements.csv (those
tagged "grid" when the file has a tag column), one row per surface grain per grid time;
displacement_events.csv adds the samples at the tilt's end (tag "end"). Per member,
summary.json gives Theta_aval (theta_aval_deg) and, for the avalanche tilt, t_aval_s (the
commencement), t_detect_s and t_W_s. All times are from the start of the tilt. A cell pools
the samples of its members (each member at its own tilt and time); its "seed sd" is the
standard deviation of the same fit done per member.

Times of a cell (tau0 = the grid step, 0.0125 s):
- a subcritical tilt (14 degrees, 17 degrees, Theta_aval - 1): the last grid sample of the
  tilt (the motion is arrested, or t_max is reached, less than tau0 later). Only members
  for which the tilt is below their Theta_aval count (a member that slides at or below
  14 degrees has no 14-degree cell).
- "t < t_aval" at Theta_aval: the latest grid sample with time <= t_aval of that member (a
  member with t_aval < tau0 has none and does not count).
- "t > t_aval", "immediately after the commencement", "t about t_aval": the grid sample
  nearest t_aval + tau0 (the first state a full grid step after the commencement; on a tie
  the earlier sample).
- the systematic time choices: the grid sample one step earlier and one step later than
  the cell's (for a subcritical tilt, "later" is the tilt's end sample, tag "end").

tau, three ways, each by `grainpile fit` (never a second implementation):
1. the paper's: `--method paper`, D(s) = a + b / (s - s0)^tau least squares on linear bins
   of the run's observe.bin_width (1.6 r model A, 2 r model B), the command's default
   range (from the bin after the peak to the last non-empty bin), movement threshold 2 um;
2. the MLE: `--method mle --json --bootstrap 100`, s_min by KS (the command's default),
   movement threshold 2 um (its default); the headline tau and its bootstrap 95 % interval;
   beside it the likelihood-ratio comparisons of that fit against the exponential and the
   lognormal ("power law preferred": the command's verdict, per alternative);
3. the systematic range: min-max of the MLE's tau (no bootstrap) over every combination of
   threshold (2 um, 0.1 sigma with sigma = 2 grain.radius), s_min (KS, one bin width) and
   time (the cell's, one grid step earlier, one later): 12 fits.
A fit needs at least 10 samples above its threshold (the command's --min-tail); fewer:
"not measurable, because ...". The MLE's seed sd is over members with at least 10 samples.

Other cells: Theta_aval, t_W (t_W_s of the avalanche tilt), t_aval (t_aval_s): mean and
sample standard deviation over members; "t_aval >= t_W": members where it holds, of the
members with both. The fraction of surface grains that move at 14 degrees: rows with
s >= 0.1 sigma over all rows at the 14-degree cell's time, pooled, with the per-member sd.

Verdicts (fixed here):
- tau: "consistent" when the paper's interval (value +- its error) overlaps ours, ours
  being the union of the bootstrap 95 % interval and the systematic range; otherwise
  "differs". Where both likelihood-ratio tests do not prefer the power law, the verdict
  adds "not a power law by the LR tests".
- Theta_aval: the paper's value within mean +- 2 sd of the seeds, sd floored at 0.5 degree
  (half the tilt step; the paper's angle is one realisation, so it is compared with the
  seed distribution, not with the standard error of the mean).
- t_W: the paper's window 0.05-0.075 s overlaps mean +- 2 sd.
- t_aval >= t_W: "consistent" when it holds in every member, else "differs" with the count.
- a quantity the paper does not state: "no paper value".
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
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import onset_study  # noqa: E402  (members(), chosen_spread(): the study's own readers)

RESULTS = HERE / "results" / "paper_table"
SCRIPT = "validation/paper_table.py"
TAU0 = 0.0125
MIN_S_DEFAULT = 2e-6
MIN_TAIL = 10
BOOTSTRAP = 100
CASES = {
    "A0.95": "model A, eta 0.95",
    "A0.5": "model A, eta 0.5",
    "B": "model B, e 0.75",
}
DEFAULT_INTEGRATORS = ["arkode", "verlet"]
MISSING = {}  # (case, integrator): why its ensemble is absent

# Every cell: (id, case, what, paper value, kind, where). kind: tau | angle | tW | taval | order | moving.
# where: (tilt rule, time rule) for tau cells.
CELLS = [
    ("A0.95-tau-14", "A0.95", "tau at 14 deg (Fig. 1b)", (2.1, 0.2, "2.1 +- 0.2 (Eq. 4; Fig. 1b at 14 deg)"),
     "tau", ("14", "end")),
    ("A0.95-tau-below", "A0.95", "tau at Theta_aval - 1 (Eq. 4)", (2.1, 0.2, "2.1 +- 0.2 (Eq. 4, Theta <= Theta_aval)"),
     "tau", ("aval-1", "end")),
    ("A0.95-tau-before", "A0.95", "tau at Theta_aval, t < t_aval (Eq. 4)", (2.1, 0.2, "2.1 +- 0.2 (Eq. 4, short times)"),
     "tau", ("aval", "before")),
    ("A0.95-tau-after", "A0.95", "tau at Theta_aval, t > t_aval (Eq. 5)", (1.45, 0.11, "1.45 +- 0.11 (Eq. 5)"),
     "tau", ("aval", "after")),
    ("A0.95-theta", "A0.95", "Theta_aval [deg]", (17.0, None, "17"), "angle", None),
    ("A0.95-tW", "A0.95", "t_W [s] (W minimum at Theta_aval)", ((0.05, 0.075), None, "0.05-0.075 (Fig. 2)"), "tW", None),
    ("A0.95-taval", "A0.95", "t_aval [s] (commencement)", (None, None, "not stated"), "taval", None),
    ("A0.95-order", "A0.95", "t_aval >= t_W", (True, None, "yes"), "order", None),
    ("A0.95-moving-14", "A0.95", "surface grains moving at 14 deg (s >= 0.1 sigma)", (None, None, "not stated"),
     "moving", ("14", "end")),
    ("A0.5-tau-before", "A0.5", "tau at Theta_aval, t < t_aval", (1.98, 0.06, "1.98 +- 0.06"), "tau", ("aval", "before")),
    ("A0.5-tau-after", "A0.5", "tau immediately after the commencement", (1.48, 0.08, "1.48 +- 0.08"),
     "tau", ("aval", "after")),
    ("A0.5-theta", "A0.5", "Theta_aval [deg]", (None, None, "not stated"), "angle", None),
    ("B-tau-17", "B", "tau at 17 deg (Fig. 3a)", (3.5, 0.2, "3.5 +- 0.2 (17 deg = Theta_aval - 1)"), "tau", ("17", "end")),
    ("B-tau-below", "B", "tau at Theta_aval - 1", (3.5, 0.2, "3.5 +- 0.2 (at 17 deg)"), "tau", ("aval-1", "end")),
    ("B-tau-before", "B", "tau at Theta_aval, t < t_aval", (1.96, 0.05, "1.96 +- 0.05"), "tau", ("aval", "before")),
    ("B-tau-after", "B", "tau at Theta_aval, t about t_aval (Fig. 3b)", (1.48, 0.06, "1.48 +- 0.06"),
     "tau", ("aval", "after")),
    ("B-theta", "B", "Theta_aval [deg]", (18.0, None, "18"), "angle", None),
    ("B-taval", "B", "t_aval [s] (commencement)", (None, None, "not stated"), "taval", None),
]
COLUMNS = ["cell", "case", "integrator", "tilt", "time", "paper", "ours: paper's fit", "ours: value",
           "seeds", "seed sd", "statistical 95 % interval", "systematic range", "power law preferred?",
           "verdict"]


# ---------------------------------------------------------------------------------------
# Reading the members


class Run:
    """One member: its summary and (lazily) its displacement samples by tilt and time."""

    def __init__(self, member):
        self.m = member
        self.summary = member.summary
        self.seed = member.seed
        cfg = self.summary.get("config", {})
        self.radius = cfg.get("grain", {}).get("radius", 1e-3)
        self.sigma = 2.0 * self.radius
        self.bin_width = cfg.get("observe", {}).get("bin_width") or \
            (1.6 if cfg.get("model", {}).get("type", "A") == "A" else 2.0) * self.radius
        self.theta = member.theta
        self.aval = self.summary["tilts"][-1] if self.theta is not None else None
        if self.aval is not None and "t_W_filtered_s" not in self.aval:
            # A run written before t_W had its rule: its t_W_s is the lowest filtered minimum,
            # not t_W. Apply the rule (the run's own since, from the Python module) to its
            # roughness.csv; without the module t_W is left out.
            r = None
            if RULE is not None:
                t, W, _ = member.roughness(self.theta)
                r = onset_study.minimum(RULE, t, W) if t else None
            self.aval = dict(self.aval, t_W_s=r["time"] if r else None)
        self._grid = None
        self._end = None

    def _load(self):
        if self._grid is not None:
            return
        self._grid, self._end = {}, {}
        with open(self.m.dir / "displacements.csv") as f:
            rows = [line for line in f if not line.startswith("#")]
        header = rows[0].strip().split(",")
        it, itime, is_, itag = (header.index("tilt_deg"), header.index("time_s"), header.index("s_m"),
                                header.index("tag") if "tag" in header else None)
        for line in rows[1:]:
            p = line.rstrip("\n").split(",")
            if itag is not None and p[itag] != "grid":
                continue
            self._grid.setdefault(float(p[it]), {}).setdefault(float(p[itime]), []).append(float(p[is_]))
        ev = onset_study.read_rows(self.m.dir / "displacement_events.csv")
        for r in ev:
            if r["tag"] == "end":
                self._end.setdefault(float(r["tilt_deg"]), (float(r["time_s"]), []))[1].append(float(r["s_m"]))

    def grid_times(self, tilt):
        self._load()
        return sorted(self._grid.get(tilt, {}))

    def grid(self, tilt, time):
        self._load()
        return self._grid.get(tilt, {}).get(time, [])

    def end(self, tilt):
        self._load()
        return self._end.get(tilt, (None, []))

    def tilt_of(self, rule):
        """The tilt of a cell's rule for this member, or None with the reason."""
        if self.theta is None:
            return None, "no avalanche"
        if rule == "aval":
            return self.theta, ""
        tilt = self.theta - 1 if rule == "aval-1" else float(rule)
        if tilt >= self.theta:
            return None, f"slid at {self.theta:g} deg"
        if not self.grid_times(tilt):
            return None, f"no {tilt:g}-degree tilt"
        return tilt, ""

    def samples(self, tilt_rule, time_rule, shift=0):
        """(tilt, time, s list, reason): the samples of a cell's rule, shifted by whole grid steps."""
        tilt, why = self.tilt_of(tilt_rule)
        if tilt is None:
            return None, None, [], why
        times = self.grid_times(tilt)
        if not times:
            return tilt, None, [], "no grid samples"
        if time_rule == "end":
            index = len(times) - 1
            if shift > 0:
                t_end, s = self.end(tilt)
                return (tilt, t_end, s, "") if s else (tilt, None, [], "no end sample")
        else:
            t_aval = self.aval.get("t_aval_s")
            if t_aval is None:
                return tilt, None, [], "no t_aval"
            if time_rule == "before":
                ok = [i for i, t in enumerate(times) if t <= t_aval]
                if not ok:
                    return tilt, None, [], "t_aval before the first grid sample"
                index = ok[-1]
            else:
                target = t_aval + TAU0
                index = min(range(len(times)), key=lambda i: (abs(times[i] - target), times[i]))
        index += shift
        if not 0 <= index < len(times):
            return tilt, None, [], "no grid sample there"
        return tilt, times[index], self.grid(tilt, times[index]), ""


def ensemble_runs(directory):
    return [Run(m) for m in onset_study.members(directory)]


# ---------------------------------------------------------------------------------------
# The project's fit


class Fitter:
    """`grainpile fit` on a list of s values, results cached by sample set and options."""

    def __init__(self, exe):
        self.exe = exe
        self.cache = {}
        self.calls = 0

    def fit(self, s, bin_width, method, min_s=MIN_S_DEFAULT, s_min=None, bootstrap=0):
        used = [v for v in s if v >= min_s]
        if len(used) < MIN_TAIL:
            return {"error": f"{len(used)} samples with s >= {min_s:g} m (fewer than {MIN_TAIL})"}
        key = (tuple(sorted(used)), bin_width, method, min_s, s_min, bootstrap)
        if key in self.cache:
            return self.cache[key]
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
            f.write("s\n" + "".join(f"{v:.12g}\n" for v in used))
            name = f.name
        cmd = [self.exe, "fit", name, "--method", method, "--json", "--bootstrap", str(bootstrap),
               "--bin-width", repr(bin_width), "--min-s", repr(min_s)]
        if s_min is not None:
            cmd += ["--s-min", repr(s_min)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        os.unlink(name)
        self.calls += 1
        if proc.returncode != 0:
            out = {"error": (proc.stderr.strip().splitlines() or ["fit failed"])[-1]}
        else:
            doc = json.loads(proc.stdout)
            r = doc["results"][0]
            if not r.get("fitted"):
                out = {"error": r.get("error", "not fitted")}
            else:
                out = {"tau": r["tau"], "stderr": r["tau_stderr"], "n": len(used), "details": r["details"],
                       "headline": doc.get("headline")}
                if method == "mle":
                    out["prefer"] = {c["alternative"]: c["preferred"] for c in r["details"].get("comparisons", [])}
                    out["tail"] = r["details"]["tail_count"]
                if method == "paper" and not r["details"].get("converged", True):
                    out["note"] = "not converged"
        self.cache[key] = out
        return out


# ---------------------------------------------------------------------------------------
# Cells


def mean_sd(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return None, None, 0
    return statistics.fmean(values), (statistics.stdev(values) if len(values) > 1 else 0.0), len(values)


def g(x, digits=3):
    return "-" if x is None else f"{x:.{digits}g}"


def blank(cell, integrator, reason):
    cid, case, what, paper, kind, where = cell
    row = {c: "" for c in COLUMNS}
    row.update({"cell": what, "case": CASES[case], "integrator": integrator, "paper": paper[2],
                "verdict": f"not measurable, because {reason}", "id": cid})
    if where:
        row["tilt"], row["time"] = describe_where(where)
    return row


def describe_where(where):
    tilt_rule, time_rule = where
    tilt = {"aval": "Theta_aval", "aval-1": "Theta_aval - 1"}.get(tilt_rule, f"{tilt_rule} deg")
    time = {"end": "last grid sample of the tilt", "before": "last grid sample <= t_aval",
            "after": "grid sample nearest t_aval + tau0"}[time_rule]
    return tilt, time


def pooled(runs, where, shift=0):
    """Per member (run, tilt, time, samples) of a cell, and the reasons of those left out."""
    got, left = [], {}
    for r in runs:
        tilt, time, s, why = r.samples(*where, shift=shift)
        if s:
            got.append((r, tilt, time, s))
        else:
            left[why] = left.get(why, 0) + 1
    return got, left


def left_text(left):
    return "; ".join(f"{n} member{'s' if n > 1 else ''}: {why}" for why, n in left.items())


def span(values, digits=3):
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    lo, hi = f"{min(values):.{digits}g}", f"{max(values):.{digits}g}"
    return lo if lo == hi else f"{lo}-{hi}"


def tau_cell(cell, integrator, runs, fitter):
    cid, case, what, paper, kind, where = cell
    row = blank(cell, integrator, "")
    got, left = pooled(runs, where)
    if not got:
        row["verdict"] = "not measurable, because " + (left_text(left) or "no members")
        return row
    bw = got[0][0].bin_width
    sigma = got[0][0].sigma
    s_all = [v for _, _, _, s in got for v in s]
    times = [t for _, _, t, _ in got]
    tilts = [t for _, t, _, _ in got]
    row["tilt"] = f"{row['tilt']}: {span(tilts)} deg"
    row["time"] = f"{row['time']}: {span(times)} s"
    paper_fit = fitter.fit(s_all, bw, "paper")
    mle = fitter.fit(s_all, bw, "mle", bootstrap=BOOTSTRAP)
    per_seed = [fitter.fit(s, bw, "mle") for _, _, _, s in got]
    tau_m, sd, n_fit = mean_sd([f.get("tau") for f in per_seed])
    row["seeds"] = f"{len(got)}" + (f" ({left_text(left)})" if left else "")
    row["seed sd"] = f"{g(sd)} (of {n_fit} per-seed fits, mean {g(tau_m)})" if n_fit else "-"
    row["ours: paper's fit"] = (f"{paper_fit['tau']:.3g} +- {paper_fit['stderr']:.2g}"
                                 + (f" ({paper_fit['note']})" if paper_fit.get("note") else "")
                                 if "tau" in paper_fit else f"not fitted: {paper_fit['error']}")
    if "tau" not in mle:
        row["verdict"] = f"not measurable, because {mle['error']}"
        return row
    h = mle["headline"]
    row["ours: value"] = f"{mle['tau']:.3g} (tail {mle['tail']} of {mle['n']})"
    row["statistical 95 % interval"] = f"[{h['low']:.3g}, {h['high']:.3g}]"
    prefer = mle.get("prefer", {})
    row["power law preferred?"] = "; ".join(f"vs {alt}: {p}" for alt, p in prefer.items()) or "-"
    # systematic: thresholds x s_min rules x times
    sys_taus, sys_notes = [], []
    for shift in (0, -1, 1):
        g_shift, _ = pooled(runs, where, shift=shift) if shift else (got, None)
        s_shift = [v for _, _, _, s in g_shift for v in s]
        for min_s in (MIN_S_DEFAULT, 0.1 * sigma):
            for s_min in (None, bw):
                f = fitter.fit(s_shift, bw, "mle", min_s=min_s, s_min=s_min) if s_shift else {"error": "no samples"}
                if "tau" in f:
                    sys_taus.append(f["tau"])
                else:
                    sys_notes.append(f"{'t' + ('%+d' % shift) if shift else 't'}, s>={min_s:g} m, "
                                     f"s_min {'KS' if s_min is None else 'one bin'}: {f['error']}")
    row["systematic range"] = (f"{min(sys_taus):.3g}-{max(sys_taus):.3g} ({len(sys_taus)} of 12 fits)"
                               if sys_taus else "-")
    row["_sys_notes"] = sys_notes
    lo = min([h["low"]] + sys_taus)
    hi = max([h["high"]] + sys_taus)
    pv, pe, _ = paper
    if pv is None:
        verdict = "no paper value"
    elif pv + pe >= lo and pv - pe <= hi:
        verdict = f"consistent: the paper's [{pv - pe:.3g}, {pv + pe:.3g}] overlaps ours [{lo:.3g}, {hi:.3g}]"
    else:
        verdict = f"differs: the paper's [{pv - pe:.3g}, {pv + pe:.3g}] is outside ours [{lo:.3g}, {hi:.3g}]"
    if prefer and all(p != "power law" for p in prefer.values()):
        verdict += "; not a power law by the LR tests"
    row["verdict"] = verdict
    row["_fig"] = {"samples": s_all, "bin_width": bw, "paper_fit": paper_fit, "members": len(got)}
    return row


def scalar_cell(cell, integrator, runs):
    cid, case, what, paper, kind, where = cell
    row = blank(cell, integrator, "")
    pv = paper[0]
    if kind in ("angle", "tW", "taval", "order"):
        slid = [r for r in runs if r.theta is not None]
        row["seeds"] = f"{len(slid)}" + (f" ({len(runs) - len(slid)} without avalanche)" if len(slid) < len(runs) else "")
        if not slid:
            row["verdict"] = "not measurable, because no member slid"
            return row
        if kind == "angle":
            row["tilt"], row["time"] = "the avalanche tilt", "-"
            m, sd, n = mean_sd([r.theta for r in slid])
            row["ours: value"] = f"{m:.3g}"
            row["seed sd"] = g(sd)
            if pv is None:
                row["verdict"] = "no paper value"
            else:
                w = 2 * max(sd, 0.5)
                row["verdict"] = (("consistent" if abs(m - pv) <= w else "differs")
                                  + f": the paper's {pv:g} {'within' if abs(m - pv) <= w else 'outside'} "
                                  f"{m - w:.3g}-{m + w:.3g} (mean +- 2 sd, sd >= 0.5)")
            return row
        row["tilt"] = "Theta_aval"
        tw = [r.aval.get("t_W_s") for r in slid]
        ta = [r.aval.get("t_aval_s") for r in slid]
        if kind in ("tW", "taval"):
            vals = tw if kind == "tW" else ta
            row["time"] = ("t_W_s of the avalanche tilt (analysis/roughness_minimum.hpp)" if kind == "tW"
                           else "t_aval_s of the avalanche tilt (commencement rule in summary.json)")
            m, sd, n = mean_sd(vals)
            if not n:
                row["verdict"] = "not measurable, because no member has it"
                return row
            row["seeds"] = str(n)
            row["ours: value"] = f"{m:.3g}"
            row["seed sd"] = g(sd)
            if kind == "tW":
                lo, hi = pv
                ok = lo <= m + 2 * sd and hi >= m - 2 * sd
                row["verdict"] = (("consistent" if ok else "differs") + f": the paper's {lo:g}-{hi:g} s "
                                  f"{'overlaps' if ok else 'is outside'} {m - 2 * sd:.3g}-{m + 2 * sd:.3g} (mean +- 2 sd)")
            else:
                row["verdict"] = "no paper value"
            return row
        both = [(a, w) for a, w in zip(ta, tw) if a is not None and w is not None]
        held = sum(1 for a, w in both if a >= w)
        row["time"] = "t_aval_s and t_W_s of the avalanche tilt"
        row["seeds"] = str(len(both))
        row["ours: value"] = f"held in {held} of {len(both)}"
        if not both:
            row["verdict"] = "not measurable, because no member has both times"
        else:
            row["verdict"] = "consistent" if held == len(both) else f"differs: fails in {len(both) - held} of {len(both)}"
        return row
    # moving fraction at 14 degrees, s >= 0.1 sigma
    got, left = pooled(runs, where)
    if not got:
        row["verdict"] = "not measurable, because " + (left_text(left) or "no members")
        return row
    row["tilt"] = f"{row['tilt']}"
    row["time"] = f"{row['time']}: {span([t for _, _, t, _ in got])} s"
    fr = [sum(1 for v in s if v >= 0.1 * r.sigma) / len(s) for r, _, _, s in got]
    total = sum(len(s) for _, _, _, s in got)
    moved = sum(sum(1 for v in s if v >= 0.1 * r.sigma) for r, _, _, s in got)
    m, sd, n = mean_sd(fr)
    row["seeds"] = f"{len(got)}" + (f" ({left_text(left)})" if left else "")
    row["ours: value"] = f"{100 * moved / total:.3g} % ({moved} of {total} rows)"
    row["seed sd"] = f"{100 * sd:.2g} %"
    row["verdict"] = "no paper value (the old README counted s >= 2 um: 91-97 %)"
    return row


def table_rows(ensembles, fitter):
    """ensembles: {case: {integrator: directory or None}}."""
    rows, info = [], {}
    for case in CASES:
        integrators = ensembles.get(case, {})
        labels = list(integrators) + [i for i in DEFAULT_INTEGRATORS if i not in integrators]
        for label in labels:
            directory = integrators.get(label)
            runs = ensemble_runs(directory) if directory and Path(directory).is_dir() else []
            if runs:
                info[(case, label)] = (directory, runs)
            for cell in CELLS:
                if cell[1] != case:
                    continue
                if not runs:
                    why = MISSING.get((case, label)) or (
                        f"no {label} ensemble" + (f" ({directory}: no completed members)" if directory else ""))
                    rows.append(blank(cell, label, why))
                elif cell[4] == "tau":
                    rows.append(tau_cell(cell, label, runs, fitter))
                else:
                    rows.append(scalar_cell(cell, label, runs))
    return rows, info


# ---------------------------------------------------------------------------------------
# Provenance, output


def provenance(info):
    lines = []
    for (case, label), (directory, runs) in info.items():
        versions = sorted({f"{r.summary.get('grainpile_version', '?')} ({r.summary.get('git_revision', '?')})" for r in runs})
        integ = sorted({r.summary.get("integrator", "?") for r in runs})
        seeds = ", ".join(str(r.seed) for r in runs)
        lines.append(f"- {CASES[case]}, {label}: `{directory}`, {len(runs)} seeds ({seeds}); grainpile "
                     f"{', '.join(versions)}; integrator {'; '.join(integ)}")
    return lines


def stamp_text(info, case, label):
    directory, runs = info[(case, label)]
    versions = ",".join(sorted({f"{r.summary.get('grainpile_version', '?')} ({r.summary.get('git_revision', '?')})"
                                for r in runs}))
    integ = runs[0].summary.get("integrator", "?").split(" rtol")[0]
    return f"{SCRIPT}; grainpile {versions}; {label}: {integ}; ensemble of {len(runs)} seeds\n({directory})"


def md_cell(text):
    return str(text).replace("|", "/")


README = HERE / "README.md"
BEGIN, END = "<!-- paper_table.py: begin (generated; do not edit) -->", "<!-- paper_table.py: end -->"


def splice_readme(block):
    """Replaces the text between the markers in validation/README.md by block (lines)."""
    text = README.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"error: {README} lacks the markers {BEGIN!r} and {END!r}")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    tmp = README.with_suffix(".md.tmp")
    tmp.write_text(head + BEGIN + "\n" + "\n".join(block) + "\n" + END + tail)
    tmp.replace(README)
    print(f"wrote the table into {README}")


def write_outputs(rows, info, out, figures):
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# The paper's table (generated)", "",
             f"Generated by `/usr/bin/python3 {SCRIPT} report` from the member runs below; the rules "
             "(times, fits, verdicts) are the script's docstring and docs/validation.md, \"The paper's table\". "
             "tau: (1) the paper's least-squares form on its bins, (2) the MLE with s_min by KS and its "
             f"bootstrap 95 % interval ({BOOTSTRAP} resamples), (3) the systematic range, min-max of the MLE over "
             "threshold (2 um, 0.1 sigma) x s_min (KS, one bin) x time (the cell's, one grid step earlier, later). "
             "Pooled over the seeds; seed sd: of the per-seed MLE fits. Angles and times: mean and seed sd.", "",
             "Ensembles:", ""] + (provenance(info) or ["- none found"]) + [""]
    cols = [c for c in COLUMNS]
    lines.append("| " + " | ".join(cols) + " |")
    lines.append("|" + "---|" * len(cols))
    for r in rows:
        lines.append("| " + " | ".join(md_cell(r.get(c, "")) for c in cols) + " |")
    notes = [(r["id"], r["integrator"], n) for r in rows for n in r.get("_sys_notes", [])]
    if notes:
        lines += ["", "Systematic fits that could not be made:", ""]
        lines += [f"- {cid} ({label}): {n}" for cid, label, n in notes]
    if figures:
        lines += ["", "Figures: " + ", ".join(f"[{p.name}]({p.name})" for p in figures)]
    text = "\n".join(lines) + "\n"
    (out / "paper_table.md").write_text(text)
    if out.resolve() == RESULTS.resolve():  # the default output: the table into validation/README.md too
        start = lines.index("Ensembles:")
        end = next(k for k in range(start, len(lines)) if lines[k].startswith("| ")) 
        while end < len(lines) and lines[end].startswith("|"):
            end += 1
        splice_readme(lines[start:end])
    with open(out / "paper_table.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["id"] + cols)
        for r in rows:
            w.writerow([r["id"]] + [r.get(c, "") for c in cols])
    return text


# ---------------------------------------------------------------------------------------
# Figures (Fig. 1a-c, 3a-b)


def histogram(s, bw, members):
    """D(s) on the linear bins from 0: counts per member per bin."""
    if not s:
        return [], []
    nb = int(max(s) / bw) + 1
    counts = [0] * nb
    for v in s:
        counts[min(int(v / bw), nb - 1)] += 1
    return [(k + 0.5) for k in range(nb)], [c / members for c in counts]


def figures(rows, info, out, runs_of):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
    except ImportError:
        print("matplotlib not found: no figures", file=sys.stderr)
        return []
    made = []

    def label(case):
        """The first integrator with members for the case (the figures show one ensemble)."""
        return next((lab for (c, lab) in info if c == case), None)

    def save(fig, name, case, lab, caption):
        fig.text(0.01, 0.005, stamp_text(info, case, lab), fontsize=6, color="0.4")
        fig.suptitle(caption, fontsize=8)
        fig.tight_layout(rect=(0, 0.05, 1, 0.93))
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made.append(path)

    def times_panel(ax, runs, tilt_rule, unit_label):
        # D(s) at several grid times of the tilt: t / tau0 = 1, 2, 4, 8, 16, and the last.
        for k in (1, 2, 4, 8, 16, None):
            s_all, n = [], 0
            for r in runs:
                tilt, _ = r.tilt_of(tilt_rule)
                if tilt is None:
                    continue
                times = r.grid_times(tilt)
                if not times:
                    continue
                t = times[-1] if k is None else min(times, key=lambda x: abs(x - k * TAU0))
                if k is not None and abs(t - k * TAU0) > 0.5 * TAU0:
                    continue
                s_all += [v for v in r.grid(tilt, t) if v >= MIN_S_DEFAULT]
                n += 1
            if n:
                bw = runs[0].bin_width
                x, y = histogram(s_all, bw, n)
                ax.plot(x, y, marker="o", ms=3, drawstyle="steps-mid", label=("last sample" if k is None else f"t = {k} tau0") + f" ({n} seeds)")
        ax.set_xlabel(unit_label)
        ax.set_ylabel("D(s) [grains per bin per seed]")
        ax.set_yscale("log")
        ax.legend(fontsize=6)

    def loglog_panel(ax, row, unit):
        fig_data = row.get("_fig")
        if not fig_data:
            ax.text(0.5, 0.5, row["verdict"], ha="center", fontsize=7, wrap=True, transform=ax.transAxes)
            return
        bw = fig_data["bin_width"]
        x, y = histogram([v for v in fig_data["samples"] if v >= MIN_S_DEFAULT], bw, fig_data["members"])
        pf = fig_data["paper_fit"]
        converged = "tau" in pf and pf["details"].get("converged", False)
        s0 = pf["details"]["s0_m"] / bw if converged else 0.0
        pts = [(xi - s0, yi) for xi, yi in zip(x, y) if yi > 0 and xi - s0 > 0]
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o", ms=3, label=f"{row['integrator']}: D(s)")
        if "tau" in pf:
            d = pf["details"]
            xs = [p[0] for p in pts]
            # the fit is on the density (per metre) of the pooled samples: back to counts per bin per seed
            scale = bw / fig_data["members"]
            # x is s - s0 in bins with the converged fit's s0, else s: the curve at s - s0_fit [m]
            xs = [xi for xi in xs if (xi + s0) * bw - d["s0_m"] > 0]
            ys = [(d["a"] + d["b"] / (((xi + s0) * bw - d["s0_m"]) ** pf["tau"])) * scale for xi in xs]
            ax.loglog(xs, ys, "-", label=f"paper's form: tau = {pf['tau']:.3g}" + ("" if converged else ", NOT CONVERGED"))
        ax.set_xlabel(f"s - s0 [{unit}]" if converged else f"s [{unit}] (the paper's fit did not converge: s0 not used)")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_ylabel("D(s) [grains per bin per seed]")
        ax.legend(fontsize=6)
        ax.set_title(f"{row['cell']}\n{row['tilt']}; {row['time']}", fontsize=6)

    lab_a, lab_b = label("A0.95"), label("B")
    row_of = {(r["id"], r["integrator"]): r for r in rows}
    if lab_a:
        by_id = {cid: r for (cid, lab), r in row_of.items() if lab == lab_a}
        runs = runs_of[("A0.95", lab_a)]
        fig, ax = plt.subplots(figsize=(6, 4))
        times_panel(ax, runs, "14", "s [1.6 r]")
        save(fig, "fig1a.png", "A0.95", lab_a,
             "Fig. 1(a): D(s) vs s (1.6 r bins) at times t (tau0 = 0.0125 s) at 14 deg, model A eta 0.95\n"
             "(s from the start of the tilt, surface grains, s >= 2 um, pooled over seeds)")
        fig, ax = plt.subplots(figsize=(6, 4))
        loglog_panel(ax, by_id["A0.95-tau-14"], "1.6 r")
        save(fig, "fig1b.png", "A0.95", lab_a,
             "Fig. 1(b): D(s) vs s - s0 at 14 deg, model A eta 0.95, with the paper's form D = a + b/(s - s0)^tau\n"
             "(grainpile fit --method paper on the pooled samples at the last grid sample of the tilt)")
        fig, axs = plt.subplots(1, 2, figsize=(9, 4))
        loglog_panel(axs[0], by_id["A0.95-tau-before"], "1.6 r")
        loglog_panel(axs[1], by_id["A0.95-tau-after"], "1.6 r")
        save(fig, "fig1c.png", "A0.95", lab_a,
             "Fig. 1(c): D(s) at Theta_aval (each seed's own) at t < t_aval and at t >= t_aval, model A eta 0.95")
    if lab_b:
        by_id = {cid: r for (cid, lab), r in row_of.items() if lab == lab_b}
        runs = runs_of[("B", lab_b)]
        fig, axs = plt.subplots(1, 2, figsize=(9, 4))
        times_panel(axs[0], runs, "17", "s [2 r]")
        loglog_panel(axs[1], by_id["B-tau-17"], "2 r")
        save(fig, "fig3a.png", "B", lab_b,
             "Fig. 3(a): D(s) vs s (2 r bins) at 17 deg, model B e 0.75: at times t (left), log-log with the paper's form (right)")
        fig, axs = plt.subplots(1, 2, figsize=(9, 4))
        loglog_panel(axs[0], by_id["B-tau-before"], "2 r")
        loglog_panel(axs[1], by_id["B-tau-after"], "2 r")
        save(fig, "fig3b.png", "B", lab_b,
             "Fig. 3(b): D(s) at Theta_aval (each seed's own), model B e 0.75: t < t_aval (left), t about t_aval (right)")
    return made


# ---------------------------------------------------------------------------------------
# Commands


def grainpile_exe(build):
    exe = Path(build) / "grainpile"
    if not exe.is_file():
        raise SystemExit(f"error: {exe} not found: build first (cmake --build {build} --target grainpile_app)")
    return str(exe)


def parse_ensembles(specs, work):
    ensembles = {}
    if specs:
        for spec in specs:
            try:
                head, directory = spec.split("=", 1)
                case, label = head.split(":", 1)
            except ValueError:
                raise SystemExit(f"error: --ensemble {spec!r}: expected CASE:INTEGRATOR=DIR")
            if case not in CASES:
                raise SystemExit(f"error: --ensemble {spec!r}: CASE must be one of {', '.join(CASES)}")
            if label in ensembles.get(case, {}):
                raise SystemExit(f"error: --ensemble {spec!r}: {case}:{label} given twice")
            ensembles.setdefault(case, {})[label] = directory
        return ensembles
    work = Path(work)
    for case, model in (("A0.95", "A"), ("B", "B")):
        try:
            spread = onset_study.chosen_spread(work, model)
            ensembles[case] = {"arkode": str(onset_study.point_dir(work, model, spread))}
        except SystemExit as e:
            print(f"note: {CASES[case]}: {e}", file=sys.stderr)
            ensembles[case] = {"arkode": None}
            MISSING[(case, "arkode")] = f"no arkode ensemble yet ({str(e).removeprefix('error: ')})"
    ensembles["A0.5"] = {"arkode": str(work / "eta0.5")}
    for case, sub in (("A0.95", "A"), ("B", "B"), ("A0.5", "A0.5")):  # onset_study.py run verlet
        if (work / "verlet" / sub / "members").is_dir():
            ensembles[case]["verlet"] = str(work / "verlet" / sub)
    return ensembles


RULE = None  # the Python module's prominent_minimum, for runs older than the t_W rule


def report(args):
    global RULE
    try:
        RULE = onset_study.load_module(args.build)
    except ImportError as e:
        print(f"note: no grainpile Python module in {args.build} ({e}): t_W of runs older than its rule left out",
              file=sys.stderr)
    fitter = Fitter(grainpile_exe(args.build))
    ensembles = parse_ensembles(args.ensemble, args.work)
    rows, info = table_rows(ensembles, fitter)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs_of = {k: v[1] for k, v in info.items()}
    made = [] if args.no_figures else figures(rows, info, out, runs_of)
    text = write_outputs(rows, info, out, made)
    print(text)
    print(f"({fitter.calls} fits; written to {out})")


DEV = {
    "A0.95": {"model.type": "A", "model.eta": "0.95"},
    "B": {"model.type": "B", "model.restitution": "0.75"},
}


def run(args):
    exe = grainpile_exe(args.build)
    for case, settings in DEV.items():
        cmd = [exe, "ensemble", "--preset", "quick", "--seeds", str(args.seeds), "--jobs", "1", "--quiet",
               "--out", str(Path(args.dev) / case)]
        for k, v in {**settings, "pile.size_spread": "0.05", "protocol.tilt_start": "12",
                     "protocol.tilt_step": "1", "output.snapshots": "false"}.items():
            cmd += ["--set", f"{k}={v}"]
        print(" ".join(cmd), flush=True)
        rc = subprocess.call(cmd)
        if rc != 0:
            raise SystemExit(f"error: the ensemble of {case} exited {rc}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="action", required=True)
    rp = sub.add_parser("report", help="read the ensembles, write the table and figures")
    rp.add_argument("--build", default="build")
    rp.add_argument("--work", default="/work/study/onset")
    rp.add_argument("--ensemble", action="append", metavar="CASE:INTEGRATOR=DIR")
    rp.add_argument("--out", default=str(RESULTS))
    rp.add_argument("--no-figures", action="store_true")
    rr = sub.add_parser("run", help="make the small development ensembles (not the study's)")
    rr.add_argument("--build", default="build")
    rr.add_argument("--dev", required=True, metavar="DIR")
    rr.add_argument("--seeds", type=int, default=2)
    args = ap.parse_args()
    report(args) if args.action == "report" else run(args)


if __name__ == "__main__":
    main()
