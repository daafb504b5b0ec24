//! Exact input-output linearization of the design model (paper eqs 2-3):
//! V''' = f_V + b11 phi_c + b12 delta_e,  h'''' = f_h + b21 phi_c + b22 delta_e.
//!
//! The design model is the rigid plant with the elastic states at zero and the fuel-ratio
//! actuator kept; its state is (V, gamma, alpha, Q, h, phi, phi_dot). The drift's Lie
//! derivatives are the Taylor coefficients of the drift trajectory, obtained exactly by
//! truncated power-series arithmetic on the same force model as the plant. The decoupling
//! matrix B has short closed forms because phi_c enters only phi'' and delta_e only Q'.

use crate::num::lanes::Real;
use crate::num::{Dual, Jet, MulAdd, Scalar, Unfused};
use crate::plant::{actuator_accel, forces, ix, rigid_rates, Coupling, Surfaces, Uncertainty, NX};
use crate::vehicle::Vehicle;

/// Dimension of the design model's state.
pub const ND: usize = 7;

/// How the elevator's (and ganged canard's) lift and drag enter the design model; they
/// would lower the relative degree of h if differentiated, so they are either dropped or
/// held at a deflection the controller supplies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ElevatorLift {
    /// Dropped (Parker et al. 2007's simplification).
    Removed,
    /// Kept at a frozen deflection (rad), not differentiated.
    Frozen(f64),
}

impl ElevatorLift {
    fn surfaces<T: Scalar>(self, moment: T) -> Surfaces<T> {
        let lift_drag = match self {
            ElevatorLift::Removed => None,
            ElevatorLift::Frozen(de) => Some(T::cst(de)),
        };
        Surfaces { lift_drag, moment }
    }
}

/// Result of one evaluation: `f`, `b` and the lower output derivatives the sliding
/// variables need.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IoLinearization<T = f64> {
    pub f: [T; 2],
    pub b: [[T; 2]; 2],
    pub v_dot: T,
    pub v_ddot: T,
    pub h_dot: T,
    pub h_ddot: T,
    pub h_dddot: T,
}

impl<T: Real> IoLinearization<T> {
    /// Lane i (of runs side by side).
    #[inline(always)]
    pub fn lane(&self, i: usize) -> IoLinearization {
        let l = |v: &T| v.lane(i);
        IoLinearization {
            f: self.f.each_ref().map(l),
            b: self.b.each_ref().map(|r| r.each_ref().map(l)),
            v_dot: l(&self.v_dot),
            v_ddot: l(&self.v_ddot),
            h_dot: l(&self.h_dot),
            h_ddot: l(&self.h_ddot),
            h_dddot: l(&self.h_dddot),
        }
    }
}

/// Design-model state from the 13-element plant state.
#[inline]
pub fn design_state(x: &[f64; NX]) -> [f64; ND] {
    DESIGN_STATES.map(|j| x[j])
}

/// Where the design model's states are in the truth plant's state (`design_state`).
pub const DESIGN_STATES: [usize; ND] = [ix::V, ix::GAMMA, ix::ALPHA, ix::Q, ix::H, ix::PHI, ix::PHI_DOT];

/// Right-hand side of the design model with inputs (phi_c, delta_e).
#[inline(always)]
pub fn design_rhs<T: Scalar>(v: &Vehicle, x: &[T; ND], u: [f64; 2], lift: ElevatorLift) -> [T; ND] {
    design_rhs_with(v, Coupling::of(v), x, u, lift)
}

/// [`design_rhs`] for a vehicle whose term groups `c` (`Coupling::of(v)`) the caller found.
#[inline(always)]
pub fn design_rhs_with<T: Scalar>(v: &Vehicle, c: Coupling, x: &[T; ND], u: [f64; 2], lift: ElevatorLift) -> [T; ND] {
    let z = T::cst(0.0);
    let f = forces::<Unfused, T>(
        v,
        c,
        x[0],
        x[4],
        x[2],
        x[5],
        lift.surfaces(T::cst(u[1])),
        [z; 3],
        &Uncertainty::default(),
    );
    let r = rigid_rates::<Unfused, T>(v, x[0], x[1], x[2], x[3], &f);
    [r[0], r[1], r[2], r[3], r[4], x[6], actuator_accel(v, x[5], x[6], T::cst(u[0]))]
}

/// Taylor coefficients (orders 0..=4) of the design-model trajectory through `x0` under
/// constant inputs `u`. Order-k coefficient = k-th time derivative / k!.
pub fn taylor(v: &Vehicle, x0: &[f64; ND], u: [f64; 2], lift: ElevatorLift) -> [[f64; 5]; ND] {
    let mut c = [[0.0; 5]; ND];
    for i in 0..ND {
        c[i][0] = x0[i];
    }
    // Pass k knows coefficients 0..=k of x, which fix coefficient k of x' exactly.
    for k in 0..4 {
        let xj: [Jet<4>; ND] = std::array::from_fn(|i| Jet { c: [c[i][0], c[i][1], c[i][2], c[i][3]] });
        let dx = design_rhs(v, &xj, u, lift);
        for i in 0..ND {
            c[i][k + 1] = dx[i].c[k] / (k + 1) as f64;
        }
    }
    c
}

/// f, B and the lower derivatives at design state `x`, by the generic route: four passes of
/// [`Jet`] arithmetic over [`design_rhs`] and dual numbers over the force model. Kept as the
/// reference that [`io_linearization`] is checked against.
pub fn io_linearization_generic(v: &Vehicle, x: &[f64; ND], lift: ElevatorLift) -> IoLinearization {
    let c = taylor(v, x, [0.0, 0.0], lift);
    let b = decoupling_matrix(v, x, lift);
    IoLinearization {
        f: [6.0 * c[0][3], 24.0 * c[4][4]],
        b,
        v_dot: c[0][1],
        v_ddot: 2.0 * c[0][2],
        h_dot: c[4][1],
        h_ddot: 2.0 * c[4][2],
        h_dddot: 6.0 * c[4][3],
    }
}

/// f, B and the lower derivatives at design state `x` (the controller's hot path).
///
/// The same Taylor-mode computation as [`io_linearization_generic`], written out once on the
/// design model's equations (those of `plant::forces` and `plant::rigid_rates` with the
/// elastic states at zero and u = 0): every intermediate keeps its coefficient array and
/// pass k computes only coefficient k of each (`num::series`). This costs about a quarter
/// of the arithmetic of four generic passes, and one exp and two sin_cos instead of four
/// and eight. The last pass computes only what the fourth derivative of h needs, and B
/// reuses qbar and the sines and cosines of order 0. The operations run in the same order
/// as the generic jets' (the tests check the agreement).
#[inline(always)]
pub fn io_linearization(v: &Vehicle, x: &[f64; ND], lift: ElevatorLift) -> IoLinearization {
    io_linearization_with::<Unfused>(v, x, lift)
}

/// [`io_linearization`] with the series products and the order-0 exp and sin_cos evaluated
/// by `M`.
#[inline(always)]
pub fn io_linearization_with<M: MulAdd>(v: &Vehicle, x: &[f64; ND], lift: ElevatorLift) -> IoLinearization {
    let frozen = match lift {
        ElevatorLift::Removed => None,
        ElevatorLift::Frozen(de) => Some(de),
    };
    io_linearization_by::<M, f64>(v, x, frozen)
}

/// [`io_linearization_with`] for one run (`T = f64`) or for runs side by side
/// (`T = num::lanes::F64xN`: every lane has the bits of its run alone), with the elevator's
/// lift and drag frozen at `frozen` (`None`: removed).
#[allow(unused_assignments)] // the last pass skips what the output does not need
#[inline(always)]
pub fn io_linearization_by<M: MulAdd, T: Real>(v: &Vehicle, x: &[T; ND], frozen: Option<T>) -> IoLinearization<T> {
    use crate::num::series;
    const N: usize = 5;
    let mul = |a: &[T; N], b: &[T; N], k: usize| series::mul_by::<M, T, N>(a, b, k);
    let div = |a_k: T, b: &[T; N], q: &[T; N], inv: T, k: usize| series::div_by::<M, T, N>(a_k, b, q, inv, k);
    let exp = |a: &[T; N], e: &[T; N], k: usize| series::exp_by::<M, T, N>(a, e, k);
    let sin_cos = |a: &[T; N], s: &[T; N], c: &[T; N], k: usize| series::sin_cos_by::<M, T, N>(a, s, c, k);
    let zero = T::cst(0.0);
    let st = |i: usize| -> [T; N] {
        let mut a = [zero; N];
        a[0] = x[i];
        a
    };
    let (mut vel, mut gam, mut al, mut q, mut h, mut phi, mut phid) = (st(0), st(1), st(2), st(3), st(4), st(5), st(6));
    // Elevator lift and drag held at a constant deflection: constants added at order 0.
    let frozen = frozen.map(|de| {
        let dc = de * v.k_ec;
        ([de * v.cl_de, dc * v.cl_dc], [de * (de * v.cd_de2 + v.cd_de), dc * (dc * v.cd_dc2 + v.cd_dc)])
    });
    let z: [T; N] = [zero; N];
    let (mut arg, mut e, mut rho, mut rv, mut qb, mut a2, mut cl, mut cd, mut cm) = (z, z, z, z, z, z, z, z, z);
    let (mut c0, mut c1, mut c2, mut c3, mut p1, mut p2, mut tp, mut thr) = (z, z, z, z, z, z, z, z);
    let (mut qs, mut sa, mut ca, mut sg, mut cg, mut gd) = (z, z, z, z, z, z);
    let (inv_m, inv_iyy, inv_v) = (1.0 / v.m, 1.0 / v.iyy, T::cst(1.0) / x[0]);
    let (c_act_d, c_act) = (2.0 * v.zeta_n * v.omega_n, v.omega_n * v.omega_n);
    let mut vdot2 = zero;
    // Pass k, with k a literal so that every inner sum is unrolled.
    macro_rules! pass {
        ($k:literal) => {{
            let k: usize = $k;
            let first = k == 0;
            let at0 = |c: f64| if first { c } else { 0.0 };
            arg[k] = (if first { h[0] + (-v.h0) } else { h[k] }) * (-1.0 / v.hs);
            e[k] = exp(&arg, &e, k);
            rho[k] = e[k] * v.rho0;
            rv[k] = mul(&rho, &vel, k);
            qb[k] = mul(&rv, &vel, k) * 0.5;
            a2[k] = mul(&al, &al, k);
            cl[k] = al[k] * v.cl_alpha + at0(v.cl_0);
            cd[k] = a2[k] * v.cd_alpha2 + al[k] * v.cd_alpha + at0(v.cd_0);
            if let (true, Some((cl_s, cd_s))) = (first, frozen) {
                cl[0] = cl[0] + cl_s[0] + cl_s[1];
                cd[0] = cd[0] + cd_s[0] + cd_s[1];
            }
            cm[k] = a2[k] * v.cm_alpha2 + al[k] * v.cm_alpha + at0(v.cm_0);
            c0[k] = phi[k] * v.ct_phi[0] + at0(v.ct[0]);
            c1[k] = phi[k] * v.ct_phi[1] + at0(v.ct[1]);
            c2[k] = phi[k] * v.ct_phi[2] + at0(v.ct[2]);
            c3[k] = phi[k] * v.ct_phi[3] + at0(v.ct[3]);
            p1[k] = mul(&c0, &al, k) + c1[k];
            p2[k] = mul(&p1, &al, k) + c2[k];
            tp[k] = mul(&p2, &al, k) + c3[k];
            thr[k] = if v.thrust_scales_with_qbar { mul(&qb, &tp, k) } else { tp[k] };
            qs[k] = qb[k] * v.s;
            let (lf, dg) = (mul(&qs, &cl, k), mul(&qs, &cd, k));
            (sa[k], ca[k]) = sin_cos(&al, &sa, &ca, k);
            (sg[k], cg[k]) = sin_cos(&gam, &sg, &cg, k);
            let vdot = (mul(&thr, &ca, k) - dg) * inv_m - sg[k] * v.g;
            let gn = (lf + mul(&thr, &sa, k)) * inv_m - cg[k] * v.g;
            gd[k] = div(gn, &vel, &gd, inv_v, k);
            let r = (k + 1) as f64;
            vel[k + 1] = vdot / r;
            gam[k + 1] = gd[k] / r;
            h[k + 1] = mul(&vel, &sg, k) / r;
            if k < 2 {
                // alpha, Q, phi, phi' beyond order 2 do not reach V''' or h''''.
                let mo = thr[k] * v.z_t + mul(&qs, &cm, k) * v.cbar;
                al[k + 1] = (q[k] - gd[k]) / r;
                q[k + 1] = mo * inv_iyy / r;
                phi[k + 1] = phid[k] / r;
                phid[k + 1] = -(phid[k] * c_act_d + phi[k] * c_act) / r;
            } else {
                vdot2 = vdot;
            }
        }};
    }
    pass!(0);
    pass!(1);
    pass!(2);
    // Order 3: only h' = V sin(gamma) is needed, for h''''.
    sg[3] = sin_cos(&gam, &sg, &cg, 3).0;
    let h4 = mul(&vel, &sg, 3) / 4.0;
    let b = decoupling_from(v, x, qb[0], [sa[0], ca[0]], [sg[0], cg[0]]);
    IoLinearization {
        f: [(vdot2 / 3.0) * 6.0, h4 * 24.0],
        b,
        v_dot: vel[1],
        v_ddot: vel[2] * 2.0,
        h_dot: h[1],
        h_ddot: h[2] * 2.0,
        h_dddot: h[3] * 6.0,
    }
}

/// [`decoupling_matrix`] from the dynamic pressure and the sines and cosines already known,
/// for one run or for runs in lanes. The elevator's frozen lift and drag do not depend on
/// alpha or phi, so B does not see them.
#[inline(always)]
fn decoupling_from<T: Real>(v: &Vehicle, x: &[T; ND], qbar: T, sca: [T; 2], scg: [T; 2]) -> [[T; 2]; 2] {
    let tpd = crate::plant::thrust_poly(v, Dual::<2, T>::var(x[2], 0), Dual::<2, T>::var(x[5], 1));
    let (t, t_a, t_phi) = if v.thrust_scales_with_qbar {
        (qbar * tpd.v, qbar * tpd.d[0], qbar * tpd.d[1])
    } else {
        (tpd.v, tpd.d[0], tpd.d[1])
    };
    let qs = qbar * v.s;
    let d_a = qs * ((x[2] + x[2]) * v.cd_alpha2 + v.cd_alpha);
    let l_a = qs * v.cl_alpha;
    let ([sa, ca], [sg, cg]) = (sca, scg);
    let m = v.m;
    let g_phi = v.omega_n * v.omega_n;
    let g_q = qbar * v.s * v.cbar * (v.cm_de + v.k_ec * v.cm_dc) / v.iyy;
    let dv_dphid = t_phi * ca / m;
    let dv_da = (t_a * ca - t * sa - d_a) / m;
    let dh_dphid = sg * dv_dphid + cg * t_phi * sa / m;
    let dh_dq = sg * dv_da + cg * (l_a + t_a * sa + t * ca) / m;
    [[dv_dphid * g_phi, dv_da * g_q], [dh_dphid * g_phi, dh_dq * g_q]]
}

/// B = [[L_g1 L_f^2 V, L_g2 L_f^2 V], [L_g1 L_f^3 h, L_g2 L_f^3 h]].
///
/// phi_c enters only phi'' (gain omega_n^2) and reaches V'' and h''' through phi' in T;
/// delta_e enters only Q' (gain qbar S cbar C_M^de_eff / Iyy) and reaches them through
/// alpha' = Q - gamma'. Hence, with T_phi, T_alpha, D_alpha, L_alpha the partials of the
/// forces:
///   dV''/dphi'  = T_phi cos(a)/m,           dV''/dQ  = dV'/da = (T_a cos a - T sin a - D_a)/m
///   dh'''/dphi' = sin(g) dV''/dphi' + cos(g) T_phi sin(a)/m
///   dh'''/dQ    = sin(g) dV'/da + cos(g) (L_a + T_a sin a + T cos a)/m
pub fn decoupling_matrix(v: &Vehicle, x: &[f64; ND], lift: ElevatorLift) -> [[f64; 2]; 2] {
    let (alpha, phi) = (Dual::<2>::var(x[2], 0), Dual::<2>::var(x[5], 1));
    let z = Dual::cst(0.0);
    let f = forces::<Unfused, _>(
        v,
        Coupling::of(v),
        Dual::cst(x[0]),
        Dual::cst(x[4]),
        alpha,
        phi,
        lift.surfaces(z),
        [z; 3],
        &Uncertainty::default(),
    );
    let (t, t_a, t_phi) = (f.thrust.v, f.thrust.d[0], f.thrust.d[1]);
    let (d_a, l_a) = (f.drag.d[0], f.lift.d[0]);
    let (sa, ca) = crate::num::sin_cos(x[2]);
    let (sg, cg) = crate::num::sin_cos(x[1]);
    let m = v.m;
    let g_phi = v.omega_n * v.omega_n;
    let g_q = f.qbar.v * v.s * v.cbar * (v.cm_de + v.k_ec * v.cm_dc) / v.iyy;
    let dv_dphid = t_phi * ca / m;
    let dv_da = (t_a * ca - t * sa - d_a) / m;
    let dh_dphid = sg * dv_dphid + cg * t_phi * sa / m;
    let dh_dq = sg * dv_da + cg * (l_a + t_a * sa + t * ca) / m;
    [[g_phi * dv_dphid, g_q * dv_da], [g_phi * dh_dphid, g_q * dh_dq]]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::trim::trim;

    /// A design state off the parker2007 trim (7710 ft/s, 85 000 ft).
    pub(crate) fn test_state() -> [f64; ND] {
        let v = Vehicle::parker2007();
        let t = trim(&v, 7710.0, 85000.0, &Uncertainty::default()).unwrap();
        let mut x = design_state(&t.state);
        // Off trim so that every term of the chain is exercised.
        x[1] = 0.02;
        x[3] = 0.004;
        x[5] += 0.05;
        x[6] = 0.03;
        x
    }

    #[test]
    fn relative_degrees_are_three_and_four_and_b_matches_input_perturbation() {
        let v = Vehicle::parker2007();
        let x = test_state();
        for lift in [ElevatorLift::Removed, ElevatorLift::Frozen(0.2)] {
            let c0 = taylor(&v, &x, [0.0, 0.0], lift);
            let b = decoupling_matrix(&v, &x, lift);
            for (j, u) in [[1.0, 0.0], [0.0, 1.0]].into_iter().enumerate() {
                let cu = taylor(&v, &x, u, lift);
                // L_g L_f^k V = 0 for k < 2 and L_g L_f^k h = 0 for k < 3.
                for k in 0..3 {
                    assert!((cu[0][k] - c0[0][k]).abs() <= 1e-12 * c0[0][k].abs().max(1.0), "V order {k}");
                }
                for k in 0..4 {
                    assert!((cu[4][k] - c0[4][k]).abs() <= 1e-12 * c0[4][k].abs().max(1.0), "h order {k}");
                }
                // The order-r coefficient is affine in u: its increment is the B column / r!.
                let bv = 6.0 * (cu[0][3] - c0[0][3]);
                let bh = 24.0 * (cu[4][4] - c0[4][4]);
                assert!((bv - b[0][j]).abs() <= 1e-9 * b[0][j].abs(), "b1{j}: {bv} vs {}", b[0][j]);
                assert!((bh - b[1][j]).abs() <= 1e-9 * b[1][j].abs(), "b2{j}: {bh} vs {}", b[1][j]);
            }
        }
    }

    /// Derivatives of a finely integrated design-model trajectory, by 7-point central
    /// differences of an RK4 solution, against the Taylor-mode values.
    #[test]
    fn matches_finite_differences_of_a_trajectory() {
        let v = Vehicle::parker2007();
        let x0 = test_state();
        let (lift, u) = (ElevatorLift::Frozen(0.21), [0.31, 0.2]);
        // The integrated state holds h - h(0) so that altitude keeps all its digits.
        let rk4 = |x: [f64; ND], dt: f64| {
            let f = |y: &[f64; ND]| {
                let mut abs = *y;
                abs[4] += x0[4];
                design_rhs(&v, &abs, u, lift)
            };
            let add = |y: &[f64; ND], k: &[f64; ND], s: f64| -> [f64; ND] { std::array::from_fn(|i| y[i] + s * k[i]) };
            let k1 = f(&x);
            let k2 = f(&add(&x, &k1, dt / 2.0));
            let k3 = f(&add(&x, &k2, dt / 2.0));
            let k4 = f(&add(&x, &k3, dt));
            std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        };
        // 7-point central stencils (error O(step^4)) on a trajectory integrated with 100 RK4
        // substeps per spacing; returns (V''', h'''').
        let stencil = |step: f64| {
            let sub = 100;
            let mut rel = x0;
            rel[4] = 0.0;
            let mut traj = [rel; 7];
            for (dir, range) in [(1.0, [4, 5, 6]), (-1.0, [2, 1, 0])] {
                let mut x = rel;
                for idx in range {
                    for _ in 0..sub {
                        x = rk4(x, dir * step / sub as f64);
                    }
                    traj[idx] = x;
                }
            }
            // Deviations from the centre keep rounding low.
            let s = |i: usize, k: usize| traj[k][i] - rel[i];
            let d3 = (s(0, 0) - 8.0 * s(0, 1) + 13.0 * s(0, 2) - 13.0 * s(0, 4) + 8.0 * s(0, 5) - s(0, 6))
                / (8.0 * step.powi(3));
            let d4 = (-s(4, 0) + 12.0 * s(4, 1) - 39.0 * s(4, 2) - 39.0 * s(4, 4) + 12.0 * s(4, 5) - s(4, 6))
                / (6.0 * step.powi(4));
            (d3, d4)
        };
        // Richardson extrapolation of two O(step^4) estimates (omega_n * step < 1).
        let (a, b) = (stencil(0.02), stencil(0.01));
        let (fd_v, fd_h) = ((16.0 * b.0 - a.0) / 15.0, (16.0 * b.1 - a.1) / 15.0);
        let io = io_linearization(&v, &x0, lift);
        let vddd = io.f[0] + io.b[0][0] * u[0] + io.b[0][1] * u[1];
        let hdddd = io.f[1] + io.b[1][0] * u[0] + io.b[1][1] * u[1];
        assert!((fd_v - vddd).abs() < 1e-5 * vddd.abs(), "V''': fd {fd_v} vs {vddd}");
        assert!((fd_h - hdddd).abs() < 1e-5 * hdddd.abs(), "h'''': fd {fd_h} vs {hdddd}");
    }

    /// The hot path against the generic four-pass jets and the dual-number B, over a box of
    /// off-trim states, both lift treatments and both shipped vehicles (one of them with
    /// qbar-scaled thrust and a canard).
    #[test]
    fn fast_path_matches_the_generic_jets() {
        let derived = Vehicle::from_toml_str(
            include_str!("../../../python/fahv/vehicles/fahv-derived.toml"),
            "fahv-derived.toml",
        )
        .unwrap();
        let mut unif = crate::test_rng::uniform_pm1(0x2545f4914f6cdd1d);
        let mut worst = 0.0f64;
        for v in [Vehicle::parker2007(), derived] {
            for _ in 0..200 {
                let x = [
                    7700.0 + 600.0 * unif(),
                    0.03 * unif(),
                    0.03 + 0.05 * unif(),
                    0.02 * unif(),
                    85000.0 + 8000.0 * unif(),
                    0.4 + 0.3 * unif(),
                    0.5 * unif(),
                ];
                for lift in [ElevatorLift::Removed, ElevatorLift::Frozen(0.3 * unif())] {
                    let (a, b) = (io_linearization(&v, &x, lift), io_linearization_generic(&v, &x, lift));
                    let pairs = [
                        (a.f[0], b.f[0]),
                        (a.f[1], b.f[1]),
                        (a.v_dot, b.v_dot),
                        (a.v_ddot, b.v_ddot),
                        (a.h_dot, b.h_dot),
                        (a.h_ddot, b.h_ddot),
                        (a.h_dddot, b.h_dddot),
                        (a.b[0][0], b.b[0][0]),
                        (a.b[0][1], b.b[0][1]),
                        (a.b[1][0], b.b[1][0]),
                        (a.b[1][1], b.b[1][1]),
                    ];
                    for (i, (p, r)) in pairs.into_iter().enumerate() {
                        let err = (p - r).abs() / r.abs().max(1e-300);
                        worst = worst.max(err);
                        assert!(err < 1e-12, "{} {x:?} {lift:?} item {i}: {p} vs {r}", v.name);
                    }
                }
            }
        }
        eprintln!("fast vs generic io_linearization: worst relative difference {worst:.2e}");
    }

    #[test]
    fn f_plus_b_u_vanishes_at_a_design_model_trim() {
        // The design model with the elevator's lift frozen at the plant trim deflection has
        // the plant trim as an equilibrium (elastic states are zero for parker2007).
        let v = Vehicle::parker2007();
        let t = trim(&v, 7710.0, 85000.0, &Uncertainty::default()).unwrap();
        let x = design_state(&t.state);
        let io = io_linearization(&v, &x, ElevatorLift::Frozen(t.inputs[1]));
        for r in 0..2 {
            let acc = io.f[r] + io.b[r][0] * t.inputs[0] + io.b[r][1] * t.inputs[1];
            assert!(acc.abs() < 1e-10, "row {r}: {acc}");
        }
        for d in [io.v_dot, io.v_ddot, io.h_dot, io.h_ddot, io.h_dddot] {
            assert!(d.abs() < 1e-9, "{d}");
        }
    }
}
