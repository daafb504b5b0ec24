"""Case 1 of the paper: trim, simulate, read the metrics, save Fig 2(a) and export the run.

    python examples/01_case1.py
"""

import matplotlib

matplotlib.use("Agg")

import fahv
import numpy as np
from _common import QUICK, out_dir

t = fahv.trim("parker2007", V=7710, h=85000)
print(t)

sc = fahv.scenarios.case1()
if QUICK:
    sc.duration = 40.0
res = fahv.simulate(sc)
print(res)
m = res.metrics
print(f"max |V - V_d| after {sc.tracking_from:g} s: {m['max_abs_err_V_after']:.4g} ft/s")
print(f"max |h - h_d| after {sc.tracking_from:g} s: {m['max_abs_err_h_after']:.4g} ft")
assert res.success, res.message

# The recorded arrays: rows are signals, columns time points.
h = res.signal("h")
print(f"altitude climbed {h[-1] - h[0]:.1f} ft in {res.t_end:g} s; max alpha {np.degrees(m['max_abs_alpha']):.3f} deg")

out = out_dir("case1")
res.plot().savefig(out / "fig2a.png", dpi=90)
fahv.export.export(res, out / "case1.csv")
fahv.export.export(res, out / "case1.npz")
print("wrote", sorted(p.name for p in out.iterdir()))
