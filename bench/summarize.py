#!/usr/bin/env python3
"""Markdown tables from grainpile_bench JSON output (--benchmark_out=FILE.json with
--benchmark_repetitions=N): CPU times from the "min" aggregates, rates from the "max"
aggregates (both the fastest repetition), ARKODE overhead recomputed from the minima.

    bench/summarize.py after.json [before.json]
"""
import json
import sys

MODELS = {"0": "A", "1": "B"}
PILES = {"0": "1196", "1": "11996"}
TABLES = {"0": "BS23", "1": "DP45", "2": "Verner56"}
SETUPS = {"0": "Verlet dt 1e-7 s", "1": "Verlet dt 2e-6 s", "2": "ARKODE DP45 rtol 1e-6",
          "3": "Verlet dt 1e-7 s, 2 threads, pile.order x"}


def load(path):
    runs = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type") != "aggregate" or b["aggregate_name"] not in ("min", "max"):
            continue
        runs.setdefault(b["run_name"], {})[b["aggregate_name"]] = b
    return runs


def args(name):
    parts = dict(p.split(":") for p in name.split("/")[1:] if ":" in p)
    return parts


def cpu_us(b):
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b["time_unit"]]
    return b["cpu_time"] * scale


def main():
    after = load(sys.argv[1])
    before = load(sys.argv[2]) if len(sys.argv) > 2 else {}

    def pair(name, fn, fmt):
        a = fmt.format(fn(after[name])) if name in after else "-"
        b = fmt.format(fn(before[name])) if name in before else "-"
        return b, a

    print("| benchmark | model | grains | before | after | unit |")
    print("|---|---|---|---|---|---|")
    # Verlet: the layer numbering on one thread (older files: no order/threads arguments),
    # the x numbering on one and on two threads (us_per_step: wall time with two).
    verlet = (("", "Verlet step"), ("/order:0/threads:1", "Verlet step"),
              ("/order:1/threads:1", "Verlet step, pile.order x"),
              ("/order:1/threads:2", "Verlet step, pile.order x, 2 threads"))
    for kind in ("BM_Force", "BM_VerletStep"):
        for m in "01":
            for p in "01":
                for suffix, label in (("", "force evaluation"),) if kind == "BM_Force" else verlet:
                    name = f"{kind}/model:{m}/pile:{p}{suffix}"
                    if name not in after and name not in before:
                        continue
                    if kind == "BM_Force":
                        b, a = pair(name, lambda r: cpu_us(r["min"]), "{:.1f}")
                    else:
                        b, a = pair(name, lambda r: r["min"]["us_per_step"], "{:.1f}")
                    unit = "us (wall)" if "threads:2" in suffix else "us (CPU)"
                    print(f"| {label} | {MODELS[m]} | {PILES[p]} | {b} | {a} | {unit} |")
                    if "threads:2" in suffix:
                        n = float(PILES[p])
                        b, a = pair(name, lambda r: n / r["min"]["us_per_step"], "{:.1f}")
                    else:
                        b, a = pair(name, lambda r: r["max"]["particle_steps_per_s"] / 1e6, "{:.1f}")
                    print(f"| {label} | {MODELS[m]} | {PILES[p]} | {b} | {a} | M particle-steps/s |")
                    b, a = pair(name, lambda r: r["min"]["ns_per_pair"], "{:.2f}")
                    if "threads:2" not in suffix:
                        print(f"| {label} | {MODELS[m]} | {PILES[p]} | {b} | {a} | ns per listed pair |")
    print()
    print("| ARKODE (rtol 1e-6) | model | grains | ops | us/step | rhs/step | force us | overhead us | overhead / force |")
    print("|---|---|---|---|---|---|---|---|---|")
    for src, runs in (("before", before), ("after", after)):
        for name in sorted(runs):
            if not name.startswith("BM_ArkodeStep"):
                continue
            a = args(name)
            ops = "stock" if a.get("ops", "0" if src == "before" else "1") == "0" else "project"
            r = runs[name]["min"]
            step, force, rhs = r["us_per_step"], r["force_us"], r["rhs_per_step"]
            over = step - rhs * force
            print(f"| {src} {TABLES[a['table']]} | {MODELS[a['model']]} | {PILES[a['pile']]} | {ops} | "
                  f"{step:.1f} | {rhs:.2f} | {force:.1f} | {over:.1f} | {over / force:.2f} |")
    print()
    print("| tilt protocol, 1196 grains | model | before CPU s / sim s | after CPU s / sim s | before wall | after wall |")
    print("|---|---|---|---|---|---|")
    for m in "01":
        for s in "0123":
            name = f"BM_Protocol/model:{m}/setup:{s}/iterations:1"
            b1, a1 = pair(name, lambda r: r["min"]["cpu_s_per_sim_s"], "{:.2f}")
            b2, a2 = pair(name, lambda r: r["min"]["wall_s_per_sim_s"], "{:.2f}")
            print(f"| {SETUPS[s]} | {MODELS[m]} | {b1} | {a1} | {b2} | {a2} |")


if __name__ == "__main__":
    main()
