//! The results folder: `configs.parquet`, `curves.parquet`, `summary.json`.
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
use crate::sweep::Record;

/// File names inside a results folder.
pub const CONFIGS: &str = "configs.parquet";
/// Response curves.
pub const CURVES: &str = "curves.parquet";
/// Summary.
pub const SUMMARY: &str = "summary.json";

/// Frequencies per curve: over the road band, and for the drum up to [`DRUM_CURVE_MAX_HZ`].
pub const CURVE_POINTS: usize = 300;
/// Upper end of the drum transmissibility curves, Hz.
pub const DRUM_CURVE_MAX_HZ: f64 = 60.0;

/// Writes the files of one results folder, each atomically.
pub struct ResultsWriter {
    dir: PathBuf,
}

impl ResultsWriter {
    /// Prepares `dir`: refuses one that already holds results unless `force`, in which
    /// case the previous results files are removed first.
    pub fn create(dir: &Path, force: bool) -> Result<Self> {
        let existing: Vec<&str> =
            [CONFIGS, CURVES, SUMMARY].into_iter().filter(|f| dir.join(f).exists()).collect();
        if !existing.is_empty() {
            if !force {
                bail!(
                    "{} already holds results ({}); pass --force to overwrite them",
                    dir.display(),
                    existing.join(", ")
                );
            }
            for f in existing {
                std::fs::remove_file(dir.join(f))
                    .with_context(|| format!("removing {}", dir.join(f).display()))?;
            }
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self { dir: dir.to_owned() })
    }

    /// The folder written to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn atomically(&self, name: &str, write: impl FnOnce(File) -> Result<()>) -> Result<PathBuf> {
        let path = self.dir.join(name);
        let tmp = self.dir.join(format!(".{name}.partial"));
        let file = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        write(file).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
        Ok(path)
    }

    /// Writes a table as zstd-compressed Parquet.
    pub fn parquet(&self, name: &str, df: &mut DataFrame) -> Result<PathBuf> {
        self.atomically(name, |f| {
            ParquetWriter::new(f).with_compression(ParquetCompression::Zstd(None)).finish(df)?;
            Ok(())
        })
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

/// The `configs.parquet` table: one row per record, in the records' order.
pub fn configs_frame(
    study: &Study,
    columns: &[MetricColumn],
    records: &[Record],
    ranks: &[Vec<u64>],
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
    for (d, r) in ranks.iter().enumerate() {
        cols.push(Column::new(rank_column(study, d).into(), r.clone()));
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
