//! `cabsweep report`: report.html of an existing results folder.

use anyhow::{Context, Result};
use results::layout::REPORT;
use results::lock::FolderLock;
use results::manifest::Manifest;
use results::reader::study;

use crate::Outcome;
use crate::cli::ReportArgs;

/// Runs `cabsweep report`.
pub fn run(args: &ReportArgs) -> Result<Outcome> {
    let dir = &args.results;
    // The report is of a finished folder: its summary and its plots.
    Manifest::read_complete(dir)?;
    let s = study(dir)?;
    // Read and written under the folder's lock: not while a run, a merge or `plot`
    // writes it.
    let _lock = FolderLock::acquire(dir)?;
    let html = runner::report::render(dir, &s).context("rendering the report")?;
    let path = dir.join(REPORT);
    results::writer::text_atomically(&path, &html)?;
    println!("{}", path.display());
    Ok(Outcome::Success)
}
