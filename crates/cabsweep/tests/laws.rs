//! End-to-end tests of studies with element laws (docs/model.md section 11): the
//! shipped rubber-mounts study against solver-core's reference route, and a sampled
//! study with a Sobol analysis through run, shards, merge and rank.

mod common;

use std::path::Path;

use common::{cabsweep, f64s, repo, sharded_and_merged, study_path};
use polars::prelude::*;
use results::reader::configs;
use results::schema::metric_columns;
use solver_core::{Model, Param, Params, SearchOptions, evaluate};
use study_spec::Study;

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Every row of the results folder `out` of `study`: its 36 parameters those of its
/// configuration (Parquet stores f64 exactly, so the round trip is exact), and every
/// metric and mode within 1e-6 relative of the reference route (faer's LU at 1000
/// points per decade, the modes by faer's eigenpairs in the section's fixed point),
/// an evaluation independent of the sweep's route. 1e-6 is what the results promise
/// (the run-time verification's limit); solver-core's tests hold the routes to 1e-9.
fn agrees_with_the_reference_route(study: &Study, out: &Path) {
    let df = configs(out).unwrap();
    assert_eq!(df.height() as u64, study.len());
    let cols = metric_columns(study);
    let ids: Vec<u64> = {
        let c = df.column("config_id").unwrap().u64().unwrap();
        (0..c.len()).map(|i| c.get(i).unwrap()).collect()
    };
    for (row, &id) in ids.iter().enumerate() {
        let mut params = Params::REFERENCE;
        for q in Param::ALL {
            params.set(q, f64s(&df, q.name())[row].expect("every parameter is a column"));
        }
        assert_eq!(params, study.config(id).params, "parameters of config {id}");
        let m = evaluate(&Model::new(params).unwrap(), &study.excitation, SearchOptions::default())
            .unwrap();
        for c in &cols {
            match (f64s(&df, &c.name)[row], c.metric.of(&m, c.drum)) {
                (Some(g), Some(e)) => {
                    assert!((g - e).abs() <= 1e-6 * e.abs(), "config {id} {}: {g} {e}", c.name)
                }
                (None, None) => {}
                (g, e) => panic!("config {id} {}: {g:?} vs {e:?}", c.name),
            }
        }
        for (k, mode) in m.modes.iter().enumerate() {
            let hz = f64s(&df, &format!("mode{}_hz", k + 1))[row].unwrap();
            assert!((hz - mode.natural_hz).abs() <= 1e-6 * hz, "config {id} mode {k}");
        }
    }
}

#[test]
fn the_rubber_mounts_study_agrees_with_the_reference_route() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rubber");
    ok(&cabsweep(&["run", p(&study_path("rubber-mounts")), "--out", p(&out), "-q"]));
    let study = Study::load(&study_path("rubber-mounts")).unwrap();
    agrees_with_the_reference_route(&study, &out);
    // The viscous corner is the reference roller of docs/model.md section 10: seat
    // drum response 0.00173769 m/s^2 at 28 Hz (printed to 6 digits).
    let df = configs(&out).unwrap();
    let row = (0..df.height())
        .find(|&r| {
            ["mount_scale", "dashpot", "r"].iter().all(|a| f64s(&df, a)[r] == Some(1.0))
                && f64s(&df, "eta")[r] == Some(0.0)
        })
        .unwrap();
    let drum = f64s(&df, "seat_drum_acc_28hz")[row].unwrap();
    assert!((drum / 0.00173769 - 1.0).abs() < 5e-6, "{drum}");
    for plot in ["mount-stiffness.svg", "mount-stiffness.png"] {
        assert!(out.join("plots").join(plot).is_file(), "{plot}");
    }
}

#[test]
fn a_sampled_study_with_laws_runs_sharded_merged_ranked_and_in_a_sobol_analysis() {
    let tmp = tempfile::tempdir().unwrap();
    let file = repo().join("crates/cabsweep/tests/data/laws-sampled.toml");
    let study = Study::load(&file).unwrap();
    let full = tmp.path().join("full");
    ok(&cabsweep(&["run", p(&file), "--out", p(&full), "-q", "--chunk-size", "16"]));
    agrees_with_the_reference_route(&study, &full);
    let merged = sharded_and_merged(&file, tmp.path(), "16", &[], &[]);
    // The same dataset and the same Sobol indices, bit for bit.
    let (a, b) = (configs(&merged).unwrap(), configs(&full).unwrap());
    assert!(a.equals_missing(&b), "merged configs differ from the unsharded run");
    let read = |d: &Path| {
        let f = std::fs::File::open(d.join("sensitivity.parquet")).unwrap();
        ParquetReader::new(f).finish().unwrap()
    };
    let (sa, sb) = (read(&merged), read(&full));
    assert!(sa.equals_missing(&sb), "Sobol indices differ between merge and run");
    let inputs = sa.column("param").unwrap().str().unwrap();
    let names: std::collections::BTreeSet<_> =
        (0..inputs.len()).filter_map(|i| inputs.get(i)).collect();
    assert_eq!(names, ["eta_c1", "fz_c1", "k_c1", "r_c1"].into_iter().collect());
    // rank by a law-sensitive metric lists configurations with their axes.
    let o =
        cabsweep(&["rank", p(&merged), "--by", "seat_drum_acc", "--drum", "28hz", "--top", "3"]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("seat_drum_acc_28hz") && text.contains("eta"), "{text}");
}
