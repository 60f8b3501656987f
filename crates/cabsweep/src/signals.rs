//! Ctrl-C, SIGTERM and SIGHUP. The first while a run evaluates stops it after the
//! chunk in flight, so that nothing computed is lost (a chunk of one configuration,
//! whose `[robust]` cases are a chunk's work or more, stops among its cases and is
//! computed again on resume); the second stops it at once,
//! dropping that chunk (its part is never written: `--resume` computes it); any
//! while a run finishes or a merge works stops at once: the sweep's parts are saved,
//! and what the finish computes (the `[optimize]` searches, the rankings, the
//! summary) is done again by a resume, since the manifest is marked complete only at
//! the very end. Each exits 130.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result};

/// The handler's state, shared with the run.
pub struct Signals {
    stop: Arc<AtomicBool>,
    finishing: Arc<AtomicBool>,
}

impl Signals {
    /// The handler of a run, whose resume command is `resume`.
    pub fn install(resume: String) -> Result<Self> {
        let (stop, finishing) =
            (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
        let (flag, late, count) =
            (Arc::clone(&stop), Arc::clone(&finishing), Arc::new(AtomicUsize::new(0)));
        ctrlc::set_handler(move || {
            let n = count.fetch_add(1, Ordering::SeqCst) + 1;
            if late.load(Ordering::SeqCst) {
                eprintln!(
                    "\ninterrupted while finishing; the sweep's evaluations are saved, the finishing steps (the rankings, the summary, plots and report; [optimize]'s searches not yet ended) run again on resume (seconds to minutes); resume with:\n  {resume}"
                );
                std::process::exit(i32::from(crate::EXIT_INTERRUPTED));
            }
            if n == 1 {
                flag.store(true, Ordering::SeqCst);
                eprintln!(
                    "\ninterrupted: stopping after the chunk in flight; press Ctrl-C again to stop now"
                );
            } else {
                eprintln!(
                    "\nstopped now: the chunk in flight is dropped, every chunk before it is saved; resume with:\n  {resume}"
                );
                std::process::exit(i32::from(crate::EXIT_INTERRUPTED));
            }
        })
        .context("installing the Ctrl-C handler")?;
        Ok(Self { stop, finishing })
    }

    /// The handler of a merge into `out`: it stops at once.
    pub fn install_merge(out: String) -> Result<()> {
        ctrlc::set_handler(move || {
            eprintln!(
                "\ninterrupted: the merge into {out} is not finished (the shards are untouched); merge again with --force"
            );
            std::process::exit(i32::from(crate::EXIT_INTERRUPTED));
        })
        .context("installing the Ctrl-C handler")
    }

    /// The flag the driver stops at, set by the first signal.
    pub fn stop(&self) -> &AtomicBool {
        &self.stop
    }

    /// The run has evaluated everything: a signal now stops it at once.
    pub fn finishing(&self) {
        self.finishing.store(true, Ordering::SeqCst);
    }
}
