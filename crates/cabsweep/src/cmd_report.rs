//! `cabsweep report`: report.html of an existing results folder.

use anyhow::{Context, Result};
use results::layout::REPORT;
use results::lock::FolderLock;
use results::manifest::Manifest;
use results::reader::study;
use results::store::check_folder;

use crate::Outcome;
use crate::cli::ReportArgs;

/// Runs `cabsweep report`.
pub fn run(args: &ReportArgs) -> Result<Outcome> {
    let dir = &args.results;
    // The report is of a finished folder: its summary and its plots, drawn from its
    // parts and tables. Every one of them is checked against its digest first: a
    // report is not written of results that changed since they were computed.
    let m = Manifest::read_complete(dir)?;
    let s = study(dir)?;
    let checked = check_folder(dir, &m)?;
    eprintln!("note: checked against their digests: {checked}");
    // Read and written under the folder's lock: not while a run, a merge or `plot`
    // writes it.
    let _lock = FolderLock::acquire(dir)?;
    let html = runner::report::render(dir, &s).context("rendering the report")?;
    let path = dir.join(REPORT);
    results::writer::text_atomically(&path, &html)?;
    println!("{}", path.display());
    Ok(Outcome::Success)
}
