"""Case 3: the four controllers at dt and dt/2; a sign law's total variation doubles.

    python examples/04_compare.py
"""

import matplotlib

matplotlib.use("Agg")

import fahv
from _common import QUICK, out_dir

sc = fahv.scenarios.case3()
if QUICK:
    sc.duration = 60.0  # > chatter_from (50 s), so the chattering metrics have a window
cmp = fahv.compare(sc)
print(cmp.markdown_table())
for c in cmp.controllers:
    print(f"{c:>10}: total variation of delta_e at dt/2 over dt = {cmp.dt_growth('tv_delta_e', c):.3g}")
cmp.plot().savefig(out_dir("compare") / "fig6.png", dpi=80)
