//! Level-flight trim: gamma = 0, Q = 0, every derivative zero, elastic modes at their static
//! deflection. Newton on (alpha, phi, delta_e, eta1..3) with the exact Jacobian (dual numbers).

use nalgebra::{SMatrix, SVector};

use crate::error::{check_finite, invalid, Error, Result};
use crate::num::{Dual, Scalar};
use crate::plant::{derivatives, ix, Uncertainty, NU, NX};
use crate::vehicle::Vehicle;

#[derive(Clone, Debug, PartialEq)]
pub struct Trim {
    pub state: [f64; NX],
    pub inputs: [f64; NU],
    /// Largest absolute state derivative at the solution.
    pub residual: f64,
    pub iterations: usize,
}

const NT: usize = 6;

fn residual<T: Scalar>(v: &Vehicle, vel: f64, h: f64, y: &[T; NT], unc: &Uncertainty) -> ([T; NT], [T; NX]) {
    let (x, u) = assemble(vel, h, y);
    let dx = derivatives(v, &x, &u, unc);
    let r = [dx[ix::V], dx[ix::GAMMA], dx[ix::Q], dx[ix::ETA_DOT[0]], dx[ix::ETA_DOT[1]], dx[ix::ETA_DOT[2]]];
    (r, dx)
}

fn assemble<T: Scalar>(vel: f64, h: f64, y: &[T; NT]) -> ([T; NX], [T; NU]) {
    let z = T::cst(0.0);
    let mut x = [z; NX];
    x[ix::V] = T::cst(vel);
    x[ix::H] = T::cst(h);
    x[ix::ALPHA] = y[0];
    x[ix::PHI] = y[1];
    for i in 0..3 {
        x[ix::ETA[i]] = y[3 + i];
    }
    (x, [y[1], y[2]])
}

/// Trim the truth plant (with uncertainty multipliers `unc`) in level flight at (V, h).
pub fn trim(v: &Vehicle, vel: f64, h: f64, unc: &Uncertainty) -> Result<Trim> {
    check_finite("V", &[vel])?;
    check_finite("h", &[h])?;
    if vel <= 0.0 {
        return Err(invalid("V", format!("must be > 0, got {vel}")));
    }
    let mut y = [1.5f64.to_radians(), 0.25, 10f64.to_radians(), 0.0, 0.0, 0.0];
    let norm = |r: &[f64; NT]| r.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let eval = |y: &[f64; NT]| residual(v, vel, h, y, unc).0;
    let mut r = eval(&y);
    let mut iterations = 0;
    while iterations < 60 && norm(&r) > 1e-13 {
        iterations += 1;
        let yd: [Dual<NT>; NT] = std::array::from_fn(|i| Dual::var(y[i], i));
        let (rd, _) = residual(v, vel, h, &yd, unc);
        let jac = SMatrix::<f64, NT, NT>::from_fn(|i, j| rd[i].d[j]);
        let rhs = SVector::<f64, NT>::from_fn(|i, _| rd[i].v);
        let step = jac.lu().solve(&rhs).ok_or_else(|| Error::Trim {
            message: format!("no level-flight trim at V = {vel} ft/s, h = {h} ft: singular trim Jacobian"),
            residual: norm(&r),
        })?;
        // Damped Newton: halve the step until the residual decreases.
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let trial: [f64; NT] = std::array::from_fn(|i| y[i] - lambda * step[i]);
            let rt = eval(&trial);
            if rt.iter().all(|x| x.is_finite()) && norm(&rt) < norm(&r) {
                y = trial;
                r = rt;
                accepted = true;
                break;
            }
            lambda *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let (x, u) = assemble(vel, h, &y);
    let dx = derivatives(v, &x, &u, unc);
    let res = dx.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let alpha = y[0];
    let env = &v.envelope;
    if res.is_nan() || res > 1e-8 {
        return Err(Error::Trim {
            message: format!("no level-flight trim found at V = {vel} ft/s, h = {h} ft (Newton stalled after {iterations} iterations)"),
            residual: res,
        });
    }
    if alpha < env.alpha_min || alpha > env.alpha_max || y[1] < 0.0 {
        return Err(Error::Trim {
            message: format!(
                "the level-flight trim at V = {vel} ft/s, h = {h} ft has alpha = {:.3} deg, phi = {:.3}: outside the model's domain",
                alpha.to_degrees(), y[1]
            ),
            residual: res,
        });
    }
    Ok(Trim { state: x, inputs: u, residual: res, iterations })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Level-flight trims of parker2007 from an independent fsolve of the same equations
    /// (docs/paper-deviations.md D1 quotes the Case 1 rows).
    #[test]
    fn parker_trims_match_reference_table() {
        let v = Vehicle::parker2007();
        let cases = [
            (7702.0808, 85000.0, 1.644, 0.268, 12.54),
            (7710.0, 85000.0, 1.639, 0.268, 12.53),
            (7810.0, 87000.0, 1.812, 0.265, 12.94),
            (7846.4, 85000.0, 1.554, 0.270, 12.33),
        ];
        for (vel, h, a, phi, de) in cases {
            let t = trim(&v, vel, h, &Uncertainty::default()).unwrap();
            let a_deg = t.state[ix::ALPHA].to_degrees();
            assert!((a_deg - a).abs() < 1e-3 + 5e-4, "alpha {a_deg} vs {a}");
            assert!((t.inputs[0] - phi).abs() < 1e-3, "phi {} vs {phi}", t.inputs[0]);
            assert!((t.inputs[1].to_degrees() - de).abs() < 5e-3, "de {} vs {de}", t.inputs[1].to_degrees());
            assert!(t.residual < 1e-9, "residual {}", t.residual);
        }
    }

    #[test]
    fn impossible_trim_is_a_clear_error() {
        let v = Vehicle::parker2007();
        let e = trim(&v, 1500.0, 85000.0, &Uncertainty::default()).unwrap_err();
        assert!(matches!(e, Error::Trim { .. }), "{e}");
        assert!(trim(&v, f64::NAN, 85000.0, &Uncertainty::default()).is_err());
    }
}
