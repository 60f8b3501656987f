//! # study-spec
//!
//! The cabsweep study file: a TOML document naming a baseline roller, the
//! excitation, grids of parameters, the ranking and the output. The format is
//! documented in `docs/study-format.md`.
//!
//! Parsing is two-stage. [`raw`] mirrors the file with serde and rejects
//! unknown keys; [`Study::from_toml`] then validates it into solver-core types
//! (ranges, parameter names, physical admissibility at every axis value), so
//! that nothing downstream sees the file format. Every error names the file,
//! the key path and the offending value; parse errors also carry the line and
//! column that the TOML parser reports.
//!
//! [`measurement`] holds the study's measurements of the user's roller and reads
//! their CSV files ([`measurement::read`], each refusal naming the file, the row
//! and the column); the study itself holds only their paths.

mod canonical;
pub mod columns;
pub mod measurement;
pub mod metric;
pub mod raw;
mod resolve;
pub mod robust;
mod suggest;

use std::fmt;
use std::path::Path;

use solver_core::{Excitation, Param, Params};

pub use metric::{Metric, Tag};
pub use robust::Robust;

pub use resolve::drum_tag;

/// A study file that could not be read, parsed or validated.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {kind}")]
pub struct StudyError {
    /// The study file (as given).
    pub file: String,
    /// What is wrong.
    pub kind: ErrorKind,
}

/// What is wrong with a study file.
#[derive(Debug, thiserror::Error)]
pub enum ErrorKind {
    /// The file could not be read.
    #[error("cannot read the study file: {0}")]
    Io(#[from] std::io::Error),
    /// The path is no regular file (a directory, a FIFO, a device, a socket): refused
    /// from its metadata, before it is opened, so that reading never blocks.
    #[error("is {what}, not a study file (a regular file of TOML text)")]
    NotAFile {
        /// What it is: "a directory", "a FIFO (named pipe)", ...
        what: &'static str,
    },
    /// The file is larger than any study ([`MAX_FILE_BYTES`]): refused before it is
    /// read or parsed.
    #[error(
        "the study file is {bytes} bytes, above the limit of {limit} bytes (1 MiB; a study is a few kilobytes: an axis of many values is a linspace or logspace)"
    )]
    TooLarge {
        /// Its size (at least: the bytes found before the reading stopped).
        bytes: u64,
        /// [`MAX_FILE_BYTES`].
        limit: u64,
    },
    /// Not TOML, an unknown key or a wrong type: the parser's message, with line and column.
    #[error("{0}")]
    Toml(String),
    /// A value that parses but is not valid.
    #[error("`{key}` = {value}: {reason}")]
    Invalid {
        /// Key path, e.g. `axis[1].linspace`.
        key: String,
        /// The offending value as written.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A value outside what any roller has (a sag bound above 1 m): refused unless
    /// the study is loaded with [`LoadOptions::allow_implausible`], which makes it a
    /// warning.
    #[error("`{key}` = {value}: {reason}; if it is meant, --allow-implausible accepts it")]
    Implausible {
        /// Key path, e.g. `constraints.sag_c1.max`.
        key: String,
        /// The offending value as written.
        value: String,
        /// What no roller has, and the likely slip.
        reason: String,
    },
}

impl StudyError {
    /// Whether the study was refused for a value outside what any roller has alone
    /// ([`ErrorKind::Implausible`]): [`LoadOptions::allow_implausible`] would accept it.
    pub fn is_implausible(&self) -> bool {
        matches!(self.kind, ErrorKind::Implausible { .. })
    }
}

/// How a study file is read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Accept values outside what any roller has (a sag bound above 1 m, a stroke
    /// bound above 0.5 m, a bound on a parameter outside its range: docs/study-format.md,
    /// Validation) as warnings in [`Study::warnings`] instead of refusing the study
    /// with [`ErrorKind::Implausible`]: `--allow-implausible`, and every study read
    /// back from a results folder (it was accepted when its run started).
    pub allow_implausible: bool,
}

impl LoadOptions {
    /// Every check an error: what [`Study::load`] and [`Study::from_toml`] do.
    pub const STRICT: Self = Self { allow_implausible: false };
    /// Values outside what any roller has accepted, as warnings: for a study that was
    /// accepted so once (the study text of a results folder's manifest).
    pub const ALLOW_IMPLAUSIBLE: Self = Self { allow_implausible: true };
}

/// The largest study file read, in bytes: 1 MiB. A study of every feature written
/// out is a few kilobytes; a larger file is refused before it is read or parsed, so
/// that no input costs more memory than this (and its parse) before its counts are
/// checked.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// The TOML parser's message with every quoted value longer than
/// [`resolve::MAX_SHOWN`] characters cut to them (`"xxx..." (5000000 characters)`),
/// and every line still longer than 400 characters (the source line; the carets
/// under it beyond 120) cut: a long value of the wrong type is shown once, in a few
/// lines, not at its length three times.
fn clip_message(message: &str) -> String {
    const MAX_LINE: usize = 400;
    const MAX_CARETS: usize = 120;
    let mut out = String::with_capacity(message.len().min(4096));
    for (n, line) in message.lines().enumerate() {
        if n > 0 {
            out.push('\n');
        }
        let mut clipped = String::new();
        let mut rest = line;
        while let Some(open) = rest.find('"') {
            clipped.push_str(&rest[..=open]);
            let after = &rest[open + 1..];
            // The closing quote: the next one not escaped.
            let mut close = None;
            let mut escaped = false;
            for (i, c) in after.char_indices() {
                match c {
                    '\\' if !escaped => escaped = true,
                    '"' if !escaped => {
                        close = Some(i);
                        break;
                    }
                    _ => escaped = false,
                }
            }
            let (inner, tail) = match close {
                Some(i) => (&after[..i], &after[i..]),
                None => (after, ""),
            };
            let count = inner.chars().count();
            if count > resolve::MAX_SHOWN {
                let cut: String = inner.chars().take(resolve::MAX_SHOWN).collect();
                clipped.push_str(&format!("{cut}...\" ({count} characters)"));
                rest = tail.strip_prefix('"').unwrap_or(tail);
            } else {
                clipped.push_str(inner);
                match tail.strip_prefix('"') {
                    Some(t) => {
                        clipped.push('"');
                        rest = t;
                    }
                    None => rest = tail,
                }
            }
        }
        clipped.push_str(rest);
        // The carets under the source line: as many as the value was long.
        let carets = clipped.chars().all(|c| " |^".contains(c));
        let max = if carets { MAX_CARETS } else { MAX_LINE };
        if clipped.chars().count() > max {
            let cut: String = clipped.chars().take(max).collect();
            out.push_str(&cut);
            out.push_str("...");
        } else {
            out.push_str(&clipped);
        }
    }
    out
}

/// What a path that is no regular file is, from its metadata.
fn not_a_file(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() { "a directory" } else { "not a regular file" }
}

/// The text of the study file at `path`: a regular file (checked from its metadata
/// before it is opened, so that a FIFO or a device is refused without blocking) of
/// at most [`MAX_FILE_BYTES`] (checked from the metadata, and again while reading: at
/// most one byte more is read).
fn read_study(path: &Path) -> Result<String, ErrorKind> {
    use std::io::Read;
    let too_large = |bytes| ErrorKind::TooLarge { bytes, limit: MAX_FILE_BYTES };
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(ErrorKind::NotAFile { what: not_a_file(meta.file_type()) });
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_large(meta.len()));
    }
    let file = std::fs::File::open(path)?;
    // The path may have been replaced between the two looks: the file opened is
    // what counts.
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(ErrorKind::NotAFile { what: not_a_file(meta.file_type()) });
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(meta.len().max(bytes.len() as u64)));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        ErrorKind::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {at})"),
        ))
    })
}

/// What an axis does to the parameters at its value `v`.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    /// `p = p0 * v^e` for each (parameter, exponent).
    Scale(Vec<(Param, f64)>),
    /// `p = v` for each parameter (one or more).
    Set(Vec<Param>),
}

impl Effect {
    /// The parameters it changes, in the order written.
    pub fn params(&self) -> Vec<Param> {
        match self {
            Effect::Scale(terms) => terms.iter().map(|&(p, _)| p).collect(),
            Effect::Set(ps) => ps.clone(),
        }
    }
}

/// One axis of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The axis name (a column of the results).
    pub name: String,
    /// Its values, in order.
    pub values: Vec<f64>,
    /// What it does.
    pub effect: Effect,
    /// Whether its values are log-spaced (`logspace`): samples are then drawn
    /// uniformly in `ln v`.
    pub log: bool,
}

impl Axis {
    /// The range its samples are drawn from: its smallest to its largest value.
    pub fn range(&self) -> (f64, f64) {
        let lo = self.values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }

    /// The value at `u` in [0, 1) of its range (uniform, or uniform in `ln v`).
    pub fn at(&self, u: f64) -> f64 {
        let (lo, hi) = self.range();
        if self.log { lo * (hi / lo).powf(u) } else { lo + (hi - lo) * u }
    }

    /// Applies this axis at value `v` to `params`.
    pub fn apply(&self, params: &mut Params, v: f64) {
        match &self.effect {
            Effect::Scale(terms) => {
                for &(p, e) in terms {
                    params.set(p, params.get(p) * v.powf(e));
                }
            }
            Effect::Set(ps) => {
                for &p in ps {
                    params.set(p, v);
                }
            }
        }
    }
}

/// `[optimize]`: the best design between the grid points, under the study's bounds
/// (its `[constraints]`), by local searches from the design's best configurations.
#[derive(Clone, Debug, PartialEq)]
pub struct Optimize {
    /// The result column minimised (or maximised): a metric column or a mode's.
    pub objective: String,
    /// Its order: [`Order::Asc`] minimises.
    pub order: Order,
    /// Local searches, from the best feasible (else least infeasible)
    /// configurations of the design.
    pub starts: usize,
    /// Evaluations at most of each local search.
    pub max_evaluations: usize,
    /// The relative tolerance on the objective and the variables.
    pub tolerance: f64,
    /// The variables, each continuous over its range (`values`' smallest to
    /// largest), acting as an axis does; searched in `ln v` where `log`.
    pub variables: Vec<Axis>,
    /// Whether the variables are the study's axes (applied as the grid applies
    /// them), else the study's own (applied to the baseline alone).
    pub from_axes: bool,
    /// The trade-off, if asked for.
    pub front: Option<FrontSpec>,
}

impl Optimize {
    /// The parameters of `study` at the variables' values `x`: the baseline with the
    /// study's axes applied as the grid applies them (the variables at `x`, an axis of
    /// one value at it), or, for variables of their own, the baseline with them alone.
    pub fn params(&self, study: &Study, x: &[f64]) -> Params {
        let mut p = study.base;
        if self.from_axes {
            for a in &study.axes {
                match self.variables.iter().position(|v| v.name == a.name) {
                    Some(k) => a.apply(&mut p, x[k]),
                    None => a.apply(&mut p, a.values[0]),
                }
            }
        } else {
            for (v, &xv) in self.variables.iter().zip(x) {
                v.apply(&mut p, xv);
            }
        }
        p
    }
}

/// `[optimize.front]`: the optimum as the bound on `columns` takes each of `values`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontSpec {
    /// The bounded result columns, sharing one value.
    pub columns: Vec<String>,
    /// Which side the value bounds (`Min` where the study bounds them from below).
    pub side: Side,
    /// The bound's values, increasing.
    pub values: Vec<f64>,
}

/// Ascending or descending ranking (`asc`, `desc` in the summary).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// Smallest first (the default: lower acceleration is better).
    Asc,
    /// Largest first.
    Desc,
}

/// How configurations are ranked at each drum point.
#[derive(Clone, Debug, PartialEq)]
pub struct Ranking {
    /// The metric (tagged by drum point in the results when it depends on it).
    pub by: Metric,
    /// Its order.
    pub order: Order,
    /// How many the summary lists per drum point.
    pub top: usize,
    /// Metrics whose Pareto front (all minimised) the summary lists; empty for none.
    pub pareto: Vec<Metric>,
}

/// A space-filling design in place of the grid (`[sampling]`; `lhs`, `sobol` in the
/// summary).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplingMethod {
    /// A Latin hypercube: one sample in each of `samples` strata of every axis.
    Lhs,
    /// A Sobol sequence (digitally shifted by the seed; seed 0 is the plain sequence).
    Sobol,
}

/// `[sampling]`: `samples` points over the axes' ranges instead of their grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampling {
    /// The design.
    pub method: SamplingMethod,
    /// How many points.
    pub samples: u64,
    /// Its seed: the same seed gives the same points.
    pub seed: u64,
}

/// The points of a [`Sampling`], built once per study.
#[derive(Clone)]
pub struct SampleDesign {
    spec: Sampling,
    points: Points,
}

#[derive(Clone)]
enum Points {
    Lhs(analysis::LatinHypercube),
    Sobol(analysis::SobolSequence),
}

impl SampleDesign {
    fn new(spec: Sampling, dims: usize) -> Result<Self, analysis::DesignError> {
        let points = match spec.method {
            SamplingMethod::Lhs => {
                Points::Lhs(analysis::LatinHypercube::new(spec.samples, dims, spec.seed)?)
            }
            SamplingMethod::Sobol => {
                Points::Sobol(analysis::SobolSequence::shifted(dims, spec.seed)?)
            }
        };
        Ok(Self { spec, points })
    }

    /// Point `id` in the unit cube, one coordinate per axis.
    pub fn point(&self, id: u64, out: &mut [f64]) {
        match &self.points {
            Points::Lhs(l) => l.point(id, out),
            Points::Sobol(s) => s.point(id, out),
        }
    }

    /// Its specification.
    pub fn spec(&self) -> Sampling {
        self.spec
    }
}

impl PartialEq for SampleDesign {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec
    }
}

impl fmt::Debug for SampleDesign {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.spec.fmt(f)
    }
}

/// One input of a Sobol sensitivity analysis and its range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SobolInput {
    /// The parameter.
    pub param: Param,
    /// Its range (uniform).
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// `[sensitivity]`: how the study's metrics respond to its parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum Sensitivity {
    /// Elasticities at the baseline by central differences.
    Oat {
        /// Relative step: each parameter times `1 +- step`.
        step: f64,
        /// The parameters varied.
        params: Vec<Param>,
    },
    /// First-order and total Sobol indices over ranges of the parameters.
    Sobol {
        /// The inputs and their ranges.
        inputs: Vec<SobolInput>,
        /// The metrics analysed (each at every drum point when it depends on it).
        metrics: Vec<Metric>,
        /// Base sample count N (the design evaluates N (d + 2) configurations).
        samples: u64,
        /// Bootstrap resamples for the intervals.
        bootstrap: usize,
        /// Confidence level of the intervals.
        confidence: f64,
        /// Bootstrap seed.
        seed: u64,
    },
}

/// A validated study.
#[derive(Clone, Debug, PartialEq)]
pub struct Study {
    /// The study's name (the default results folder is `results/<name>`).
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The baseline roller: the preset with `[model.params]` applied.
    pub base: Params,
    /// Road and drum excitation.
    pub excitation: Excitation,
    /// The drum points' tags, parallel to `excitation.drums`.
    pub drum_tags: Vec<String>,
    /// The operations' names, parallel to `excitation.operations`.
    pub operation_names: Vec<String>,
    /// Grid axes; the grid is their Cartesian product, the last varying fastest.
    pub axes: Vec<Axis>,
    /// The ranking.
    pub rank: Ranking,
    /// Output folder from `[output] dir`, if given.
    pub output_dir: Option<String>,
    /// How many of the best configurations per drum point get curves.
    pub curves_top: usize,
    /// Warnings about the baseline (admissible but suspicious), as text.
    pub warnings: Vec<String>,
    /// A space-filling design over the axes' ranges in place of their grid.
    pub sampling: Option<SampleDesign>,
    /// The sensitivity analysis to run, if any.
    pub sensitivity: Option<Sensitivity>,
    /// The bounds of `[constraints]`, each side of a column's range one bound.
    pub constraints: Vec<Bound>,
    /// `[optimize]`, if the study asks for the best design between its points.
    pub optimize: Option<Optimize>,
    /// `[robust]`, if every configuration is evaluated in several cases.
    pub robust: Option<Robust>,
    /// The measurements of the user's roller (`[[measurement]]`, section 15): their
    /// files are read by the caller, [`measurement::read`].
    pub measurements: Vec<measurement::Measurement>,
    /// `[calibrate]`: the parameters fitted to the measurements before the rest of
    /// the study runs on the fitted roller.
    pub calibrate: Option<measurement::Calibrate>,
}

/// Which side of a column's range a [`Bound`] limits (`min`, `max` in the summary).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// `column >= value`.
    Min,
    /// `column <= value`.
    Max,
}

/// A bound on a numeric result column: a configuration whose value is outside it,
/// or missing, is infeasible (docs/model.md section 14).
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The column, e.g. `sag_c1`.
    pub column: String,
    /// Lower or upper.
    pub side: Side,
    /// The limit, in the column's unit.
    pub value: f64,
}

impl Bound {
    /// The bound as text, `sag_c1<=0.045`, `mode1_hz>=1`: its name in the results.
    pub fn name(&self) -> String {
        let op = if self.side == Side::Min { ">=" } else { "<=" };
        format!("{}{op}{}", self.column, self.value)
    }

    /// Whether `value` (`None`: missing) satisfies the bound.
    pub fn admits(&self, value: Option<f64>) -> bool {
        match (value, self.side) {
            (Some(v), Side::Min) => v >= self.value,
            (Some(v), Side::Max) => v <= self.value,
            (None, _) => false,
        }
    }

    /// A bound written `column<=value` or `column>=value` (spaces allowed), as
    /// `cabsweep rank --constraint` takes it; the column is checked against `study`'s,
    /// and a value outside what any roller has is refused, as in `[constraints]`.
    pub fn parse(text: &str, study: &Study) -> Result<Bound, ErrorKind> {
        Self::parse_with(text, study, &LoadOptions::STRICT)
    }

    /// [`Bound::parse`], a value outside what any roller has accepted where `options`
    /// allow it.
    pub fn parse_with(
        text: &str,
        study: &Study,
        options: &LoadOptions,
    ) -> Result<Bound, ErrorKind> {
        let key = "--constraint";
        let (column, side, value) = if let Some((c, v)) = text.split_once("<=") {
            (c, Side::Max, v)
        } else if let Some((c, v)) = text.split_once(">=") {
            (c, Side::Min, v)
        } else {
            return Err(ErrorKind::Invalid {
                key: key.into(),
                value: format!("{text:?}"),
                reason: "write `column<=value` or `column>=value`, e.g. 'sag_c1<=0.04'".into(),
            });
        };
        let column = column.trim().to_owned();
        let value: f64 = value.trim().parse().map_err(|_| ErrorKind::Invalid {
            key: key.into(),
            value: format!("{text:?}"),
            reason: format!("`{}` is not a number", value.trim()),
        })?;
        resolve::known_column(key, &column, study)?;
        if !value.is_finite() {
            return Err(ErrorKind::Invalid {
                key: key.into(),
                value: format!("{text:?}"),
                reason: "the bound must be finite".into(),
            });
        }
        if let Some(f) = resolve::implausible_bound(key, &column, value, study)
            && !options.allow_implausible
        {
            return Err(ErrorKind::Implausible {
                key: f.key,
                value: format!("{text:?}"),
                reason: f.reason,
            });
        }
        Ok(Bound { column, side, value })
    }
}

/// One point of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// 0-based grid index.
    pub id: u64,
    /// The value of each axis, in axis order.
    pub axis_values: Vec<f64>,
    /// The parameters actually used.
    pub params: Params,
}

impl Study {
    /// Reads and validates the study file at `path`, strictly ([`LoadOptions::STRICT`]).
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        Self::load_with(path, &LoadOptions::STRICT)
    }

    /// Reads and validates the study file at `path` as `options` say.
    pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Self, StudyError> {
        Self::load_with_text(path, options).map(|(study, _)| study)
    }

    /// Like [`Study::load_with`], also returning the file's text (kept with results).
    pub fn load_with_text(
        path: &Path,
        options: &LoadOptions,
    ) -> Result<(Self, String), StudyError> {
        let file = path.display().to_string();
        let text = read_study(path).map_err(|kind| StudyError { file: file.clone(), kind })?;
        Ok((Self::from_toml_with(&text, &file, options)?, text))
    }

    /// Parses and validates study text strictly; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, StudyError> {
        Self::from_toml_with(text, file, &LoadOptions::STRICT)
    }

    /// Parses and validates study text as `options` say; `file` names it in errors.
    pub fn from_toml_with(
        text: &str,
        file: &str,
        options: &LoadOptions,
    ) -> Result<Self, StudyError> {
        let err = |kind| StudyError { file: file.to_owned(), kind };
        let raw: raw::RawStudy =
            toml::from_str(text).map_err(|e| err(ErrorKind::Toml(clip_message(&e.to_string()))))?;
        resolve::resolve(raw, options).map_err(err)
    }

    /// Number of configurations: the samples of `[sampling]`, else the grid's (1
    /// without axes).
    pub fn len(&self) -> u64 {
        match &self.sampling {
            Some(s) => s.spec.samples,
            None => self.axes.iter().map(|a| a.values.len() as u64).product(),
        }
    }

    /// Whether the grid is empty (never, for a validated study).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The configuration with index `id` (`id < len()`): grid point or sample `id`.
    pub fn config(&self, id: u64) -> Config {
        let mut axis_values = vec![0.0; self.axes.len()];
        if let Some(design) = &self.sampling {
            design.point(id, &mut axis_values);
            for (v, axis) in axis_values.iter_mut().zip(&self.axes) {
                *v = axis.at(*v);
            }
        } else {
            let mut rest = id;
            for (k, axis) in self.axes.iter().enumerate().rev() {
                let n = axis.values.len() as u64;
                axis_values[k] = axis.values[(rest % n) as usize];
                rest /= n;
            }
        }
        let mut params = self.base;
        for (axis, &v) in self.axes.iter().zip(&axis_values) {
            axis.apply(&mut params, v);
        }
        Config { id, axis_values, params }
    }

    /// The grid point that is the baseline, if the grid has one: each axis at a value
    /// that leaves the baseline's parameters as they are (a scale's 1, a set's own
    /// value), the axes' values and the point's id. `None` for a sampled design or
    /// where an axis has no such value.
    pub fn baseline_point(&self) -> Option<(u64, Vec<f64>)> {
        if self.sampling.is_some() || self.axes.is_empty() {
            return None;
        }
        let (mut id, mut values) = (0u64, Vec::with_capacity(self.axes.len()));
        for axis in &self.axes {
            let j = axis.values.iter().position(|&v| {
                let mut p = self.base;
                axis.apply(&mut p, v);
                Param::ALL.iter().all(|&q| p.get(q).to_bits() == self.base.get(q).to_bits())
            })?;
            id = id * axis.values.len() as u64 + j as u64;
            values.push(axis.values[j]);
        }
        Some((id, values))
    }

    /// The evaluations of one configuration: its own, and its `[robust]` cases.
    pub fn evaluations_per_config(&self) -> u64 {
        1 + self.robust.as_ref().map_or(0, |r| r.cases() as u64)
    }

    /// The unit of `metric`'s columns: [`Metric::unit`], or for a `[robust]` column
    /// its metric's (a share and a count have none: "-").
    pub fn metric_unit(&self, metric: Metric) -> &'static str {
        match metric {
            Metric::Robust(k) => {
                let Some(r) = &self.robust else { return "" };
                let c = &r.columns[usize::from(k)];
                match (&c.stat, c.metric) {
                    (robust::Stat::Exceed | robust::Stat::Cases, _) | (_, None) => "-",
                    (_, Some(m)) => r.metrics[m].metric.unit(),
                }
            }
            m => m.unit(),
        }
    }

    /// Whether `metric` is a daily exposure ([`Metric::is_exposure`]) or a `[robust]`
    /// statistic that is one (its best, worst, mean, a quantile or a scenario's own
    /// value of an A(8); not a share or a count).
    pub fn is_exposure(&self, metric: Metric) -> bool {
        match (metric, &self.robust) {
            (Metric::Robust(k), Some(r)) => {
                let c = &r.columns[usize::from(k)];
                let value = matches!(
                    c.stat,
                    robust::Stat::Best
                        | robust::Stat::Worst
                        | robust::Stat::Mean
                        | robust::Stat::Quantile(_)
                        | robust::Stat::Scenario(_)
                );
                value && c.metric.is_some_and(|j| r.metrics[j].metric.is_exposure())
            }
            (m, _) => m.is_exposure(),
        }
    }

    /// Whether result column `column` is [`Study::is_exposure`]: the column's metric
    /// looked up among the study's (a column that names none is not).
    pub fn is_exposure_column(&self, column: &str) -> bool {
        self.metric_named("", column).is_ok_and(|m| self.is_exposure(m))
    }

    /// The name of `metric` as a study writes it: [`Metric::name`], prefixed with
    /// `op_{operation}_` for the metrics of one operation (`op_compaction_seat_z_aw`);
    /// result columns add the drum tag to those that depend on the drum point.
    pub fn metric_label(&self, metric: Metric) -> String {
        if let (Metric::Robust(k), Some(r)) = (metric, &self.robust) {
            return r.columns[usize::from(k)].name.clone();
        }
        match metric.operation() {
            Some(o) => format!("op_{}_{}", self.operation_names[o], metric.name()),
            None => metric.name(),
        }
    }

    /// The metric a study file or a command line names `name` (`key` names where, in
    /// the error): see [`Study::metric_label`].
    pub fn metric_named(&self, key: &str, name: &str) -> Result<Metric, ErrorKind> {
        resolve::study_metric(key, name, self)
    }
}

impl fmt::Display for Side {
    /// `min` or `max`, as the summary writes it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::Min => "min",
            Side::Max => "max",
        })
    }
}

impl fmt::Display for Order {
    /// `asc` or `desc`, as the summary writes it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Order::Asc => "asc",
            Order::Desc => "desc",
        })
    }
}

impl fmt::Display for Effect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Effect::Scale(terms) => {
                let t: Vec<String> = terms.iter().map(|(p, e)| format!("{p} x v^{e}")).collect();
                write!(f, "scales {}", t.join(", "))
            }
            Effect::Set(ps) => {
                let names: Vec<&str> = ps.iter().map(|p| p.name()).collect();
                write!(f, "sets {} = v", names.join(", "))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exposures_and_their_statistics_are_known_by_their_metric() {
        // A day with [robust] over a8 and sag_s in a cold scenario: the exposures and
        // the statistics of a8 that are A(8)s (its worst, mean, quantile, a scenario's
        // own) are exposures; the share of cases above, the count, the sag's
        // statistics and the per-drum metrics are not; a name that is no column is
        // none. Looked up through the study's metrics, not by the name's shape.
        let s = Study::from_toml(
            "name = \"e\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[[operation]]\nname = \"compaction\"\nspeed_kmh = 4.0\nroad = \"D\"\nhours = 8.0\n[robust]\nmetrics = [\"a8\", \"sag_s\"]\nquantiles = [0.95]\nexceed = { a8 = 0.5 }\nsamples = 4\n[[robust.scenario]]\nname = \"cold\"\nfactor = { k_c1 = 1.8 }\n[[robust.tolerance]]\nparams = \"k_s\"\nrelative = 0.1\n",
            "e.toml",
        )
        .unwrap();
        for c in ["a8", "a8_z", "a8_x", "a8_q95", "a8_worst", "a8_mean", "a8_best", "sc_cold_a8"] {
            assert!(s.is_exposure_column(c), "{c}");
        }
        for c in [
            "a8_p_exceed",
            "robust_cases",
            "sag_s_worst",
            "sc_cold_sag_s",
            "seat_aw_28hz",
            "op_compaction_av",
            "vdv_z",
            "not_a_column",
        ] {
            assert!(!s.is_exposure_column(c), "{c}");
        }
    }
}
