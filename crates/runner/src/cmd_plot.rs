//! `cabsweep plot`: the plots of an existing results folder.

use anyhow::{Context, Result, bail};
use runner::plots::{PLOTS, write_all};
use runner::reader::study;

use crate::Outcome;
use crate::cli::PlotArgs;

/// Runs `cabsweep plot`.
pub fn run(args: &PlotArgs) -> Result<Outcome> {
    let s = study(&args.results)?;
    let axes = match args.axes.as_deref() {
        None => None,
        Some([a, b]) => Some((a.as_str(), b.as_str())),
        Some(other) => {
            bail!("--axes takes two axis names, e.g. --axes alpha,mount_scale; got {other:?}")
        }
    };
    let written = write_all(&args.results, &s, axes)
        .with_context(|| format!("plotting into {}", args.results.join(PLOTS).display()))?;
    for f in &written {
        println!("{}", f.display());
    }
    Ok(Outcome::Success)
}
