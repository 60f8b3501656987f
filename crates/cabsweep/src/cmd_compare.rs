//! `cabsweep compare`: whether two results folders hold the same results.

use anyhow::Result;
use results::reader::compare;

use crate::Outcome;
use crate::cli::CompareArgs;

/// Runs `cabsweep compare`.
pub fn run(args: &CompareArgs) -> Result<Outcome> {
    let (a, b) = (&args.a, &args.b);
    Ok(match compare(a, b)? {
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
