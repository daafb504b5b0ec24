"""A gain sweep with fahv.sweep, and the plant and a run handed to python-control.

    python examples/06_sweep_and_control.py      (needs fahv[pandas] and fahv[control])
"""

import matplotlib

matplotlib.use("Agg")

import control
import fahv
import matplotlib.pyplot as plt
import numpy as np
from _common import QUICK, out_dir

# 1. Sweep the altitude surface gain and the step size (cartesian product: 3 x 2 runs).
sc = fahv.scenarios.case1()
gains, dts = [0.5, 1.0, 2.0], [1e-3, 2e-3]
if QUICK:
    sc.duration = 60.0  # > chatter_from (50 s), so tv_delta_e has a window
df = fahv.sweep(sc, {"controller_options.lambda_h": gains, "dt": dts}, progress=False)
cols = ["controller_options.lambda_h", "dt", "success", "max_abs_err_h", "final_abs_err_h", "tv_delta_e"]
print(df[cols].to_string(index=False))
units = fahv.simulate(sc.copy(duration=1.0)).to_pandas().attrs["units"]
best = df.loc[df["max_abs_err_h"].idxmin()]
print(f"sweep: {len(df)} runs, best lambda_h = {best['controller_options.lambda_h']:g} at dt = {best['dt']:g} s "
      f"(max |h - h_d| = {best['max_abs_err_h']:.3g} {units['h']})")

# 2. The plant as a python-control system: open-loop response at trim, C_L as a parameter.
t = fahv.trim("parker2007")
plant = fahv.Plant("parker2007")
sys = plant.to_nlsys()
T = np.linspace(0.0, 2.0 if QUICK else 10.0, 201)
U = np.tile(t.inputs[:, None], (1, T.size))
nominal = control.input_output_response(sys, T, U, t.state)
lifted = control.input_output_response(sys, T, U, t.state, params={"C_L": 1.05})
g = fahv.STATE_NAMES.index("gamma")
print(f"open loop at trim: gamma after {T[-1]:g} s = {np.degrees(nominal.outputs[g, -1]):.4f} deg nominal, "
      f"{np.degrees(lifted.outputs[g, -1]):.4f} deg with C_L x 1.05")
x = t.state.copy()
x[fahv.STATE_NAMES.index("alpha")] = 3.0
try:
    plant.derivatives(x, t.inputs)
except fahv.DomainError as e:
    print(f"outside the envelope: {e}")

# 3. A closed-loop fahv run as python-control time-response data, and a figure on our own axes.
res = fahv.simulate(sc.copy(controller_options=fahv.ControllerOptions(lambda_h=float(best["controller_options.lambda_h"]))))
data = res.to_control()
print(f"to_control: {data.outputs.shape[0]} outputs x {data.time.size} samples, inputs {data.input_labels}")
fig, axes = plt.subplots(2, 2, figsize=(10, 6), constrained_layout=True)
res.plot(ax=axes)
fig.suptitle(f"Best swept gain: lambda_h = {best['controller_options.lambda_h']:g}")
fig.savefig(out_dir("sweep") / "best.png", dpi=80)
