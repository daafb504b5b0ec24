//! Scenario files: TOML whose keys are `ScenarioSpec`'s, plus an optional `description`, a
//! `[metrics]` table (the metric windows, which may also stand at the top level) and the
//! `[montecarlo]` and `[compare]` settings of the commands that read them.

use serde::{Deserialize, Serialize};
use toml::de::DeValue;

use super::ScenarioSpec;
use crate::control::ControllerKind;
use crate::error::{invalid, Error, Location, Result};
use crate::tomlfile::Document;

/// `[montecarlo]`: used by `fahv montecarlo FILE`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSettings {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub runs: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub workers: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub record_every: Option<i64>,
}

/// `[compare]`: used by `fahv compare FILE`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareSettings {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controllers: Option<Vec<String>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dts: Option<Vec<f64>>,
}

/// A parsed scenario file.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ScenarioDocument {
    pub scenario: ScenarioSpec,
    pub description: Option<String>,
    pub montecarlo: MonteCarloSettings,
    pub compare: CompareSettings,
}

/// Keys of the file that are not scenario fields.
const EXTRA: [&str; 4] = ["description", "metrics", "montecarlo", "compare"];
/// The scenario fields that `[metrics]` may hold.
const METRICS: [&str; 5] = ["tracking_from", "chatter_from", "final_window", "settle_eps", "highpass_hz"];

impl ScenarioDocument {
    /// Parse a scenario file's text; `file` names it in errors (which carry file, line,
    /// column and the key's dotted path). Settings of `[montecarlo]` and `[compare]` are
    /// checked here; the scenario's values are checked by `ScenarioSpec::resolve`.
    pub fn from_toml_str(text: &str, file: &str) -> Result<ScenarioDocument> {
        let doc = Document::parse(text, file)?;
        let (span, mut root) = (doc.root.span(), doc.root.get_ref().clone());
        let mut extra: Vec<Option<toml::Spanned<DeValue>>> = EXTRA.iter().map(|k| root.remove(*k)).collect();
        if let Some(metrics) = extra[1].take() {
            let DeValue::Table(t) = metrics.into_inner() else {
                return Err(doc_error(&doc, "metrics", "expected a table"));
            };
            for (key, value) in t {
                if !METRICS.contains(&key.get_ref().as_ref()) {
                    let msg = format!("unknown key; expected one of {METRICS:?}");
                    return Err(Error::Parse {
                        at: at(&doc, key.span().start),
                        field: Some(format!("metrics.{}", key.get_ref())),
                        message: msg,
                    });
                }
                if root.contains_key(key.get_ref().as_ref()) {
                    let msg = "also given at the top level".to_string();
                    return Err(Error::Parse {
                        at: at(&doc, key.span().start),
                        field: Some(format!("metrics.{}", key.get_ref())),
                        message: msg,
                    });
                }
                root.insert(key, value);
            }
        }
        let name_given = root.contains_key("name");
        let mut scenario: ScenarioSpec = doc.deserialize(toml::Spanned::new(span, root), "")?;
        if !name_given && file != "<string>" {
            // An unnamed file's runs are labelled by its stem.
            scenario.name =
                std::path::Path::new(file).file_stem().map_or("custom".into(), |s| s.to_string_lossy().into());
        }
        let description = match extra[0].take() {
            Some(v) => Some(doc.deserialize_value(v, "description")?),
            None => None,
        };
        let montecarlo: MonteCarloSettings = match extra[2].take() {
            Some(v) => doc.deserialize_value(v, "montecarlo")?,
            None => MonteCarloSettings::default(),
        };
        let compare: CompareSettings = match extra[3].take() {
            Some(v) => doc.deserialize_value(v, "compare")?,
            None => CompareSettings::default(),
        };
        montecarlo.validate().and_then(|_| compare.validate()).map_err(|e| locate(&doc, e))?;
        Ok(ScenarioDocument { scenario, description, montecarlo, compare })
    }
}

fn at(doc: &Document, offset: usize) -> Location {
    Location::at_offset(doc.file, doc.text, offset)
}

fn doc_error(doc: &Document, field: &str, message: &str) -> Error {
    Error::Parse { at: doc.locate(field), field: Some(field.into()), message: message.into() }
}

/// The error located at its field in the file.
fn locate(doc: &Document, e: Error) -> Error {
    match e.field() {
        Some(field) => {
            let loc = doc.locate(field);
            e.located(loc)
        }
        None => e,
    }
}

/// Where a scenario field is given in a scenario file (the metric windows also in `[metrics]`).
pub fn locate_field(text: &str, file: &str, field: &str) -> Result<Location> {
    let doc = Document::parse(text, file)?;
    let loc = doc.locate(field);
    if loc.line.is_none() && METRICS.contains(&field) {
        return Ok(doc.locate(&format!("metrics.{field}")));
    }
    Ok(loc)
}

impl MonteCarloSettings {
    fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("montecarlo.runs", self.runs),
            ("montecarlo.workers", self.workers),
            ("montecarlo.record_every", self.record_every),
        ] {
            if let Some(v) = v {
                if v < 1 {
                    return Err(invalid(field, format!("must be >= 1, got {v}")));
                }
            }
        }
        match self.seed {
            Some(s) if s < 0 => Err(invalid("montecarlo.seed", format!("must be >= 0, got {s}"))),
            _ => Ok(()),
        }
    }
}

impl CompareSettings {
    fn validate(&self) -> Result<()> {
        for c in self.controllers.iter().flatten() {
            if ControllerKind::from_name(c).is_none() {
                let names = ControllerKind::NAMES;
                return Err(invalid(
                    "compare.controllers",
                    format!("unknown controller {c:?}; expected one of {names:?}"),
                ));
            }
        }
        if let Some(dts) = &self.dts {
            if dts.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
                return Err(invalid("compare.dts", format!("every step must be finite and > 0, got {dts:?}")));
            }
        }
        Ok(())
    }
}
