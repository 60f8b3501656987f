//! The terminal progress bar: an indicatif [`Reporter`] on stderr.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use runner::evaluate::Reporter;

/// A progress bar with rate and ETA; hidden when `quiet` or stderr is not a terminal.
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar, not yet started.
    pub fn new(quiet: bool) -> Self {
        let target =
            if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let bar = ProgressBar::with_draw_target(None, target);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} {msg}, {per_sec:0}, ETA {eta}",
            )
            .expect("valid template"),
        );
        bar.set_message("evaluations");
        Self(bar)
    }
}

impl Reporter for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
        self.0.reset();
    }

    fn phase(&self, what: &str) {
        self.0.set_message(what.to_owned());
    }

    fn advance(&self, n: u64) {
        self.0.inc(n);
    }

    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
