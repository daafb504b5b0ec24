//! How a sampled law with non-Lipschitz terms is advanced between samples.

/// Explicit evaluation takes every term at the sample's state; implicit evaluation takes
/// the terms that are singular at the origin (the sign of the observer, the top power of
/// Hong's law) at the state the sample leads to, which removes the period-2 chattering that
/// their unbounded gain near zero causes at a fixed step (Acary & Brogliato 2010;
/// Polyakov, Efimov & Brogliato 2019; docs/paper-deviations.md D22).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Discretization {
    Explicit,
    Implicit,
}

impl Discretization {
    pub const NAMES: [&'static str; 2] = ["implicit", "explicit"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "implicit" => Some(Self::Implicit),
            "explicit" => Some(Self::Explicit),
            _ => None,
        }
    }
}
