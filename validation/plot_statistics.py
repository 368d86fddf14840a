#!/usr/bin/env python3
"""Figures of the statistics study from the CSV tables statistics_study.py writes.

    python3 validation/plot_statistics.py RESULTS_DIR [map] [steps] [paper]

map:   statistics_map.png   Theta_aval and tau per preparation, both models, the paper's values
steps: statistics_steps.png Theta_aval, tau after onset and t_W against Verlet dt and ARKODE rtol
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from plot_common import number, read_rows  # noqa: E402

NO_SLIDE_DEG = 41.0  # where a member without an avalanche up to 40 degrees is drawn

PAPER = {"A_eta0.95": {"theta": 17, "below": 2.1, "after": 1.45},
         "B_e0.75": {"theta": 18, "below": 1.96, "after": 1.48}}


def plot_map(results):
    rows = read_rows(results / "map.csv")
    models = sorted({r["model"] for r in rows})
    fig, axes = plt.subplots(2, len(models), figsize=(6.5 * len(models), 8), squeeze=False, sharex="col")
    for col, model in enumerate(models):
        mine = [r for r in rows if r["model"] == model]
        names = [r["preparation"] for r in mine]
        x = list(range(len(mine)))
        ax = axes[0][col]
        for i, r in enumerate(mine):
            mean, sd = number(r["theta_mean"]), number(r["theta_sd"]) or 0.0
            members, none = int(r["members"]), int(r["no_slide"])
            if mean is not None:
                ax.errorbar(i, mean, yerr=sd, fmt="o", color="C0", capsize=3)
            if none:
                ax.plot(i, NO_SLIDE_DEG, "v", color="C3")
                ax.annotate(f"{none}/{members}", (i, NO_SLIDE_DEG), textcoords="offset points",
                            xytext=(0, -14), ha="center", fontsize=7, color="C3")
        ax.axhline(PAPER[model]["theta"], color="k", ls="--", lw=1, label=f"paper {PAPER[model]['theta']} deg")
        ax.axhline(NO_SLIDE_DEG, color="C3", lw=0.5, ls=":")
        ax.set_ylabel("Theta_aval [deg] (red: no avalanche up to 40)")
        ax.set_title(f"model {model}: onset angle (mean ± sd over seeds)")
        ax.set_ylim(10, 43)
        ax.legend(loc="lower left", fontsize=8)
        ax = axes[1][col]
        for key, colour, label, offset in (("tau14", "C2", "14 deg", -0.2), ("tau_below", "C0", "below onset", 0.0),
                                           ("tau_after", "C1", "after onset", 0.2)):
            xs, ys, es = [], [], []
            for i, r in enumerate(mine):
                tau = number(r[key])
                if tau is not None:
                    xs.append(i + offset)
                    ys.append(tau)
                    es.append(number(r[key + "_err"]) or 0.0)
            ax.errorbar(xs, ys, yerr=es, fmt="o", color=colour, capsize=3, label=f"tau {label} (pooled MLE)")
        ax.axhline(PAPER[model]["below"], color="C0", ls="--", lw=1, label="paper, below onset")
        ax.axhline(PAPER[model]["after"], color="C1", ls="--", lw=1, label="paper, after onset")
        ax.set_yscale("log")
        ax.set_ylabel("tau")
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=60, ha="right", fontsize=8)
        ax.legend(fontsize=7)
    fig.suptitle("Preparation map: 158-grain pile (40/39/40/39), Verlet dt 2e-6 s, t_max 0.25 s per 1-degree tilt")
    fig.tight_layout()
    fig.savefig(results / "statistics_map.png", dpi=110)
    plt.close(fig)


def setting_value(name):
    kind, value = name.split("_", 1)
    return kind, float(value.replace("dt", "").replace("rtol", ""))


def plot_steps(results):
    rows = read_rows(results / "steps.csv")
    models = sorted({r["model"] for r in rows})
    quantities = (("theta_mean", "theta_sd", "Theta_aval [deg]"),
                  ("tau_below_fixed", "tau_below_fixed_err", "tau below onset\n(s_min = bin width)"),
                  ("tau_after_fixed", "tau_after_fixed_err", "tau after onset\n(s_min = bin width)"),
                  ("tau_after", "tau_after_err", "tau after onset\n(s_min by KS)"),
                  ("tW_mean", "tW_sd", "t_W [s]"), ("taval_mean", "taval_sd", "t_aval [s]"))
    fig, axes = plt.subplots(len(quantities), 2, figsize=(11, 2.6 * len(quantities)), squeeze=False)
    for col, kind in enumerate(("verlet", "arkode")):
        for row, (key, err, label) in enumerate(quantities):
            ax = axes[row][col]
            for j, model in enumerate(models):
                pts = []
                for r in rows:
                    if r["model"] != model:
                        continue
                    k, v = setting_value(r["setting"])
                    if k != kind:
                        continue
                    y = number(r[key])
                    if y is not None:
                        pts.append((v, y, number(r[err]) or 0.0))
                pts.sort()
                if pts:
                    ax.errorbar([p[0] * (1 + 0.05 * j) for p in pts], [p[1] for p in pts],
                                yerr=[p[2] for p in pts], fmt="o-", capsize=3, label=model)
            ax.set_xscale("log")
            ax.set_ylabel(label)
            ax.set_xlabel("Verlet dt [s]" if kind == "verlet" else "ARKODE DP45 rtol")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8)
    fig.suptitle("Statistics against the step, 158-grain pile, 6 seeds per point\n"
                 "(Theta, t_W, t_aval: mean ± sd over seeds; tau: MLE of the pooled samples ± its standard error)")
    fig.tight_layout()
    fig.savefig(results / "statistics_steps.png", dpi=110)
    plt.close(fig)


def main():
    results = Path(sys.argv[1])
    which = sys.argv[2:] or ["map", "steps"]
    if "map" in which and (results / "map.csv").exists():
        plot_map(results)
    if "steps" in which and (results / "steps.csv").exists():
        plot_steps(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
