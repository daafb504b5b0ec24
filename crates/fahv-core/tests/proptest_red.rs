//! Properties of hosm_red's differentiator step (docs/paper-deviations.md E1) over random
//! states, gains, samples and steps: finite, odd, and a bounded step: the implicit
//! correction never overshoots, so the output error after a sample has the sign of the
//! predicted error (or is zero) and is no larger.

use fahv_core::red::Red;
use proptest::prelude::*;

fn state() -> impl Strategy<Value = [f64; 5]> {
    prop::array::uniform5(-1e3..1e3f64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn one_step_is_finite_odd_and_never_overshoots(
        z0 in state(), w in prop::array::uniform5(-50.0..50.0f64),
        lipschitz in 0.01..1e3f64, y in -2e3..2e3f64, dt in 1e-5..1e-1f64,
    ) {
        let (mut a, mut b) = (Red::<5>::new(lipschitz, z0), Red::<5>::new(lipschitz, z0.map(|v| -v)));
        a.step_implicit(y, w, dt);
        b.step_implicit(-y, w.map(|v| -v), dt);
        for i in 0..5 {
            prop_assert!(a.z[i].is_finite(), "z[{}] = {}", i, a.z[i]);
            prop_assert!((a.z[i] + b.z[i]).abs() <= 1e-12 * (1.0 + a.z[i].abs()), "not odd at {}", i);
        }
        let sigma = a.z[0] - y;
        // The predicted error: with a vanishing gain the step is the exact prediction alone.
        let mut pred = Red::<5>::new(1e-300, z0);
        pred.step_implicit(y, w, dt);
        let r = pred.z[0] - y;
        prop_assert!(sigma * r >= 0.0, "sigma {} against the predicted error {}", sigma, r);
        prop_assert!(sigma.abs() <= r.abs() * (1.0 + 1e-12) + 1e-9, "sigma {} > {}", sigma, r);
    }
}
