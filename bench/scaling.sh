#!/usr/bin/env bash
# Wall seconds per simulated second against the number of grains, for both integrators:
# the paper's four-layer pile (paper-A / paper-B preparations) at 1, 10 and 100 times its
# width (1196, 11960, 119600 grains requested, fewer fit at the size spread), settled for
# SETTLE s with the settling drag and tilted to 18 degrees for 5 ms (Verlet dt 2e-6 s);
# from that state one tilt to 19 degrees of TILT s with each integrator (Verlet at dt 1e-7
# s for TILT / 5). The figure is the tilt's wall time over its simulated time (tilts.csv),
# with the whole protocol and its observers (on grids scaled to the short tilt: W of Eq. 6-7
# over a tenth of it, D(s), energies and checks every quarter). One process at a time, one core.
#
#   bench/scaling.sh [BUILD [WIDTHS [SETTLE [TILT]]]]
#     BUILD   build directory with grainpile (default: build)
#     WIDTHS  pile widths in multiples of the paper's (default: "1 10 100")
#     SETTLE  settling time [s] (default: 0.02)
#     TILT    tilt duration [s] (default: 0.01)
#
# Not run by CI. Prints one Markdown row per model, integrator and width.
set -euo pipefail

build=${1:-build}
widths=${2:-1 10 100}
settle=${3:-0.02}
tilt=${4:-0.01}
bin=$(realpath "$build/grainpile")
work=$(mktemp -d "${TMPDIR:-/tmp}/grainpile-scaling.XXXXXX")
trap 'rm -rf "$work"' EXIT

echo "grainpile $("$bin" --version 2>/dev/null | head -1), $(nproc) cores, load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "each pile settled $settle s (drag 100 1/s) and tilted to 18 degrees for 0.005 s with Verlet dt 2e-6 s;"
echo "from that state one tilt to 19 degrees of $tilt s per integrator (Verlet dt 1e-7 s: $tilt / 5 s)"
echo
echo "| model | integrator | grains | steps in the tilt | tilt wall [s] | wall s per simulated s | load |"
echo "|---|---|---|---|---|---|---|"
for model in A B; do
  for k in $widths; do
    layers="[$((300 * k)),$((298 * k)),$((300 * k)),$((298 * k))]"
    prep="$work/$model-$k-prep"
    "$bin" run --preset "paper-$model" --quiet --allow-large --set "pile.layers=$layers" \
      --set protocol.settle_time="$settle" --set protocol.tilt_start=17 --set protocol.tilt_max=18 \
      --set protocol.t_max=0.005 --set protocol.min_time=0 --set output.snapshots=false --set observe.roughness_window=0.001 --set observe.sample_interval=0.001 \
      --set integrator.method=verlet --set integrator.dt=2e-6 --out "$prep" > /dev/null
    for integrator in "verlet 2e-6" "verlet 1e-7" "arkode 1e-6"; do
      read -r method step <<< "$integrator"
      duration=$tilt
      [ "$step" = 1e-7 ] && duration=$(awk -v t="$tilt" 'BEGIN { print t / 5 }')
      window=$(awk -v t="$duration" 'BEGIN { print t / 10 }')
      sample=$(awk -v t="$duration" 'BEGIN { print t / 4 }')
      args=(--preset "paper-$model" --quiet --allow-large --set "pile.initial_state=\"$prep/state_tilt_018.00.csv\""
            --set pile.max_initial_overlap=0.2 --set protocol.settle_time=0 --set model.settling_drag_rate=0
            --set protocol.tilt_start=18 --set protocol.tilt_max=19 --set protocol.t_max="$duration"
            --set protocol.min_time=0 --set protocol.post_onset_time=0 --set protocol.check_interval="$sample"
            --set protocol.arrest_interval="$sample" --set observe.roughness_window="$window" --set observe.sample_interval="$sample"
            --set output.snapshots=false --set integrator.method="$method")
      if [ "$method" = verlet ]; then args+=(--set integrator.dt="$step"); else args+=(--set integrator.rtol="$step"); fi
      out="$work/$model-$k-$method-$step"
      "$bin" run "${args[@]}" --out "$out" > /dev/null
      /usr/bin/python3 - "$out" "$model" "$method $step" "$(cut -d' ' -f1 /proc/loadavg)" <<'PY'
import csv, json, sys
out, model, integrator, load = sys.argv[1:]
rows = [r for r in csv.DictReader(l for l in open(f"{out}/tilts.csv") if not l.startswith("#"))]
t = rows[-1]
grains = json.load(open(f"{out}/summary.json"))["settled_pile"]["grains"]
label = {"verlet 2e-6": "Verlet dt 2e-6 s", "verlet 1e-7": "Verlet dt 1e-7 s", "arkode 1e-6": "ARKODE DP45 rtol 1e-6"}[integrator]
wall, dur = float(t["wall_s"]), float(t["duration_s"])
print(f"| {model} | {label} | {grains} | {t['steps']} | {wall:.2f} | {wall / dur:.0f} | {load} |")
PY
    done
  done
done
