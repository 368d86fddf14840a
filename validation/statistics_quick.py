#!/usr/bin/env python3
"""Quick check of the statistics study (ctest label `validation`): the two findings of the
preparation map that must keep holding, on the study pile with short tilts.

    python3 validation/statistics_quick.py BUILD_DIR

1. The literal reading (touching lattice on the immobile row, 1e-6 m perturbation) shows
   no surface motion below 20 degrees: no surface grain has moved 0.01 sigma (20 um) at the
   end of any tilt from 6 to 20 degrees (model A, 2 seeds). Its grains do move a few um
   (the lattice's elastic response to each tilt), just above the 2 um threshold of D(s);
   the loosened, polydisperse piles of the map move by millimetres at these angles.
2. A 10 % size spread brings the layer-sliding onset below 20 degrees in model B
   (2 seeds; the map: 15.2 +- 1.0 deg over 4 seeds), and the report of the study computes
   tau for it with `grainpile fit` (a pooled MLE with a finite standard error).
Exits 1 with the reason when either fails.
"""
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import statistics_study as study  # noqa: E402

MIN_S = 2e-6
LITERAL_MAX_S = 2e-5  # 0.01 sigma


def ensemble(exe, out, settings, seeds):
    cmd = [exe, "ensemble", "--preset", "quick", "--seeds", str(seeds), "--out", str(out), "--jobs", "2", "--quiet"]
    for k, v in study.legacy_geometry(settings).items():
        cmd += ["--set", f"{k}={v}"]
    rc = subprocess.call(cmd)
    if rc != 0:
        raise SystemExit(f"FAIL: grainpile ensemble exited {rc}")
    return study.members(out)


def main():
    exe = study.grainpile(sys.argv[1] if len(sys.argv) > 1 else "build")
    failures = []
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        literal = {**study.COMMON, **study.MODELS["A_eta0.95"], **study.MAP_POINTS["literal"],
                   "protocol.tilt_max": "20", "protocol.t_max": "0.05", "protocol.settle_time": "0.05"}
        runs = ensemble(exe, work / "literal", literal, 2)
        moved = [(m.summary["seed"], t, max(m.at_end(t)))
                 for m in runs for t in m.tilts if m.at_end(t) and max(m.at_end(t)) >= LITERAL_MAX_S]
        if len(runs) != 2:
            failures.append(f"literal: {len(runs)} of 2 members completed")
        elif moved:
            failures.append(f"literal: surface grains moved below 20 deg (seed, tilt, largest s): {moved[:5]}")
        else:
            largest = max(max(m.at_end(t)) for m in runs for t in m.tilts if m.at_end(t))
            print(f"PASS literal lattice: no surface grain moved {LITERAL_MAX_S} m at 6-20 deg "
                  f"(largest s {largest:.2e} m)")

        spread = {**study.COMMON, **study.MODELS["B_e0.75"], **study.MAP_POINTS["spread0.10"],
                  "protocol.tilt_start": "10", "protocol.tilt_max": "22"}
        runs = ensemble(exe, work / "spread", spread, 2)
        thetas = [m.theta for m in runs]
        if len(runs) != 2 or any(t is None or t >= 20 for t in thetas):
            failures.append(f"size spread 0.10: Theta_aval {thetas}, expected both below 20 deg")
        else:
            print(f"PASS size spread 0.10, model B: Theta_aval {thetas} deg (< 20)")
        fitter = study.Fitter(exe, MIN_S)
        stats = study.PointStats(work / "spread", fitter, float(study.MODELS["B_e0.75"]["observe.bin_width"]))
        fit = stats.tau_pooled["after"]
        if fit is None or not (fit["tau"] > 1 and 0 < fit["stderr"] < fit["tau"]):
            failures.append(f"size spread 0.10: no usable pooled tau after onset ({fit})")
        else:
            print(f"PASS pooled tau after onset: {fit['tau']:.2f} +- {fit['stderr']:.2f} "
                  f"({fit['tail']} of {fit['n']} samples in the tail)")
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
