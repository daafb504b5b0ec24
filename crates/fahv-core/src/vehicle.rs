//! Vehicle definitions: curve-fit coefficients read from TOML, every one with provenance.

use serde::Deserialize;

use crate::tomlfile::Document;

use crate::error::{invalid, Error, Result};

/// Confidence tags a coefficient may carry (docs/model-provenance.md).
pub const TAGS: [&str; 6] = ["V3", "V", "C", "B", "R", "F"];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Coef<T> {
    value: T,
    #[allow(dead_code)]
    units: String,
    tag: String,
    #[allow(dead_code)]
    source: String,
}

macro_rules! section {
    ($name:ident { $($field:ident : $ty:ty),* $(,)? }) => {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(non_snake_case)]
        struct $name { $($field: Coef<$ty>),* }
        impl $name {
            fn tags(&self) -> Vec<(&'static str, &str)> {
                vec![$((stringify!($field), self.$field.tag.as_str())),*]
            }
        }
    };
}

section!(MassSec { m: f64, Iyy: f64, g: f64 });
section!(GeometrySec { S: f64, cbar: f64, z_T: f64 });
section!(AtmosphereSec { rho0: f64, h0: f64, hs: f64 });
section!(LiftSec { CL_alpha: f64, CL_de: f64, CL_dc: f64, CL_0: f64, CL_eta: [f64; 3] });
section!(DragSec {
    CD_alpha2: f64,
    CD_alpha: f64,
    CD_de2: f64,
    CD_de: f64,
    CD_dc2: f64,
    CD_dc: f64,
    CD_0: f64,
    CD_eta: [f64; 3],
});
section!(MomentSec { CM_alpha2: f64, CM_alpha: f64, CM_0: f64, CM_de: f64, CM_dc: f64, CM_eta: [f64; 3] });
section!(ThrustSec { CT_phi: [f64; 4], CT: [f64; 4], CT_eta: [f64; 3] });
section!(CanardSec { k_ec: f64 });
section!(ActuatorSec { zeta_n: f64, omega_n: f64 });
section!(ModesSec {
    omega: [f64; 3],
    zeta: [f64; 3],
    N_alpha2: [f64; 3],
    N_alpha: [f64; 3],
    N_de: [f64; 3],
    N_dc: [f64; 3],
    N_0: [f64; 3],
    N_eta: [[f64; 3]; 3],
});
section!(EnvelopeSec { V_min: f64, V_max: f64, h_min: f64, h_max: f64, alpha_min: f64, alpha_max: f64 });

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    schema: u32,
    name: String,
    #[allow(dead_code)]
    description: String,
    thrust_law: String,
    mass: MassSec,
    geometry: GeometrySec,
    atmosphere: AtmosphereSec,
    lift: LiftSec,
    drag: DragSec,
    moment: MomentSec,
    thrust: ThrustSec,
    canard: CanardSec,
    actuator: ActuatorSec,
    modes: ModesSec,
    envelope: EnvelopeSec,
    /// Free-form record of how a fitted vehicle was produced.
    #[serde(default)]
    #[allow(dead_code)]
    fit: Option<toml::Table>,
}

/// Where the curve fit may be trusted; the simulator stops outside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    pub v_min: f64,
    pub v_max: f64,
    pub h_min: f64,
    pub h_max: f64,
    pub alpha_min: f64,
    pub alpha_max: f64,
}

/// Plain numbers of a vehicle, in ft, s, slug, lbf, rad.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    pub name: String,
    /// Thrust law: `true` for T = qbar * (...) (Fiorentini form), `false` for lbf/ft (Parker).
    pub thrust_scales_with_qbar: bool,
    pub m: f64,
    pub iyy: f64,
    pub g: f64,
    pub s: f64,
    pub cbar: f64,
    pub z_t: f64,
    pub rho0: f64,
    pub h0: f64,
    pub hs: f64,
    pub cl_alpha: f64,
    pub cl_de: f64,
    pub cl_dc: f64,
    pub cl_0: f64,
    pub cl_eta: [f64; 3],
    pub cd_alpha2: f64,
    pub cd_alpha: f64,
    pub cd_de2: f64,
    pub cd_de: f64,
    pub cd_dc2: f64,
    pub cd_dc: f64,
    pub cd_0: f64,
    pub cd_eta: [f64; 3],
    pub cm_alpha2: f64,
    pub cm_alpha: f64,
    pub cm_0: f64,
    pub cm_de: f64,
    pub cm_dc: f64,
    pub cm_eta: [f64; 3],
    /// Coefficients of alpha^3, alpha^2, alpha, 1 multiplying phi.
    pub ct_phi: [f64; 4],
    /// Coefficients of alpha^3, alpha^2, alpha, 1 independent of phi.
    pub ct: [f64; 4],
    pub ct_eta: [f64; 3],
    pub k_ec: f64,
    pub zeta_n: f64,
    pub omega_n: f64,
    pub omega: [f64; 3],
    pub zeta: [f64; 3],
    pub n_alpha2: [f64; 3],
    pub n_alpha: [f64; 3],
    pub n_de: [f64; 3],
    pub n_dc: [f64; 3],
    pub n_0: [f64; 3],
    pub n_eta: [[f64; 3]; 3],
    pub envelope: Envelope,
}

impl Vehicle {
    /// Parse a vehicle file. `file` only names the source in error messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Vehicle> {
        let doc = Document::parse(text, file)?;
        let parse_err = |field: &str, message: String| Error::Parse {
            at: doc.locate(field),
            field: Some(field.to_string()),
            message,
        };
        let f: VehicleFile = doc.deserialize(doc.root.clone(), "")?;
        if f.schema != 1 {
            return Err(parse_err("schema", format!("unsupported schema version {}", f.schema)));
        }
        let thrust_scales_with_qbar = match f.thrust_law.as_str() {
            "parker" => false,
            "qbar" => true,
            other => return Err(parse_err("thrust_law", format!("expected \"parker\" or \"qbar\", got {other:?}"))),
        };
        let sections: [(&str, Vec<(&str, &str)>); 11] = [
            ("mass", f.mass.tags()),
            ("geometry", f.geometry.tags()),
            ("atmosphere", f.atmosphere.tags()),
            ("lift", f.lift.tags()),
            ("drag", f.drag.tags()),
            ("moment", f.moment.tags()),
            ("thrust", f.thrust.tags()),
            ("canard", f.canard.tags()),
            ("actuator", f.actuator.tags()),
            ("modes", f.modes.tags()),
            ("envelope", f.envelope.tags()),
        ];
        for (section, tags) in &sections {
            for (key, tag) in tags {
                if !TAGS.contains(tag) {
                    return Err(parse_err(
                        &format!("{section}.{key}.tag"),
                        format!("unknown confidence tag {tag:?} (expected one of {TAGS:?})"),
                    ));
                }
            }
        }
        let v = Vehicle {
            name: f.name,
            thrust_scales_with_qbar,
            m: f.mass.m.value,
            iyy: f.mass.Iyy.value,
            g: f.mass.g.value,
            s: f.geometry.S.value,
            cbar: f.geometry.cbar.value,
            z_t: f.geometry.z_T.value,
            rho0: f.atmosphere.rho0.value,
            h0: f.atmosphere.h0.value,
            hs: f.atmosphere.hs.value,
            cl_alpha: f.lift.CL_alpha.value,
            cl_de: f.lift.CL_de.value,
            cl_dc: f.lift.CL_dc.value,
            cl_0: f.lift.CL_0.value,
            cl_eta: f.lift.CL_eta.value,
            cd_alpha2: f.drag.CD_alpha2.value,
            cd_alpha: f.drag.CD_alpha.value,
            cd_de2: f.drag.CD_de2.value,
            cd_de: f.drag.CD_de.value,
            cd_dc2: f.drag.CD_dc2.value,
            cd_dc: f.drag.CD_dc.value,
            cd_0: f.drag.CD_0.value,
            cd_eta: f.drag.CD_eta.value,
            cm_alpha2: f.moment.CM_alpha2.value,
            cm_alpha: f.moment.CM_alpha.value,
            cm_0: f.moment.CM_0.value,
            cm_de: f.moment.CM_de.value,
            cm_dc: f.moment.CM_dc.value,
            cm_eta: f.moment.CM_eta.value,
            ct_phi: f.thrust.CT_phi.value,
            ct: f.thrust.CT.value,
            ct_eta: f.thrust.CT_eta.value,
            k_ec: f.canard.k_ec.value,
            zeta_n: f.actuator.zeta_n.value,
            omega_n: f.actuator.omega_n.value,
            omega: f.modes.omega.value,
            zeta: f.modes.zeta.value,
            n_alpha2: f.modes.N_alpha2.value,
            n_alpha: f.modes.N_alpha.value,
            n_de: f.modes.N_de.value,
            n_dc: f.modes.N_dc.value,
            n_0: f.modes.N_0.value,
            n_eta: f.modes.N_eta.value,
            envelope: Envelope {
                v_min: f.envelope.V_min.value,
                v_max: f.envelope.V_max.value,
                h_min: f.envelope.h_min.value,
                h_max: f.envelope.h_max.value,
                alpha_min: f.envelope.alpha_min.value,
                alpha_max: f.envelope.alpha_max.value,
            },
        };
        v.validate().map_err(|e| match e {
            Error::Invalid { field, message, .. } => parse_err(&field, message),
            other => other,
        })?;
        Ok(v)
    }

    /// Physical sanity of the numbers (the file parser already checked types and keys).
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("mass.m", self.m),
            ("mass.Iyy", self.iyy),
            ("mass.g", self.g),
            ("geometry.S", self.s),
            ("geometry.cbar", self.cbar),
            ("atmosphere.rho0", self.rho0),
            ("atmosphere.hs", self.hs),
            ("actuator.zeta_n", self.zeta_n),
            ("actuator.omega_n", self.omega_n),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(k, format!("must be finite and > 0, got {v}")));
            }
        }
        for i in 0..3 {
            if !(self.omega[i].is_finite() && self.omega[i] > 0.0) {
                return Err(invalid("modes.omega", format!("element {i} must be > 0, got {}", self.omega[i])));
            }
            if !(self.zeta[i].is_finite() && self.zeta[i] >= 0.0) {
                return Err(invalid("modes.zeta", format!("element {i} must be >= 0, got {}", self.zeta[i])));
            }
        }
        let scalars = [
            ("geometry.z_T", self.z_t),
            ("atmosphere.h0", self.h0),
            ("lift.CL_alpha", self.cl_alpha),
            ("lift.CL_de", self.cl_de),
            ("lift.CL_dc", self.cl_dc),
            ("lift.CL_0", self.cl_0),
            ("drag.CD_alpha2", self.cd_alpha2),
            ("drag.CD_alpha", self.cd_alpha),
            ("drag.CD_de2", self.cd_de2),
            ("drag.CD_de", self.cd_de),
            ("drag.CD_dc2", self.cd_dc2),
            ("drag.CD_dc", self.cd_dc),
            ("drag.CD_0", self.cd_0),
            ("moment.CM_alpha2", self.cm_alpha2),
            ("moment.CM_alpha", self.cm_alpha),
            ("moment.CM_0", self.cm_0),
            ("moment.CM_de", self.cm_de),
            ("moment.CM_dc", self.cm_dc),
            ("canard.k_ec", self.k_ec),
        ];
        for (k, v) in scalars {
            crate::error::check_finite(k, &[v]).map_err(|_| invalid(k, format!("must be finite, got {v}")))?;
        }
        let arrays: [(&str, &[f64]); 14] = [
            ("lift.CL_eta", &self.cl_eta),
            ("drag.CD_eta", &self.cd_eta),
            ("moment.CM_eta", &self.cm_eta),
            ("thrust.CT_eta", &self.ct_eta),
            ("thrust.CT_phi", &self.ct_phi),
            ("thrust.CT", &self.ct),
            ("modes.N_alpha2", &self.n_alpha2),
            ("modes.N_alpha", &self.n_alpha),
            ("modes.N_de", &self.n_de),
            ("modes.N_dc", &self.n_dc),
            ("modes.N_0", &self.n_0),
            ("modes.N_eta", &self.n_eta[0]),
            ("modes.N_eta", &self.n_eta[1]),
            ("modes.N_eta", &self.n_eta[2]),
        ];
        for (k, a) in arrays {
            crate::error::check_finite(k, a)?;
        }
        let e = &self.envelope;
        for (k, v) in [
            ("envelope.V_min", e.v_min),
            ("envelope.V_max", e.v_max),
            ("envelope.h_min", e.h_min),
            ("envelope.h_max", e.h_max),
            ("envelope.alpha_min", e.alpha_min),
            ("envelope.alpha_max", e.alpha_max),
        ] {
            if !v.is_finite() {
                return Err(invalid(k, format!("must be finite, got {v}")));
            }
        }
        for (k, lo, hi) in [
            ("envelope.V", e.v_min, e.v_max),
            ("envelope.h", e.h_min, e.h_max),
            ("envelope.alpha", e.alpha_min, e.alpha_max),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(invalid(k, format!("needs min < max, got [{lo}, {hi}]")));
            }
        }
        if e.v_min <= 0.0 {
            return Err(invalid("envelope.V_min", "must be > 0"));
        }
        Ok(())
    }

    /// The rigid Parker 2007 set shipped with the package (used by the core's own tests).
    pub fn parker2007() -> Vehicle {
        Vehicle::from_toml_str(PARKER2007_TOML, "parker2007.toml").expect("shipped vehicle file is valid")
    }

    /// Air density of the exponential atmosphere.
    #[inline]
    pub fn density(&self, h: f64) -> f64 {
        self.rho0 * crate::num::exp(-(h - self.h0) / self.hs)
    }
}

pub const PARKER2007_TOML: &str = include_str!("../../../python/fahv/vehicles/parker2007.toml");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parker_file_parses_with_the_verified_numbers() {
        let v = Vehicle::parker2007();
        assert_eq!(v.m, 300.0);
        assert_eq!(v.cm_0, 0.18979);
        assert_eq!(v.ct_phi[0], -3.7693e5);
        assert_eq!(v.ct[3], -1.0090e2);
        assert!(!v.thrust_scales_with_qbar);
    }

    #[test]
    fn malformed_files_name_the_file_and_key() {
        let missing = PARKER2007_TOML.replace("Iyy = {", "Izz = {");
        let e = Vehicle::from_toml_str(&missing, "bad.toml").unwrap_err().to_string();
        assert!(e.starts_with("bad.toml:"), "{e}");
        assert!(e.contains("Izz") || e.contains("Iyy"), "{e}");

        let neg = PARKER2007_TOML.replace("m   = { value = 300.0", "m   = { value = -3.0");
        let e = Vehicle::from_toml_str(&neg, "neg.toml").unwrap_err().to_string();
        assert!(e.contains("mass.m") && e.contains("neg.toml"), "{e}");

        let tag = PARKER2007_TOML
            .replace("tag = \"V3\", source = \"[A], [B], [C]\" }\ncbar", "tag = \"XX\", source = \"\" }\ncbar");
        let e = Vehicle::from_toml_str(&tag, "tag.toml").unwrap_err().to_string();
        assert!(e.contains("geometry.S.tag"), "{e}");

        let law = PARKER2007_TOML.replace("thrust_law = \"parker\"", "thrust_law = \"rocket\"");
        assert!(Vehicle::from_toml_str(&law, "x").unwrap_err().to_string().contains("thrust_law"));
    }
}
