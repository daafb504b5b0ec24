//! The output chains of `hosm_red` with `red_chains = "accelerations"` (docs/paper-deviations.md
//! E1): the design model's lower derivatives of V and h, and its drift at the top of each
//! chain, with the accelerations the design model misses added. Linear extended-state
//! observers of the measured V, gamma and Q, with the design model's rates as known input,
//! estimate these accelerations.

use crate::control::Measurement;
use crate::iolin::{design_rhs_with, design_state, ElevatorLift, IoLinearization, ND};
use crate::num::{Jet, MulAdd};
use crate::plant::{ix, Coupling, NX};
use crate::sim::OutOfLine;
use crate::vehicle::Vehicle;

/// The observers of the missing accelerations of V', gamma' and Q' and what they imply.
#[derive(Clone, Debug)]
pub struct AccelerationChains {
    /// Bandwidths (rad/s) of the V, gamma and Q observers (a triple pole at -omega each).
    omega: [f64; 3],
    /// Per channel (y, a, a'): the measured state, the missing acceleration and its rate;
    /// None until the first sample.
    z: Option<[[f64; 3]; 3]>,
    /// The design model's V', gamma', Q' at the last sample, with the deflection applied since.
    f_start: [f64; 3],
    /// The elevator deflection applied since the last sample.
    de: f64,
    /// The corrected drift (V''', h'''' at u = 0) less the design model's, at the last sample.
    df: [f64; 2],
    /// `Coupling::of` the design model, found once: it scans every coefficient group.
    coupling: Coupling,
}

/// The design model's V', gamma' and Q' with the elevator (lift, drag and moment) at `de`;
/// `c` is `Coupling::of(design)`.
#[inline(always)]
fn design_rates(design: &Vehicle, c: Coupling, x: &[f64; ND], de: f64) -> [f64; 3] {
    let r = design_rhs_with::<f64>(design, c, x, [0.0, de], ElevatorLift::Frozen(de));
    [r[0], r[1], r[3]]
}

/// V', V'', h', h'', h''' and the drift (V''', h'''' at u = 0) of the design model at `x`
/// with accelerations a_i + b_i t added to V', gamma' and Q' (and gamma's subtracted from
/// alpha' = Q - gamma'): the Taylor passes of `iolin::taylor` over the augmented right side.
/// `d` = (a_V, a_gamma, a_Q, b_V, b_gamma, b_Q).
pub fn corrected_derivatives(design: &Vehicle, x: &[f64; ND], lift: ElevatorLift, d: [f64; 6]) -> [f64; 7] {
    corrected_derivatives_with(design, Coupling::of(design), x, lift, d)
}

/// [`corrected_derivatives`] with the design model's term groups `cp` (`Coupling::of`).
#[inline(always)]
fn corrected_derivatives_with(
    design: &Vehicle,
    cp: Coupling,
    x: &[f64; ND],
    lift: ElevatorLift,
    d: [f64; 6],
) -> [f64; 7] {
    let mut c = [[0.0; 5]; ND];
    for i in 0..ND {
        c[i][0] = x[i];
    }
    // Pass k knows coefficients 0..=k of x, which fix coefficient k of x' exactly. A jet's
    // coefficient k depends only on its operands' coefficients 0..=k, so pass k runs on jets
    // of k + 1 terms: the bits of 4-term passes at about half their arithmetic.
    corrected_pass::<1>(design, cp, &mut c, lift, &d);
    corrected_pass::<2>(design, cp, &mut c, lift, &d);
    corrected_pass::<3>(design, cp, &mut c, lift, &d);
    corrected_pass::<4>(design, cp, &mut c, lift, &d);
    [c[0][1], 2.0 * c[0][2], c[4][1], 2.0 * c[4][2], 6.0 * c[4][3], 6.0 * c[0][3], 24.0 * c[4][4]]
}

/// Pass N - 1 of `corrected_derivatives`: from coefficients 0..N of the series `c`, its
/// coefficient N (coefficient N - 1 of the augmented right side, over N).
#[inline(always)]
fn corrected_pass<const N: usize>(
    design: &Vehicle,
    cp: Coupling,
    c: &mut [[f64; 5]; ND],
    lift: ElevatorLift,
    d: &[f64; 6],
) {
    let xj: [Jet<N>; ND] = std::array::from_fn(|i| Jet { c: std::array::from_fn(|k| c[i][k]) });
    let acc = |i: usize| Jet::<N> { c: std::array::from_fn(|k| [d[i], d[i + 3]].get(k).copied().unwrap_or(0.0)) };
    let mut dx = design_rhs_with(design, cp, &xj, [0.0, 0.0], lift);
    dx[0] = dx[0] + acc(0);
    dx[1] = dx[1] + acc(1);
    dx[2] = dx[2] - acc(1);
    dx[3] = dx[3] + acc(2);
    for i in 0..ND {
        c[i][N] = dx[i].c[N - 1] / N as f64;
    }
}

impl AccelerationChains {
    /// Observers of bandwidths `omega` (V, gamma, Q) for a run of the design model `design`
    /// starting at the trim's elevator deflection `de0`.
    pub fn new(omega: [f64; 3], de0: f64, design: &Vehicle) -> Self {
        let coupling = Coupling::of(design);
        AccelerationChains { omega, z: None, f_start: [0.0; 3], de: de0, df: [0.0; 2], coupling }
    }

    /// Close the interval that ended at the sample `y` (V, gamma, Q). Over it y' = w + a,
    /// a' = b, b' = 0, with w the design rates at the applied deflection, taken as their mean
    /// at the two ends (error O(dt^3) per step); the prediction is exact for that chain, and
    /// the innovation corrects with dt (3 omega, 3 omega^2, omega^3): the continuous gains of
    /// a triple pole at -omega, to first order in omega dt (0.01 at 1 ms).
    #[inline(always)]
    fn observe(&mut self, y: [f64; 3], f_end: [f64; 3], dt: f64) -> [[f64; 3]; 3] {
        let Some(z) = self.z.as_mut() else {
            return *self.z.insert(std::array::from_fn(|i| [y[i], 0.0, 0.0]));
        };
        for (i, zi) in z.iter_mut().enumerate() {
            let (om, w) = (self.omega[i], 0.5 * (self.f_start[i] + f_end[i]));
            let p = [zi[0] + dt * (zi[1] + w) + 0.5 * dt * dt * zi[2], zi[1] + dt * zi[2], zi[2]];
            let r = y[i] - p[0];
            *zi = [p[0] + 3.0 * om * dt * r, p[1] + 3.0 * om * om * dt * r, p[2] + om.powi(3) * dt * r];
        }
        *z
    }

    /// The output errors at a sample (e_V chain, e_h chain): V and h as measured, their
    /// derivatives from the design model at the measured state with the estimated
    /// accelerations added; `io` is the design model's linearization there with `lift`.
    /// (Inlined into the caller, so that it is compiled with the caller's target features:
    /// the step loops take it through `sim::out_of_line`.)
    #[inline(always)]
    pub fn errors(
        &mut self,
        design: &Vehicle,
        m: &Measurement,
        io: &IoLinearization,
        lift: ElevatorLift,
        dt: f64,
    ) -> ([f64; 3], [f64; 4]) {
        debug_assert_eq!(self.coupling, Coupling::of(design), "the chains' design model is `new`'s");
        let x = design_state(&m.x);
        let f_end = design_rates(design, self.coupling, &x, self.de);
        let z = self.observe([m.x[ix::V], m.x[ix::GAMMA], m.x[ix::Q]], f_end, dt);
        let d = [z[0][1], z[1][1], z[2][1], z[0][2], z[1][2], z[2][2]];
        let y = corrected_derivatives_with(design, self.coupling, &x, lift, d);
        self.df = [y[5] - io.f[0], y[6] - io.f[1]];
        let (rv, rh) = (&m.ref_v, &m.ref_h);
        (
            [m.x[ix::V] - rv[0], y[0] - rv[1], y[1] - rv[2]],
            [m.x[ix::H] - rh[0], y[2] - rh[1], y[3] - rh[2], y[4] - rh[3]],
        )
    }

    /// The corrected drift less the design model's at the last sample (after `errors`): the
    /// part of each chain's top the estimated accelerations explain.
    pub fn drift_correction(&self) -> [f64; 2] {
        self.df
    }

    /// After the control: `de` is applied over the coming interval (inlined for the reason
    /// `errors` is).
    #[inline(always)]
    pub fn hold(&mut self, design: &Vehicle, x: &[f64; NX], de: f64) {
        self.de = de;
        self.f_start = design_rates(design, self.coupling, &design_state(x), de);
    }
}

/// [`AccelerationChains::errors`] as a part of the step, for `sim::out_of_line`: the step
/// loops take it in a function compiled like themselves (as a function of its own it was
/// compiled for the baseline processor). Its arithmetic is unfused in every loop, so its
/// bits do not depend on where it is compiled (tested).
pub(crate) struct ErrorsAt<'a> {
    pub chains: &'a mut AccelerationChains,
    pub design: &'a Vehicle,
    pub m: &'a Measurement,
    pub io: &'a IoLinearization,
    pub lift: ElevatorLift,
    pub dt: f64,
}

impl OutOfLine for ErrorsAt<'_> {
    type Output = ([f64; 3], [f64; 4]);
    #[inline(always)]
    fn run<M: MulAdd>(self) -> Self::Output {
        let ErrorsAt { chains, design, m, io, lift, dt } = self;
        chains.errors(design, m, io, lift, dt)
    }
}

/// [`AccelerationChains::hold`] as a part of the step, like [`ErrorsAt`].
pub(crate) struct HoldAt<'a> {
    pub chains: &'a mut AccelerationChains,
    pub design: &'a Vehicle,
    pub x: &'a [f64; NX],
    pub de: f64,
}

impl OutOfLine for HoldAt<'_> {
    type Output = ();
    #[inline(always)]
    fn run<M: MulAdd>(self) {
        self.chains.hold(self.design, self.x, self.de)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::iolin::tests::test_state;
    use crate::iolin::{design_rhs, io_linearization_generic};

    fn off_trim() -> (Vehicle, [f64; ND]) {
        (Vehicle::parker2007(), test_state())
    }

    /// Taken out of line as the x86-64-v3 loop takes them (`sim::out_of_line` with fused
    /// kernels) or as the baseline loop does, the errors and the hold give the bits of the
    /// plain calls, sample after sample along a moving state.
    #[test]
    fn out_of_line_errors_and_hold_keep_their_bits() {
        use crate::iolin::io_linearization;
        use crate::num::{Fused, Unfused};
        use crate::sim::out_of_line;
        let design = Vehicle::parker2007();
        let (lift, dt) = (ElevatorLift::Frozen(0.2), 1e-3);
        let new = || AccelerationChains::new([20.0, 20.0, 40.0], 0.2, &design);
        let mut chains = [new(), new(), new()];
        for n in 0..200 {
            let mut x = [0.0; NX];
            for (j, v) in test_state().iter().enumerate() {
                x[crate::iolin::DESIGN_STATES[j]] = v * (1.0 + 1e-3 * (n as f64 * 0.37 + j as f64).sin());
            }
            let m = Measurement {
                x,
                ref_v: [x[ix::V] + 1.0, 0.1, 0.0, 0.0, 0.0],
                ref_h: [x[ix::H] - 3.0, 1.0, 0.0, 0.0, 0.0],
                int_e: [0.0; 2],
            };
            let io = io_linearization(&design, &design_state(&x), lift);
            let [a, b, c] = &mut chains;
            let want = a.errors(&design, &m, &io, lift, dt);
            let fused = out_of_line::<Fused, _>(ErrorsAt { chains: b, design: &design, m: &m, io: &io, lift, dt });
            let unfused = out_of_line::<Unfused, _>(ErrorsAt { chains: c, design: &design, m: &m, io: &io, lift, dt });
            assert_eq!(format!("{want:?}"), format!("{fused:?}"), "sample {n}");
            assert_eq!(format!("{want:?}"), format!("{unfused:?}"), "sample {n}");
            let de = 0.2 + 1e-3 * n as f64;
            a.hold(&design, &x, de);
            out_of_line::<Fused, _>(HoldAt { chains: b, design: &design, x: &x, de });
            out_of_line::<Unfused, _>(HoldAt { chains: c, design: &design, x: &x, de });
            assert_eq!(format!("{:?}", chains[0]), format!("{:?}", chains[1]), "sample {n}");
            assert_eq!(format!("{:?}", chains[0]), format!("{:?}", chains[2]), "sample {n}");
        }
    }

    /// The passes on jets of k + 1 terms give the bits of passes on 4-term jets: a jet's
    /// coefficient k depends only on its operands' coefficients 0..=k.
    #[test]
    fn truncated_passes_keep_the_bits_of_full_ones() {
        let full = |v: &Vehicle, x: &[f64; ND], lift: ElevatorLift, d: [f64; 6]| {
            let mut c = [[0.0; 5]; ND];
            for i in 0..ND {
                c[i][0] = x[i];
            }
            let acc = |i: usize| Jet { c: [d[i], d[i + 3], 0.0, 0.0] };
            for k in 0..4 {
                let xj: [Jet<4>; ND] = std::array::from_fn(|i| Jet { c: [c[i][0], c[i][1], c[i][2], c[i][3]] });
                let mut dx = design_rhs(v, &xj, [0.0, 0.0], lift);
                (dx[0], dx[1], dx[2], dx[3]) = (dx[0] + acc(0), dx[1] + acc(1), dx[2] - acc(1), dx[3] + acc(2));
                for i in 0..ND {
                    c[i][k + 1] = dx[i].c[k] / (k + 1) as f64;
                }
            }
            [c[0][1], 2.0 * c[0][2], c[4][1], 2.0 * c[4][2], 6.0 * c[4][3], 6.0 * c[0][3], 24.0 * c[4][4]]
        };
        let mut rng = crate::test_rng::uniform_pm1(7);
        // The flexible vehicle as a design model: every term group of the forces is on.
        let text = include_str!("../../../python/fahv/vehicles/parker2007-flex.toml");
        for v in [Vehicle::parker2007(), Vehicle::from_toml_str(text, "parker2007-flex.toml").unwrap()] {
            for _ in 0..200 {
                let mut x = test_state();
                for xi in x.iter_mut() {
                    *xi *= 1.0 + 0.1 * rng();
                }
                let d: [f64; 6] = std::array::from_fn(|_| 0.5 * rng());
                for lift in [ElevatorLift::Removed, ElevatorLift::Frozen(0.05 * rng())] {
                    let (a, b) = (corrected_derivatives(&v, &x, lift, d), full(&v, &x, lift, d));
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{a:?} vs {b:?} at {x:?}, {d:?}");
                }
            }
        }
    }

    /// With no added acceleration the chain is the design model's (the controller's `io`).
    #[test]
    fn zero_accelerations_give_the_design_models_derivatives() {
        let (v, x) = off_trim();
        let lift = ElevatorLift::Frozen(0.2);
        let io = io_linearization_generic(&v, &x, lift);
        let y = corrected_derivatives(&v, &x, lift, [0.0; 6]);
        let want = [io.v_dot, io.v_ddot, io.h_dot, io.h_ddot, io.h_dddot, io.f[0], io.f[1]];
        for (a, b) in y.iter().zip(want) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }

    /// A constant acceleration a_V adds a_V to V' and its effect through the state to V''
    /// (checked against a central difference of the design model along the corrected flow).
    #[test]
    fn an_added_acceleration_enters_the_chain_through_the_state() {
        let (v, x) = off_trim();
        let lift = ElevatorLift::Frozen(0.2);
        let d = [0.3, 2e-4, 1e-3, 0.0, 0.0, 0.0];
        let y = corrected_derivatives(&v, &x, lift, d);
        let y0 = corrected_derivatives(&v, &x, lift, [0.0; 6]);
        assert!((y[0] - y0[0] - 0.3).abs() < 1e-12);
        // V'' = d/dt V'(x(t)) along x' = f(x) + (a_V, a_gamma, -a_gamma, a_Q, 0, 0, 0).
        let rhs = |x: &[f64; ND]| {
            let mut r = design_rhs::<f64>(&v, x, [0.0, 0.0], lift);
            r[0] += d[0];
            r[1] += d[1];
            r[2] -= d[1];
            r[3] += d[2];
            r
        };
        let eps = 1e-4;
        let f = rhs(&x);
        let step = |s: f64| std::array::from_fn::<f64, ND, _>(|i| x[i] + s * eps * f[i]);
        let vdd = (rhs(&step(1.0))[0] - rhs(&step(-1.0))[0]) / (2.0 * eps);
        assert!((y[1] - vdd).abs() < 1e-6 * (1.0 + vdd.abs()), "{} vs {vdd}", y[1]);
    }

    /// Started on a trajectory of its own model (y' = w + a + b t with w linear in t, which the
    /// mean of the two ends integrates exactly), the observer stays on it: every innovation is
    /// zero to rounding, so no state drifts (the prediction is exact, not first order).
    #[test]
    fn exact_on_the_polynomials_of_its_model() {
        let (dt, om) = (1e-3, 5.0);
        let mut c = AccelerationChains::new([om; 3], 0.0, &Vehicle::parker2007());
        let w = |t: f64| 0.4 - 0.3 * t;
        let (a0, b) = (0.25, 0.05);
        let y = |t: f64| 2.0 + 0.4 * t - 0.15 * t * t + a0 * t + 0.5 * b * t * t;
        c.z = Some([[y(0.0), a0, b]; 3]);
        for k in 1..=5000 {
            let t = k as f64 * dt;
            c.f_start = [w(t - dt); 3];
            let z = c.observe([y(t); 3], [w(t); 3], dt)[0];
            let want = [y(t), a0 + b * t, b];
            for (i, (zi, wi)) in z.iter().zip(want).enumerate() {
                assert!((zi - wi).abs() <= 1e-12 * (1.0 + wi.abs()), "step {k}, state {i}: {zi} vs {wi}");
            }
        }
    }

    /// The update is linear in the measurements and the known rates: the observer of a sum
    /// of two signals is the sum of their observers (to rounding), so the observed acceleration
    /// of -y is the mirror of y's and a bounded innovation moves the state by a bounded step.
    #[test]
    fn linear_and_odd() {
        let (dt, om) = (1e-3, [5.0, 5.0, 10.0]);
        let signal = |t: f64| [((1.3 * t).sin(), (0.5 * t).cos()), (0.2 * t * t - (0.7 * t).cos(), -0.1 * t)];
        // Observers of signal 0, signal 1, their sum and signal 0 mirrored: (y, w) of each.
        let of = |t: f64| {
            let [(ya, wa), (yb, wb)] = signal(t);
            [(ya, wa), (yb, wb), (ya + yb, wa + wb), (-ya, -wa)]
        };
        let mut obs: [AccelerationChains; 4] =
            std::array::from_fn(|_| AccelerationChains::new(om, 0.0, &Vehicle::parker2007()));
        for k in 0..4000 {
            let t = k as f64 * dt;
            let z: [[[f64; 3]; 3]; 4] = std::array::from_fn(|j| {
                obs[j].f_start = [of(t - dt)[j].1; 3];
                obs[j].observe([of(t)[j].0; 3], [of(t)[j].1; 3], dt)
            });
            let flat = |j: usize| z[j].iter().flatten().copied().collect::<Vec<f64>>();
            let (a, b, sum, neg) = (flat(0), flat(1), flat(2), flat(3));
            for i in 0..a.len() {
                let want = a[i] + b[i];
                assert!((sum[i] - want).abs() <= 1e-9 * (1.0 + want.abs()), "{k} {i}: {} vs {want}", sum[i]);
                assert_eq!(neg[i], -a[i], "{k} {i}");
            }
        }
    }

    /// The observers recover a ramp of acceleration exactly in the limit: y' = w + a0 + a1 t
    /// with a known, varying w.
    #[test]
    fn the_observer_follows_a_ramp_of_acceleration() {
        let (dt, om) = (1e-3, 5.0);
        let mut c = AccelerationChains::new([om; 3], 0.0, &Vehicle::parker2007());
        let w = |t: f64| 0.5 * (2.0 * t).sin();
        let (a0, a1) = (0.3, -0.02);
        // y(t) = int w + a0 t + a1 t^2 / 2, y(0) = 1.
        let y = |t: f64| 1.0 + 0.25 * (1.0 - (2.0 * t).cos()) + a0 * t + 0.5 * a1 * t * t;
        c.observe([y(0.0); 3], [0.0; 3], dt);
        for k in 1..=20_000 {
            let t = k as f64 * dt;
            c.f_start = [w(t - dt); 3];
            c.observe([y(t); 3], [w(t); 3], dt);
        }
        let z = c.z.unwrap()[0];
        let t = 20.0;
        assert!((z[1] - (a0 + a1 * t)).abs() < 1e-6, "{z:?}");
        assert!((z[2] - a1).abs() < 1e-6, "{z:?}");
    }
}
