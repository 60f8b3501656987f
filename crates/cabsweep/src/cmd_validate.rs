//! `cabsweep validate`: check a study and show what it describes.

use anyhow::Result;
use solver_core::{Param, Params};
use study_spec::Study;

use crate::Outcome;
use crate::cli::ValidateArgs;

/// Runs `cabsweep validate`.
pub fn run(args: &ValidateArgs) -> Result<Outcome> {
    let s = Study::load_with(&args.study, &args.read.options())?;
    println!("{}: valid study `{}`", args.study.display(), s.name);
    if let Some(d) = &s.description {
        println!("  {d}");
    }
    for w in &s.warnings {
        println!("warning: {w}");
    }
    if args.strict && !s.warnings.is_empty() {
        return Err(crate::usage(format!(
            "{}: {} with --strict",
            args.study.display(),
            runner::report::format::plural(s.warnings.len() as u64, "warning")
        )));
    }
    let e = &s.excitation;
    println!("road: {} m over {} to {} Hz", e.road_amplitude, e.band.lo_hz, e.band.hi_hz);
    for (d, tag) in e.drums.iter().zip(&s.drum_tags) {
        println!("drum {tag}: {} Hz at {:.4} mm", d.freq_hz, d.amplitude * 1e3);
    }
    for (o, name) in e.operations.iter().zip(&s.operation_names) {
        let drum =
            o.drum.map_or_else(|| "drum off".to_owned(), |d| format!("drum at {} Hz", d.freq_hz));
        println!(
            "operation {name}: {} h at {} km/h, G_d(n0) = {:e} m^3, waviness {}, {}, {drum}",
            o.hours,
            o.speed * 3.6,
            o.gd0,
            o.waviness,
            o.direction.name().replace('_', " ")
        );
    }
    println!("axes (the last varies fastest):");
    if s.axes.is_empty() {
        println!("  none: the baseline alone");
    }
    for a in &s.axes {
        let first = a.values.first().copied().unwrap_or(f64::NAN);
        let last = a.values.last().copied().unwrap_or(f64::NAN);
        println!("  {:<16} {:>5} values, {first} .. {last}; {}", a.name, a.values.len(), a.effect);
    }
    // Every measured file read and checked, as a run reads them.
    crate::measurements::read_all(&args.study, &s)?;
    for m in &s.measurements {
        println!(
            "measurement {} ({}): {} read and checked",
            m.name,
            m.kind.name(),
            m.file.display()
        );
    }
    if let Some(c) = &s.calibrate {
        let names: Vec<&str> = c.parameters.iter().map(|p| p.param.name()).collect();
        println!(
            "calibrate: {} from {} starts, at most {} evaluations each, before the rest runs on the fitted roller",
            names.join(", "),
            c.starts,
            c.max_evaluations
        );
    }
    println!("grid: {} configurations", s.len());
    if let Some(plan) = runner::sensitivity::plan(&s)? {
        let method = match s.sensitivity {
            Some(study_spec::Sensitivity::Oat { .. }) => "one-at-a-time",
            _ => "Sobol",
        };
        println!(
            "sensitivity ({method}): {} evaluations after the grid, parameters {}",
            plan.design.len(),
            plan.schema.design.join(", ")
        );
    }
    if let Some(r) = &s.robust {
        let scenarios: Vec<&str> = r.scenarios.iter().map(|x| x.name.as_str()).collect();
        let scenarios = if scenarios.is_empty() { "none".to_owned() } else { scenarios.join(", ") };
        println!(
            "robust: {} cases per configuration (scenarios: {scenarios}; {} draws each of {} tolerances{}), {} evaluations in all; columns {}",
            r.cases(),
            r.samples,
            r.tolerances.len(),
            if r.calibrated.is_some() {
                " and of the calibrated parameters from the fit"
            } else {
                ""
            },
            s.len().saturating_mul(s.evaluations_per_config()),
            r.columns.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
        );
    }
    let order = match s.rank.order {
        study_spec::Order::Asc => "asc",
        study_spec::Order::Desc => "desc",
    };
    println!("rank by {} ({order}), top {}", s.metric_label(s.rank.by), s.rank.top);
    if !s.constraints.is_empty() {
        let bounds: Vec<String> = s.constraints.iter().map(study_spec::Bound::name).collect();
        println!("constraints (rankings take the feasible first): {}", bounds.join(", "));
    }
    let c = s.config(0);
    println!(
        "configuration 0 (* differs from the baseline, + baseline differs from the reference):"
    );
    for p in Param::ALL {
        let (v, b, r) = (c.params.get(p), s.base.get(p), Params::REFERENCE.get(p));
        let mark = if v.to_bits() != b.to_bits() {
            "*"
        } else if b.to_bits() != r.to_bits() {
            "+"
        } else {
            " "
        };
        println!("  {mark} {:<6} = {v:<12} {}", p.name(), p.kind().unit());
    }
    Ok(Outcome::Success)
}
