//! A new user's first hour: a first study whose bounds nothing meets ends with how
//! close it came (the nearest misses against a brute-force count from the parts),
//! `rank` prints every row asked for and adds its `--constraint`s to the study's, and
//! `validate --strict` stops on a slip.

mod common;

use std::path::Path;

use common::{cabsweep, f64s, run, study_path, summary};

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn text(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_study_that_nothing_passes_says_how_close_it_came() {
    // The worked first study of docs/study-format.md: mount stiffness x seat damping
    // over the reference roller's day, A(8) at most 0.5 and the mounts' sag at most
    // 5 cm: nothing meets both (the soft mounts that pass the action value sag 11 cm and more).
    let tmp = tempfile::tempdir().unwrap();
    let study = study_path("does-it-pass");
    let out = tmp.path().join("out");
    let o = cabsweep(&["run", p(&study), "--out", p(&out), "--no-plots"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(text(&o).contains("the nearest misses"), "{}", text(&o));
    let s = summary(&out);
    let m = s.rankings[0].nearest_misses.as_ref().expect("nearest misses");
    // Brute force from the parts: per configuration the bounds it breaks and the sum
    // of its relative violations, then the order of the rule (1e-12 relative on the
    // sums: another order of the same additions).
    let df = results::store::read_configs(&out, None).unwrap();
    let (a8, sag1, sag2) = (f64s(&df, "a8"), f64s(&df, "sag_c1"), f64s(&df, "sag_c2"));
    let config: Vec<u64> =
        df.column("config_id").unwrap().u64().unwrap().iter().flatten().collect();
    let mut rows: Vec<(u32, f64, f64, u64)> = (0..df.height())
        .map(|i| {
            let mut n = 0;
            let mut sum = 0.0;
            for (v, limit) in [(a8[i], 0.5), (sag1[i], 0.05), (sag2[i], 0.05)] {
                let past = (v.unwrap() - limit) / limit;
                if past > 0.0 {
                    n += 1;
                    sum += past;
                }
            }
            (n, sum, a8[i].unwrap(), config[i])
        })
        .collect();
    rows.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.total_cmp(&b.2)));
    assert!(rows[0].0 > 0, "the study is meant to have nothing feasible");
    assert_eq!(m.misses.len(), 5);
    for (x, want) in m.misses.iter().zip(&rows) {
        assert_eq!(x.config_id, want.3);
        assert_eq!(x.violated.len(), want.0 as usize);
        assert!(
            (x.violation - want.1).abs() <= 1e-12 * want.1,
            "{} against {}",
            x.violation,
            want.1
        );
    }
    // Per bound, the best any configuration reaches: the smallest value, exactly.
    for (r, values) in m.reach.iter().zip([&a8, &sag1, &sag2]) {
        let best = values.iter().flatten().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(r.best.map(f64::to_bits), Some(best.to_bits()), "{}", r.bound);
        // ... and what that configuration's other bounded columns are: its row's.
        let row = config.iter().position(|&id| Some(id) == r.config_id).unwrap();
        for (c, values) in [("a8", &a8), ("sag_c1", &sag1), ("sag_c2", &sag2)] {
            assert_eq!(r.values[c].map(f64::to_bits), values[row].map(f64::to_bits), "{c}");
        }
    }
    // `rank` says the same in the same words (one printer), and the report has it.
    let misses = |o: &std::process::Output| -> Vec<String> {
        let t = text(o);
        t.lines().filter(|l| l.starts_with("    config ")).map(str::to_owned).collect()
    };
    let run_lines = misses(&o);
    assert_eq!(run_lines.len(), m.misses.len());
    assert!(run_lines[0].starts_with(&format!("    config {} (", m.misses[0].config_id)));
    let ranked = cabsweep(&["rank", p(&out)]);
    assert!(
        text(&ranked).contains("no configuration under the study's a8<=0.5"),
        "{}",
        text(&ranked)
    );
    // rank lists up to 10 (its --top), the summary 5: the same lines first.
    assert_eq!(misses(&ranked)[..run_lines.len()], run_lines[..]);
    // --format csv: one row per miss, nearest first.
    let csv = cabsweep(&["rank", p(&out), "--format", "csv"]);
    let rows: Vec<String> = text(&csv).lines().skip(1).map(str::to_owned).collect();
    assert_eq!(rows.len(), misses(&ranked).len(), "{}", text(&csv));
    assert!(rows[0].starts_with(&format!("{},", m.misses[0].config_id)), "{}", text(&csv));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("No configuration meets every bound"));
}

#[test]
fn rank_prints_every_row_asked_for_and_adds_its_bounds_to_the_study_s() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("wide.toml");
    std::fs::write(
        &file,
        "name = \"wide\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[[drum]]\nfrequency = 35.0\namplitude = 0.9e-3\n[[axis]]\nname = \"mount_scale\"\nlinspace = [0.5, 1.5, 21]\nscale = { k_c1 = 1, k_c2 = 1 }\n[[axis]]\nname = \"seat_scale\"\nlinspace = [0.6, 1.4, 21]\nscale = { k_s = 1 }\n[constraints]\nsag_s = { max = 0.12 }\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    run(&file, &out, &["--no-plots", "--no-report"]);
    let o = cabsweep(&[
        "rank",
        p(&out),
        "--drum",
        "28hz",
        "--top",
        "400",
        "--format",
        "csv",
        "--unconstrained",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = text(&o);
    assert_eq!(csv.lines().count(), 401, "a header and 400 rows");
    assert!(csv.starts_with("config_id,mount_scale,seat_scale,"), "{csv}");
    // --constraint adds to the study's bound: every row within both, and the header
    // names both.
    let o = cabsweep(&[
        "rank",
        p(&out),
        "--all",
        "--constraint",
        "sag_c1<=0.05",
        "--format",
        "json",
        "--drum",
        "28hz",
    ]);
    let rows: serde_json::Value = serde_json::from_str(&text(&o)).unwrap();
    let rows = rows.as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        assert!(
            r["sag_s"].as_f64().unwrap() <= 0.12 && r["sag_c1"].as_f64().unwrap() <= 0.05,
            "{r}"
        );
    }
    let o = cabsweep(&["rank", p(&out), "--constraint", "sag_c1<=0.05", "--drum", "28hz"]);
    assert!(text(&o).contains("under the study's sag_s<=0.12 and sag_c1<=0.05"), "{}", text(&o));
    let o = cabsweep(&[
        "rank",
        p(&out),
        "--replace-constraints",
        "--constraint",
        "sag_c1<=0.05",
        "--all",
        "--format",
        "csv",
        "--drum",
        "28hz",
    ]);
    let replaced = text(&o).lines().count() - 1;
    assert!(
        replaced > rows.len(),
        "the study's bound dropped: {replaced} rows against {}",
        rows.len()
    );
    // With two drum points, a metric of drum points in csv needs its drum point.
    let o = cabsweep(&["rank", p(&out), "--format", "csv"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn validate_strict_stops_on_a_slip() {
    let slip = common::repo().join("crates/study-spec/tests/data/slips/mass-in-tonnes.toml");
    let o = cabsweep(&["validate", p(&slip)]);
    assert!(o.status.success() && text(&o).contains("warning: the baseline's m_c = 0.9 kg"));
    let o = cabsweep(&["validate", p(&slip), "--strict"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_value_no_roller_has_is_refused_unless_allowed_and_its_results_read_back() {
    // A sag bound of 5 (cm meant): validate and run refuse it (exit 2, nothing
    // written); --allow-implausible makes it a warning (and --strict an error again);
    // the folder of a run that allowed it is ranked, and resumed without the flag,
    // since its manifest's study was accepted when the run started.
    let tmp = tempfile::tempdir().unwrap();
    let study =
        common::repo().join("crates/study-spec/tests/data/implausible/sag-in-centimetres.toml");
    let err = |o: &std::process::Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let o = cabsweep(&["validate", p(&study)]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("`constraints.sag_c1.max` = 5.0: sag_c1 is a sag"), "{}", err(&o));
    assert!(err(&o).contains("--allow-implausible accepts it"), "{}", err(&o));
    let o = cabsweep(&["validate", p(&study), "--allow-implausible"]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(text(&o).contains("warning: constraints.sag_c1.max = 5.0"), "{}", text(&o));
    let o = cabsweep(&["validate", p(&study), "--allow-implausible", "--strict"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));

    let refused = tmp.path().join("refused");
    let o = cabsweep(&["run", p(&study), "--out", p(&refused), "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(!refused.exists(), "nothing written for a refused study");
    let o = cabsweep(&["run", p(&study), "--out", p(&refused), "-q", "--resume"]);
    assert_eq!(o.status.code(), Some(2), "nothing to resume: refused: {}", err(&o));

    let out = tmp.path().join("out");
    let run = |extra: &[&str]| {
        let mut args = vec!["run", p(&study), "--out", p(&out), "-q", "--no-plots", "--no-report"];
        args.extend(extra);
        cabsweep(&args)
    };
    let o = run(&["--allow-implausible"]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(err(&o).contains("warning: "), "the allowed value is a warning: {}", err(&o));
    let o = cabsweep(&["rank", p(&out)]);
    assert!(o.status.success(), "rank reads the folder's study: {}", err(&o));
    assert!(text(&o).contains("sag_c1<=5"), "ranked under the study's bound: {}", text(&o));
    let o = run(&["--resume"]);
    assert!(o.status.success(), "resumed without the flag: {}", err(&o));
    // A bound of the command line is held to the same rule.
    let o = cabsweep(&["rank", p(&out), "--constraint", "stroke_s_peak<=8"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("stroke_s_peak is a stroke"), "{}", err(&o));
    let o = cabsweep(&["rank", p(&out), "--constraint", "stroke_s_peak<=8", "--allow-implausible"]);
    assert!(o.status.success(), "{}", err(&o));
}

#[test]
fn rank_as_toml_gives_the_best_configuration_s_parameters_to_the_bit() {
    // `rank --format toml` prints the best configuration as a [model.params] block:
    // read back by the study parser, it is the configuration's parameters exactly
    // (every digit that matters, the axes' products included: 0.65 x k_c1 is no
    // short decimal).
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("toml.toml");
    let drum = "[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n";
    std::fs::write(
        &file,
        format!("name = \"toml\"\n{drum}[[axis]]\nname = \"mount_scale\"\nlinspace = [0.5, 1.5, 21]\nscale = {{ k_c1 = 1, k_c2 = 1 }}\n[[axis]]\nname = \"seat_damping\"\nvalues = [400.0, 1500.0]\nset = \"c_s\"\n"),
    )
    .unwrap();
    let out = tmp.path().join("out");
    run(&file, &out, &["--no-plots", "--no-report"]);
    let o = cabsweep(&["rank", p(&out), "--format", "toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let block = text(&o);
    let id: u64 = {
        let o = cabsweep(&["rank", p(&out), "--format", "csv", "--top", "1"]);
        let csv = text(&o);
        csv.lines().nth(1).unwrap().split(',').next().unwrap().parse().unwrap()
    };
    let again = study_spec::Study::from_toml(
        &format!("name = \"again\"\n[model]\npreset = \"reference\"\n{block}{drum}"),
        "again.toml",
    )
    .unwrap_or_else(|e| panic!("{e}\n{block}"));
    let s = study_spec::Study::load(&file).unwrap();
    let want = s.config(id).params;
    for q in solver_core::Param::ALL {
        assert_eq!(again.base.get(q).to_bits(), want.get(q).to_bits(), "{q} in\n{block}");
    }
}
