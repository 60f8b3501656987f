//! `cabsweep plot`: the plots of an existing results folder.

use anyhow::{Context, Result};
use results::layout::PLOTS;
use results::lock::FolderLock;
use results::manifest::Manifest;
use results::reader::study;
use runner::plots::{heat_map_axes, write_all};

use crate::cli::PlotArgs;
use crate::{Outcome, usage};

/// Runs `cabsweep plot`.
pub fn run(args: &PlotArgs) -> Result<Outcome> {
    let s = study(&args.results)?;
    let axes = match args.axes.as_deref() {
        None => None,
        Some([a, b]) => {
            heat_map_axes(&s, a, b).map_err(|e| usage(format!("--axes {a},{b}: {e}")))?;
            Some((a.as_str(), b.as_str()))
        }
        Some(other) => {
            return Err(usage(format!(
                "--axes takes two axis names, e.g. --axes alpha,mount_scale; got {other:?}"
            )));
        }
    };
    // Plots are written into the folder: not while a run or merge writes it.
    let _lock = FolderLock::acquire(&args.results)?;
    let plotted = write_all(&args.results, &s, axes)
        .with_context(|| format!("plotting into {}", args.results.join(PLOTS).display()))?;
    // Listed in the manifest with their digests: the report inlines a figure only
    // through its digest.
    let mut m = Manifest::read(&args.results)?;
    m.plots.extend(results::store::plot_digests(&plotted.files)?);
    results::writer::manifest_atomically(&args.results, &m)?;
    for f in &plotted.files {
        println!("{}", f.display());
    }
    for note in &plotted.skipped {
        eprintln!("note: {note}");
    }
    Ok(Outcome::Success)
}
