"""A user LQR on the paper's vehicle, against the paper's HOSM+SMDO: designed on fahv's
linearization of the rigid model at the trim, run on the flexible truth through
`fahv.simulate(..., controller=fn)` and stepped through `fahv.Simulator` (the same bits), then
both controllers under a gust, an elevator actuator and sensor noise (`Reference`, `Profile`).

    python examples/08_lqr.py        (needs scipy for the Riccati equation: fahv[matlab])
"""

import matplotlib

matplotlib.use("Agg")

import fahv
import numpy as np
from _common import QUICK, out_dir
from scipy.linalg import solve_continuous_are

sc = fahv.scenarios.case1()  # flexible truth, rigid design model (the paper's setup)
sc.duration = 20.0 if QUICK else 300.0
if QUICK:  # the metric windows inside the short run
    sc.tracking_from, sc.chatter_from = 10.0, 10.0
trim = fahv.trim("parker2007", sc.V0, sc.h0)
x_trim, u_trim = np.asarray(trim.state), np.asarray(trim.inputs)


def lqr_gain():
    """LQR on the rigid states (V, gamma, alpha, Q, h, phi, phi') and the integrals of e_V and
    e_h, with Bryson's weights: 1 / (acceptable deviation)^2."""
    lin = fahv.linearize("parker2007", x_trim, u_trim)
    rigid = list(range(7))
    A = np.zeros((9, 9))
    A[:7, :7] = lin.A[np.ix_(rigid, rigid)]
    A[7, 0] = A[8, 4] = 1.0  # d/dt int e_V = e_V, d/dt int e_h = e_h
    B = np.zeros((9, 2))
    B[:7] = lin.B[rigid]
    dev = np.array([1.0, 0.01, 0.01, 0.01, 10.0, 0.1, 0.1, 10.0, 100.0])
    Q, R = np.diag(dev**-2.0), np.diag(np.array([0.1, np.radians(2.0)]) ** -2.0)
    P = solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


K = lqr_gain()


def lqr(t, x, ref):
    """u = u_trim - K z, z the deviations from the reference (climb angle h_d' / V_d)."""
    z = np.empty(9)
    z[:7] = np.asarray(x[:7]) - x_trim[:7]
    z[0], z[4] = x[0] - ref["V_d"], x[4] - ref["h_d"]
    z[1] = x[1] - ref["h_d_dot"] / ref["V_d"]
    z[7], z[8] = ref["int_e_V"], ref["int_e_h"]
    u = u_trim - K @ z
    return float(u[0]), float(u[1])


res = fahv.simulate(sc, controller=lqr)
assert res.success, res.message
sim = fahv.Simulator(sc, controller=lqr)
while sim.step():
    pass
same = np.array_equal(sim.result().states, res.states) and np.array_equal(sim.result().inputs, res.inputs)
print(f"LQR through simulate and through Simulator, the same bits: {same}")
assert same

# Both laws under a seeded gust, a 20 rad/s elevator actuator and sensor noise.
rough = sc.copy(actuator={"omega": 20.0, "rate_limit": 0.5},
                sensor={"noise": {"V": 0.1, "h": 1.0, "alpha": 1e-4, "gamma": 1e-4, "Q": 1e-4}, "seed": 1})
rough.disturbances = {"gust": fahv.Profile.random(5.0, 0.5, sc.duration, seed=2)}
rows = []
for label, scen, ctrl in (("hosm_smdo", sc, None), ("LQR", sc, lqr), ("hosm_smdo, gust+actuator+noise", rough, None),
                          ("LQR, gust+actuator+noise", rough, lqr)):
    r = res if (scen is sc and ctrl is lqr) else fahv.simulate(scen, controller=ctrl)
    m = r.metrics
    rows.append((label, r))
    print(f"{label:32s} {'ok' if r.success else 'FAILED'}: max |e_V| after {sc.tracking_from:g} s "
          f"{m['max_abs_err_V_after']:.3g} ft/s, |e_h| {m['max_abs_err_h_after']:.3g} ft, "
          f"TV(delta_e) {m['tv_delta_e']:.3g}")

out = out_dir("08_lqr")
fig = rows[3][1].plot_exogenous()
fig.savefig(out / "lqr_rough.png", dpi=90)
print(f"figure: {out / 'lqr_rough.png'}")
