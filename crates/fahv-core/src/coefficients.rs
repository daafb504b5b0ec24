//! The vehicle's coefficients as the truth plant's rate reads them (`plant`): f64 from a
//! [`Vehicle`] for one run, or [`LaneCoefficients`], the same numbers already in lanes, for
//! the batched loop (`sim::lanes`). In lanes a product with a coefficient is then one vector
//! instruction reading memory, where an f64 coefficient needs a broadcast first
//! (docs/performance.md, "The per-run layer in lanes"). The derived constants (the modes'
//! damping 2 zeta omega, ...) are computed by the same lines in both, so every lane has
//! the bits of the scalar plant.

use std::ops::{Add, Mul};

use crate::num::lanes::F64xN;
use crate::num::Scalar;
use crate::vehicle::Vehicle;

/// A number the force model multiplies and adds coefficients of type `C` to.
pub trait WithCoefficients<C>: Scalar + Mul<C, Output = Self> + Add<C, Output = Self> {}

impl<C, T: Scalar + Mul<C, Output = T> + Add<C, Output = T>> WithCoefficients<C> for T {}

macro_rules! plant_coefficients {
    (
        one: [$($s:ident),* $(,)?],
        three: [$($t:ident),* $(,)?],
        four: [$($f:ident),* $(,)?],
        nine: [$($n:ident),* $(,)?],
        derived_one: [$($ds:ident = $de:expr),* $(,)?],
        derived_three: [$($dt:ident = $dte:expr),* $(,)?] $(,)?
    ) => {
        /// The coefficients of the truth plant's rate, each of type `C` (f64, or one per lane).
        pub trait PlantCoefficients {
            type C: Copy;
            /// Whether the thrust is the polynomial times the dynamic pressure.
            fn thrust_scales_with_qbar(&self) -> bool;
            /// The reference chord, as f64: it multiplies an uncertainty `Factor`.
            fn cbar(&self) -> f64;
            $(fn $s(&self) -> Self::C;)*
            $(fn $t(&self) -> [Self::C; 3];)*
            $(fn $f(&self) -> [Self::C; 4];)*
            $(fn $n(&self) -> [[Self::C; 3]; 3];)*
            $(fn $ds(&self) -> Self::C;)*
            $(fn $dt(&self) -> [Self::C; 3];)*
        }

        impl PlantCoefficients for Vehicle {
            type C = f64;
            #[inline(always)]
            fn thrust_scales_with_qbar(&self) -> bool {
                self.thrust_scales_with_qbar
            }
            #[inline(always)]
            fn cbar(&self) -> f64 {
                self.cbar
            }
            $(#[inline(always)] fn $s(&self) -> f64 { self.$s })*
            $(#[inline(always)] fn $t(&self) -> [f64; 3] { self.$t })*
            $(#[inline(always)] fn $f(&self) -> [f64; 4] { self.$f })*
            $(#[inline(always)] fn $n(&self) -> [[f64; 3]; 3] { self.$n })*
            $(#[inline(always)] fn $ds(&self) -> f64 { ($de)(self) })*
            $(#[inline(always)] fn $dt(&self) -> [f64; 3] { ($dte)(self) })*
        }

        /// A vehicle's [`PlantCoefficients`] with every number in all `W` lanes.
        #[derive(Clone, Debug)]
        pub struct LaneCoefficients<const W: usize> {
            thrust_scales_with_qbar: bool,
            cbar: f64,
            $($s: F64xN<W>,)*
            $($t: [F64xN<W>; 3],)*
            $($f: [F64xN<W>; 4],)*
            $($n: [[F64xN<W>; 3]; 3],)*
            $($ds: F64xN<W>,)*
            $($dt: [F64xN<W>; 3],)*
        }

        impl<const W: usize> LaneCoefficients<W> {
            pub fn of(v: &Vehicle) -> Self {
                let s = F64xN::splat;
                LaneCoefficients {
                    thrust_scales_with_qbar: v.thrust_scales_with_qbar,
                    cbar: v.cbar,
                    $($s: s(v.$s),)*
                    $($t: v.$t.map(s),)*
                    $($f: v.$f.map(s),)*
                    $($n: v.$n.map(|r| r.map(s)),)*
                    $($ds: s(($de)(v)),)*
                    $($dt: ($dte)(v).map(s),)*
                }
            }
        }

        impl<const W: usize> PlantCoefficients for LaneCoefficients<W> {
            type C = F64xN<W>;
            #[inline(always)]
            fn thrust_scales_with_qbar(&self) -> bool {
                self.thrust_scales_with_qbar
            }
            #[inline(always)]
            fn cbar(&self) -> f64 {
                self.cbar
            }
            $(#[inline(always)] fn $s(&self) -> F64xN<W> { self.$s })*
            $(#[inline(always)] fn $t(&self) -> [F64xN<W>; 3] { self.$t })*
            $(#[inline(always)] fn $f(&self) -> [F64xN<W>; 4] { self.$f })*
            $(#[inline(always)] fn $n(&self) -> [[F64xN<W>; 3]; 3] { self.$n })*
            $(#[inline(always)] fn $ds(&self) -> F64xN<W> { self.$ds })*
            $(#[inline(always)] fn $dt(&self) -> [F64xN<W>; 3] { self.$dt })*
        }
    };
}

plant_coefficients! {
    one: [
        g, s, z_t, rho0, k_ec,
        cl_alpha, cl_de, cl_dc, cl_0,
        cd_alpha2, cd_alpha, cd_de2, cd_de, cd_dc2, cd_dc, cd_0,
        cm_alpha2, cm_alpha, cm_0, cm_de, cm_dc,
    ],
    three: [cl_eta, cd_eta, cm_eta, ct_eta, n_alpha2, n_alpha, n_de, n_dc, n_0],
    four: [ct_phi, ct],
    nine: [n_eta],
    derived_one: [
        // exp((h - h0) / (-hs)) is taken as exp((h + (-h0)) * (-1 / hs)).
        neg_h0 = |v: &Vehicle| -v.h0,
        neg_inv_hs = |v: &Vehicle| -1.0 / v.hs,
        // The fuel-ratio actuator's 2 zeta_n omega_n and omega_n^2.
        actuator_damping = |v: &Vehicle| 2.0 * v.zeta_n * v.omega_n,
        actuator_stiffness = |v: &Vehicle| v.omega_n * v.omega_n,
    ],
    derived_three: [
        // The modes' 2 zeta_i omega_i and omega_i^2.
        mode_damping = |v: &Vehicle| std::array::from_fn(|i| 2.0 * v.zeta[i] * v.omega[i]),
        mode_stiffness = |v: &Vehicle| std::array::from_fn(|i| v.omega[i] * v.omega[i]),
    ],
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane holds the vehicle's number (the derived ones by the same expression).
    #[test]
    fn lanes_hold_the_vehicles_numbers() {
        let v = Vehicle::parker2007();
        let l = LaneCoefficients::<4>::of(&v);
        let same = |a: F64xN<4>, b: f64| a.0.iter().all(|x| x.to_bits() == b.to_bits());
        assert!(same(l.cl_alpha(), v.cl_alpha) && same(l.neg_inv_hs(), -1.0 / v.hs));
        for i in 0..3 {
            assert!(same(l.mode_damping()[i], 2.0 * v.zeta[i] * v.omega[i]));
            assert!(same(l.n_eta()[i][2], v.n_eta[i][2]) && same(l.n_0()[i], v.n_0[i]));
        }
        assert!(same(l.ct()[3], v.ct[3]) && l.cbar() == v.cbar);
    }
}
