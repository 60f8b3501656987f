//! Verification at run time: the fast route checked against the reference route on
//! the configurations reported and a keyed sample, end to end.

mod common;

use std::path::Path;

use common::{cabsweep, f64s, study_path, summary};
use results::reader::configs;
use results::schema::{column_name, metric_columns};
use solver_core::{Model, SearchOptions, evaluate};
use study_spec::Study;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn same(a: &Path, b: &Path) {
    let o = cabsweep(&["compare", p(a), p(b)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
}

#[test]
fn every_run_reports_its_verification_and_the_sample_does_not_depend_on_chunks() {
    // design-grid (9261 configurations) with 1 % sampled: at least one per block of
    // 8192 ids plus about 93, and the best 10 of each drum point; the fast route is
    // within 1e-6 of the reference on all of them (the tests hold it to 1e-9), so
    // nothing is replaced, and two chunkings give the same dataset.
    let tmp = tempfile::tempdir().unwrap();
    let grid = study_path("design-grid");
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for (dir, chunk) in [(&a, "1000"), (&b, "333")] {
        let args = ["run", p(&grid), "--out", p(dir), "-q", "--no-plots", "--verify", "0.01"];
        let o = cabsweep(&[&args[..], &["--chunk-size", chunk]].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("verified by the reference route"));
    }
    same(&a, &b);
    let v = summary(&a).verification;
    let (checked, sampled) = (v.checked, v.sampled);
    assert!((50..200).contains(&sampled) && checked > sampled, "{checked} {sampled}");
    assert_eq!(v, summary(&b).verification);
    assert_eq!(v.replaced, 0);
    let max = v.worst.as_ref().unwrap().relative_deviation.0;
    assert!(max < 1e-6, "worst deviation {max}");
    assert!(v.max_relative_deviation["seat_combined_peak_28hz"].0 < 1e-6);
    // The fallbacks: every count named, each the sum over the parts the manifest lists.
    let fallbacks = summary(&a).fallbacks.configs.named();
    let m = results::manifest::Manifest::read(&a).unwrap();
    for name in [
        "pivoted_lanes",
        "qr_spectra",
        "faer_spectra",
        "unconverged_refinements",
        "unconverged_integrals",
        "quadrature_days",
    ] {
        let sum: u64 = m.configs.parts.iter().map(|p| p.fallbacks[name]).sum();
        let count = fallbacks.iter().find(|(n, _)| *n == name).unwrap().1;
        assert_eq!(count, sum, "{name}");
    }
}

#[test]
fn configurations_off_by_more_than_the_tolerance_hold_the_reference_numbers() {
    // The tolerance lowered below round-off (1e-15) turns the last bits by which the
    // two routes differ into deviations: every configuration checked then takes the
    // reference route's numbers. They must equal what solver-core's reference route
    // gives here (bit for bit: the same function), the ranks must follow the values
    // as stored, the exit code must be 4, and a sharded run merged must hold the same.
    let tmp = tempfile::tempdir().unwrap();
    let seat = study_path("seat-tuning");
    let out = tmp.path().join("out");
    let flags = ["-q", "--no-plots", "--verify", "0.05", "--verify-tolerance", "1e-15"];
    let o = cabsweep(&[&["run", p(&seat), "--out", p(&out)][..], &flags].concat());
    assert_eq!(o.status.code(), Some(4), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("reference route's numbers"));
    let v = summary(&out).verification;
    assert!(v.replaced > 5, "{v:?}");

    let s = Study::load(&seat).unwrap();
    let df = configs(&out).unwrap();
    let columns = metric_columns(&s);
    for &id in &v.replaced_ids {
        let model = Model::new(s.config(id).params).unwrap();
        let r = evaluate(&model, &s.excitation, SearchOptions::default()).unwrap();
        for c in &columns {
            let stored = f64s(&df, &c.name)[id as usize];
            let want = c.metric.of(&r, c.drum);
            assert_eq!(stored.map(f64::to_bits), want.map(f64::to_bits), "{} of {id}", c.name);
        }
        let hz = f64s(&df, "mode1_hz")[id as usize].unwrap();
        assert_eq!(hz.to_bits(), r.modes[0].natural_hz.to_bits(), "mode1_hz of {id}");
    }
    // Rank 1 holds the smallest stored value of the ranking metric.
    let metric = f64s(&df, &column_name(&s, s.rank.by, 0));
    let ranks = df.column("rank_28hz").unwrap().u64().unwrap().clone();
    let best = (0..df.height()).find(|&i| ranks.get(i) == Some(1)).unwrap();
    let min = metric.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(metric[best].unwrap().to_bits(), min.to_bits());

    let shards: Vec<_> = (0..2).map(|i| tmp.path().join(format!("s{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let shard = format!("{i}/2");
        let args = ["run", p(&seat), "--out", p(dir), "--shard", &shard];
        let o = cabsweep(&[&args[..], &flags].concat());
        assert_eq!(o.status.code(), Some(4), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = tmp.path().join("merged");
    let args = ["merge", p(&shards[0]), p(&shards[1]), "--out", p(&merged)];
    let o = cabsweep(&[&args[..], &flags].concat());
    assert_eq!(o.status.code(), Some(4), "{}", String::from_utf8_lossy(&o.stderr));
    same(&merged, &out);
}

/// The corners of a study's parameter space: every combination of each axis at its
/// smallest and largest value (grid or sampled range), and, for a Sobol analysis, up
/// to 64 corners of its input ranges (all of them when there are few), about the
/// baseline.
fn corners(s: &Study) -> Vec<(String, solver_core::Params)> {
    let mut out = Vec::new();
    let n = s.axes.len();
    for mask in 0..(1u64 << n) {
        let mut p = s.base;
        let mut label = Vec::new();
        for (k, a) in s.axes.iter().enumerate() {
            let (lo, hi) = a.range();
            let v = if mask >> k & 1 == 1 { hi } else { lo };
            a.apply(&mut p, v);
            label.push(format!("{} = {v}", a.name));
        }
        out.push((label.join(", "), p));
    }
    if let Some(study_spec::Sensitivity::Sobol { inputs, .. }) = &s.sensitivity {
        let d = inputs.len();
        let masks: Vec<u64> = if d <= 6 {
            (0..1u64 << d).collect()
        } else {
            (0..64u64).map(|k| analysis::rng::mix(k + 1) & ((1u64 << d) - 1)).collect()
        };
        for mask in masks {
            let mut p = s.base;
            for (k, i) in inputs.iter().enumerate() {
                p.set(i.param, if mask >> k & 1 == 1 { i.hi } else { i.lo });
            }
            out.push((format!("sensitivity corner {mask:#b}"), p));
        }
    }
    out
}

#[test]
fn the_fast_route_agrees_with_the_reference_at_every_corner_of_every_shipped_study() {
    // The shipped grids reach beyond the random rollers of solver-core's agreement
    // tests (alpha 0.5 with mounts 0.6x is 0.3x the reference stiffness): at each
    // corner, with the study's own excitation, every metric and mode of the fast route
    // within 1e-9 (relative) of the reference route; the integrals of the operations
    // (docs/model.md section 13), within 1e-7.
    let mut dir: Vec<_> = std::fs::read_dir(common::repo().join("studies"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    dir.sort();
    let mut checked = 0;
    let mut scratch = Default::default();
    for path in dir {
        let s = Study::load(&path).unwrap();
        let schema = results::schema::Schema::configs(&s);
        let columns = &schema.metrics;
        let eval = runner::evaluate::Evaluator::of(&s, &schema);
        let names = runner::verify::quantities(columns);
        for (label, params) in corners(&s) {
            // The `[robust]` columns are statistics of evaluations by the same routes:
            // tests/robust.rs checks them by the reference route.
            let c = runner::verify::check(&eval, 0, 0, vec![], params, &mut scratch, false);
            for (k, &dev) in c.deviations.iter().enumerate() {
                let day = columns.get(k).is_some_and(|c| c.metric.needs_operations());
                let tol = if day { 1e-7 } else { 1e-9 };
                assert!(dev <= tol, "{}: {label}: {} off by {dev:e}", path.display(), names[k]);
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} corners");
}

#[test]
fn the_members_of_the_pareto_fronts_are_checked_too() {
    // mounts-lhs lists the Pareto front of two metrics. With the tolerance below
    // round-off, every front member the fast route differs on takes the reference
    // route's numbers and the fronts are taken again: in the end each member's stored
    // objectives are the reference route's, bit for bit (equal bits need no
    // replacing), computed here by solver-core directly.
    let tmp = tempfile::tempdir().unwrap();
    let path = study_path("mounts-lhs");
    let out = tmp.path().join("out");
    let args =
        ["run", p(&path), "--out", p(&out), "-q", "--no-plots", "--verify-tolerance", "1e-15"];
    let o = cabsweep(&args);
    assert!(matches!(o.status.code(), Some(0 | 4)), "{}", String::from_utf8_lossy(&o.stderr));
    let s = Study::load(&path).unwrap();
    let summary = summary(&out);
    let df = configs(&out).unwrap();
    let mut members = 0;
    for front in &summary.pareto {
        let objectives = &front.objectives;
        for row in &front.front {
            let id = row.config_id;
            let model = Model::new(s.config(id).params).unwrap();
            let r = evaluate(&model, &s.excitation, SearchOptions::default()).unwrap();
            for name in objectives {
                let c = metric_columns(&s).into_iter().find(|c| c.name == *name).unwrap();
                let stored = f64s(&df, name)[id as usize].map(f64::to_bits);
                assert_eq!(stored, c.metric.of(&r, c.drum).map(f64::to_bits), "{name} of {id}");
            }
            members += 1;
        }
    }
    assert!(members > 0);
    assert!(summary.verification.checked as usize >= members);
}
