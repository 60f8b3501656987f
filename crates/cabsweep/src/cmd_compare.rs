//! `cabsweep compare`: whether two results folders hold the same results.

use anyhow::Result;
use results::reader::compare;

use crate::cli::CompareArgs;
use crate::{Outcome, Unreadable};

/// Runs `cabsweep compare`: 0 the same results, 1 different, 2 a folder that cannot
/// be read as results.
pub fn run(args: &CompareArgs) -> Result<Outcome> {
    let (a, b) = (&args.a, &args.b);
    let c = compare(a, b).map_err(|e| anyhow::Error::new(Unreadable(e)))?;
    let compared = c.compared.join(", ");
    Ok(match c.difference {
        None => {
            println!("{} and {} hold the same results", a.display(), b.display());
            eprintln!(
                "note: compared {compared}, every file read through its digest; summary.json checked, not compared (it holds the runs' times and hosts)"
            );
            Outcome::Success
        }
        Some(why) => {
            println!("{} and {} differ: {why}", a.display(), b.display());
            if !compared.is_empty() {
                eprintln!("note: the same before that: {compared}");
            }
            Outcome::Differs
        }
    })
}
