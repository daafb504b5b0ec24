//! Jacobian linearization of the full plant at any state and input (exact, by dual numbers).

use nalgebra::{Complex, DMatrix, SMatrix};

use crate::error::{check_finite, Result};
use crate::num::Dual;
use crate::plant::{derivatives, ix, Uncertainty, NU, NX};
use crate::vehicle::Vehicle;

pub const NY: usize = 2;
pub const OUTPUT_NAMES: [&str; NY] = ["V", "h"];

#[derive(Clone, Debug)]
pub struct Linearization {
    pub a: SMatrix<f64, NX, NX>,
    pub b: SMatrix<f64, NX, NU>,
    pub c: SMatrix<f64, NY, NX>,
    pub d: SMatrix<f64, NY, NU>,
}

impl Linearization {
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        let a = DMatrix::from_iterator(NX, NX, self.a.iter().copied());
        let mut ev: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
        ev.sort_by(|p, q| {
            p.re.partial_cmp(&q.re)
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(p.im.partial_cmp(&q.im).unwrap_or(std::cmp::Ordering::Equal))
        });
        ev
    }
}

pub fn linearize(v: &Vehicle, x: &[f64; NX], u: &[f64; NU], unc: &Uncertainty) -> Result<Linearization> {
    check_finite("state", x)?;
    check_finite("inputs", u)?;
    const N: usize = NX + NU;
    let xd: [Dual<N>; NX] = std::array::from_fn(|i| Dual::var(x[i], i));
    let ud: [Dual<N>; NU] = std::array::from_fn(|i| Dual::var(u[i], NX + i));
    let f = derivatives(v, &xd, &ud, unc);
    let a = SMatrix::<f64, NX, NX>::from_fn(|i, j| f[i].d[j]);
    let b = SMatrix::<f64, NX, NU>::from_fn(|i, j| f[i].d[NX + j]);
    let mut c = SMatrix::<f64, NY, NX>::zeros();
    c[(0, ix::V)] = 1.0;
    c[(1, ix::H)] = 1.0;
    Ok(Linearization { a, b, c, d: SMatrix::zeros() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::trim;

    #[test]
    fn jacobian_matches_central_differences() {
        let v = Vehicle::parker2007();
        let t = trim(&v, 7702.0808, 85000.0, &Uncertainty::default()).unwrap();
        let mut x = t.state;
        x[ix::GAMMA] = 0.01;
        x[ix::Q] = 0.003;
        x[ix::ETA[0]] = 0.2;
        let u = [0.3, 0.21];
        let unc = Uncertainty::default();
        let lin = linearize(&v, &x, &u, &unc).unwrap();
        for j in 0..NX + NU {
            let scale = [1.0, 1e-4, 1e-4, 1e-4, 1.0, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4][j];
            let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
            if j < NX {
                xp[j] += scale;
                xm[j] -= scale;
            } else {
                up[j - NX] += scale;
                um[j - NX] -= scale;
            }
            let fp = derivatives(&v, &xp, &up, &unc);
            let fm = derivatives(&v, &xm, &um, &unc);
            for i in 0..NX {
                let fd = (fp[i] - fm[i]) / (2.0 * scale);
                let an = if j < NX { lin.a[(i, j)] } else { lin.b[(i, j - NX)] };
                assert!((fd - an).abs() <= 1e-6 * an.abs() + 1e-9, "d f{i}/d{j}: fd {fd} exact {an}");
            }
        }
    }

    #[test]
    fn trim_has_one_unstable_real_short_period_pole() {
        let v = Vehicle::parker2007();
        let t = trim(&v, 7702.0808, 85000.0, &Uncertainty::default()).unwrap();
        let lin = linearize(&v, &t.state, &t.inputs, &Uncertainty::default()).unwrap();
        let unstable: Vec<_> = lin.eigenvalues().into_iter().filter(|e| e.re > 1e-6).collect();
        assert_eq!(unstable.len(), 1, "{unstable:?}");
        assert!(unstable[0].im == 0.0 && (unstable[0].re - 1.69).abs() < 0.02, "{unstable:?}");
    }
}
