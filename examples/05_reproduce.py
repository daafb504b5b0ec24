"""`fahv reproduce` from Python: run the three cases and write the report.

    python examples/05_reproduce.py
"""

import fahv.report
from _common import QUICK, out_dir

out = out_dir("reproduce")
rep, paths = fahv.report.reproduce(out, runs=4 if QUICK else 200, duration=60.0 if QUICK else None)
print("report:", paths["report.html"])
print("case 1 max |h - h_d| after 30 s:", rep.metrics()["case1"]["metrics"]["max_abs_err_h_after"], "ft")
