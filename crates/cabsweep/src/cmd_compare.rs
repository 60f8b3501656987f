//! `cabsweep compare`: whether two results folders hold the same results.

use anyhow::Result;
use results::reader::compare_within;

use crate::cli::CompareArgs;
use crate::{Outcome, Unreadable};

/// Runs `cabsweep compare`: 0 the same results, 1 different, 2 a folder that cannot
/// be read as results.
pub fn run(args: &CompareArgs) -> Result<Outcome> {
    let (a, b) = (&args.a, &args.b);
    if !(args.tolerance >= 0.0 && args.tolerance.is_finite()) {
        return Err(crate::usage(format!(
            "--tolerance {}: must be a finite number >= 0",
            args.tolerance
        )));
    }
    let c = compare_within(a, b, args.tolerance).map_err(|e| anyhow::Error::new(Unreadable(e)))?;
    let within = if args.tolerance > 0.0 {
        format!(" (floats within {:e} relative)", args.tolerance)
    } else {
        String::new()
    };
    let compared = c.compared.join(", ");
    Ok(match c.difference {
        None => {
            println!("{} and {} hold the same results{within}", a.display(), b.display());
            eprintln!(
                "note: compared {compared}, every file read through its digest; summary.json checked, not compared (it holds the runs' times and hosts)"
            );
            Outcome::Success
        }
        Some(why) => {
            println!("{} and {} differ{within}: {why}", a.display(), b.display());
            if !compared.is_empty() {
                eprintln!("note: the same before that: {compared}");
            }
            Outcome::Differs
        }
    })
}
