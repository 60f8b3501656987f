//! The analysis features end to end: sensitivity (one-at-a-time against the
//! reference route, Sobol on a small design), space-filling samples, Pareto fronts
//! against brute force, and the plots of a results folder.

mod common;

use std::path::Path;

use common::{cabsweep, f64s, run, study_path};

use polars::prelude::*;
use results::reader::{configs, front};
use results::schema::metric_columns;
use solver_core::{Model, SearchOptions, evaluate};
use study_spec::Study;

fn read(path: &Path) -> DataFrame {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    ParquetReader::new(f).finish().unwrap()
}

fn strings(df: &DataFrame, name: &str) -> Vec<String> {
    let c = df.column(name).unwrap().str().unwrap();
    (0..c.len()).map(|i| c.get(i).unwrap().to_owned()).collect()
}

#[test]
fn oat_elasticities_match_the_reference_route() {
    // A second route: the reference evaluation of solver-core (faer modes, dense grid)
    // at p (1 +- step), the elasticity formed here. The sweep's route agrees with it to
    // 1e-7 relative on peaks, which a step of 1e-3 turns into 5e-5 on an elasticity:
    // tolerance 2e-4 absolute.
    let tmp = tempfile::tempdir().unwrap();
    let path = study_path("baseline-elasticities");
    run(&path, tmp.path(), &["--no-plots"]);
    let s = Study::load(&path).unwrap();
    let df = read(&tmp.path().join("sensitivity.parquet"));
    let columns = metric_columns(&s);
    // The default parameters: the 22 of sections 1-3 (this baseline leaves the element
    // laws at their defaults, which OAT skips, and has no operations, without which
    // OAT skips h_s).
    let physical = solver_core::Param::ALL.iter().take_while(|p| !p.kind().is_law()).count();
    assert_eq!(physical, 22);
    assert_eq!(df.height(), columns.len() * physical);
    let (metric, param) = (strings(&df, "metric"), strings(&df, "param"));
    let el = f64s(&df, "elasticity");
    let step = 1e-3;
    let mut checked = 0;
    for (k, (m, p)) in metric.iter().zip(&param).enumerate() {
        // Every 7th row: a spread of metrics and parameters, in a few seconds.
        if k % 7 != 0 {
            continue;
        }
        let c = columns.iter().find(|c| &c.name == m).unwrap();
        let q = solver_core::Param::from_name(p).unwrap();
        let at = |f: f64| {
            let mut x = s.base;
            x.set(q, x.get(q) * f);
            let r = evaluate(&Model::new(x).unwrap(), &s.excitation, SearchOptions::default());
            c.metric.of(&r.unwrap(), c.drum)
        };
        let (fp, fm, f0) = (at(1.0 + step), at(1.0 - step), at(1.0));
        let want = match (fp, fm, f0) {
            (Some(a), Some(b), Some(c)) => analysis::oat::elasticity(a, b, c, step),
            _ => None,
        };
        match (want, el[k]) {
            (Some(w), Some(g)) => assert!((w - g).abs() < 2e-4, "{m} / {p}: {g} vs reference {w}"),
            (None, None) => {}
            (w, g) => panic!("{m} / {p}: {g:?} vs reference {w:?}"),
        }
        checked += 1;
    }
    assert!(checked > 100);
    let summary = common::summary(tmp.path());
    let Some(results::summary::SensitivitySummary::Oat(oat)) = &summary.sensitivity else {
        panic!("a one-at-a-time analysis: {:?}", summary.sensitivity)
    };
    assert_eq!(oat.failed, 0);
}

#[test]
fn sobol_analysis_writes_bounded_indices_for_every_metric_and_input() {
    // A small design (64 rows, 2 inputs): the table has one row per metric column and
    // input; every row of the design is used; indices lie in [-0.1, 1.1] (sampling
    // noise at N = 64), each inside its bootstrap interval, the intervals within
    // [-0.5, 1.5] (at N = 64 a 95 % interval is about +-0.3 wide); for the seat's
    // peak, the seat spring matters more than the seat damper (total index), as the
    // physics of a tuned seat says.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(
        &file,
        r#"name = "sobol-small"
[[drum]]
frequency = 28.0
amplitude = 1.9e-3
[sensitivity]
method = "sobol"
params = ["k_s", "c_s"]
spread = 0.3
metrics = ["seat_peak_acc", "seat_combined_peak"]
samples = 64
bootstrap = 20
"#,
    )
    .unwrap();
    let out = tmp.path().join("out");
    run(&file, &out, &["--no-plots"]);
    let df = read(&out.join("sensitivity.parquet"));
    assert_eq!(df.height(), 2 * 2);
    for c in ["s1", "st"] {
        let (x, lo, hi) =
            (f64s(&df, c), f64s(&df, &format!("{c}_lo")), f64s(&df, &format!("{c}_hi")));
        for i in 0..df.height() {
            let (x, lo, hi) = (x[i].unwrap(), lo[i].unwrap(), hi[i].unwrap());
            assert!((-0.1..=1.1).contains(&x), "{c} = {x}");
            assert!(lo <= x && x <= hi && -0.5 <= lo && hi <= 1.5, "{c} {x} in ({lo}, {hi})");
        }
    }
    let used = df.column("rows_used").unwrap().u64().unwrap();
    assert!((0..used.len()).all(|i| used.get(i) == Some(64)));
    let (metric, param, st) = (strings(&df, "metric"), strings(&df, "param"), f64s(&df, "st"));
    let total = |p: &str| {
        (0..df.height())
            .find(|&i| metric[i] == "seat_peak_acc" && param[i] == p)
            .and_then(|i| st[i])
    };
    assert!(total("k_s").unwrap() > total("c_s").unwrap());
}

#[test]
fn latin_hypercube_study_samples_every_stratum_of_every_axis() {
    let tmp = tempfile::tempdir().unwrap();
    let path = study_path("mounts-lhs");
    run(&path, tmp.path(), &["--no-plots"]);
    let s = Study::load(&path).unwrap();
    let df = configs(tmp.path()).unwrap();
    let n = s.len() as usize;
    assert_eq!(df.height(), n);
    for a in &s.axes {
        let (lo, hi) = a.range();
        let mut seen = vec![false; n];
        for v in f64s(&df, &a.name) {
            let t = (v.unwrap() - lo) / (hi - lo);
            let k = (t * n as f64) as usize;
            assert!(!seen[k], "{}: stratum {k} twice", a.name);
            seen[k] = true;
        }
    }
    // The summary lists the Pareto front the study asks for.
    assert!(!common::summary(tmp.path()).pareto[0].front.is_empty());
}

#[test]
fn pareto_front_matches_brute_force() {
    // Brute force over the configurations table: a row is on the front when no other
    // row is at least as low on both objectives and lower on one.
    let tmp = tempfile::tempdir().unwrap();
    run(&study_path("mounts-lhs"), tmp.path(), &["--no-plots"]);
    let objectives = ["seat_peak_acc".to_owned(), "cab_pitch_peak_acc".to_owned()];
    let got = front(tmp.path(), &objectives, &[], None, &results::reader::Rows::Feasible).unwrap();
    let ids = got.column("config_id").unwrap().u64().unwrap();
    let mut got: Vec<u64> = (0..ids.len()).filter_map(|i| ids.get(i)).collect();
    got.sort_unstable();
    let all = configs(tmp.path()).unwrap();
    let (a, b) = (f64s(&all, &objectives[0]), f64s(&all, &objectives[1]));
    let want: Vec<u64> = (0..a.len())
        .filter(|&i| {
            let (ai, bi) = (a[i].unwrap(), b[i].unwrap());
            !(0..a.len()).any(|j| {
                let (aj, bj) = (a[j].unwrap(), b[j].unwrap());
                aj <= ai && bj <= bi && (aj < ai || bj < bi)
            })
        })
        .map(|i| i as u64)
        .collect();
    assert!(!want.is_empty());
    assert_eq!(got, want);
    let o = cabsweep(&[
        "rank",
        tmp.path().to_str().unwrap(),
        "--pareto",
        "seat_peak_acc,cab_pitch_peak_acc",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("{} configurations", want.len())));
}

#[test]
fn plots_of_paper_alpha_are_written_with_labelled_axes() {
    let tmp = tempfile::tempdir().unwrap();
    run(&study_path("paper-alpha"), tmp.path(), &[]);
    for name in ["seat-response", "cab-pitch-response", "drum-transmissibility"] {
        let png = std::fs::read(tmp.path().join(format!("plots/{name}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 20_000, "{name}.png");
        let svg = std::fs::read_to_string(tmp.path().join(format!("plots/{name}.svg"))).unwrap();
        for text in ["Frequency (Hz)", "alpha = 0.5", "alpha = 1.5"] {
            assert!(svg.contains(text), "{name}.svg lacks {text:?}");
        }
    }
    let svg = std::fs::read_to_string(tmp.path().join("plots/seat-response.svg")).unwrap();
    assert!(svg.contains("Seat acceleration (m/s²)") && svg.contains("28 Hz"));
    // `plot` redraws them from the folder; a heat map needs two axes.
    let o = cabsweep(&["plot", tmp.path().to_str().unwrap(), "--axes", "alpha,alpha"]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("heat map needs a grid of two or more axes")
    );
    let o = cabsweep(&["plot", tmp.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
