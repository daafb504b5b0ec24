//! The implicit observer step ([`Smdo::step_implicit`]) for four runs side by side
//! (`num::lanes`), with each lane's bits those of its run alone: the set-valued sign lane by
//! lane, and the cubic's Newton iteration run to the slowest lane with the final lanes
//! frozen.

#![allow(clippy::needless_range_loop)] // i is the lane: it indexes every per-lane array

use super::Smdo;
use crate::discretization::Discretization;
use crate::num::lanes::{F64x4, LANES};

/// Four lanes' observers of one channel, all stepped implicitly, each with its (A, u~) held.
#[derive(Clone, Copy, Debug)]
pub struct SmdoLanes {
    pub z: [F64x4; 3],
    k: [f64; 3],
    c1: f64,
    held: [F64x4; 2],
}

impl SmdoLanes {
    /// The lanes of `o`, if every one is implicit, holds its (A, u~) and has the first
    /// lane's gains; else None.
    pub fn pack(o: [&Smdo; LANES]) -> Option<Self> {
        let ok = o
            .iter()
            .all(|s| s.method == Discretization::Implicit && s.held.is_some() && s.k == o[0].k && s.c1 == o[0].c1);
        if !ok {
            return None;
        }
        let held = o.map(|s| s.held.unwrap_or_default());
        Some(SmdoLanes {
            z: std::array::from_fn(|j| F64x4(o.map(|s| s.z[j]))),
            k: o[0].k,
            c1: o[0].c1,
            held: [F64x4(held.map(|h| h.0)), F64x4(held.map(|h| h.1))],
        })
    }

    /// Lane `to` becomes a copy of lane `from`.
    pub fn copy_lane(&mut self, from: usize, to: usize) {
        for v in self.z.iter_mut().chain(self.held.iter_mut()) {
            v.0[to] = v.0[from];
        }
    }

    /// `Smdo::sample` then, at the end of the sample, `hold`: the interval that ended with
    /// `s` is closed with the held values.
    #[inline(always)]
    pub fn sample(&mut self, s: F64x4, dt: f64) {
        let [a, u] = self.held;
        self.step_implicit(s, a, u, dt);
    }

    #[inline(always)]
    pub fn hold(&mut self, a: F64x4, u: F64x4) {
        self.held = [a, u];
    }

    /// [`Smdo::step_implicit`] in every lane.
    #[inline(always)]
    fn step_implicit(&mut self, s: F64x4, a: F64x4, u: F64x4, dt: f64) {
        let (c0, c1, c2) = (self.k[0], self.c1, self.k[2]);
        let [z0, z1, z2] = self.z;
        let r = z0 - s + (z1 + a + u) * dt + z2 * (dt * dt);
        let dead = dt * dt * dt * c2;
        let inside = r.test(|r| r.abs() <= dead);
        let y = positive_cubic_roots(dt * c0, dt * dt * c1, r.map(|r| r.abs() - dead), inside);
        let mut sgn = r.map(f64::signum);
        let mut y0 = y;
        for i in 0..LANES {
            if inside[i] {
                (y0.0[i], sgn.0[i]) = (0.0, if dead > 0.0 { r.0[i] / dead } else { 0.0 });
            }
        }
        let z2n = z2 - sgn * (dt * c2);
        let z1n = z1 + (-(y0 * c1) * sgn + z2n) * dt;
        self.z = [s + y0 * y0 * y0 * sgn, z1n, z2n];
    }
}

/// `positive_cubic_root` in the lanes not `skip`ped (the others' values are not used).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN stops the iteration too
fn positive_cubic_roots(a: f64, b: f64, c: F64x4, skip: [bool; LANES]) -> F64x4 {
    let mut active = skip.map(|s| !s);
    if !active.iter().any(|a| *a) {
        return c;
    }
    let mut y = c;
    for i in 0..LANES {
        if active[i] {
            y.0[i] = c.0[i].cbrt();
        }
    }
    if a > 0.0 {
        y = y.zip_with(c, |y, c| y.min((c / a).sqrt()));
    }
    if b > 0.0 {
        y = y.zip_with(c, |y, c| y.min(c / b));
    }
    for _ in 0..100 {
        if !active.iter().any(|a| *a) {
            break;
        }
        let f = ((y + a) * y + b) * y - c;
        let df = (y * 3.0 + 2.0 * a) * y + b;
        let next = y - f / df;
        for i in 0..LANES {
            if !active[i] {
                continue;
            }
            if !(f.0[i] > 0.0 && df.0[i] > 0.0 && next.0[i] < y.0[i]) {
                active[i] = false;
                continue;
            }
            y.0[i] = next.0[i].max(0.0);
        }
    }
    y
}
