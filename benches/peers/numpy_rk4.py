"""Peer (b): the closed loop as a NumPy user writes it: a Python loop over fixed RK4 steps,
the state in a NumPy array, the Lie derivatives from the SymPy-generated, CSE'd source
(benches/peers/gen_lie.py) evaluated on Python floats."""

from __future__ import annotations

import math

import numpy as np
from peer_common import Setup, hong_exponents, hong_implicit, lie_module, smdo_implicit


class Hong:
    def __init__(self, gains, p):
        self.gains = list(gains)
        self.beta, self.outer = hong_exponents(len(gains), p)
        self.roots = [0.0, 0.0]

    def control(self, z, dt):
        return hong_implicit(z, self.gains, self.beta, self.outer, dt, self.roots)


class Smdo:
    """Implicit Euler with the set-valued sign, closed when the interval's end sample of S
    arrives (`sample`); `hold` gives the drift and input held over the next interval."""

    def __init__(self, L, lam, s0):
        self.c0 = lam[0] * L ** (1.0 / 3.0)
        self.c1 = lam[1] * math.sqrt(L) * math.sqrt(self.c0)
        self.c2 = lam[2] * L
        self.z = (s0, 0.0, 0.0)
        self.held = None

    def sample(self, s, dt):
        if self.held is not None:
            self.z = smdo_implicit(*self.z, s, *self.held, dt, self.c0, self.c1, self.c2)
            self.held = None

    def hold(self, a, u):
        self.held = (a, u)


def make_plant(p):
    """Truth-plant right-hand side (13 states) plus prefilters and error integrals (23)."""
    rho0, h0, hs = p["rho0"], p["h0"], p["hs"]
    m, g, iyy, S, cbar, zt = p["m"], p["g"], p["Iyy"], p["S"], p["cbar"], p["z_T"]
    cl_eta, cd_eta, cm_eta, ct_eta = (np.array(p[k]) for k in ("CL_eta", "CD_eta", "CM_eta", "CT_eta"))
    ctp, ct = p["CT_phi"], p["CT"]
    omega, zeta = np.array(p["omega"]), np.array(p["zeta"])
    n_a2, n_a, n_de, n_dc, n_0 = (np.array(p[k]) for k in ("N_alpha2", "N_alpha", "N_de", "N_dc", "N_0"))
    n_eta = np.array(p["N_eta"])
    k_ec, wn, zn = p["k_ec"], p["omega_n"], p["zeta_n"]
    qbar_thrust = p["thrust_qbar"]

    def rate(a, u, wf, cf, cmd):
        V, gam, al, Q, h, phi, phid = a[:7]
        eta, etad = a[7:13:2], a[8:13:2]
        phic, de = u
        dc = k_ec * de
        qbar = 0.5 * rho0 * math.exp(-(h - h0) / hs) * V * V
        cl = p["CL_alpha"] * al + p["CL_0"] + p["CL_de"] * de + p["CL_dc"] * dc + cl_eta @ eta
        cd = (p["CD_alpha2"] * al * al + p["CD_alpha"] * al + p["CD_0"] + de * (p["CD_de2"] * de + p["CD_de"])
              + dc * (p["CD_dc2"] * dc + p["CD_dc"]) + cd_eta @ eta)
        cm = p["CM_alpha2"] * al * al + p["CM_alpha"] * al + p["CM_0"] + p["CM_de"] * de + p["CM_dc"] * dc + cm_eta @ eta
        tp = sum((ctp[k] * phi + ct[k]) * al ** (3 - k) for k in range(4)) + ct_eta @ eta
        thrust = qbar * tp if qbar_thrust else tp
        lift, drag = qbar * S * cl, qbar * S * cd
        moment = thrust * zt + qbar * S * cbar * cm
        n = qbar * (n_a2 * al * al + n_a * al + n_de * de + n_dc * dc + n_eta @ eta + n_0)
        sa, ca = math.sin(al), math.cos(al)
        gdot = ((lift + thrust * sa) / m - g * math.cos(gam)) / V
        out = np.empty(23)
        out[0] = (thrust * ca - drag) / m - g * math.sin(gam)
        out[1] = gdot
        out[2] = Q - gdot
        out[3] = moment / iyy
        out[4] = V * math.sin(gam)
        out[5] = phid
        out[6] = -(2 * zn * wn * phid + wn * wn * (phi - phic))
        out[7:13:2] = etad
        out[8:13:2] = n - 2 * zeta * omega * etad - omega**2 * eta
        # Prefilters y'' = w^2 (r - y) - c y' and the integrals of e_V, e_h.
        fv, fh = a[13:15], a[17:19]
        out[13] = fv[1]
        out[14] = wf * (cmd[0] - fv[0]) - cf * fv[1]
        out[15] = out[16] = 0.0
        out[17] = fh[1]
        out[18] = wf * (cmd[1] - fh[0]) - cf * fh[1]
        out[19] = out[20] = 0.0
        out[21] = V - fv[0]
        out[22] = h - fh[0]
        return out

    return rate


def reference(y, yd, r, wf, cf):
    """y, y', y'', y''', y'''' of the second-order prefilter."""
    ydd = wf * (r - y) - cf * yd
    y3 = -wf * yd - cf * ydd
    return y, yd, ydd, y3, -wf * ydd - cf * y3


def rk4_step(rate, a, u, dt, wf, cf, cmd):
    """One classical RK4 step with the control held."""
    k1 = rate(a, u, wf, cf, cmd)
    k2 = rate(a + 0.5 * dt * k1, u, wf, cf, cmd)
    k3 = rate(a + 0.5 * dt * k2, u, wf, cf, cmd)
    k4 = rate(a + dt * k3, u, wf, cf, cmd)
    return a + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)


def simulate(s: Setup, record: bool = True, step=rk4_step):
    """Run the closed loop; returns (time, states (13, n), inputs (2, n)) (or None, None,
    None if record is False). `step(rate, a, u, dt, wf, cf, cmd)` advances the augmented
    state over one sample with the control held (RK4 by default)."""
    lie = lie_module().lie
    rate = make_plant(s.p)
    wf, cf = s.pf_omega**2, 2 * s.pf_zeta * s.pf_omega
    cmd = s.command
    dt, steps = s.dt, s.steps
    lv, lh = s.lam
    law_v, law_h = Hong(s.gains_v, s.p_hom), Hong(s.gains_h, s.p_hom)
    a = np.zeros(23)
    a[:13] = s.x0
    a[13], a[17] = s.x0[0], s.x0[4]
    a[15], a[19] = s.x0[0], s.x0[4]  # unused second stage, at rest as in fahv
    de_f = s.u0[1]
    obs = None
    states = np.empty((13, steps + 1)) if record else None
    inputs = np.empty((2, steps + 1)) if record else None
    for k in range(steps + 1):
        rv = reference(a[13], a[14], cmd[0], wf, cf)
        rh = reference(a[17], a[18], cmd[1], wf, cf)
        V1, V2, fV, h1, h2, h3, fh, b11, b12, b21, b22 = lie(*a[:7], de_f)
        ev = (a[0] - rv[0], V1 - rv[1], V2 - rv[2])
        eh = (a[4] - rh[0], h1 - rh[1], h2 - rh[2], h3 - rh[3])
        zv = (ev[0] + lv * a[21], ev[1] + lv * ev[0], ev[2] + lv * ev[1])
        zh = (eh[0] + lh * a[22], eh[1] + lh * eh[0], eh[2] + lh * eh[1], eh[3] + lh * eh[2])
        a_ref = (-rv[3] + lv * ev[2], -rh[4] + lh * eh[3])
        sv, sh = zv[2], zh[3]
        if obs is None:
            obs = (Smdo(s.smdo_L, s.smdo_lambda, sv), Smdo(s.smdo_L, s.smdo_lambda, sh))
        obs[0].sample(sv, dt)
        obs[1].sample(sh, dt)
        d_hat = (obs[0].z[1], obs[1].z[1])
        nu0 = law_v.control(zv, dt) - d_hat[0] - a_ref[0]
        nu1 = law_h.control(zh, dt) - d_hat[1] - a_ref[1]
        det = b11 * b22 - b12 * b21
        r0, r1 = nu0 - fV, nu1 - fh
        u = ((b22 * r0 - b12 * r1) / det, (b11 * r1 - b21 * r0) / det)
        de_f += dt / (s.lift_tau + dt) * (u[1] - de_f)
        obs[0].hold(fV + a_ref[0], b11 * u[0] + b12 * u[1])
        obs[1].hold(fh + a_ref[1], b21 * u[0] + b22 * u[1])
        if record:
            states[:, k] = a[:13]
            inputs[:, k] = u
        if k == steps:
            break
        a = step(rate, a, u, dt, wf, cf, cmd)
    t = np.arange(steps + 1) * dt if record else None
    return t, states, inputs
