"""The contact time of the two-grain example from its trajectory.csv, against the Hertz value.

usage: python3 contact_time.py RUN/trajectory.csv [--check TOLERANCE]
Contact: the centre distance d below sigma = 2 r = 2 mm; its two crossings of sigma are
found by linear interpolation between samples. Elastic Hertz contact of reduced mass m_eff,
stiffness k and relative speed v lasts t_c = 3.2181 (m_eff^2 / (k^2 v))^(1/5).
With --check, exits 1 unless |t_c(measured) / t_c(Hertz) - 1| <= TOLERANCE.
"""
import csv
import sys

SIGMA, M_EFF, K = 2e-3, 2.2e-4, 1e6  # the example's grains: r = 1 mm, m = 0.44 g; k_n

rows = list(csv.reader(line for line in open(sys.argv[1]) if not line.startswith("#")))[1:]
state = {}
for _tilt, t, grain, x, _y, vx, _vy in rows:
    state.setdefault(float(t), {})[int(grain)] = (float(x), float(vx))
times = sorted(state)
gap = [state[t][1][0] - state[t][0][0] - SIGMA for t in times]
crossings = [times[k - 1] + (times[k] - times[k - 1]) * gap[k - 1] / (gap[k - 1] - gap[k])
             for k in range(1, len(times)) if (gap[k - 1] > 0) != (gap[k] > 0)]
v_in = state[times[0]][0][1] - state[times[0]][1][1]
v_out = state[times[-1]][1][1] - state[times[-1]][0][1]
measured = crossings[1] - crossings[0]
hertz = 3.2181 * (M_EFF ** 2 / (K ** 2 * v_in)) ** 0.2
print(f"relative speed {v_in:.6g} m/s in, {v_out:.6g} m/s out; contact time {measured:.7g} s, "
      f"Hertz 3.2181 (m_eff^2/(k^2 v))^(1/5) = {hertz:.7g} s, ratio {measured / hertz:.6f}")
if len(sys.argv) > 3 and sys.argv[2] == "--check":
    sys.exit(0 if abs(measured / hertz - 1) <= float(sys.argv[3]) else 1)
