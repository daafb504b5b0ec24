//! Property tests of the homogeneous-power functions: `spow`, Hong's law and the SMDO rate,
//! with zero, subnormal, huge and non-finite inputs.

use fahv_core::discretization::Discretization;
use fahv_core::hosm::{implicit_controls, spow, HongLaw, HongState};
use fahv_core::num::Unfused;
use fahv_core::smdo::{Smdo, SmdoGains};
use fahv_core::Error;
use proptest::prelude::*;

/// Any finite f64, with zero, subnormals, tiny and huge magnitudes over-represented.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1e3f64..1e3,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => prop_oneof![Just(f64::MIN_POSITIVE), Just(5e-324), Just(-5e-324), Just(1e-310), Just(-2.2e-308)],
        1 => prop_oneof![Just(f64::MAX), Just(-f64::MAX), Just(1e308), Just(-1e300), Just(1e200)],
        2 => any::<f64>().prop_filter("finite", |x| x.is_finite()),
    ]
}

/// Any f64, NaN and infinities included.
fn anything() -> impl Strategy<Value = f64> {
    prop_oneof![4 => finite(), 1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]]
}

fn law() -> impl Strategy<Value = HongLaw> {
    (1usize..=4, prop::collection::vec(1e-3f64..20.0, 4), 0.01f64..0.99).prop_map(|(r, g, frac)| {
        let p = -frac / r as f64; // p in (-1/r, 0)
        HongLaw::new(&g[..r], p).expect("valid gains")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn spow_is_odd_finite_and_bounded(x in finite(), k in 1e-3f64..1.0) {
        let y = spow(x, k);
        prop_assert!(y.is_finite(), "spow({x}, {k}) = {y}");
        prop_assert!(spow(-x, k) == -y);
        // |x|^k with 0 < k < 1 lies between |x| and 1.
        prop_assert!(y.abs() <= x.abs().max(1.0));
        prop_assert!(y.abs() >= x.abs().min(1.0) * (1.0 - 1e-15) || x.abs() < 1e-300);
        prop_assert!(x == 0.0 || y.signum() == x.signum());
        prop_assert!(x != 0.0 || y == 0.0);
    }

    #[test]
    fn spow_is_monotone(a in -1e6f64..1e6, b in -1e6f64..1e6, k in 0.05f64..3.0) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(spow(lo, k) <= spow(hi, k));
    }

    #[test]
    fn spow_never_panics(x in anything(), k in anything()) {
        let y = spow(x, k);
        prop_assert!(!x.is_nan() || k == 0.0 || y.is_nan());
    }

    // Up to 1e300 only: w_1 = -l |z|^(1+p) itself exceeds f64::MAX for |z| near f64::MAX when
    // p -> 0- and l > MAX^(-p) (e.g. p = -0.0025, l > 5.9), so no implementation can be finite there.
    #[test]
    fn hong_law_is_finite_for_finite_inputs(law in law(), z in prop::collection::vec(finite().prop_map(|x| x.clamp(-1e300, 1e300)), 4)) {
        let w = law.virtual_controls(&z);
        for k in 0..law.r {
            prop_assert!(w[k].is_finite(), "r = {}, p = {}, z = {z:?} -> w = {w:?}", law.r, law.p);
        }
    }

    #[test]
    fn hong_law_is_odd(law in law(), z in prop::collection::vec(finite(), 4)) {
        let neg: Vec<f64> = z.iter().map(|v| -v).collect();
        let (w, wn) = (law.virtual_controls(&z), law.virtual_controls(&neg));
        for k in 0..law.r {
            prop_assert!(wn[k] == -w[k] || (w[k].is_nan() && wn[k].is_nan()), "{z:?}: {w:?} vs {wn:?}");
        }
    }

    #[test]
    fn hong_law_is_zero_only_at_the_origin_of_its_chain(law in law()) {
        prop_assert_eq!(law.control(&[0.0; 4]), 0.0);
        prop_assert_eq!(law.control(&[-0.0; 4]), 0.0);
    }

    /// Homogeneity: w_k(eps^q_1 z_1, .., eps^q_r z_r) = eps^q_{k+1} w_k(z), q_k = 1 + (k-1) p.
    #[test]
    fn hong_law_is_homogeneous(law in law(), z in prop::collection::vec(-10.0f64..10.0, 4), eps in 0.1f64..10.0) {
        let q = |k: usize| 1.0 + (k as f64 - 1.0) * law.p;
        let zd: Vec<f64> = (0..4).map(|i| eps.powf(q(i + 1)) * z[i]).collect();
        let (w, wd) = (law.virtual_controls(&z), law.virtual_controls(&zd));
        for k in 0..law.r {
            let want = eps.powf(q(k + 2)) * w[k];
            // Rounding grows where the differences inside the law nearly cancel: compare with
            // the size of the terms, not only of the result.
            let scale = eps.powf(q(k + 2)) * (w[k].abs() + law.gains[k] * (1.0 + z.iter().fold(0.0f64, |m, v| m.max(v.abs()))).powf(2.0));
            prop_assert!((wd[k] - want).abs() <= 1e-9 * scale, "k = {k}: {} vs {want}", wd[k]);
        }
    }

    #[test]
    fn hong_law_never_panics_on_non_finite(law in law(), z in prop::collection::vec(anything(), 4)) {
        let _ = law.virtual_controls(&z);
    }

    #[test]
    fn hong_law_rejects_bad_parameters(g in prop::collection::vec(anything(), 0..6), p in anything()) {
        match HongLaw::new(&g, p) {
            Ok(l) => {
                prop_assert!((1..=4).contains(&l.r));
                prop_assert!(p < 0.0 && 1.0 + l.r as f64 * p > 0.0);
                prop_assert!(g.iter().all(|v| v.is_finite() && *v > 0.0));
            }
            Err(Error::Invalid { field, message, .. }) => {
                prop_assert!((field == "gains" || field == "p") && !message.is_empty(), "{field}: {message}")
            }
            Err(e) => prop_assert!(false, "not an invalid-input error: {e}"),
        }
    }

    #[test]
    fn smdo_rate_is_finite_for_bounded_inputs(
        z in prop::collection::vec(-1e100f64..1e100, 3), s in -1e100f64..1e100, a in -1e100f64..1e100,
        u in -1e100f64..1e100, l in 1e-6f64..1e3, lam in prop::collection::vec(1e-3f64..10.0, 3),
    ) {
        let o = Smdo::at(SmdoGains { lipschitz: l, lambda: [lam[0], lam[1], lam[2]] }, [z[0], z[1], z[2]]);
        let r = o.rate(s, a, u);
        prop_assert!(r.iter().all(|v| v.is_finite()), "{r:?}");
        // The top observer state moves by the discontinuous injection only.
        prop_assert!(r[2] == 0.0 || (r[2].abs() - lam[2] * l).abs() <= 1e-12 * lam[2] * l);
    }

    #[test]
    fn smdo_rate_has_no_nan_for_finite_inputs(
        z in prop::collection::vec(finite(), 3), s in finite(), a in finite(), u in finite(),
        l in 1e-6f64..1e3, lam in prop::collection::vec(1e-3f64..10.0, 3),
    ) {
        let o = Smdo::at(SmdoGains { lipschitz: l, lambda: [lam[0], lam[1], lam[2]] }, [z[0], z[1], z[2]]);
        let r = o.rate(s, a, u);
        prop_assert!(r.iter().all(|v| !v.is_nan()), "{o:?} s={s} a={a} u={u} -> {r:?}");
    }

    #[test]
    fn smdo_rate_is_odd(
        z in prop::collection::vec(-1e6f64..1e6, 3), s in -1e6f64..1e6, a in -1e6f64..1e6, u in -1e6f64..1e6,
    ) {
        let o = Smdo::at(SmdoGains::paper(), [z[0], z[1], z[2]]);
        let on = Smdo::at(SmdoGains::paper(), [-z[0], -z[1], -z[2]]);
        let (r, rn) = (o.rate(s, a, u), on.rate(-s, -a, -u));
        for i in 0..3 {
            prop_assert!(rn[i] == -r[i], "{i}: {r:?} vs {rn:?}");
        }
    }

    #[test]
    fn smdo_rate_never_panics(
        z in prop::collection::vec(anything(), 3), s in anything(), a in anything(), u in anything(),
        l in anything(), lam in prop::collection::vec(anything(), 3),
    ) {
        let o = Smdo::at(SmdoGains { lipschitz: l, lambda: [lam[0], lam[1], lam[2]] }, [z[0], z[1], z[2]]);
        let _ = o.rate(s, a, u);
    }

    #[test]
    fn implicit_hong_law_is_odd_and_between_zero_and_the_explicit_law(
        law in law(), z in prop::collection::vec(-1e6f64..1e6, 4), dt in prop_oneof![Just(1e-3), 1e-6f64..1.0],
    ) {
        let w = law.control_implicit(&z, dt);
        let we = law.control(&z);
        prop_assert!(w.is_finite(), "{law:?} {z:?} dt={dt}: {w}");
        prop_assert!(w * we >= 0.0 && w.abs() <= we.abs() * (1.0 + 1e-12), "{z:?} dt={dt}: {w} vs explicit {we}");
        let neg: Vec<f64> = z.iter().map(|x| -x).collect();
        prop_assert!(law.control_implicit(&neg, dt) == -w);
    }

    #[test]
    fn implicit_hong_law_never_panics(law in law(), z in prop::collection::vec(anything(), 4), dt in anything()) {
        let _ = law.control_implicit(&z, dt);
    }

    /// Two laws evaluated together give each law's own bits (NaN for NaN), whatever the inputs.
    #[test]
    fn laws_evaluated_together_match_each_alone(
        a in law(), b in law(), za in prop::collection::vec(anything(), 4), zb in prop::collection::vec(anything(), 4),
        dt in prop_oneof![Just(1e-3), anything()],
    ) {
        let both = implicit_controls::<Unfused, 2>([&a, &b], [&mut HongState::default(), &mut HongState::default()], [&za, &zb], dt);
        let alone = [a.control_implicit(&za, dt), b.control_implicit(&zb, dt)];
        for (x, y) in both.iter().zip(alone) {
            prop_assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{both:?} vs {alone:?}");
        }
    }

    #[test]
    fn implicit_smdo_step_is_finite_and_odd(
        z in prop::collection::vec(-1e6f64..1e6, 3), s in -1e6f64..1e6, a in -1e6f64..1e6, u in -1e6f64..1e6,
        dt in prop_oneof![Just(1e-3), 1e-6f64..0.1], l in 1e-3f64..1e3,
    ) {
        let g = SmdoGains { lipschitz: l, lambda: [1.5, 1.3, 1.1] };
        let mut o = Smdo::at(g, [z[0], z[1], z[2]]).stepped(Discretization::Implicit);
        let mut on = Smdo::at(g, [-z[0], -z[1], -z[2]]).stepped(Discretization::Implicit);
        o.step_implicit(s, a, u, dt);
        on.step_implicit(-s, -a, -u, dt);
        prop_assert!(o.z.iter().all(|v| v.is_finite()), "{o:?}");
        for i in 0..3 {
            prop_assert!(on.z[i] == -o.z[i], "{i}: {:?} vs {:?}", o.z, on.z);
        }
        // The sign's value lies in [-1, 1]: zeta_2 moves by at most dt lambda_2 L.
        prop_assert!((o.z[2] - z[2]).abs() <= dt * 1.1 * l * (1.0 + 1e-12) + 1e-12 * z[2].abs());
    }

    #[test]
    fn implicit_smdo_step_never_panics(
        z in prop::collection::vec(anything(), 3), s in anything(), a in anything(), u in anything(), dt in anything(),
    ) {
        let mut o = Smdo::at(SmdoGains::paper(), [z[0], z[1], z[2]]).stepped(Discretization::Implicit);
        o.step_implicit(s, a, u, dt);
    }
}
