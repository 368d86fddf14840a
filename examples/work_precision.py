"""Work-precision of Verlet and three ARKODE tables on the settled pile (docs/python.md): the
largest position error at time T against a tight reference, versus force evaluations.
Elastic tilt dynamics (model.eta = 0) by default; --eta 0.95 is the quick preset's dashpot."""
import argparse
import os
import matplotlib.pyplot as plt
import numpy as np
import grainpile

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--out", default="work_precision.png")
p.add_argument("--eta", type=float, default=0.0)
p.add_argument("--full", action="store_true", help="the quick preset's pile (40/39 rows) and T = 0.02 s")
a = p.parse_args()
small = {} if a.full else {"pile.layers": [20, 19, 20, 19], "protocol.settle_time": 0.03}
cfg = grainpile.Config(**small, **{"model.eta": a.eta, "protocol.tilt_max": 10.0})  # settle at 10 deg only
settled = grainpile.run_in_memory(cfg)["settled_state"]
system = grainpile.System(cfg)
system.tilt_deg, system.drag_rate, T = 24.0, 0.0, (0.02 if a.full else 0.005)  # a tilt: no drag

def solve(make, **params):
    state = grainpile.State.from_arrays(settled.positions, settled.velocities)
    integrator = make(system, state, **params)
    integrator.advance(T)
    return state.positions.copy(), integrator.stats["rhs_evaluations"]

def arkode(table, tol):  # atol: tol * sigma / 2 for positions, tol * 1 cm/s for velocities
    return solve(grainpile.arkode, table=table, rtol=tol, atol_position=tol * 1e-3, atol_velocity=tol * 1e-2)

ref, _ = arkode("VERNER_8_5_6", 1e-11)
runs = {"Verlet": [solve(grainpile.verlet, dt=dt) for dt in (2e-6, 1e-6, 5e-7, 2.5e-7, 1.25e-7)]}
for table in ("BOGACKI_SHAMPINE_4_2_3", "DORMAND_PRINCE_7_4_5", "VERNER_8_5_6"):
    runs[table] = [arkode(table, tol) for tol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8)]
for name, points in runs.items():
    errors = [max(np.abs(x - ref).max() / system.sigma, 1e-16) for x, _ in points]
    plt.loglog([n for _, n in points], errors, "o-", label=name)
    print(name, [(n, "%.3g" % e) for (_, n), e in zip(points, errors)])
plt.xlabel("force evaluations")
plt.ylabel("max position error at T / sigma")
plt.title("%d grains settled, %g deg, eta = %g, T = %g s" % (system.grain_count, system.tilt_deg, a.eta, T))
plt.legend()
os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
plt.savefig(a.out, dpi=120)
print("wrote", a.out)
