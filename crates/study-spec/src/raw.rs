//! Stage one: the study file as written, a serde mirror of the TOML that
//! rejects unknown keys. Nothing here is validated beyond types.

// The fields mirror the keys of the file format, documented once in
// docs/study-format.md rather than a second time here.
#![allow(missing_docs)]

use std::collections::BTreeMap;

use serde::Deserialize;

/// A whole study file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStudy {
    pub name: String,
    pub description: Option<String>,
    #[serde(default)]
    pub model: RawModel,
    pub road: Option<RawRoad>,
    #[serde(default)]
    pub drum: Vec<RawDrum>,
    #[serde(default)]
    pub operation: Vec<RawOperation>,
    #[serde(default)]
    pub axis: Vec<RawAxis>,
    #[serde(default)]
    pub rank: RawRank,
    #[serde(default)]
    pub output: RawOutput,
    pub sampling: Option<RawSampling>,
    pub sensitivity: Option<RawSensitivity>,
    /// `[constraints]`: column name to `{ min = .., max = .. }`, values as written
    /// (checked to be numbers in stage two, with the key in the message).
    #[serde(default)]
    pub constraints: BTreeMap<String, toml::Value>,
    pub optimize: Option<RawOptimize>,
    pub robust: Option<RawRobust>,
    #[serde(default)]
    pub measurement: Vec<RawMeasurement>,
    pub calibrate: Option<RawCalibrate>,
}

/// One `[[measurement]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMeasurement {
    pub name: String,
    pub kind: String,
    pub file: String,
    pub operation: Option<String>,
    pub channels: Option<Vec<String>>,
    pub band: Option<(f64, f64)>,
    pub resolution: Option<f64>,
    pub weight: Option<f64>,
    pub input: Option<String>,
    pub output: Option<String>,
    pub reference: Option<String>,
}

/// `[calibrate]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCalibrate {
    pub starts: Option<i64>,
    pub seed: Option<i64>,
    pub max_evaluations: Option<i64>,
    #[serde(default)]
    pub parameter: Vec<RawCalibrated>,
}

/// One `[[calibrate.parameter]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCalibrated {
    pub name: String,
    pub range: (f64, f64),
    pub log: Option<bool>,
}

/// `[robust]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobust {
    pub metrics: Vec<String>,
    pub quantiles: Option<Vec<f64>>,
    /// Column name to the value whose exceedance share is reported.
    #[serde(default)]
    pub exceed: BTreeMap<String, f64>,
    pub samples: Option<i64>,
    pub seed: Option<i64>,
    pub keep_cases: Option<bool>,
    /// Whether the configuration itself is a scenario (`nominal`, first) beside
    /// `scenario` (default true).
    pub nominal: Option<bool>,
    #[serde(default)]
    pub scenario: Vec<RawScenario>,
    #[serde(default)]
    pub tolerance: Vec<RawTolerance>,
}

/// One `[[robust.scenario]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    pub name: String,
    #[serde(default)]
    pub set: BTreeMap<String, f64>,
    #[serde(default)]
    pub factor: BTreeMap<String, f64>,
}

/// One `[[robust.tolerance]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTolerance {
    pub params: Option<OneOrMany>,
    pub relative: Option<f64>,
    pub distribution: Option<String>,
    /// `"calibration"`: the calibrated parameters drawn from the fit's distribution.
    pub from: Option<String>,
}

/// `[optimize]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOptimize {
    pub objective: String,
    pub order: Option<String>,
    pub starts: Option<i64>,
    pub max_evaluations: Option<i64>,
    pub tolerance: Option<f64>,
    #[serde(default)]
    pub variable: Vec<RawVariable>,
    pub front: Option<RawFront>,
}

/// One `[[optimize.variable]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVariable {
    pub name: String,
    pub range: Vec<f64>,
    pub scale: Option<BTreeMap<String, f64>>,
    pub set: Option<OneOrMany>,
    pub log: Option<bool>,
}

/// `[optimize.front]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFront {
    pub bound: OneOrMany,
    /// As written (each checked to be a number in stage two, with the key).
    pub values: Vec<toml::Value>,
}

/// `[sampling]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSampling {
    pub method: String,
    pub samples: i64,
    pub seed: Option<i64>,
}

/// `[sensitivity]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensitivity {
    pub method: String,
    pub step: Option<f64>,
    pub params: Option<Vec<String>>,
    pub spread: Option<f64>,
    #[serde(default)]
    pub ranges: BTreeMap<String, (f64, f64)>,
    pub metrics: Option<Vec<String>>,
    pub samples: Option<i64>,
    pub bootstrap: Option<i64>,
    pub confidence: Option<f64>,
    pub seed: Option<i64>,
}

/// `[model]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    pub preset: Option<String>,
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
}

/// `[road]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRoad {
    pub amplitude: Option<f64>,
    pub band: Option<Vec<f64>>,
}

/// One `[[drum]]` operating point.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDrum {
    pub frequency: f64,
    pub amplitude: Option<f64>,
    pub eccentric_moment: Option<f64>,
    pub drum_mass: Option<f64>,
}

/// One `[[operation]]` of a driver's day.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOperation {
    pub name: String,
    pub speed_kmh: f64,
    pub road: Option<String>,
    pub gd0: Option<f64>,
    pub waviness: Option<f64>,
    pub direction: Option<String>,
    pub drum: Option<String>,
    pub hours: f64,
}

/// One `[[axis]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAxis {
    pub name: String,
    pub values: Option<Vec<f64>>,
    pub linspace: Option<(f64, f64, i64)>,
    pub logspace: Option<(f64, f64, i64)>,
    pub scale: Option<BTreeMap<String, f64>>,
    pub set: Option<OneOrMany>,
}

/// `set = "p"` or `set = ["p", "q"]`.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    /// One parameter.
    One(String),
    /// Several, all set to the axis value.
    Many(Vec<String>),
}

/// `[rank]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRank {
    pub by: Option<String>,
    pub order: Option<String>,
    pub top: Option<i64>,
    pub pareto: Option<Vec<String>>,
}

/// `[output]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub dir: Option<String>,
    pub curves_top: Option<i64>,
}
