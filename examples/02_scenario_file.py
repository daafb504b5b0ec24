"""A custom manoeuvre from a scenario file, changed in Python, exported for MATLAB users.

    python examples/02_scenario_file.py
"""

from pathlib import Path

import fahv
from _common import QUICK, out_dir
from fahv.scenario_file import dumps, load_scenario

ROOT = Path(__file__).resolve().parents[1]
sc = load_scenario(ROOT / "scenarios" / "descent-worst-corner.toml")
if QUICK:
    sc.duration = 30.0
print(f"{sc.name}: dV = {sc.dV:g} ft/s, dh = {sc.dh:g} ft, uncertainty {sc.uncertainty}")

res = fahv.simulate(sc)
print(res)

out = out_dir("scenario-file")
(out / "used.toml").write_text(dumps(sc))  # the exact scenario, re-loadable
for ext in ("csv", "npz"):
    fahv.export.export(res, out / f"run.{ext}")
try:
    fahv.export.export(res, out / "run.mat")  # needs scipy: pip install 'fahv[matlab]'
    print("MATLAB: s = load('run.mat'); plot(s.time, s.h)")
except ImportError as e:
    print(e)

cols, meta = fahv.export.read_csv(out / "run.csv")
print(f"CSV round trip: {len(cols)} columns, {cols['time'].size} rows, fahv {meta['fahv_version']}, "
      f"max_abs_err_h = {meta['metrics']['max_abs_err_h']:.4g} ft")
