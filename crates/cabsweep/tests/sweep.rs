//! End-to-end tests of `cabsweep run`, `validate` and `rank` on the shipped studies.

mod common;

use std::path::Path;
use std::process::Output;

use common::{cabsweep, f64s, repo, study_path};

use polars::prelude::*;
use results::reader::{configs, ranked};
use results::schema::{metric_columns, rankings};
use solver_core::{Model, Param, Params, SearchOptions, evaluate};
use study_spec::Metric;
use study_spec::Study;

fn run_study(name: &str, out: &Path, extra: &[&str]) -> Output {
    let study = study_path(name);
    let mut args = vec!["run", study.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = cabsweep(&args);
    assert!(o.status.success(), "run {name} failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

fn u64s(df: &DataFrame, name: &str) -> Vec<u64> {
    let ca = df.column(name).unwrap().u64().unwrap();
    (0..ca.len()).map(|i| ca.get(i).unwrap()).collect()
}

#[test]
fn paper_study_metrics_equal_what_solver_core_computes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    let o = run_study("paper-alpha", &out, &[]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("best configuration") && stdout.contains("drum 28hz"), "{stdout}");
    for f in ["manifest.json", "curves.parquet", "summary.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(out.join("configs/part-000000000000.parquet").is_file());

    let study = Study::load(&study_path("paper-alpha")).unwrap();
    let df = configs(&out).unwrap();
    assert_eq!(df.height(), 3);
    assert_eq!(u64s(&df, "config_id"), [0, 1, 2]);
    assert_eq!(f64s(&df, "alpha"), [Some(0.5), Some(1.0), Some(1.5)]);
    let cols = metric_columns(&study);
    for row in 0..df.height() {
        // The parameters written are those of the grid point...
        let mut params = Params::REFERENCE;
        for p in Param::ALL {
            params.set(p, f64s(&df, p.name())[row].unwrap());
        }
        let expected = study.config(row as u64).params;
        assert_eq!(params, expected, "parameters of config {row}");
        // ...and every metric equals solver-core's reference route for them (the sweep
        // runs the fast route: tolerance 1e-7 relative for the peaks, 1e-9 for the rest;
        // Parquet stores f64 exactly).
        let m = evaluate(&Model::new(params).unwrap(), &study.excitation, SearchOptions::default())
            .unwrap();
        for c in &cols {
            let got = f64s(&df, &c.name)[row];
            let tol = if matches!(c.metric, Metric::PeakHz(_) | Metric::PeakAcc(_)) {
                1e-7
            } else {
                1e-9
            };
            match (got, c.metric.of(&m, c.drum)) {
                (Some(g), Some(e)) => {
                    assert!((g - e).abs() <= tol * e.abs(), "{}: {g} {e}", c.name)
                }
                (None, None) => {}
                (g, e) => panic!("{}: {g:?} vs {e:?}", c.name),
            }
        }
        let hz = f64s(&df, "mode1_hz")[row].unwrap();
        assert!((hz - m.modes[0].natural_hz).abs() <= 1e-13 * hz);
        let status = df.column("status").unwrap().str().unwrap().get(row).unwrap().to_owned();
        assert_eq!(status, "ok");
    }

    let curves = polars::prelude::ParquetReader::new(
        std::fs::File::open(out.join("curves.parquet")).unwrap(),
    )
    .finish()
    .unwrap();
    let names: Vec<&str> = curves.get_column_names().iter().map(|s| s.as_str()).collect();
    assert_eq!(names, ["config_id", "input", "output", "freq_hz", "acc_per_unit", "re", "im"]);
    // Baseline (null id) plus the three alphas, 2 inputs x 5 outputs x 300 points each.
    assert_eq!(curves.height(), 4 * 2 * 5 * 300);

    let summary = common::summary(&out);
    assert_eq!(summary.study, "paper-alpha");
    assert_eq!(summary.study_hash, study.hash());
    assert_eq!(summary.counts.configurations, 3);
    assert_eq!(summary.counts.failed, 0);
    assert_eq!(summary.rankings[0].drum.as_ref().unwrap().tag, "28hz");
    assert_eq!(summary.rankings[0].rank_column, "rank_28hz");
    assert_eq!(summary.rankings[1].best.len(), 3);
}

#[test]
fn thread_count_does_not_change_the_results() {
    let dir = tempfile::tempdir().unwrap();
    let (one, two) = (dir.path().join("t1"), dir.path().join("t2"));
    run_study("seat-tuning", &one, &["--threads", "1"]);
    run_study("seat-tuning", &two, &["--threads", "2"]);
    let (a, b) = (configs(&one).unwrap(), configs(&two).unwrap());
    assert_eq!(a.height(), 297);
    // Every column, metric columns included, bit for bit (nulls in the same places).
    assert!(a.equals_missing(&b), "configurations differ between 1 and 2 threads");
}

#[test]
fn rank_agrees_with_the_ranks_written_by_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seat");
    run_study("seat-tuning", &out, &[]);
    let study = Study::load(&study_path("seat-tuning")).unwrap();
    let df = configs(&out).unwrap();
    let axes: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
    for (ranking, tag) in rankings(&study).iter().zip(&study.drum_tags) {
        let ranks = u64s(&df, &ranking.name);
        let column = format!("seat_aw_{tag}");
        let top = ranked(&out, &column, study.rank.order, df.height(), &axes).unwrap();
        // The k-th row of the re-ranking is the configuration that run ranked k.
        for (k, id) in u64s(&top, "config_id").into_iter().enumerate() {
            assert_eq!(ranks[id as usize], k as u64 + 1, "{tag}: position {k}");
        }
    }
    let o = cabsweep(&[
        "rank",
        out.to_str().unwrap(),
        "--by",
        "cab_pitch_aw",
        "--drum",
        "35hz",
        "--top",
        "4",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("cab_pitch_aw_35hz") && text.contains("top 4:") && text.lines().count() == 7,
        "{text}"
    );
    let bad = cabsweep(&["rank", out.to_str().unwrap(), "--by", "nope"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`--by` = \"nope\": unknown metric"));
}

#[test]
fn a_bad_study_writes_nothing_and_existing_results_are_kept() {
    let dir = tempfile::tempdir().unwrap();
    let bad = repo().join("crates/study-spec/tests/data/bad/reversed-range.toml");
    let out = dir.path().join("bad");
    let o = cabsweep(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("reversed-range.toml") && err.contains("axis[0].linspace"), "{err}");
    assert!(!out.exists(), "nothing is written for a bad study");

    let out = dir.path().join("paper");
    run_study("paper-alpha", &out, &[]);
    let part = out.join("configs/part-000000000000.parquet");
    let before = std::fs::read(&part).unwrap();
    let study = study_path("paper-alpha");
    let again = cabsweep(&["run", study.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert_eq!(std::fs::read(&part).unwrap(), before);
    run_study("paper-alpha", &out, &["--force"]);
}

#[test]
fn validate_describes_the_grid() {
    let o = cabsweep(&["validate", study_path("design-grid").to_str().unwrap()]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("grid: 9261 configurations"), "{text}");
    assert!(text.contains("cab_mass_scale") && text.contains("k_c1"), "{text}");
}

#[test]
fn a_reader_that_goes_away_ends_the_output_quietly() {
    // `cabsweep validate STUDY | head -0`: the pipe is closed before the first line
    // is printed; the command ends with 141 (128 + SIGPIPE), as a shell reports a
    // program SIGPIPE ended, and no panic message.
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["validate", study_path("design-grid").to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(141), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
