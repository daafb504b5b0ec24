//! How a * b + c is evaluated: fused (one rounding) or unfused (two).

/// How the hot path's polynomial and dot-product kernels evaluate a * b + c: `Fused`, with
/// the processor's fused multiply-add (one rounding, one instruction), in the x86-64-v3 step
/// loop; `Unfused`, as a product and a sum (two roundings), everywhere else. Hardware FMA
/// is not in the x86-64 baseline, where `f64::mul_add` would be a slow library call, so the
/// choice is made once per loop, at compile time, by this type parameter.
pub trait MulAdd: Copy {
    /// Whether this is `Fused`: the loops of the x86-64-v3 features (`sim::cpu`).
    const FUSED: bool;
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

/// a * b + c with one rounding.
#[derive(Clone, Copy, Debug)]
pub struct Fused;

/// a * b + c rounded after the product and after the sum.
#[derive(Clone, Copy, Debug)]
pub struct Unfused;

impl MulAdd for Fused {
    const FUSED: bool = true;
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

impl MulAdd for Unfused {
    const FUSED: bool = false;
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}
