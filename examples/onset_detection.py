"""Onset detection: one run of the tilt protocol in memory; for the avalanche tilt, the
median displacement s of the surface grains (the D(s) samples) with the onset's commencement
t_aval and its detection t_detect, and the
filtered roughness z with its minima, and W(t) of Eq. 6-7 with t_W (the minimum rule), as the run's rules define them
(docs/physics.md "Events"). --full: the quick preset as it is."""
import argparse
import os

import matplotlib.pyplot as plt
import numpy as np

import grainpile

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--out", default="onset_detection.png")
p.add_argument("--full", action="store_true")
a = p.parse_args()
small = {} if a.full else {"pile.layers": [20, 19, 20, 19], "protocol.settle_time": 0.03, "protocol.tilt_start": 24.0,
                           "protocol.t_max": 0.08, "protocol.post_onset_time": 0.02, "integrator.dt": 5e-7}
cfg = grainpile.Config(**small, **{"observe.sample_interval": 1e-3})
res = grainpile.run_in_memory(cfg)
if not res["avalanche"]:
    raise SystemExit("no avalanche up to %g deg: nothing to mark" % cfg["protocol.tilt_max"])
theta, t_aval, t_detect = res["theta_aval_deg"], res["t_aval_s"], res["t_detect_s"]
tilt = res["tilts"][-1]
sigma = 2 * cfg["grain.radius"]
print("onset at %g deg, t_aval = %.4g s (detected at %.4g s), t_W = %s s, filtered minima %s"
      % (theta, t_aval, t_detect, tilt["t_W_s"], tilt["roughness_minima_s"]))

d = res["displacements"]
at = d["tilt_deg"] == theta
times = np.unique(d["time_s"][at])
median = [np.median(d["s_m"][at & (d["time_s"] == t)]) / sigma for t in times]
e = res["energies"]
ea = e["tilt_deg"] == theta
fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
top.plot(times, median, ".-", label="median s of the %d surface grains" % tilt["surface_grains"])
top.axhline(cfg["observe.onset_distance"], color="grey", ls=":", label="onset distance")
top.axvline(t_aval, color="red", label="commencement t_aval = %.4g s" % t_aval)
top.axvline(t_detect, color="purple", ls="--", label="detection t_detect = %.4g s" % t_detect)
top.set_ylabel("s / sigma")
top.legend(fontsize=8)
bottom.plot(e["time_s"][ea], e["filtered_roughness_m"][ea] / sigma, label="filtered roughness z")
for t in tilt["roughness_minima_s"]:
    bottom.axvline(t, color="orange", ls="--", lw=0.8)
if tilt["t_W_filtered_s"] is not None:
    bottom.axvline(tilt["t_W_filtered_s"], color="orange", label="lowest filtered minimum %.4g s" % tilt["t_W_filtered_s"])
r = res["roughness"]
ra = (r["tilt_deg"] == theta) & np.isfinite(r["W_m"])
w_axis = bottom.twinx()
w_axis.plot(r["time_s"][ra], r["W_m"][ra] / sigma, color="grey", lw=0.8)
w_axis.set_ylabel("W of Eq. 6-7 / sigma (grey)")
if tilt["t_W_s"] is not None:
    bottom.axvline(tilt["t_W_s"], color="green", label="t_W = %.4g s (the minimum rule on W)" % tilt["t_W_s"])
bottom.axvline(t_aval, color="red")
bottom.axvline(t_detect, color="purple", ls="--")
bottom.set_xlabel("time in the %g deg tilt [s]" % theta)
bottom.set_ylabel("z / sigma")
bottom.legend(fontsize=8)
fig.suptitle("%d grains: onset at %g deg" % (res["grains"], theta))
os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
fig.savefig(a.out, dpi=120)
print("wrote", a.out)
