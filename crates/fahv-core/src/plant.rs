//! The longitudinal equations of motion (stability axes, flat Earth, per foot of span) and the
//! curve-fit forces. Written once over [`Scalar`] so values, Jacobians and Lie derivatives
//! all come from the same lines.

use crate::coefficients::{PlantCoefficients, WithCoefficients};
use crate::num::lanes::F64xN;
use crate::num::{MulAdd, Scalar, Unfused};
use crate::vehicle::Vehicle;

pub const NX: usize = 13;
pub const NU: usize = 2;

pub const STATE_NAMES: [&str; NX] =
    ["V", "gamma", "alpha", "Q", "h", "phi", "phi_dot", "eta1", "eta1_dot", "eta2", "eta2_dot", "eta3", "eta3_dot"];
pub const INPUT_NAMES: [&str; NU] = ["phi_c", "delta_e"];

/// State indices.
pub mod ix {
    pub const V: usize = 0;
    pub const GAMMA: usize = 1;
    pub const ALPHA: usize = 2;
    pub const Q: usize = 3;
    pub const H: usize = 4;
    pub const PHI: usize = 5;
    pub const PHI_DOT: usize = 6;
    pub const ETA: [usize; 3] = [7, 9, 11];
    pub const ETA_DOT: [usize; 3] = [8, 10, 12];
}

/// Multipliers on the aerodynamic and propulsive coefficients (eq. 4 of the paper: each in
/// [0.9, 1.1]). They act on the truth plant only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uncertainty {
    pub cl: f64,
    pub cd: f64,
    pub cm: f64,
    pub ct: f64,
}

impl Default for Uncertainty {
    fn default() -> Self {
        Uncertainty { cl: 1.0, cd: 1.0, cm: 1.0, ct: 1.0 }
    }
}

impl Uncertainty {
    pub fn as_array(&self) -> [f64; 4] {
        [self.cl, self.cd, self.cm, self.ct]
    }
    pub fn from_array(a: [f64; 4]) -> Self {
        Uncertainty { cl: a[0], cd: a[1], cm: a[2], ct: a[3] }
    }
}

/// Forces per foot of span (lbf/ft), pitching moment (lbf ft/ft), generalized forces.
#[derive(Clone, Copy, Debug)]
pub struct Forces<T> {
    pub lift: T,
    pub drag: T,
    pub thrust: T,
    pub moment: T,
    pub n: [T; 3],
    pub qbar: T,
}

/// How the control surfaces enter the force model.
#[derive(Clone, Copy, Debug)]
pub struct Surfaces<T> {
    /// Deflection seen by lift and drag; `None` drops the surfaces' lift and drag.
    pub lift_drag: Option<T>,
    /// Deflection seen by the pitching moment and the generalized forces.
    pub moment: T,
}

#[inline(always)]
fn dot3<C: Copy, T: WithCoefficients<C>>(eta: &[T; 3], c: &[C; 3]) -> T {
    eta[0] * c[0] + eta[1] * c[1] + eta[2] * c[2]
}

/// Thrust polynomial sum_k (ct_phi[k] phi + ct[k]) alpha^(3-k), in Horner form.
#[inline(always)]
pub fn thrust_poly<V: PlantCoefficients, T: WithCoefficients<V::C>>(v: &V, alpha: T, phi: T) -> T {
    let (ct_phi, ct) = (v.ct_phi(), v.ct());
    let c = |k: usize| phi * ct_phi[k] + ct[k];
    ((c(0) * alpha + c(1)) * alpha + c(2)) * alpha + c(3)
}

/// Which optional groups of terms a vehicle's force model has: the ones it lacks are
/// exactly zero and are skipped (the rigid parker2007 fit has no elastic coupling, no
/// modal forcing and no canard: about a third of the plant's arithmetic). Skipping a
/// zero term gives the same value as adding it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// The elastic states enter the coefficients (CL_eta, CD_eta, CM_eta, CT_eta).
    pub elastic: bool,
    /// The generalized forces are not identically zero (any N coefficient).
    pub modal: bool,
    /// The canard is ganged to the elevator (k_ec != 0).
    pub canard: bool,
}

impl Coupling {
    pub fn of(v: &Vehicle) -> Coupling {
        let nonzero = |c: &[f64]| c.iter().any(|x| *x != 0.0);
        Coupling {
            elastic: [&v.cl_eta, &v.cd_eta, &v.cm_eta, &v.ct_eta].iter().any(|c| nonzero(&c[..])),
            modal: [&v.n_alpha2, &v.n_alpha, &v.n_de, &v.n_dc, &v.n_0]
                .iter()
                .chain(&v.n_eta.each_ref())
                .any(|c| nonzero(&c[..])),
            canard: v.k_ec != 0.0,
        }
    }
}

/// Curve-fit forces at speed `vel`, altitude `h`, angle of attack `alpha`, fuel ratio `phi`,
/// for a vehicle with the term groups `c` (`Coupling::of(v)`, which the simulator finds
/// once per run); `M` evaluates the density's exponential.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn forces<M: MulAdd, T: Scalar>(
    v: &Vehicle,
    c: Coupling,
    vel: T,
    h: T,
    alpha: T,
    phi: T,
    surf: Surfaces<T>,
    eta: [T; 3],
    unc: &Uncertainty,
) -> Forces<T> {
    forces_by::<M, Vehicle, T, f64>(v, c, vel, h, alpha, phi, surf, eta, &Factors::of(unc))
}

/// A multiplier of the force model: an `f64` for one run, or one per lane for runs side by
/// side (`num::lanes`), whose multipliers differ.
pub trait Factor<T>: Copy {
    /// x times the multiplier.
    fn scale(self, x: T) -> T;
    /// c times the multiplier.
    fn times(self, c: f64) -> Self;
}

impl<T: Scalar> Factor<T> for f64 {
    #[inline(always)]
    fn scale(self, x: T) -> T {
        x * self
    }
    #[inline(always)]
    fn times(self, c: f64) -> f64 {
        c * self
    }
}

impl<const W: usize> Factor<F64xN<W>> for F64xN<W> {
    #[inline(always)]
    fn scale(self, x: F64xN<W>) -> F64xN<W> {
        x * self
    }
    #[inline(always)]
    fn times(self, c: f64) -> F64xN<W> {
        F64xN::splat(c) * self
    }
}

/// The uncertainty multipliers as [`Factor`]s.
#[derive(Clone, Copy, Debug)]
pub struct Factors<U> {
    pub cl: U,
    pub cd: U,
    pub cm: U,
    pub ct: U,
}

impl Factors<f64> {
    #[inline(always)]
    pub fn of(u: &Uncertainty) -> Self {
        Factors { cl: u.cl, cd: u.cd, cm: u.cm, ct: u.ct }
    }
}

/// [`forces`] with multipliers that may differ lane by lane.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
#[allow(clippy::needless_range_loop)] // i is the mode: it indexes every per-mode array
pub fn forces_by<M: MulAdd, V: PlantCoefficients, T: WithCoefficients<V::C>, U: Factor<T>>(
    v: &V,
    c: Coupling,
    vel: T,
    h: T,
    alpha: T,
    phi: T,
    surf: Surfaces<T>,
    eta: [T; 3],
    unc: &Factors<U>,
) -> Forces<T> {
    let rho = ((h + v.neg_h0()) * v.neg_inv_hs()).exp_with::<M>() * v.rho0();
    let qbar = rho * vel * vel * 0.5;
    let a2 = alpha * alpha;
    // The terms are added in one fixed order whichever are present.
    let mut cl = alpha * v.cl_alpha() + v.cl_0();
    let mut cd = a2 * v.cd_alpha2() + alpha * v.cd_alpha() + v.cd_0();
    if c.elastic {
        cl = cl + dot3(&eta, &v.cl_eta());
        cd = cd + dot3(&eta, &v.cd_eta());
    }
    let de = surf.moment;
    let dc = de * v.k_ec();
    if let Some(de) = surf.lift_drag {
        let dc = de * v.k_ec();
        cl = cl + de * v.cl_de();
        cd = cd + de * (de * v.cd_de2() + v.cd_de());
        if c.canard {
            cl = cl + dc * v.cl_dc();
            cd = cd + dc * (dc * v.cd_dc2() + v.cd_dc());
        }
    }
    let mut cm = a2 * v.cm_alpha2() + alpha * v.cm_alpha() + v.cm_0() + de * v.cm_de();
    let mut tp = thrust_poly(v, alpha, phi);
    if c.canard {
        cm = cm + dc * v.cm_dc();
    }
    if c.elastic {
        cm = cm + dot3(&eta, &v.cm_eta());
        tp = tp + dot3(&eta, &v.ct_eta());
    }
    let thrust = unc.ct.scale(if v.thrust_scales_with_qbar() { qbar * tp } else { tp });
    let qs = qbar * v.s();
    let mut n = [T::cst(0.0); 3];
    if c.modal {
        let (n_alpha2, n_alpha, n_de, n_dc, n_eta, n_0) =
            (v.n_alpha2(), v.n_alpha(), v.n_de(), v.n_dc(), v.n_eta(), v.n_0());
        for i in 0..3 {
            let mut ni = a2 * n_alpha2[i] + alpha * n_alpha[i] + de * n_de[i];
            if c.canard {
                ni = ni + dc * n_dc[i];
            }
            if c.elastic {
                ni = ni + dot3(&eta, &n_eta[i]);
            }
            n[i] = qbar * (ni + n_0[i]);
        }
    }
    Forces {
        lift: unc.cl.scale(qs * cl),
        drag: unc.cd.scale(qs * cd),
        thrust,
        moment: thrust * v.z_t() + unc.cm.times(v.cbar()).scale(qs * cm),
        n,
        qbar,
    }
}

/// Rigid-body rates (V', gamma', alpha', Q', h') of eq. (1); `M` evaluates the sines and
/// cosines.
#[inline(always)]
pub fn rigid_rates<M: MulAdd, T: Scalar>(v: &Vehicle, vel: T, gamma: T, alpha: T, q: T, f: &Forces<T>) -> [T; 5] {
    rigid_rates_by::<M, Vehicle, T, f64>(v, Inertia::of(v), vel, gamma, alpha, q, f)
}

/// 1 / m and 1 / Iyy, as [`Factor`]s (per lane for runs side by side).
#[derive(Clone, Copy, Debug)]
pub struct Inertia<U> {
    pub inv_m: U,
    pub inv_iyy: U,
}

impl Inertia<f64> {
    #[inline(always)]
    pub fn of(v: &Vehicle) -> Self {
        Inertia { inv_m: 1.0 / v.m, inv_iyy: 1.0 / v.iyy }
    }
}

/// [`rigid_rates`] with a mass and inertia that may differ lane by lane.
#[inline(always)]
pub fn rigid_rates_by<M: MulAdd, V: PlantCoefficients, T: WithCoefficients<V::C>, U: Factor<T>>(
    v: &V,
    inertia: Inertia<U>,
    vel: T,
    gamma: T,
    alpha: T,
    q: T,
    f: &Forces<T>,
) -> [T; 5] {
    let (sa, ca) = alpha.sin_cos_with::<M>();
    let (sg, cg) = gamma.sin_cos_with::<M>();
    let vdot = inertia.inv_m.scale(f.thrust * ca - f.drag) - sg * v.g();
    let gdot = (inertia.inv_m.scale(f.lift + f.thrust * sa) - cg * v.g()) / vel;
    [vdot, gdot, q - gdot, inertia.inv_iyy.scale(f.moment), vel * sg]
}

/// Fuel-ratio actuator: phi'' = -2 zeta_n omega_n phi' - omega_n^2 (phi - phi_c).
#[inline(always)]
pub fn actuator_accel<V: PlantCoefficients, T: WithCoefficients<V::C>>(v: &V, phi: T, phi_dot: T, phi_c: T) -> T {
    -(phi_dot * v.actuator_damping() + (phi - phi_c) * v.actuator_stiffness())
}

/// Forces of the full (truth) plant at state `x` and inputs `u` = (phi_c, delta_e).
#[inline(always)]
pub fn truth_forces<T: Scalar>(v: &Vehicle, x: &[T; NX], u: &[T; NU], unc: &Uncertainty) -> Forces<T> {
    truth_forces_with::<Unfused, T>(v, Coupling::of(v), x, u, unc)
}

#[inline(always)]
fn truth_forces_with<M: MulAdd, T: Scalar>(
    v: &Vehicle,
    c: Coupling,
    x: &[T; NX],
    u: &[T; NU],
    unc: &Uncertainty,
) -> Forces<T> {
    truth_forces_by::<M, Vehicle, T, f64>(v, c, x, u, &Factors::of(unc))
}

/// The truth plant's forces at state `x` and inputs `u`, with multipliers that may differ
/// lane by lane.
#[inline(always)]
fn truth_forces_by<M: MulAdd, V: PlantCoefficients, T: WithCoefficients<V::C>, U: Factor<T>>(
    v: &V,
    c: Coupling,
    x: &[T; NX],
    u: &[T; NU],
    unc: &Factors<U>,
) -> Forces<T> {
    let eta = [x[ix::ETA[0]], x[ix::ETA[1]], x[ix::ETA[2]]];
    let surf = Surfaces { lift_drag: Some(u[1]), moment: u[1] };
    forces_by::<M, V, T, U>(v, c, x[ix::V], x[ix::H], x[ix::ALPHA], x[ix::PHI], surf, eta, unc)
}

/// Time derivative of the full 13-state plant.
#[inline(always)]
pub fn derivatives<T: Scalar>(v: &Vehicle, x: &[T; NX], u: &[T; NU], unc: &Uncertainty) -> [T; NX] {
    derivatives_with::<Unfused, T>(v, Coupling::of(v), x, u, unc)
}

/// [`derivatives`] with the vehicle's [`Coupling`] known and the kernels evaluated by `M`.
#[inline(always)]
pub fn derivatives_with<M: MulAdd, T: Scalar>(
    v: &Vehicle,
    c: Coupling,
    x: &[T; NX],
    u: &[T; NU],
    unc: &Uncertainty,
) -> [T; NX] {
    let f = truth_forces_with::<M, T>(v, c, x, u, unc);
    let r = rigid_rates::<M, T>(v, x[ix::V], x[ix::GAMMA], x[ix::ALPHA], x[ix::Q], &f);
    assemble(v, x, u, &f, r)
}

/// [`derivatives_with`] with multipliers, mass and inertia that may differ lane by lane
/// (`v`'s own m and Iyy are not used): the batched loop's plant.
#[inline(always)]
pub fn derivatives_by<M: MulAdd, V: PlantCoefficients, T: WithCoefficients<V::C>, U: Factor<T>>(
    v: &V,
    c: Coupling,
    x: &[T; NX],
    u: &[T; NU],
    unc: &Factors<U>,
    inertia: Inertia<U>,
) -> [T; NX] {
    let f = truth_forces_by::<M, V, T, U>(v, c, x, u, unc);
    let r = rigid_rates_by::<M, V, T, U>(v, inertia, x[ix::V], x[ix::GAMMA], x[ix::ALPHA], x[ix::Q], &f);
    assemble(v, x, u, &f, r)
}

/// The 13 rates from the rigid-body rates `r` and the forces' generalized forces.
#[inline(always)]
fn assemble<V: PlantCoefficients, T: WithCoefficients<V::C>>(
    v: &V,
    x: &[T; NX],
    u: &[T; NU],
    f: &Forces<T>,
    r: [T; 5],
) -> [T; NX] {
    let (damping, stiffness) = (v.mode_damping(), v.mode_stiffness());
    let mut dx = [T::cst(0.0); NX];
    dx[..5].copy_from_slice(&r);
    dx[ix::PHI] = x[ix::PHI_DOT];
    dx[ix::PHI_DOT] = actuator_accel(v, x[ix::PHI], x[ix::PHI_DOT], u[0]);
    for i in 0..3 {
        let (e, ed) = (x[ix::ETA[i]], x[ix::ETA_DOT[i]]);
        dx[ix::ETA[i]] = ed;
        dx[ix::ETA_DOT[i]] = f.n[i] - ed * damping[i] - e * stiffness[i];
    }
    dx
}

/// [`derivatives_with`] under exogenous inputs `d` = (d_V, d_gamma, d_Q, w): d_V, d_gamma and
/// d_Q are added to V', gamma' and Q' (so alpha' = Q - gamma' sees d_gamma), and the
/// aerodynamic and propulsive coefficients see alpha + atan(w / V) for a vertical gust of w
/// ft/s (up positive). The small-gust approximation: the forces keep the inertial flight path
/// as their axes.
#[inline(always)]
pub fn derivatives_disturbed<M: MulAdd>(
    v: &Vehicle,
    c: Coupling,
    x: &[f64; NX],
    u: &[f64; NU],
    unc: &Uncertainty,
    d: &[f64; 4],
) -> [f64; NX] {
    // The forces at the gust's angle of attack; the kinematics keep the state's.
    let mut aero = *x;
    aero[ix::ALPHA] += (d[3] / x[ix::V]).atan();
    let f = truth_forces_with::<M, f64>(v, c, &aero, u, unc);
    let mut r = rigid_rates::<M, f64>(v, x[ix::V], x[ix::GAMMA], x[ix::ALPHA], x[ix::Q], &f);
    r[0] += d[0];
    r[1] += d[1];
    r[2] -= d[1];
    r[3] += d[2];
    assemble(v, x, u, &f, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Derivatives against the paper's eq (1), the fuel actuator (docs/paper-deviations.md D3)
    /// and the modes, with Parker et al. (2007)'s curve fits (docs/model-provenance.md; thrust
    /// law D2), evaluated by hand, term by term.
    #[test]
    fn derivatives_match_hand_evaluation() {
        let v = Vehicle::parker2007();
        let (vel, gam, al, q, h, phi, phid) = (7750.0, 0.01, 0.03, 0.002, 86000.0, 0.3, 0.1);
        let (phic, de) = (0.35, 0.2);
        let mut x = [0.0; NX];
        x[..7].copy_from_slice(&[vel, gam, al, q, h, phi, phid]);
        x[7] = 0.1;
        x[8] = -0.2;
        let dx = derivatives(&v, &x, &[phic, de], &Uncertainty::default());

        let rho = 6.7429e-5 * (-(h - 85000.0) / 21358.8f64).exp();
        let qb = 0.5 * rho * vel * vel;
        let cl = 4.6773 * al + 0.76224 * de - 0.018714;
        let cd = 5.8224 * al * al - 0.045315 * al + 0.81993 * de * de + 2.7699e-4 * de + 0.010131;
        let cm = 6.2926 * al * al + 2.1335 * al + 0.18979 - 1.2897 * de;
        let t = (-3.7693e5 * phi - 3.7225e4) * al.powi(3)
            + (2.6814e4 * phi - 1.7277e4) * al.powi(2)
            + (3.5542e4 * phi - 2.4216e3) * al
            + (6.3785e3 * phi - 1.0090e2);
        let (l, d) = (qb * 17.0 * cl, qb * 17.0 * cd);
        let m = 8.36 * t + qb * 17.0 * 17.0 * cm;
        let vdot = (t * al.cos() - d) / 300.0 - 32.17 * gam.sin();
        let gdot = (l + t * al.sin()) / (300.0 * vel) - 32.17 * gam.cos() / vel;
        let expect = [
            vdot,
            gdot,
            q - gdot,
            m / 5.0e5,
            vel * gam.sin(),
            phid,
            -2.0 * 0.7 * 20.0 * phid - 400.0 * (phi - phic),
            -0.2,
            -2.0 * 0.02 * 21.85 * (-0.2) - 21.85f64.powi(2) * 0.1,
        ];
        for (i, e) in expect.iter().enumerate() {
            let err = (dx[i] - e).abs() / e.abs().max(1e-12);
            assert!(err < 1e-12, "state {} ({}): {} vs {}", i, STATE_NAMES[i], dx[i], e);
        }
    }

    /// Skipping the groups a vehicle lacks gives the bits of adding their zero terms, on the
    /// rigid parker2007 fit (nothing coupled) and with the groups switched on one at a time.
    #[test]
    fn skipped_terms_change_nothing() {
        let v = Vehicle::parker2007();
        assert_eq!(Coupling::of(&v), Coupling { elastic: false, modal: false, canard: false });
        let full = Coupling { elastic: true, modal: true, canard: true };
        let mut unif = crate::test_rng::uniform_pm1(0x2545f4914f6cdd1d);
        for _ in 0..1000 {
            let mut x = [0.0; NX];
            x[..7].copy_from_slice(&[
                7700.0 + 500.0 * unif(),
                0.03 * unif(),
                0.03 + 0.05 * unif(),
                0.02 * unif(),
                85000.0 + 5000.0 * unif(),
                0.3 + 0.2 * unif(),
                0.1 * unif(),
            ]);
            for xi in &mut x[7..] {
                *xi = 0.5 * unif();
            }
            let u = [0.3 + 0.2 * unif(), 0.2 * unif()];
            let want = derivatives_with::<Unfused, f64>(&v, full, &x, &u, &Uncertainty::default());
            for c in [
                Coupling::of(&v),
                Coupling { elastic: true, ..Coupling::of(&v) },
                Coupling { modal: true, ..Coupling::of(&v) },
                Coupling { canard: true, ..Coupling::of(&v) },
            ] {
                let got = derivatives_with::<Unfused, f64>(&v, c, &x, &u, &Uncertainty::default());
                for i in 0..NX {
                    assert!(got[i] == want[i], "{c:?} state {}: {} vs {}", STATE_NAMES[i], got[i], want[i]);
                }
            }
        }
    }

    #[test]
    fn uncertainty_multipliers_scale_the_named_forces() {
        let v = Vehicle::parker2007();
        let mut x = [0.0; NX];
        x[..7].copy_from_slice(&[7710.0, 0.0, 0.028, 0.0, 85000.0, 0.27, 0.0]);
        let u = [0.27, 0.22];
        let f0 = truth_forces(&v, &x, &u, &Uncertainty::default());
        let f1 = truth_forces(&v, &x, &u, &Uncertainty { cl: 1.1, cd: 0.9, cm: 1.1, ct: 0.9 });
        assert!((f1.lift / f0.lift - 1.1).abs() < 1e-14);
        assert!((f1.drag / f0.drag - 0.9).abs() < 1e-14);
        assert!((f1.thrust / f0.thrust - 0.9).abs() < 1e-14);
        let aero_m0 = f0.moment - v.z_t * f0.thrust;
        let aero_m1 = f1.moment - v.z_t * f1.thrust;
        assert!((aero_m1 / aero_m0 - 1.1).abs() < 1e-12);
    }
}
