//! The results folder: its parts, `curves.parquet`, `summary.json`, `manifest.json`.
//!
//! [`ResultsWriter`] is the one way results reach the disk. Each file is
//! written under a temporary name and renamed when complete, as soon as its
//! content is ready, so a failure later in the run loses nothing already
//! written and never leaves a half-written file under a final name.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use polars::prelude::*;
use serde_json::{Value, json};
use solver_core::frf::frf;
use solver_core::peaks::Band;
use solver_core::{Dof, Input, Model, Param, Params};
use study_spec::Study;

use crate::columns::{MODE_COLUMNS, MetricColumn, rank_column};
use crate::manifest::{MANIFEST, Manifest, PARTS_DIR};
use crate::plots::PLOTS;
use crate::sensitivity::SENSITIVITY;
use crate::sweep::Record;

/// File names inside a results folder (besides the manifest and the parts folder).
pub const CURVES: &str = "curves.parquet";
/// Summary.
pub const SUMMARY: &str = "summary.json";

/// Frequencies per curve: over the road band, and for the drum up to [`DRUM_CURVE_MAX_HZ`].
pub const CURVE_POINTS: usize = 300;
/// Upper end of the drum transmissibility curves, Hz.
pub const DRUM_CURVE_MAX_HZ: f64 = 60.0;

/// What to do with results already in the folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to touch them (the default of `run`).
    Refuse,
    /// Remove them first (`--force`).
    Replace,
    /// Keep them (`--resume`).
    Keep,
}

/// Writes the files of one results folder, each atomically.
pub struct ResultsWriter {
    dir: PathBuf,
}

impl ResultsWriter {
    /// Prepares `dir` (and its parts folder) for results, dealing with earlier ones as
    /// `existing` says.
    pub fn create(dir: &Path, existing: Existing) -> Result<Self> {
        let found: Vec<&str> = [MANIFEST, PARTS_DIR, CURVES, SUMMARY, SENSITIVITY, PLOTS]
            .into_iter()
            .filter(|f| dir.join(f).exists())
            .collect();
        if !found.is_empty() {
            match existing {
                Existing::Keep => {}
                Existing::Refuse => bail!(
                    "{} already holds results ({}); pass --resume to finish an interrupted sweep or --force to overwrite them",
                    dir.display(),
                    found.join(", ")
                ),
                Existing::Replace => {
                    for f in found {
                        let p = dir.join(f);
                        let r = if p.is_dir() {
                            std::fs::remove_dir_all(&p)
                        } else {
                            std::fs::remove_file(&p)
                        };
                        r.with_context(|| format!("removing {}", p.display()))?;
                    }
                }
            }
        }
        let parts = dir.join(PARTS_DIR);
        std::fs::create_dir_all(&parts).with_context(|| format!("creating {}", parts.display()))?;
        // Files a killed run was writing: never listed, never complete.
        for d in [dir, parts.as_path()] {
            for entry in std::fs::read_dir(d).with_context(|| format!("listing {}", d.display()))? {
                let path = entry?.path();
                if path.extension().is_some_and(|e| e == "partial") {
                    std::fs::remove_file(&path)
                        .with_context(|| format!("removing {}", path.display()))?;
                }
            }
        }
        Ok(Self { dir: dir.to_owned() })
    }

    /// The folder written to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn atomically(&self, name: &str, write: impl FnOnce(File) -> Result<()>) -> Result<PathBuf> {
        let path = self.dir.join(name);
        let tmp = match path.parent() {
            Some(parent) => {
                parent.join(format!(".{}.partial", path.file_name().unwrap_or_default().display()))
            }
            None => PathBuf::from(format!(".{name}.partial")),
        };
        let file = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        write(file).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
        Ok(path)
    }

    /// Writes a table as zstd-compressed Parquet, synced to disk before it is renamed.
    pub fn parquet(&self, name: &str, df: &mut DataFrame) -> Result<PathBuf> {
        self.atomically(name, |f| {
            let f2 = f.try_clone()?;
            ParquetWriter::new(f).with_compression(ParquetCompression::Zstd(None)).finish(df)?;
            f2.sync_all()?;
            Ok(())
        })
    }

    /// Writes one part of the configurations dataset.
    pub fn part(&self, file: &str, df: &mut DataFrame) -> Result<PathBuf> {
        self.parquet(&format!("{PARTS_DIR}/{file}"), df)
    }

    /// Writes the manifest.
    pub fn manifest(&self, m: &Manifest) -> Result<PathBuf> {
        self.json(MANIFEST, &serde_json::to_value(m)?)
    }

    /// Writes pretty-printed JSON.
    pub fn json(&self, name: &str, value: &Value) -> Result<PathBuf> {
        self.atomically(name, |mut f| {
            serde_json::to_writer_pretty(&mut f, value)?;
            f.write_all(b"\n")?;
            f.sync_all()?;
            Ok(())
        })
    }
}

/// A part of the configurations table: one row per record, in the records' order.
/// The `rank_*` columns are null until the ranking pass fills them.
pub fn configs_frame(
    study: &Study,
    columns: &[MetricColumn],
    records: &[Record],
) -> PolarsResult<DataFrame> {
    let n = records.len();
    let mut cols: Vec<Column> = Vec::new();
    cols.push(Column::new("config_id".into(), records.iter().map(|r| r.id).collect::<Vec<u64>>()));
    for (k, axis) in study.axes.iter().enumerate() {
        let v: Vec<f64> = records.iter().map(|r| r.axis_values[k]).collect();
        cols.push(Column::new(axis.name.as_str().into(), v));
    }
    for p in Param::ALL {
        let v: Vec<f64> = records.iter().map(|r| r.params.get(p)).collect();
        cols.push(Column::new(p.name().into(), v));
    }
    let status: Vec<&str> = records.iter().map(|r| r.status.as_str()).collect();
    cols.push(Column::new("status".into(), status));
    for k in 0..MODE_COLUMNS {
        let mode = |r: &Record| r.modes.get(k).copied();
        let hz: Vec<Option<f64>> = records.iter().map(|r| mode(r).map(|m| m.natural_hz)).collect();
        let zeta: Vec<Option<f64>> = records.iter().map(|r| mode(r).map(|m| m.zeta)).collect();
        let dof: Vec<Option<&str>> =
            records.iter().map(|r| mode(r).map(|m| m.dominant.name())).collect();
        cols.push(Column::new(format!("mode{}_hz", k + 1).into(), hz));
        cols.push(Column::new(format!("mode{}_zeta", k + 1).into(), zeta));
        cols.push(Column::new(format!("mode{}_dof", k + 1).into(), dof));
    }
    for (j, c) in columns.iter().enumerate() {
        let v: Vec<Option<f64>> = records.iter().map(|r| r.values[j]).collect();
        cols.push(Column::new(c.name.as_str().into(), v));
    }
    for d in 0..study.drum_tags.len() {
        cols.push(Column::new(rank_column(study, d).into(), vec![None::<u64>; n]));
    }
    DataFrame::new(n, cols)
}

/// The `curves.parquet` table (long format) for `configs`: `(config_id, params)`,
/// `None` for the baseline. Road over the study's band, drum from the band's lower
/// edge to [`DRUM_CURVE_MAX_HZ`]; `acc_per_unit = w^2 |H|`, `re`/`im` of H.
pub fn curves_frame(study: &Study, configs: &[(Option<u64>, Params)]) -> Result<DataFrame> {
    let road_f = study.excitation.band.log_grid(CURVE_POINTS);
    let drum_band = Band::new(study.excitation.band.lo_hz.min(0.1), DRUM_CURVE_MAX_HZ)?;
    let drum_f = drum_band.log_grid(CURVE_POINTS);
    let (mut id, mut input, mut output) = (Vec::new(), Vec::new(), Vec::new());
    let (mut freq, mut acc, mut re, mut im) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &(cid, params) in configs {
        let Ok(model) = Model::new(params) else { continue };
        for (inp, freqs) in [(Input::Road, &road_f), (Input::Drum, &drum_f)] {
            let points = frf(&model, inp, freqs);
            for dof in Dof::ALL {
                let i = dof.index();
                for p in &points {
                    id.push(cid);
                    input.push(inp.name());
                    output.push(dof.name());
                    freq.push(p.freq_hz);
                    acc.push(p.acc[i]);
                    re.push(p.h[i].re);
                    im.push(p.h[i].im);
                }
            }
        }
    }
    let n = id.len();
    Ok(DataFrame::new(
        n,
        vec![
            Column::new("config_id".into(), id),
            Column::new("input".into(), input),
            Column::new("output".into(), output),
            Column::new("freq_hz".into(), freq),
            Column::new("acc_per_unit".into(), acc),
            Column::new("re".into(), re),
            Column::new("im".into(), im),
        ],
    )?)
}

/// One configuration as JSON: id, rank, axis values and every metric column.
pub fn config_json(
    study: &Study,
    columns: &[MetricColumn],
    r: &Record,
    rank: Option<u64>,
    drum: Option<usize>,
) -> Value {
    let axes: serde_json::Map<String, Value> =
        study.axes.iter().zip(&r.axis_values).map(|(a, v)| (a.name.clone(), json!(v))).collect();
    let metrics: serde_json::Map<String, Value> = columns
        .iter()
        .zip(&r.values)
        .filter(|(c, _)| drum.is_none_or(|d| !c.metric.per_drum() || c.drum == d))
        .map(|(c, v)| (c.name.clone(), json!(v)))
        .collect();
    let mut o = json!({ "config_id": r.id, "status": r.status, "axes": axes, "metrics": metrics });
    if let Some(rank) = rank {
        o["rank"] = json!(rank);
    }
    o
}
