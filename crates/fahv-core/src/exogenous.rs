//! What acts on the closed loop from outside the plant and the controller: time-varying
//! commands, additive disturbances and a vertical gust, an elevator actuator, and a sensor
//! with delay and noise. All are off by default (the paper's loop); each is a scenario field.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_positive, invalid, Result};
use crate::plant::{NX, STATE_NAMES};

/// A piecewise-linear signal through knots (`timepts` strictly increasing, s), held at the
/// first value before the first knot and at the last after the last.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    pub timepts: Vec<f64>,
    pub values: Vec<f64>,
}

impl Profile {
    pub fn validate(&self, field: &str) -> Result<()> {
        let (t, v) = (&self.timepts, &self.values);
        if t.is_empty() || t.len() != v.len() {
            let msg = format!("needs as many values as timepts, at least one (got {} and {})", t.len(), v.len());
            return Err(invalid(field, msg));
        }
        check_finite(&format!("{field}.timepts"), t)?;
        check_finite(&format!("{field}.values"), v)?;
        if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
            let msg = format!("timepts must increase strictly: {} then {}", t[i], t[i + 1]);
            return Err(invalid(&format!("{field}.timepts"), msg));
        }
        Ok(())
    }

    /// The value at t.
    #[inline(always)]
    pub fn at(&self, t: f64) -> f64 {
        piecewise_linear(&self.timepts, &self.values, t).0
    }

    /// The slope at t (from the right at a knot; zero outside the knots).
    #[inline(always)]
    pub fn slope(&self, t: f64) -> f64 {
        piecewise_linear(&self.timepts, &self.values, t).1
    }
}

/// The piecewise-linear interpolant of (timepts, values) at t and its slope (from the right
/// at a knot), held with zero slope outside the knots; `timepts` increase strictly.
#[inline(always)]
pub fn piecewise_linear(timepts: &[f64], values: &[f64], t: f64) -> (f64, f64) {
    let n = timepts.len();
    if t < timepts[0] {
        return (values[0], 0.0);
    }
    if t >= timepts[n - 1] {
        return (values[n - 1], 0.0);
    }
    let i = timepts.partition_point(|&tk| tk <= t) - 1;
    let (t0, t1, v0, v1) = (timepts[i], timepts[i + 1], values[i], values[i + 1]);
    (v0 + (v1 - v0) * ((t - t0) / (t1 - t0)), (v1 - v0) / (t1 - t0))
}

/// The command the reference follows. `Step` is the paper's (dV, dh at t = 0 through the
/// prefilter); `Table` goes through the same prefilter; `Samples` is the reference itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ReferenceSpec {
    #[default]
    Step,
    /// Piecewise-linear commands of V (ft/s) and h (ft) at `timepts` (s), prefiltered.
    Table {
        timepts: Vec<f64>,
        #[serde(rename = "V")]
        v: Vec<f64>,
        h: Vec<f64>,
    },
    /// The reference and its derivatives 0..4 given at every sample k dt (from `t0` = 0):
    /// `V` and `h` hold 5 values per sample, derivative-minor.
    Samples {
        dt: f64,
        #[serde(rename = "V")]
        v: Vec<f64>,
        h: Vec<f64>,
    },
}

impl ReferenceSpec {
    pub fn validate(&self) -> Result<()> {
        match self {
            ReferenceSpec::Step => Ok(()),
            ReferenceSpec::Table { timepts, v, h } => {
                for (key, vals) in [("V", v), ("h", h)] {
                    let p = Profile { timepts: timepts.clone(), values: vals.clone() };
                    p.validate(&format!("reference.{key}"))?;
                }
                Ok(())
            }
            ReferenceSpec::Samples { dt, v, h } => {
                check_positive("reference.dt", *dt)?;
                for (key, vals) in [("V", v), ("h", h)] {
                    let field = format!("reference.{key}");
                    if vals.is_empty() || vals.len() % 5 != 0 || vals.len() != v.len() {
                        let msg = format!("needs 5 values per sample for V and h alike, got {}", vals.len());
                        return Err(invalid(&field, msg));
                    }
                    check_finite(&field, vals)?;
                }
                Ok(())
            }
        }
    }
}

/// Additive disturbances on the equations of motion and a vertical gust, each a profile of
/// time; None is zero.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)] // the states' names, as in the Python API
pub struct Disturbances {
    /// Added to V', ft/s^2 (a force along the flight path, per unit mass).
    pub V: Option<Profile>,
    /// Added to gamma', rad/s (a force normal to the flight path; alpha' = Q - gamma' sees it).
    pub gamma: Option<Profile>,
    /// Added to Q', rad/s^2 (a pitching moment per unit inertia).
    pub Q: Option<Profile>,
    /// Vertical gust velocity, ft/s, up positive: the aerodynamic forces see alpha + atan(w/V).
    pub gust: Option<Profile>,
}

impl Disturbances {
    pub const NAMES: [&'static str; 4] = ["V", "gamma", "Q", "gust"];

    pub fn profiles(&self) -> [Option<&Profile>; 4] {
        [self.V.as_ref(), self.gamma.as_ref(), self.Q.as_ref(), self.gust.as_ref()]
    }

    pub fn is_empty(&self) -> bool {
        self.profiles().iter().all(|p| p.is_none())
    }

    pub fn validate(&self) -> Result<()> {
        for (name, p) in Self::NAMES.iter().zip(self.profiles()) {
            if let Some(p) = p {
                p.validate(&format!("disturbances.{name}"))?;
            }
        }
        Ok(())
    }

    /// (d_V, d_gamma, d_Q, w_gust) at t.
    #[inline(always)]
    pub fn at(&self, t: f64) -> [f64; 4] {
        self.profiles().map(|p| p.map_or(0.0, |p| p.at(t)))
    }
}

/// A second-order elevator actuator: delta'' = omega^2 (delta_c - delta) - 2 zeta omega
/// delta', with delta' limited to +-rate_limit and the applied deflection to `position`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSpec {
    /// Natural frequency, rad/s, and damping ratio.
    pub omega: f64,
    pub zeta: f64,
    /// |delta'| limit, rad/s.
    pub rate_limit: f64,
    /// (lo, hi) limits of the applied deflection, rad.
    pub position: [f64; 2],
}

impl Default for ActuatorSpec {
    /// fahv's example values, not the paper's (it has no elevator actuator): 20 rad/s,
    /// zeta 0.7, 1 rad/s, +-30 deg.
    fn default() -> Self {
        let lim = 30f64.to_radians();
        ActuatorSpec { omega: 20.0, zeta: 0.7, rate_limit: 1.0, position: [-lim, lim] }
    }
}

impl ActuatorSpec {
    pub fn validate(&self) -> Result<()> {
        check_positive("actuator.omega", self.omega)?;
        check_positive("actuator.zeta", self.zeta)?;
        check_positive("actuator.rate_limit", self.rate_limit)?;
        let [lo, hi] = self.position;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(invalid("actuator.position", format!("must be finite with lo < hi, got [{lo}, {hi}]")));
        }
        Ok(())
    }

    /// Rate of the actuator state (delta, delta') under the command `cmd`.
    #[inline(always)]
    pub fn rate(&self, s: &[f64; 2], cmd: f64) -> [f64; 2] {
        let target = cmd.clamp(self.position[0], self.position[1]);
        let w = self.omega;
        [s[1].clamp(-self.rate_limit, self.rate_limit), w * w * (target - s[0]) - 2.0 * self.zeta * w * s[1]]
    }

    /// The deflection the plant sees at actuator state `s`.
    #[inline(always)]
    pub fn applied(&self, s: &[f64; 2]) -> f64 {
        s[0].clamp(self.position[0], self.position[1])
    }
}

/// What the controller measures: the state `delay` s ago (a whole number of steps) plus
/// Gaussian white noise of standard deviation `noise[state]` per sample, seeded.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSpec {
    pub delay: f64,
    /// sigma per state name (units of the state); absent states are exact.
    pub noise: BTreeMap<String, f64>,
    pub seed: u64,
}

impl SensorSpec {
    pub fn is_ideal(&self) -> bool {
        self.delay == 0.0 && self.noise.values().all(|s| *s == 0.0)
    }

    /// Noise sigma per state, after checking the names and values.
    pub fn sigmas(&self) -> Result<[f64; NX]> {
        let mut out = [0.0; NX];
        for (name, s) in &self.noise {
            let field = format!("sensor.noise.{name}");
            let i = STATE_NAMES.iter().position(|n| n == name).ok_or_else(|| crate::error::Error::UnknownName {
                field: "sensor.noise".into(),
                name: name.clone(),
                expected: STATE_NAMES.iter().map(|s| s.to_string()).collect(),
            })?;
            if !(s.is_finite() && *s >= 0.0) {
                return Err(invalid(&field, format!("must be a finite sigma >= 0, got {s}")));
            }
            out[i] = *s;
        }
        Ok(out)
    }

    /// The delay in whole steps of `dt`.
    pub fn delay_steps(&self, dt: f64) -> Result<usize> {
        let d = self.delay;
        if !(d.is_finite() && d >= 0.0) {
            return Err(invalid("sensor.delay", format!("must be finite and >= 0, got {d}")));
        }
        let q = d / dt;
        if (q - q.round()).abs() > 1e-9 * q.max(1.0) {
            return Err(invalid("sensor.delay", format!("{d} s is not a whole number of steps of dt = {dt} s")));
        }
        if q > 1e7 {
            return Err(invalid("sensor.delay", format!("{q} steps is more than the 1e7 fahv keeps")));
        }
        Ok(q.round() as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Profile {
        Profile { timepts: vec![1.0, 3.0, 4.0], values: vec![2.0, 6.0, 0.0] }
    }

    /// Values and slopes by hand: held outside, linear inside, right slope at a knot.
    #[test]
    fn profile_interpolates_and_holds() {
        let p = ramp();
        for (t, v, s) in [(0.0, 2.0, 0.0), (1.0, 2.0, 2.0), (2.0, 4.0, 2.0), (3.0, 6.0, -6.0), (3.5, 3.0, -6.0)] {
            assert_eq!((p.at(t), p.slope(t)), (v, s), "t = {t}");
        }
        assert_eq!((p.at(4.0), p.slope(4.0), p.at(9.0)), (0.0, 0.0, 0.0));
        let one = Profile { timepts: vec![2.0], values: vec![5.0] };
        assert_eq!((one.at(-1.0), one.at(7.0), one.slope(2.0)), (5.0, 5.0, 0.0));
    }

    #[test]
    fn bad_profiles_name_their_field() {
        let mut p = ramp();
        p.timepts[2] = 3.0;
        assert_eq!(p.validate("disturbances.V").unwrap_err().field(), Some("disturbances.V.timepts"));
        p.values.pop();
        assert_eq!(p.validate("d").unwrap_err().field(), Some("d"));
        let p = Profile { timepts: vec![0.0, f64::NAN], values: vec![0.0, 1.0] };
        assert!(p.validate("d").is_err());
    }

    #[test]
    fn sensor_checks_names_and_delays() {
        let mut s = SensorSpec { delay: 0.02, ..Default::default() };
        assert_eq!(s.delay_steps(1e-3).unwrap(), 20);
        s.delay = 0.0205;
        assert_eq!(s.delay_steps(1e-3).unwrap_err().field(), Some("sensor.delay"));
        s.noise.insert("h".into(), 1.0);
        assert_eq!(s.sigmas().unwrap()[crate::plant::ix::H], 1.0);
        s.noise.insert("height".into(), 1.0);
        assert!(s.sigmas().is_err());
    }

    /// The actuator's rate limit binds and its steady state is the (limited) command.
    #[test]
    fn actuator_rate_and_position_limits() {
        let a = ActuatorSpec::default();
        assert_eq!(a.rate(&[0.0, 5.0], 0.0)[0], a.rate_limit);
        let r = a.rate(&[a.position[1], 0.0], 10.0);
        assert_eq!(r, [0.0, 0.0]);
        assert_eq!(a.applied(&[1.0, 0.0]), a.position[1]);
    }
}
