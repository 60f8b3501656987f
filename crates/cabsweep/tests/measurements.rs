//! Measurements of the user's roller (docs/model.md section 15): a record's levels
//! and spectrum against NumPy and scipy, the shipped fit against the synthetic
//! roller its files were written from, the uncertainty against a Jacobian of the
//! test's own, what a transmissibility alone cannot determine, and bad files.

mod common;

use std::path::Path;

use common::{cabsweep, repo, run, study_path, summary};
use solver_core::measured::{vdv, weighted_rms, welch};
use solver_core::predicted::Route;
use study_spec::Study;
use study_spec::measurement::{Data, Kind, Measurement, read};

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn a_record_s_levels_and_welch_spectrum_equal_numpy_and_scipy() {
    // studies/measured/reference-values.json: scripts/synthetic_roller.py's a_w and
    // VDV by NumPy's FFT and its scipy.signal.welch spectrum, of the file as
    // written. Tolerance 1e-9 relative.
    let dir = repo().join("studies");
    let spec = Measurement {
        name: "r".into(),
        file: "measured/compaction.csv".into(),
        kind: Kind::Record { operation: 0, channels: None, resolution: 0.05 },
        band: (0.5, 80.0),
        weight: 1.0,
    };
    let Data::Record { fs, channels } = read(&dir, &spec).unwrap() else { panic!("a record") };
    let text = std::fs::read_to_string(dir.join("measured/reference-values.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let l = reference["segment"].as_u64().unwrap() as usize;
    assert_eq!(solver_core::measured::segment_length(fs, 0.05), Some(l));
    let rel = |a: f64, b: f64, what: &str| {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{what}: {a} against {b}")
    };
    for (c, x) in &channels {
        let r = &reference["channels"][c.name()];
        rel(weighted_rms(x, fs, c.weighting()), r["aw"].as_f64().unwrap(), "a_w");
        rel(vdv(x, fs, c.weighting()), r["vdv"].as_f64().unwrap(), "VDV");
        let psd = welch(x, fs, l).unwrap();
        for (k, pair) in r["welch"].as_object().unwrap() {
            let k: usize = k.parse().unwrap();
            rel(k as f64 * fs / l as f64, pair[0].as_f64().unwrap(), "Welch frequency");
            rel(psd[k], pair[1].as_f64().unwrap(), &format!("Welch PSD at bin {k}"));
        }
    }
}

/// The roller scripts/synthetic_roller.py wrote the measured files from.
fn truth() -> [(&'static str, f64); 5] {
    let r = solver_core::Params::REFERENCE;
    [
        ("k_s", r.k_s * 0.9),
        ("c_s", r.c_s * 1.2),
        ("k_c1", r.k_c1 * 1.35),
        ("k_c2", r.k_c2 * 0.8),
        ("m_c", r.m_c * 1.1),
    ]
}

#[test]
fn the_shipped_fit_finds_the_synthetic_roller_within_its_intervals() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let study_file = study_path("fit-your-roller");
    run(&study_file, &out, &["--no-plots", "--no-report"]);
    let s = summary(&out);
    let c = s.calibration.as_ref().expect("a calibration section");
    assert!(c.converged, "{c:?}");
    // The truth lies within every reported interval.
    for (name, value) in truth() {
        let e = c.parameters.iter().find(|e| e.parameter == name).unwrap();
        let (lo, hi) = (e.ci_low.unwrap(), e.ci_high.unwrap());
        assert!(
            lo <= value && value <= hi,
            "{name}: the truth {value} outside {lo} .. {hi} (estimate {})",
            e.estimate
        );
    }
    // The least Phi: no start ended lower, and Phi at the truth (a second point the
    // test computes itself, through the same residuals) is not lower either.
    for st in &c.starts {
        let end = st.phi.unwrap();
        assert!(c.phi <= end, "a start ended at {end} below the estimate's {}", c.phi);
    }
    let study = Study::load(&study_file).unwrap();
    let dir = study_file.parent().unwrap();
    let prepared: Vec<_> = study
        .measurements
        .iter()
        .map(|m| runner::measured::prepare(&study, m.clone(), read(dir, m).unwrap(), String::new()))
        .collect();
    let phi_at = |theta: &[(&str, f64)]| {
        let mut params = study.base;
        for (n, v) in theta {
            params.set(solver_core::Param::from_name(n).unwrap(), *v);
        }
        let pred = runner::measured::predict(&study, &params, &prepared, Route::Direct).unwrap();
        analysis::calibrate::phi(&runner::measured::residuals(&prepared, &pred))
    };
    let phi_truth = phi_at(&truth());
    assert!(
        c.phi <= phi_truth * (1.0 + 1e-12),
        "Phi {} at the estimate above {phi_truth} at the truth",
        c.phi
    );
    let estimate: Vec<(&str, f64)> =
        c.parameters.iter().map(|e| (e.parameter.as_str(), e.estimate)).collect();
    assert!((phi_at(&estimate) / c.phi - 1.0).abs() < 1e-9, "the summary's Phi is the estimate's");
    assert!(
        c.reference_deviation.unwrap() < 1e-6,
        "the reference route at the estimate: {:?}",
        c.reference_deviation
    );

    // sigma and rho against a Jacobian of the test's own: central differences of 1e-4
    // in u (the fit's are 1e-5), J^T J inverted by Gaussian elimination. 1e-3
    // relative for sigma, 1e-3 absolute for rho.
    let u0: Vec<f64> = c.parameters.iter().map(|e| e.estimate.ln()).collect();
    let res = |u: &[f64]| {
        let theta: Vec<(&str, f64)> =
            c.parameters.iter().zip(u).map(|(e, x)| (e.parameter.as_str(), x.exp())).collect();
        let mut params = study.base;
        for (n, v) in &theta {
            params.set(solver_core::Param::from_name(n).unwrap(), *v);
        }
        runner::measured::residuals(
            &prepared,
            &runner::measured::predict(&study, &params, &prepared, Route::Direct).unwrap(),
        )
    };
    let r0 = res(&u0);
    let h = 1e-4;
    let cols: Vec<Vec<f64>> = (0..u0.len())
        .map(|j| {
            let (mut a, mut b) = (u0.clone(), u0.clone());
            a[j] += h;
            b[j] -= h;
            res(&a).iter().zip(res(&b)).map(|(x, y)| (x - y) / (2.0 * h)).collect()
        })
        .collect();
    let n = u0.len();
    let mut m: Vec<Vec<f64>> = (0..n)
        .map(|a| {
            let mut row: Vec<f64> =
                (0..n).map(|b| cols[a].iter().zip(&cols[b]).map(|(x, y)| x * y).sum()).collect();
            row.extend((0..n).map(|k| f64::from(k == a)));
            row
        })
        .collect();
    for i in 0..n {
        let piv = (i..n).max_by(|&a, &b| m[a][i].abs().total_cmp(&m[b][i].abs())).unwrap();
        m.swap(i, piv);
        let d = m[i][i];
        for v in m[i].iter_mut() {
            *v /= d;
        }
        for k in 0..n {
            if k != i {
                let f = m[k][i];
                let ri = m[i].clone();
                for (v, w) in m[k].iter_mut().zip(ri) {
                    *v -= f * w;
                }
            }
        }
    }
    let s2 = 2.0 * analysis::calibrate::phi(&r0) / (r0.len() - n) as f64;
    let cov = |a: usize, b: usize| s2 * m[a][n + b];
    for (j, e) in c.parameters.iter().enumerate() {
        let want = cov(j, j).sqrt();
        let got = e.sigma.unwrap();
        assert!((got / want - 1.0).abs() < 1e-3, "sigma of {}: {got} against {want}", e.parameter);
        for (k, f) in c.parameters.iter().enumerate() {
            let want = cov(j, k) / (cov(j, j) * cov(k, k)).sqrt();
            let got = c.correlation[&e.parameter][&f.parameter].unwrap();
            assert!(
                (got - want).abs() < 1e-3,
                "rho {} {}: {got} against {want}",
                e.parameter,
                f.parameter
            );
        }
    }

    // The rest ran on the fitted roller: the baseline's A(8) is the fitted roller's
    // day (the sweep's quadrature against the reference's, 1e-6).
    let m = s.measurements.as_ref().unwrap();
    let fitted_day = m.predicted_day_fitted.unwrap().a8;
    let a8 = s.baseline.value("a8").unwrap();
    assert!(
        (a8 / fitted_day - 1.0).abs() < 1e-6,
        "baseline a8 {a8} against the fitted day {fitted_day}"
    );
    assert!(m.measured_day.is_some() && m.channels.len() == 2);
    // fitted.toml reads back as [model.params] to the estimates' bits.
    let block = std::fs::read_to_string(out.join("fitted.toml")).unwrap();
    let again = Study::from_toml(
        &format!("name = \"again\"\n[model]\npreset = \"reference\"\n{block}[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n"),
        "again.toml",
    )
    .unwrap_or_else(|e| panic!("{e}\n{block}"));
    for e in &c.parameters {
        let q = solver_core::Param::from_name(&e.parameter).unwrap();
        assert_eq!(again.base.get(q).to_bits(), e.estimate.to_bits(), "{}", e.parameter);
    }
    // [robust]'s tolerance from the calibration: each configuration's A(8) spread by
    // the fit's own uncertainty, about its nominal value.
    let df = results::reader::configs(&out).unwrap();
    let (q5, q95, a8) =
        (common::f64s(&df, "a8_q5"), common::f64s(&df, "a8_q95"), common::f64s(&df, "a8"));
    for k in 0..df.height() {
        let (lo, hi, mid) = (q5[k].unwrap(), q95[k].unwrap(), a8[k].unwrap());
        assert!(lo < mid && mid < hi && hi / lo < 1.1, "config {k}: {lo} .. {hi} about {mid}");
    }
    for table in ["measurements.parquet", "fit.parquet", "calibration.parquet"] {
        assert!(out.join(table).is_file(), "{table}");
    }
    // A shard of a study with measurements is refused, naming the way.
    let o = cabsweep(&["run", p(&study_file), "--out", p(&tmp.path().join("s")), "--shard", "1/2"]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("fitted.toml"));
}

/// A study of `body` (its measurements and calibration) with a drum and one
/// operation, in `dir`.
fn study_in(dir: &Path, body: &str) -> std::path::PathBuf {
    let file = dir.join("s.toml");
    let text = format!(
        "name = \"s\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[[operation]]\nname = \"compaction\"\nspeed_kmh = 4.0\nroad = \"D\"\ndrum = \"28hz\"\nhours = 6.0\n{body}"
    );
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn a_seat_over_cab_transmissibility_alone_cannot_tell_the_seat_s_mass_from_its_spring() {
    // |T| = |(k_s + j w c_s) / (k_s + j w c_s - w^2 m_s)| depends on k_s / m_s and
    // c_s / m_s but for the seat's small pull on the cab: the fit wanders along the
    // ridge where all three scale together (ranges wide enough that it stays
    // inside them), and every pair of them correlates beyond 0.95.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(repo().join("studies/measured/seat-over-cab.csv"), tmp.path().join("t.csv"))
        .unwrap();
    let file = study_in(
        tmp.path(),
        "[[measurement]]\nname = \"sweep\"\nkind = \"transmissibility\"\nfile = \"t.csv\"\ninput = \"drum\"\noutput = \"seat\"\nreference = \"cab\"\nband = [2.0, 60.0]\n[calibrate]\nstarts = 2\n[[calibrate.parameter]]\nname = \"k_s\"\nrange = [1.0e3, 1.0e5]\n[[calibrate.parameter]]\nname = \"c_s\"\nrange = [50.0, 1.0e4]\n[[calibrate.parameter]]\nname = \"m_s\"\nrange = [10.0, 1000.0]\n",
    );
    let out = tmp.path().join("out");
    run(&file, &out, &["--no-plots", "--no-report"]);
    let c = summary(&out).calibration.unwrap();
    let named: Vec<&str> = c.not_identifiable.iter().flatten().map(String::as_str).collect();
    assert!(
        named.contains(&"k_s") && named.contains(&"m_s"),
        "{:?}: {}",
        c.not_identifiable,
        c.words
    );
    for e in &c.parameters {
        assert_eq!(e.identifiable, Some(false), "{e:?}");
    }
    assert!(c.words.contains("k_s") && c.words.contains("m_s"), "{}", c.words);

    // Resume fits again and holds the same results; a measured file changed since
    // is refused, naming the way out.
    common::unfinish(&out);
    let again = tmp.path().join("again");
    run(&file, &again, &["--no-plots", "--no-report"]);
    let o = cabsweep(&["run", p(&file), "--out", p(&out), "--resume", "--no-plots", "--no-report"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = cabsweep(&["compare", p(&out), p(&again)]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    common::unfinish(&out);
    let t = std::fs::read_to_string(tmp.path().join("t.csv")).unwrap();
    let mut lines: Vec<String> = t.lines().map(str::to_owned).collect();
    let (f, v) = lines[5].split_once(',').unwrap();
    lines[5] = format!("{f},{}", v.parse::<f64>().unwrap() * 1.5);
    std::fs::write(tmp.path().join("t.csv"), lines.join("\n")).unwrap();
    let o = cabsweep(&["run", p(&file), "--out", p(&out), "--resume", "--no-plots", "--no-report"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("the fit differs") && err.contains("--force"), "{err}");
}

#[test]
fn a_bad_measured_file_is_refused_naming_file_row_and_column_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let record = "[[measurement]]\nname = \"seat\"\nkind = \"record\"\nfile = \"r.csv\"\noperation = \"compaction\"\nresolution = 0.5\n";
    let file = study_in(tmp.path(), record);
    let rows = |f: &dyn Fn(usize) -> String| -> String {
        std::iter::once("t,seat_z".to_owned())
            .chain((0..2000).map(f))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let cases: Vec<(String, &str)> = vec![
        (
            rows(&|i| {
                format!(
                    "{},{}",
                    i as f64 / 200.0,
                    if i == 7 { "x".into() } else { "0.1".to_string() }
                )
            }),
            "row 9, column `seat_z`",
        ),
        (
            rows(&|i| {
                format!("{},0.1", if i < 50 { i as f64 / 200.0 } else { (i + 1) as f64 / 200.0 })
            }),
            "row 52, column `t`",
        ),
        (rows(&|i| format!("{},0.1", i as f64 / 100.0)), "sampled above 160 Hz"),
        ("time,seat_z\n0,1\n".to_owned(), "column `t`: no such column"),
    ];
    for (text, expect) in cases {
        std::fs::write(tmp.path().join("r.csv"), text).unwrap();
        let out = tmp.path().join("out");
        let o = cabsweep(&["run", p(&file), "--out", p(&out)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("r.csv") && err.contains(expect), "{expect:?} in {err}");
        assert!(!out.exists(), "nothing is written");
        let v = cabsweep(&["validate", p(&file)]);
        assert_eq!(v.status.code(), Some(2));
    }
    // An unknown channel in the header, and a record of an operation the study lacks.
    std::fs::write(
        tmp.path().join("r.csv"),
        rows(&|i| format!("{},0.1", i as f64 / 200.0)).replace("seat_z", "seat_y"),
    )
    .unwrap();
    let o = cabsweep(&["validate", p(&file)]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("column `seat_y`: an unknown channel"));
    let file = study_in(tmp.path(), &record.replace("\"compaction\"", "\"travel\""));
    let o = cabsweep(&["validate", p(&file)]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("the study has no such operation"));
    // inspect --record reads a record without a study, as a meter would.
    std::fs::write(
        tmp.path().join("r.csv"),
        rows(&|i| format!("{},{}", i as f64 / 200.0, (i as f64 * 0.3).sin())),
    )
    .unwrap();
    let o = cabsweep(&["inspect", "--record", p(&tmp.path().join("r.csv")), "--resolution", "0.5"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("seat_z") && text.contains("a_w") && text.contains("VDV"), "{text}");
}

#[test]
fn a_spectrum_of_a_known_roller_is_fitted_to_that_roller_and_its_a_w_is_section_13_s() {
    // The seat's PSD of a roller with k_s x 0.85 and c_s x 1.3 under the
    // compaction road (no drum), at 400 log-spaced points over 0.5-80 Hz, written as
    // a spectrum. Fitted from the reference: the truth to 1e-6 relative (clean data,
    // Phi at the estimate below 1e-12); the spectrum's a_w (the trapezoid rule over
    // its points) is section 13's a_w of that roller, whose quadrature resolves the
    // resonances the 400 points sample, to 2e-3.
    use solver_core::exposure::{Direction, Operation, operation_rms};
    let tmp = tempfile::tempdir().unwrap();
    let r = solver_core::Params::REFERENCE;
    let mut truth = r;
    truth.k_s = r.k_s * 0.85;
    truth.c_s = r.c_s * 1.3;
    truth.h_s = 0.8;
    let op = Operation {
        speed: 4.0 / 3.6,
        gd0: 16e-6 * 4f64.powi(3),
        waviness: 2.0,
        direction: Direction::DrumFirst,
        drum: None,
        hours: 6.0,
    };
    let model = solver_core::Model::new(truth).unwrap();
    let mut text = String::from("f,seat_z\n");
    for i in 0..400 {
        let f = 0.5 * (160f64).powf(i as f64 / 399.0);
        let s = solver_core::predicted::channel_psd(&model, &op, truth.h_s, f)[0];
        text.push_str(&format!("{f:?},{s:?}\n"));
    }
    std::fs::write(tmp.path().join("psd.csv"), text).unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(
        &file,
        "name = \"s\"\n[model.params]\nh_s = 0.8\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[[operation]]\nname = \"compaction\"\nspeed_kmh = 4.0\nroad = \"D\"\nhours = 6.0\n[[measurement]]\nname = \"psd\"\nkind = \"spectrum\"\nfile = \"psd.csv\"\noperation = \"compaction\"\n[calibrate]\nstarts = 2\n[[calibrate.parameter]]\nname = \"k_s\"\nrange = [6.0e3, 2.4e4]\n[[calibrate.parameter]]\nname = \"c_s\"\nrange = [300.0, 1500.0]\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    run(&file, &out, &["--no-plots", "--no-report"]);
    let s = summary(&out);
    let c = s.calibration.unwrap();
    for (name, want) in [("k_s", truth.k_s), ("c_s", truth.c_s)] {
        let e = c.parameters.iter().find(|e| e.parameter == name).unwrap();
        assert!((e.estimate / want - 1.0).abs() < 1e-6, "{name}: {} against {want}", e.estimate);
    }
    assert!(c.phi < 1e-12, "Phi {}", c.phi);
    let modes: Vec<f64> =
        solver_core::modes::modes(&model).unwrap().iter().map(|m| m.natural_hz).collect();
    let want = operation_rms(&model, &op, truth.h_s, &modes).seat_z;
    let m = s.measurements.unwrap();
    let got = m.channels[0].measured_aw;
    assert!(
        (got / want - 1.0).abs() < 2e-3,
        "the spectrum's a_w {got} against section 13's {want}"
    );
    assert!((m.channels[0].predicted_aw_fitted.unwrap() / want - 1.0).abs() < 1e-6);
}
