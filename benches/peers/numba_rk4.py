"""Peer (c): the whole closed loop in one Numba `@njit` function: fixed-step RK4 on
preallocated buffers, the vehicle coefficients frozen as compile-time constants, and the
Lie derivatives from the SymPy-generated, CSE'd source (benches/peers/gen_lie.py) compiled
by Numba. Needs `pip install 'fahv[bench]'` (numba, sympy)."""

from __future__ import annotations

import math

import numpy as np
from peer_common import Setup, hong_explicit, hong_exponents, hong_implicit, lie_module, smdo_explicit, smdo_implicit


def build(s: Setup, explicit: bool = False):
    """Compile the loop for this set-up; returns run(steps, record_every) -> (states,
    inputs) with samples 0, record_every, 2 record_every, ... and the last one. `explicit`:
    the observer by explicit Euler and Hong's law explicit at every level (fahv's
    `observer_step = law_step = "explicit"`)."""
    try:
        import numba
    except ImportError:  # pragma: no cover
        raise ImportError("the Numba peer needs numba: pip install 'fahv[bench]'") from None
    njit = numba.njit(cache=False, fastmath=False)
    lie = njit(lie_module().lie)
    p = s.p
    rho0, h0, hs = p["rho0"], p["h0"], p["hs"]
    m, g, iyy, S, cbar, zt = p["m"], p["g"], p["Iyy"], p["S"], p["cbar"], p["z_T"]
    cla, cl0, clde, cldc = p["CL_alpha"], p["CL_0"], p["CL_de"], p["CL_dc"]
    cda2, cda, cd0, cdde2, cdde, cddc2, cddc = (
        p[k] for k in ("CD_alpha2", "CD_alpha", "CD_0", "CD_de2", "CD_de", "CD_dc2", "CD_dc"))
    cma2, cma, cm0, cmde, cmdc = (p[k] for k in ("CM_alpha2", "CM_alpha", "CM_0", "CM_de", "CM_dc"))
    cl_eta, cd_eta, cm_eta, ct_eta = (np.array(p[k], dtype=np.float64) for k in ("CL_eta", "CD_eta", "CM_eta", "CT_eta"))
    ctp, ct = np.array(p["CT_phi"], dtype=np.float64), np.array(p["CT"], dtype=np.float64)
    omega, zeta = np.array(p["omega"], dtype=np.float64), np.array(p["zeta"], dtype=np.float64)
    n_a2, n_a, n_de, n_dc, n_0 = (np.array(p[k], dtype=np.float64) for k in ("N_alpha2", "N_alpha", "N_de", "N_dc", "N_0"))
    n_eta = np.array(p["N_eta"], dtype=np.float64)
    k_ec, wn, zn = p["k_ec"], p["omega_n"], p["zeta_n"]
    qbar_thrust = bool(p["thrust_qbar"])
    wf, cf = s.pf_omega**2, 2 * s.pf_zeta * s.pf_omega
    cmd_v, cmd_h = s.command
    dt, lv, lh, tau = s.dt, s.lam[0], s.lam[1], s.lift_tau
    beta_v, outer_v = (np.array(x) for x in hong_exponents(3, s.p_hom))
    beta_h, outer_h = (np.array(x) for x in hong_exponents(4, s.p_hom))
    gains_v, gains_h = np.array(s.gains_v), np.array(s.gains_h)
    # Observer gains of the non-recursive form: c1 = lambda_1 L^(1/2) c0^(1/2).
    c0 = s.smdo_lambda[0] * s.smdo_L ** (1.0 / 3.0)
    c1, c2 = s.smdo_lambda[1] * math.sqrt(s.smdo_L) * math.sqrt(c0), s.smdo_lambda[2] * s.smdo_L
    rec1 = s.smdo_lambda[1] * math.sqrt(s.smdo_L)  # the recursive form's lambda_1 L^(1/2)
    x0, de0 = s.x0.copy(), float(s.u0[1])

    @njit
    def rate(a, phic, de, out):
        V, gam, al, Q, h, phi, phid = a[0], a[1], a[2], a[3], a[4], a[5], a[6]
        e0, e1, e2 = a[7], a[9], a[11]
        dc = k_ec * de
        qbar = 0.5 * rho0 * math.exp(-(h - h0) / hs) * V * V
        a2 = al * al
        cl = cla * al + cl0 + clde * de + cldc * dc + cl_eta[0] * e0 + cl_eta[1] * e1 + cl_eta[2] * e2
        cd = (cda2 * a2 + cda * al + cd0 + de * (cdde2 * de + cdde) + dc * (cddc2 * dc + cddc)
              + cd_eta[0] * e0 + cd_eta[1] * e1 + cd_eta[2] * e2)
        cm = cma2 * a2 + cma * al + cm0 + cmde * de + cmdc * dc + cm_eta[0] * e0 + cm_eta[1] * e1 + cm_eta[2] * e2
        tp = (((ctp[0] * phi + ct[0]) * al + ctp[1] * phi + ct[1]) * al + ctp[2] * phi + ct[2]) * al + ctp[3] * phi + ct[3]
        tp += ct_eta[0] * e0 + ct_eta[1] * e1 + ct_eta[2] * e2
        thrust = qbar * tp if qbar_thrust else tp
        qs = qbar * S
        sa, ca = math.sin(al), math.cos(al)
        gdot = ((qs * cl + thrust * sa) / m - g * math.cos(gam)) / V
        out[0] = (thrust * ca - qs * cd) / m - g * math.sin(gam)
        out[1] = gdot
        out[2] = Q - gdot
        out[3] = (thrust * zt + qs * cbar * cm) / iyy
        out[4] = V * math.sin(gam)
        out[5] = phid
        out[6] = -(2.0 * zn * wn * phid + wn * wn * (phi - phic))
        for i in range(3):
            e, ed = a[7 + 2 * i], a[8 + 2 * i]
            n = qbar * (n_a2[i] * a2 + n_a[i] * al + n_de[i] * de + n_dc[i] * dc
                        + n_eta[i, 0] * e0 + n_eta[i, 1] * e1 + n_eta[i, 2] * e2 + n_0[i])
            out[7 + 2 * i] = ed
            out[8 + 2 * i] = n - 2.0 * zeta[i] * omega[i] * ed - omega[i] * omega[i] * e
        out[13] = a[14]
        out[14] = wf * (cmd_v - a[13]) - cf * a[14]
        out[15] = 0.0
        out[16] = 0.0
        out[17] = a[18]
        out[18] = wf * (cmd_h - a[17]) - cf * a[18]
        out[19] = 0.0
        out[20] = 0.0
        out[21] = V - a[13]
        out[22] = h - a[17]

    @njit
    def run(steps, record_every):
        n_rec = steps // record_every + 1 + (1 if steps % record_every else 0)
        states = np.empty((13, n_rec))
        inputs = np.empty((2, n_rec))
        a = np.zeros(23)
        a[:13] = x0
        a[13] = a[15] = x0[0]
        a[17] = a[19] = x0[4]
        k1, k2, k3, k4, tmp = np.empty(23), np.empty(23), np.empty(23), np.empty(23), np.empty(23)
        zv, zh = np.empty(3), np.empty(4)
        obs_v, obs_h = np.zeros(3), np.zeros(3)
        held = np.zeros(4)  # (A, u~) of each channel, held over the current interval
        roots_v, roots_h = np.zeros(2), np.zeros(2)  # last two top-level roots of each law
        de_f = de0
        j = 0
        for k in range(steps + 1):
            # References y, y', y'', y''', y'''' of the two prefilters.
            rv0, rv1 = a[13], a[14]
            rv2 = wf * (cmd_v - rv0) - cf * rv1
            rv3 = -wf * rv1 - cf * rv2
            rh0, rh1 = a[17], a[18]
            rh2 = wf * (cmd_h - rh0) - cf * rh1
            rh3 = -wf * rh1 - cf * rh2
            rh4 = -wf * rh2 - cf * rh3
            V1, V2, fV, h1, h2, h3, fh, b11, b12, b21, b22 = lie(a[0], a[1], a[2], a[3], a[4], a[5], a[6], de_f)
            ev0, ev1, ev2 = a[0] - rv0, V1 - rv1, V2 - rv2
            eh0, eh1, eh2, eh3 = a[4] - rh0, h1 - rh1, h2 - rh2, h3 - rh3
            zv[0], zv[1], zv[2] = ev0 + lv * a[21], ev1 + lv * ev0, ev2 + lv * ev1
            zh[0], zh[1], zh[2], zh[3] = eh0 + lh * a[22], eh1 + lh * eh0, eh2 + lh * eh1, eh3 + lh * eh2
            ar_v, ar_h = -rv3 + lv * ev2, -rh4 + lh * eh3
            if k == 0:
                obs_v[0], obs_h[0] = zv[2], zh[3]
            elif not explicit:
                obs_v[0], obs_v[1], obs_v[2] = smdo_implicit(obs_v[0], obs_v[1], obs_v[2], zv[2], held[0], held[1],
                                                             dt, c0, c1, c2)
                obs_h[0], obs_h[1], obs_h[2] = smdo_implicit(obs_h[0], obs_h[1], obs_h[2], zh[3], held[2], held[3],
                                                             dt, c0, c1, c2)
            if explicit:
                nu0 = hong_explicit(zv, gains_v, beta_v, outer_v) - obs_v[1] - ar_v
                nu1 = hong_explicit(zh, gains_h, beta_h, outer_h) - obs_h[1] - ar_h
            else:
                nu0 = hong_implicit(zv, gains_v, beta_v, outer_v, dt, roots_v) - obs_v[1] - ar_v
                nu1 = hong_implicit(zh, gains_h, beta_h, outer_h, dt, roots_h) - obs_h[1] - ar_h
            det = b11 * b22 - b12 * b21
            r0, r1 = nu0 - fV, nu1 - fh
            u0 = (b22 * r0 - b12 * r1) / det
            u1 = (b11 * r1 - b21 * r0) / det
            de_f += dt / (tau + dt) * (u1 - de_f)
            held[0], held[1] = fV + ar_v, b11 * u0 + b12 * u1
            held[2], held[3] = fh + ar_h, b21 * u0 + b22 * u1
            if explicit:  # the explicit observer steps from this sample at once
                obs_v[0], obs_v[1], obs_v[2] = smdo_explicit(obs_v[0], obs_v[1], obs_v[2], zv[2], held[0], held[1],
                                                             dt, c0, rec1, c2)
                obs_h[0], obs_h[1], obs_h[2] = smdo_explicit(obs_h[0], obs_h[1], obs_h[2], zh[3], held[2], held[3],
                                                             dt, c0, rec1, c2)
            if k % record_every == 0 or k == steps:
                states[:, j] = a[:13]
                inputs[0, j], inputs[1, j] = u0, u1
                j += 1
            if k == steps:
                break
            rate(a, u0, u1, k1)
            for i in range(23):
                tmp[i] = a[i] + 0.5 * dt * k1[i]
            rate(tmp, u0, u1, k2)
            for i in range(23):
                tmp[i] = a[i] + 0.5 * dt * k2[i]
            rate(tmp, u0, u1, k3)
            for i in range(23):
                tmp[i] = a[i] + dt * k3[i]
            rate(tmp, u0, u1, k4)
            for i in range(23):
                a[i] = a[i] + dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        return states, inputs

    return run


def simulate(s: Setup, record_every: int = 1, run=None):
    """(time, states, inputs); `run` reuses a compiled loop from `build(s)`."""
    run = run or build(s)
    states, inputs = run(s.steps, record_every)
    idx = list(range(0, s.steps + 1, record_every))
    if idx[-1] != s.steps:
        idx.append(s.steps)
    return np.array(idx) * s.dt, states, inputs
