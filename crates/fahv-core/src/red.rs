//! Levant's robust exact differentiator (RED) of a measured output with a known input at the
//! top of its chain: an extension beyond the paper (docs/paper-deviations.md, E1).
//!
//! For y with y^(r) = w_(r-1)(t) + Delta(t), w known and |Delta''| <= L, the observer of
//! order n = r + 1 has states z_0..z_n with z_i -> y^(i) for i < r, z_r -> Delta,
//! z_n -> Delta'. Known inputs may also enter lower levels (w_i at level i: then z_(i+1)
//! estimates y^(i+1) less the known part). In the non-recursive form (Levant 2003, Int. J.
//! Control 76, 924-941), sigma = z_0 - y,
//!   z_i' = -c_i [sigma]^((n-i)/(n+1)) + z_(i+1) + w_i,
//!   z_n' = -c_n sgn(sigma),
//! with c_0 = l_n L^(1/(n+1)), c_i = l_(n-i) L^(1/(n+1-i)) c_(i-1)^((n-i)/(n+1-i)), c_n = l_0 L
//! from the recursive gains l_0..l_n. For r = 1 this is the paper's SMDO (eqs 26-28).
//!
//! It is advanced by implicit Euler with the set-valued sign (Acary & Brogliato 2010), as the
//! SMDO is (D22): every right-hand side at the interval's end. Eliminating z_1+..z_n+ leaves
//! one scalar equation in sigma+, solved exactly (see `step_implicit`).

/// Recursive gains l_0..l_5 of Levant (2003) for differentiators up to order 5.
pub const LEVANT_LAMBDA: [f64; 6] = [1.1, 1.5, 2.0, 3.0, 5.0, 8.0];

/// One differentiator with `N` = n + 1 states; known inputs enter levels 0..N - 3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Red<const N: usize> {
    pub z: [f64; N],
    /// Non-recursive gains c_0..c_n.
    c: [f64; N],
    /// Known inputs w_i held over the current interval, awaiting its end sample.
    held: Option<[f64; N]>,
}

impl<const N: usize> Red<N> {
    /// Order n = N - 1, Lipschitz bound `lipschitz` of Delta'', Levant's gains; started at
    /// `z0` (the first sample and, for the derivatives, whatever the caller knows).
    pub fn new(lipschitz: f64, z0: [f64; N]) -> Self {
        let n = N - 1;
        let mut c = [0.0; N];
        c[0] = LEVANT_LAMBDA[n] * lipschitz.powf(1.0 / (n as f64 + 1.0));
        for i in 1..n {
            let k = (n + 1 - i) as f64;
            c[i] = LEVANT_LAMBDA[n - i] * lipschitz.powf(1.0 / k) * c[i - 1].powf((k - 1.0) / k);
        }
        c[n] = LEVANT_LAMBDA[0] * lipschitz;
        Red { z: z0, c, held: None }
    }

    /// A new sample `y`, `dt` after the previous one: closes the interval that just ended.
    #[inline(always)]
    pub fn sample(&mut self, y: f64, dt: f64) {
        if let Some(w) = self.held.take() {
            self.step_implicit(y, w, dt);
        }
    }

    /// A known jump of the derivatives at this sample (the input changed): z += dz.
    #[inline(always)]
    pub fn jump(&mut self, dz: [f64; N]) {
        for (z, d) in self.z.iter_mut().zip(dz) {
            *z += d;
        }
    }

    /// The known inputs `w` (w_i at level i; the last two are unused) that hold from now
    /// until the next sample.
    #[inline(always)]
    pub fn hold(&mut self, w: [f64; N]) {
        self.held = Some(w);
    }

    /// One interval: `y` is the sample at its end, `w` the known input held over it. The
    /// chain of integrators is advanced exactly (Taylor weights t_k = dt^k / k!), and the
    /// correction terms, held over the interval, are taken at its end (implicit, with the
    /// set-valued sign). With sigma = z_0+ - y and u = |sigma|^(1/(n+1)) that is one equation
    ///   sigma + sum_(j<n) t_(j+1) c_j [sigma]^((n-j)/(n+1)) + t_(n+1) c_n Sgn(sigma) = r,
    /// r the exact prediction of z_0 minus y, whose left side is strictly increasing:
    /// sigma = 0 when |r| <= t_(n+1) c_n, else u is the positive root of a polynomial with
    /// positive coefficients. A polynomial y of degree <= n with constant w is followed
    /// exactly (the prediction is exact and every correction vanishes).
    #[inline(always)]
    pub fn step_implicit(&mut self, y: f64, w: [f64; N], dt: f64) {
        let n = N - 1;
        // t[k] = dt^k / k!, k = 0..=N.
        let mut t = [1.0; 8];
        for k in 1..=N {
            t[k] = t[k - 1] * dt / k as f64;
        }
        let mut pred = [0.0; N];
        for (i, p) in pred.iter_mut().enumerate() {
            *p = (i..N).map(|j| t[j - i] * self.z[j]).sum::<f64>();
            *p += (i..N - 2).map(|k| t[k - i + 1] * w[k]).sum::<f64>();
        }
        let r = pred[0] - y;
        // coef[j]: the coefficient of u^(n-j) (j < n) and of Sgn (j = n).
        let coef: [f64; N] = std::array::from_fn(|j| t[j + 1] * self.c[j]);
        let dead = coef[n];
        let (u, sgn) = if r.abs() <= dead {
            (0.0, if dead > 0.0 { r / dead } else { 0.0 })
        } else {
            (positive_root::<N>(&coef, r.abs() - dead), r.signum())
        };
        // g_j = [sigma]^((n-j)/(n+1)) = u^(n-j) sgn, g_n = Sgn.
        let g: [f64; N] = std::array::from_fn(|j| if j == n { sgn } else { u.powi((n - j) as i32) * sgn });
        for i in 1..N {
            self.z[i] = pred[i] - (i..N).map(|j| t[j - i + 1] * self.c[j] * g[j]).sum::<f64>();
        }
        self.z[0] = y + u.powi(N as i32) * sgn;
    }
}

/// The positive root u of u^N + sum_(k<N-1) a_k u^(N-1-k) = c (a_k >= 0, c > 0), by Newton's
/// method from above: each term alone bounds u and the polynomial is convex on u > 0, so the
/// iterates decrease monotonically; it stops when they stop decreasing.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN stops the iteration too
fn positive_root<const N: usize>(a: &[f64; N], c: f64) -> f64 {
    let deg = |k: usize| (N - 1 - k) as i32; // degree of a_k's term
    let mut u = c.powf(1.0 / N as f64);
    for (k, ak) in a.iter().enumerate().take(N - 1) {
        if *ak > 0.0 {
            u = u.min((c / ak).powf(1.0 / deg(k) as f64));
        }
    }
    for _ in 0..200 {
        let (mut f, mut df) = (u.powi(N as i32) - c, N as f64 * u.powi(N as i32 - 1));
        for (k, ak) in a.iter().enumerate().take(N - 1) {
            let d = deg(k);
            f += ak * u.powi(d);
            df += ak * d as f64 * u.powi(d - 1);
        }
        if !(f > 0.0 && df > 0.0) {
            break;
        }
        let next = u - f / df;
        if !(next < u) {
            break;
        }
        u = next.max(0.0);
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Run the differentiator on y(t) with y^(r) = w + Delta; returns the worst errors of
    /// each state after `settle` s (states against y, y', .., Delta, Delta').
    fn track<const N: usize>(
        y: &dyn Fn(f64, usize) -> f64,
        w: &dyn Fn(f64) -> f64,
        l: f64,
        dt: f64,
        t_end: f64,
        settle: f64,
    ) -> [f64; N] {
        let r = N - 2;
        let mut o = Red::<N>::new(l, std::array::from_fn(|i| if i == 0 { y(0.0, 0) } else { 0.0 }));
        let mut worst = [0.0f64; N];
        let steps = (t_end / dt) as usize;
        for k in 0..=steps {
            let t = k as f64 * dt;
            o.sample(y(t, 0), dt);
            if t >= settle {
                for (i, wi) in worst.iter_mut().enumerate() {
                    // z_i -> y^(i) for i < r; z_r -> Delta = y^(r) - w; z_(r+1) -> Delta'.
                    let truth = match i {
                        i if i < r => y(t, i),
                        i if i == r => y(t, r) - w(t),
                        _ => y(t, r + 1) - (w(t + 1e-6) - w(t - 1e-6)) / 2e-6,
                    };
                    *wi = wi.max((o.z[i] - truth).abs());
                }
            }
            o.hold(std::array::from_fn(|i| if i == N - 3 { w(t) } else { 0.0 }));
        }
        worst
    }

    /// A polynomial of the differentiator's order with a constant known input and a linear
    /// Delta (Delta'' = 0) is followed exactly from an exact start: the errors stay at the
    /// rounding floor eps^((n+1-i)/(n+1)) that any differentiator of y has (Levant 2003),
    /// far below the O(dt) lag a backward-Euler chain would add (dt y''/2 = 6e-4 here).
    #[test]
    fn exact_on_polynomials_of_its_order() {
        let dt = 1e-3;
        // r = 3, n = 4: y''' = w + Delta with w = 0.7, Delta = 0.5 + 0.2 t.
        let y = |t: f64, i: usize| match i {
            0 => 1.2 * t.powi(3) / 6.0 + 0.2 * t.powi(4) / 24.0 + 3.0 * t - 1.0,
            1 => 1.2 * t * t / 2.0 + 0.2 * t.powi(3) / 6.0 + 3.0,
            2 => 1.2 * t + 0.2 * t * t / 2.0,
            3 => 1.2 + 0.2 * t,
            _ => 0.2,
        };
        let mut o = Red::<5>::new(3.0, [y(0.0, 0), y(0.0, 1), y(0.0, 2), 0.5, 0.2]);
        let eps = 4.0 * f64::EPSILON * (1.0 + y(2.0, 0).abs());
        for k in 1..=2000 {
            let t = k as f64 * dt;
            o.hold([0.0, 0.0, 0.7, 0.0, 0.0]);
            o.sample(y(t, 0), dt);
            let want = [y(t, 0), y(t, 1), y(t, 2), 0.5 + 0.2 * t, 0.2];
            for (i, (z, w)) in o.z.iter().zip(want).enumerate() {
                let floor = 10.0 * 3.0f64.powf(i as f64 / 5.0) * eps.powf((5 - i) as f64 / 5.0);
                assert!((z - w).abs() <= floor, "{k} z{i}: {z} vs {w} (floor {floor:e})");
            }
        }
    }

    /// A smooth disturbance on the top of a chain of order 3 (the V channel): from any
    /// start every level converges in finite time and Delta is estimated to the accuracy
    /// the step allows.
    #[test]
    fn converges_in_finite_time() {
        let dz = |t: f64| 0.2 + 0.5 * (0.5 * t).sin();
        let w = |t: f64| 0.3 * (0.2 * t).cos();
        // y''' = w + Delta, zero initial derivatives, in closed form.
        let y = move |t: f64, i: usize| -> f64 {
            match i {
                4 => -0.06 * (0.2 * t).sin() + 0.25 * (0.5 * t).cos(),
                3 => w(t) + dz(t),
                2 => 1.5 * (0.2 * t).sin() + 0.2 * t + 1.0 - (0.5 * t).cos(),
                1 => -7.5 * (0.2 * t).cos() + 7.5 + 0.1 * t * t + t - 2.0 * (0.5 * t).sin(),
                _ => {
                    -37.5 * (0.2 * t).sin() + 7.5 * t + 0.1 / 3.0 * t.powi(3) + 0.5 * t * t + 4.0 * (0.5 * t).cos()
                        - 4.0
                }
            }
        };
        let worst = track::<5>(&y, &w, 3.0, 1e-3, 40.0, 20.0);
        assert!(worst[1] < 1e-7 && worst[2] < 1e-5 && worst[3] < 1e-3 && worst[4] < 5e-2, "{worst:?}");
    }

    /// Homogeneity: time scaled by k and y by k^(n+1) (the error system's weights), with the
    /// step scaled by k, give the same trajectory with z_i scaled by k^(n+1-i).
    #[test]
    fn homogeneity_scaling() {
        let k = 2.0f64;
        let (dt, l) = (1e-3, 5.0);
        let y = |t: f64| (1.3 * t).sin() + 0.1 * t * t;
        let w = |t: f64| 0.4 * (0.7 * t).cos();
        let mut a = Red::<6>::new(l, [y(0.0), 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut b = Red::<6>::new(l, [k.powi(6) * y(0.0), 0.0, 0.0, 0.0, 0.0, 0.0]);
        for s in 1..4000 {
            let t = s as f64 * dt;
            a.hold([0.0, 0.0, 0.0, w(t - dt), 0.0, 0.0]);
            b.hold([0.0, 0.0, 0.0, k * k * w(t - dt), 0.0, 0.0]); // w enters y^(4): weight k^2
            a.sample(y(t), dt);
            b.sample(k.powi(6) * y(t), k * dt);
            for i in 0..6 {
                let want = k.powi(6 - i as i32) * a.z[i];
                assert!((b.z[i] - want).abs() <= 1e-9 * (1.0 + want.abs()), "{s} z{i}: {} vs {want}", b.z[i]);
            }
        }
    }

    /// Odd symmetry and a bounded step: the observer of -y is the mirror of that of y.
    #[test]
    fn odd_and_finite() {
        let mut a = Red::<6>::new(10.0, [1.0, 0.5, 0.0, 0.0, 0.0, 0.0]);
        let mut b = Red::<6>::new(10.0, [-1.0, -0.5, 0.0, 0.0, 0.0, 0.0]);
        for k in 0..3000 {
            let y = (k as f64 * 0.01).sin() * 3.0;
            a.sample(y, 1e-3);
            b.sample(-y, 1e-3);
            a.hold([0.0, 0.0, 0.0, 0.2, 0.0, 0.0]);
            b.hold([0.0, 0.0, 0.0, -0.2, 0.0, 0.0]);
            for i in 0..6 {
                assert!(a.z[i].is_finite() && (a.z[i] + b.z[i]).abs() <= 1e-9 * (1.0 + a.z[i].abs()));
            }
        }
    }
}
