"""Case 2: a Monte-Carlo campaign under the eq (4) uncertainty, its worst run and Fig 5.

    python examples/03_monte_carlo.py
"""

import matplotlib

matplotlib.use("Agg")

import fahv
from _common import QUICK, out_dir

sc = fahv.scenarios.case2()
runs = 200
if QUICK:
    sc.duration, runs = 40.0, 4
camp = fahv.monte_carlo(sc, runs=runs, seed=0, progress=False)
print(camp)
print(f"{camp.n_success}/{camp.runs} runs finished in {camp.wall_time:.1f} s")
w = camp.worst()["max_abs_err_h_after"]
row = camp.summary[w["run"]]
print(f"worst altitude error after {sc.tracking_from:g} s: {w['value']:.3g} ft in run {w['run']} "
      f"(C_L x {row['C_L']:.3f}, C_D x {row['C_D']:.3f}, C_M x {row['C_M']:.3f}, C_T x {row['C_T']:.3f})")

out = out_dir("monte-carlo")
camp.plot().savefig(out / "fig5.png", dpi=80)
print("traces:", {k: v.shape for k, v in camp.traces.items()})
