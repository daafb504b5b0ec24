//! Number types the model is written over, so that one source of the equations gives
//! values (`f64`), exact Jacobians (`Dual`) and exact Lie derivatives (`Jet`).
//!
//! - `muladd.rs`: [`MulAdd`], how the hot path evaluates a * b + c ([`Fused`] or [`Unfused`]);
//! - `kernels.rs`: the short-range [`sin_cos`] and [`exp`] polynomials that replace libm;
//! - `scalar.rs`: the [`Scalar`] trait the vehicle equations are generic over, for `f64`;
//! - `dual.rs`: [`Dual`], forward-mode derivatives (Jacobians);
//! - [`lanes`]: [`F64xN`](lanes::F64xN), several runs' numbers side by side (the batched loop);
//! - `jet.rs`: [`Jet`], truncated Taylor series (Lie derivatives);
//! - [`series`]: the same Taylor arithmetic order by order on plain arrays.

mod dual;
mod jet;
mod kernels;
pub mod lanes;
mod muladd;
mod scalar;
pub mod series;

pub use dual::Dual;
pub use jet::Jet;
pub use kernels::{exp, exp_with, sin_cos, sin_cos_with};
pub use muladd::{Fused, MulAdd, Unfused};
pub use scalar::Scalar;
