//! `cabsweep compare`: whether two results folders hold the same results.

use anyhow::Result;
use results::reader::compare;

use crate::cli::CompareArgs;
use crate::{Outcome, Unreadable};

/// Runs `cabsweep compare`: 0 the same results, 1 different, 2 a folder that cannot
/// be read as results.
pub fn run(args: &CompareArgs) -> Result<Outcome> {
    let (a, b) = (&args.a, &args.b);
    Ok(match compare(a, b).map_err(|e| anyhow::Error::new(Unreadable(e)))? {
        None => {
            println!("{} and {} hold the same results", a.display(), b.display());
            Outcome::Success
        }
        Some(why) => {
            println!("{} and {} differ: {why}", a.display(), b.display());
            Outcome::Differs
        }
    })
}
