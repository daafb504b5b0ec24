//! Hong's continuous homogeneous finite-time controller for an integrator chain
//! z_1' = z_2, ..., z_r' = w (paper Theorem 1, eqs 17-18; Hong 2002; Hong, Xu & Huang 2002).
//!
//! - `law.rs`: the law as the paper states it: [`spow`], [`HongLaw`] with its gains and
//!   exponents, [`HongLaw::virtual_controls`] and the explicit [`HongLaw::control`];
//! - `implicit.rs`: the top level taken implicitly at a fixed sample (docs/paper-deviations.md
//!   D22): [`HongLaw::control_implicit`], [`implicit_controls`] and its memory [`HongState`],
//!   which [`explicit_controls`] (the explicit law with the same cached powers) shares;
//! - `lanes.rs`: the implicit and explicit law of several runs at once in vector lanes
//!   ([`HongLanes`], with their memory [`HongStates`]), for the batched loop;
//! - `powers.rs`: powers near a known one by a binomial series, the implicit law's speed-up.

mod implicit;
mod lanes;
mod law;
mod powers;

pub use implicit::{explicit_controls, implicit_controls, HongState};
pub use lanes::{HongLanes, HongStates};
pub use law::{spow, HongLaw};
