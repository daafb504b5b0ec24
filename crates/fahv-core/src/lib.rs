//! fahv-core: the flexible air-breathing hypersonic vehicle of Wang, Zong, Su & Tian (2014),
//! its trim and linearizations, and the continuous HOSM controller with a sliding-mode
//! disturbance observer. No Python here: `cargo test -p fahv-core` runs on its own.

pub mod accelerations;
pub mod coefficients;
pub mod control;
pub mod discretization;
pub mod error;
pub mod exogenous;
pub mod hosm;
pub mod iolin;
pub mod limits;
pub mod linearize;
pub mod measured;
pub mod native;
pub mod num;
pub mod plant;
pub mod red;
pub mod reference;
pub mod schema;
pub mod sim;
pub mod smdo;
pub mod tomlfile;
pub mod trim;
pub mod vehicle;

#[cfg(test)]
mod test_rng;

pub use error::{Error, Result};
pub use plant::{Uncertainty, INPUT_NAMES, NU, NX, STATE_NAMES};
pub use vehicle::Vehicle;
