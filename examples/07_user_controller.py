"""Your own controller in fahv's loop: the paper's HOSM+SMDO as a component, blended with a
proportional correction of your own on the velocity error, run through `fahv.simulate` and stepped
through `fahv.Simulator` (the same bits), with the metrics and the figure of any run.

    python examples/07_user_controller.py
"""

import matplotlib

matplotlib.use("Agg")

import fahv
import matplotlib.pyplot as plt
import numpy as np
from _common import QUICK, out_dir

sc = fahv.scenarios.case1()
sc.duration = 20.0 if QUICK else 300.0
V = fahv.STATE_NAMES.index("V")


def make_controller(kp=0.002):
    """HOSM+SMDO plus a proportional term of your own on e_V in the throttle (phi_c)."""
    hosm = fahv.controllers.HosmSmdo(sc)

    def controller(t, x, ref):
        phi_c, delta_e = hosm.update(t, x, ref)
        e_v = x[V] - ref["V_d"]
        return phi_c - kp * e_v, delta_e

    return controller


res = fahv.simulate(sc, controller=make_controller())
print(res)
assert res.success, res.message
builtin = fahv.simulate(sc)
for name, r in (("built-in hosm_smdo", builtin), ("hosm_smdo + P", res)):
    m = r.metrics
    print(f"{name}: max |e_V| {m['max_abs_err_V']:.4g} ft/s, max |e_h| {m['max_abs_err_h']:.4g} ft, "
          f"{r.wall_time * 1e3:.0f} ms")

# The same controller stepped: a fresh instance (it holds the observer's state).
sim = fahv.Simulator(sc, controller=make_controller())
while sim.step():
    pass
stepped = sim.result()
same = np.array_equal(stepped.states, res.states) and np.array_equal(stepped.inputs, res.inputs)
print(f"Simulator gives the same bits: {same}")
assert same

fig, ax = plt.subplots(2, 1, sharex=True)
for r, style, label in ((res, "-", "hosm_smdo + P"), (builtin, "--", "built-in")):
    ax[0].plot(r.time, r.errors["e_V"], style, label=label)
    ax[1].plot(r.time, r.errors["e_h"], style)
ax[0].set_ylabel("e_V (ft/s)")
ax[1].set_ylabel("e_h (ft)")
ax[1].set_xlabel("t (s)")
ax[0].legend()
out = out_dir("07_user_controller") / "user_controller.png"
fig.savefig(out)
print(f"figure: {out}")
