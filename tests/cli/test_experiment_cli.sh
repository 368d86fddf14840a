#!/usr/bin/env bash
# The experiment mode (docs/user-guide.md "Experiments"): the worked two-grain example of
# docs/examples runs as documented, and the contact time in its trajectory.csv is the Hertz
# value 3.2181 (m_eff^2 / (k^2 v))^(1/5) to 1e-4 (measured: 1.1e-5 at dt = 1e-8 s, samples
# every 1e-6 s); a one-grain run thrown at a wall keeps what the eta law says; recording a
# trajectory leaves a Verlet run's other outputs bitwise the same.
# Usage: test_experiment_cli.sh /path/to/grainpile
set -euo pipefail

bin=${1:?usage: test_experiment_cli.sh /path/to/grainpile}
here=$(cd "$(dirname "$0")" && pwd)
examples=$here/../../docs/examples
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cp "$examples/two_grains.toml" "$examples/two_grains.csv" "$work/"
cd "$work"
"$bin" run --quiet two_grains.toml --out two_grains > /dev/null
python3 "$examples/contact_time.py" two_grains/trajectory.csv --check 1e-4 \
  || { echo "FAIL: the two-grain contact time is not the Hertz value" >&2; exit 1; }

# One model A grain at v_ref = 0.1401 m/s normally into the left wall, eta = 0.95: kept
# (1 - eta) + 2 (u_s / v)^2 I(0.95) = 0.050487 at the default u_s = 4e-3 m/s.
cat > one.csv <<'CSV'
# grainpile state box_width_m=0.02 time_s=0
x_m,y_m,vx_m_s,vy_m_s,radius_m,mass_kg
0.00101,0.01,-0.1401,0,0.001,4.4e-4
CSV
grep -v '^restitution' two_grains.toml | sed -e 's/two_grains.csv/one.csv/' -e 's/type = "B"/type = "A"/' \
  -e 's/eta = 0.0/eta = 0.95/' -e 's/trajectory = \[0, 1\]/trajectory = [0]/' > one.toml
"$bin" run --quiet one.toml --set protocol.t_max=0.004 --set protocol.min_time=0.004 --out one > /dev/null
python3 - one/trajectory.csv <<'PY'
import csv, sys
rows = [r for r in csv.reader(l for l in open(sys.argv[1]) if not l.startswith('#'))][1:]
kept = (float(rows[-1][5]) / 0.1401) ** 2
print(f"one grain at a wall: kept {kept:.6f} of its normal kinetic energy (eta law: 0.050487)")
sys.exit(0 if abs(kept - 0.050487) < 2e-5 else 1)
PY
# Recording a trajectory is passive with Verlet: a short quick run with and without it
# writes the same outputs (trajectory.csv and the key itself aside).
short=(--quiet --set protocol.settle_time=0.05 --set protocol.tilt_max=12 --set protocol.t_max=0.05)
"$bin" run "${short[@]}" --out plain > /dev/null
"$bin" run "${short[@]}" --set 'observe.trajectory=[0, 79, 149]' --out traced > /dev/null
rows=$(grep -vc '^#' traced/trajectory.csv)
[ "$rows" -gt 1000 ] || { echo "FAIL: traced/trajectory.csv has $rows lines" >&2; exit 1; }
rm plain/trajectory.csv traced/trajectory.csv
python3 "$here/compare_runs.py" --except-config observe.trajectory plain traced \
  || { echo "FAIL: recording a trajectory changed the run" >&2; exit 1; }
echo "all experiment checks passed"
