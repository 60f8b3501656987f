//! Data-driven tests: every shipped study validates; every bad study in
//! `tests/data/bad/` fails with the messages its `# expect:` lines name.

use std::path::{Path, PathBuf};

use study_spec::{Effect, LoadOptions, Study};

fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn every_shipped_study_validates() {
    let files = toml_files(&repo_root().join("studies"));
    assert!(files.len() >= 3, "expected the shipped studies, found {files:?}");
    for f in files {
        let study = Study::load(&f).unwrap_or_else(|e| panic!("{e}"));
        assert!(!study.is_empty());
        assert!(study.warnings.is_empty(), "{}: {:?}", f.display(), study.warnings);
        // Every configuration the grid describes keeps the roller physical.
        for id in [0, study.len() / 2, study.len() - 1] {
            study.config(id).params.validate().unwrap();
        }
    }
}

#[test]
fn shipped_studies_have_the_documented_shapes() {
    let root = repo_root().join("studies");
    let paper = Study::load(&root.join("paper-alpha.toml")).unwrap();
    assert_eq!(paper.len(), 3);
    assert_eq!(paper.drum_tags, ["28hz", "35hz"]);
    let alpha = &paper.axes[0];
    assert_eq!(alpha.values, [0.5, 1.0, 1.5]);
    assert!(matches!(&alpha.effect, Effect::Scale(t) if t.len() == 3));
    // alpha = 1.5: k_c1 x 1.5, m_c / 1.5 (tolerance: round-off of one powf).
    let p = paper.config(2).params;
    assert!((p.k_c1 / paper.base.k_c1 - 1.5).abs() < 1e-12);
    assert!((p.m_c * 1.5 / paper.base.m_c - 1.0).abs() < 1e-12);

    let grid = Study::load(&root.join("design-grid.toml")).unwrap();
    assert_eq!(grid.len(), 9261);
    let seat = Study::load(&root.join("seat-tuning.toml")).unwrap();
    // 3.48 kg m over 3870 kg: 0.899 mm (1e-9 relative).
    let a = seat.excitation.drums[1].amplitude;
    assert!((a / (3.48 / 3870.0) - 1.0).abs() < 1e-9);
}

#[test]
fn grid_order_has_the_last_axis_fastest() {
    let root = repo_root().join("studies");
    let s = Study::load(&root.join("seat-tuning.toml")).unwrap();
    let (n1, n2) = (s.axes[1].values.len() as u64, s.axes[2].values.len() as u64);
    let c = s.config(n1 * n2 + n2 + 2);
    assert_eq!(c.axis_values, [s.axes[0].values[1], s.axes[1].values[1], s.axes[2].values[2]]);
    assert_eq!(c.params.k_s.to_bits(), s.axes[0].values[1].to_bits(), "set is exact");
}

#[test]
fn every_bad_study_fails_with_its_expected_messages() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad");
    let files = toml_files(&dir);
    assert!(files.len() >= 15);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let expected: Vec<&str> =
            text.lines().filter_map(|l| l.strip_prefix("# expect: ")).collect();
        assert!(!expected.is_empty(), "{} has no `# expect:` line", f.display());
        let err = match Study::load(&f) {
            Ok(_) => panic!("{} validated but should not", f.display()),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(&f.display().to_string()), "message names the file: {err}");
        for e in expected {
            assert!(err.contains(e), "{}: expected {e:?} in:\n{err}", f.display());
        }
    }
}

#[test]
fn every_slip_validates_with_its_warning() {
    // Valid, but almost certainly not meant: `tests/data/slips/` names each warning
    // in `# warn:` lines.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/slips");
    let files = toml_files(&dir);
    assert!(files.len() >= 3);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let expected: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("# warn: ")).collect();
        assert!(!expected.is_empty(), "{} has no `# warn:` line", f.display());
        let s = Study::load(&f).unwrap_or_else(|e| panic!("{e}"));
        let all = s.warnings.join("\n");
        for e in expected {
            assert!(all.contains(e), "{}: expected {e:?} in:\n{all}", f.display());
        }
    }
}

#[test]
fn every_implausible_study_fails_unless_allowed() {
    // A value outside what any roller has: refused by a strict load with the
    // messages of its `# expect:` lines (an `Implausible` error), and with
    // `allow_implausible` accepted with the warnings of its `# warn:` lines.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/implausible");
    let files = toml_files(&dir);
    assert!(files.len() >= 6);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let lines = |prefix: &str| -> Vec<String> {
            text.lines().filter_map(|l| l.strip_prefix(prefix)).map(str::to_owned).collect()
        };
        let (expected, warned) = (lines("# expect: "), lines("# warn: "));
        assert!(!expected.is_empty() && !warned.is_empty(), "{}", f.display());
        let err = match Study::load(&f) {
            Ok(_) => panic!("{} validated but should not", f.display()),
            Err(e) => e,
        };
        assert!(err.is_implausible(), "{}: {err}", f.display());
        let message = err.to_string();
        for e in &expected {
            assert!(message.contains(e.as_str()), "{}: expected {e:?} in:\n{message}", f.display());
        }
        let s = Study::load_with(&f, &LoadOptions::ALLOW_IMPLAUSIBLE)
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let all = s.warnings.join("\n");
        for w in &warned {
            assert!(all.contains(w.as_str()), "{}: expected {w:?} in:\n{all}", f.display());
        }
        let strict = Study::from_toml_with(&text, "s", &LoadOptions::default());
        assert!(strict.is_err_and(|e| e.is_implausible()), "{}: strict by default", f.display());
    }
}

#[test]
fn a_plausible_bound_stays_a_bound() {
    // Bounds at the limits themselves (a sag of 1 m, a stroke of 0.5 m) and a
    // parameter bound inside its range are accepted strictly, without warnings.
    let text = r#"
        name = "t"
        [[drum]]
        frequency = 28.0
        amplitude = 1.9e-3
        [constraints]
        sag_c1 = { max = 1.0 }
        stroke_c2_peak = { max = 0.5 }
        k_c1 = { min = 1.0, max = 1e10 }
    "#;
    let s = Study::from_toml(text, "inline").unwrap();
    assert_eq!(s.constraints.len(), 4);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn a_scale_after_a_set_multiplies_the_value_set() {
    // `front_mount` sets k_c1, then `mount_scale` scales it: k_c1 = set x scale
    // (1e-15 relative: one powf of an exponent 1 and one product), k_c2 scaled from
    // the baseline.
    let text = r#"
        name = "t"
        [[drum]]
        frequency = 28.0
        amplitude = 1.9e-3
        [[axis]]
        name = "front_mount"
        values = [1e5, 2e5]
        set = "k_c1"
        [[axis]]
        name = "mount_scale"
        values = [0.5, 1.5]
        scale = { k_c1 = 1, k_c2 = 1 }
    "#;
    let s = Study::from_toml(text, "inline").unwrap();
    let c = s.config(3);
    assert_eq!(c.axis_values, [2e5, 1.5]);
    assert!((c.params.k_c1 / 3e5 - 1.0).abs() < 1e-15, "{}", c.params.k_c1);
    assert!((c.params.k_c2 / (1.5 * s.base.k_c2) - 1.0).abs() < 1e-15, "{}", c.params.k_c2);
}

#[test]
fn the_hash_follows_the_resolved_content() {
    let text = std::fs::read_to_string(repo_root().join("studies/paper-alpha.toml")).unwrap();
    let a = Study::from_toml(&text, "a").unwrap();
    let reformatted = text.replace("values = [0.5, 1.0, 1.5]", "values = [0.5, 1, 1.5]");
    assert_eq!(a.hash(), Study::from_toml(&reformatted, "b").unwrap().hash());
    let edited = text.replace("values = [0.5, 1.0, 1.5]", "values = [0.5, 1.0, 1.6]");
    assert_ne!(a.hash(), Study::from_toml(&edited, "c").unwrap().hash());
}

#[test]
fn the_hash_ignores_what_does_not_change_the_numbers_and_follows_what_does() {
    let path = repo_root().join("studies/overnight-sensitivity.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let hash = |t: &str| Study::from_toml(t, "s").unwrap().hash();
    let h = hash(&text);
    // Comments, the description and the output folder change no number.
    let edited = text.replacen("description = \"", "description = \"edited: ", 1).replacen(
        "curves_top = 0",
        "dir = \"elsewhere\"\ncurves_top = 0",
        1,
    );
    assert_eq!(hash(&format!("# a comment\n{edited}")), h);
    // Every section of the resolved study does.
    for (from, to) in [
        ("seed = 1", "seed = 2"),
        ("bootstrap = 200", "bootstrap = 100"),
        ("spread = 0.3", "spread = 0.2"),
        ("\"l6\"]", "\"l5\"]"),
        ("frequency = 35.0", "frequency = 35.5"),
        ("curves_top = 0", "curves_top = 1"),
    ] {
        assert!(text.contains(from), "{from}");
        assert_ne!(hash(&text.replacen(from, to, 1)), h, "{from} -> {to}");
    }
}

#[test]
fn a_default_oat_analysis_varies_the_law_parameters_that_enter() {
    // r_c1 = 1.3 switches mount 1's Zener term on: its fz enters the numbers, and so
    // does eta_d once set. The laws left at their defaults are left out: eta = 0 and
    // r = 1 (a relative step of zero, or out of range), a = 1 (on its bound), and the
    // fz of elements without a Zener term (which does not enter).
    let text = r#"
        name = "t"
        [model.params]
        r_c1 = 1.3
        eta_d = 0.1
        [[drum]]
        frequency = 28.0
        amplitude = 1.9e-3
        [sensitivity]
        method = "oat"
    "#;
    let study = Study::from_toml(text, "inline").unwrap();
    let Some(study_spec::Sensitivity::Oat { params, .. }) = &study.sensitivity else {
        panic!("an OAT analysis")
    };
    let names: Vec<&str> = params.iter().map(|p| p.name()).collect();
    let laws: Vec<&str> = names[22..].to_vec();
    let physical: Vec<&str> = solver_core::Param::ALL[..22].iter().map(|p| p.name()).collect();
    assert_eq!(names[..22], physical[..]);
    assert_eq!(laws, ["eta_d", "r_c1", "fz_c1"]);
}

#[test]
fn the_study_format_lists_every_parameter_with_the_reference_roller_s_value() {
    // docs/study-format.md's table of parameters, read back: each of the 37 once, its
    // value the reference roller's exactly (the decimal text parses to the same f64).
    let doc = std::fs::read_to_string(repo_root().join("docs/study-format.md")).unwrap();
    let table = &doc[doc.find("## The roller's parameters").unwrap()..];
    let mut seen = Vec::new();
    for line in
        table.lines().skip_while(|l| !l.starts_with("| `")).take_while(|l| l.starts_with('|'))
    {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let name = cells[1].trim_matches('`');
        let p = solver_core::Param::from_name(name).unwrap_or_else(|| panic!("{name}"));
        let value: f64 = cells[2].parse().unwrap();
        let reference = solver_core::Params::REFERENCE.get(p);
        assert_eq!(value.to_bits(), reference.to_bits(), "{name}: {value} against {reference}");
        seen.push(p);
    }
    assert_eq!(seen, solver_core::Param::ALL, "every parameter once, in order");
}

#[test]
fn the_worked_first_study_is_the_shipped_one() {
    // The study the docs build from a blank file is studies/does-it-pass.toml, whole.
    let doc = std::fs::read_to_string(repo_root().join("docs/study-format.md")).unwrap();
    let file = std::fs::read_to_string(repo_root().join("studies/does-it-pass.toml")).unwrap();
    assert!(
        doc.contains(&format!("```toml\n{file}```")),
        "docs/study-format.md quotes another study"
    );
}

#[test]
fn the_baseline_s_grid_point_is_the_configuration_of_the_baseline_s_parameters() {
    // daily-exposure's axes hold the baseline (mount_scale 1, mount_eta 0, seat_scale
    // 1): its point's configuration has the baseline's parameters, bit for bit; a
    // grid without the baseline's value on an axis, and a sampled design, have none.
    let root = repo_root().join("studies");
    let s = Study::load(&root.join("daily-exposure.toml")).unwrap();
    let (id, values) = s.baseline_point().expect("the baseline is a grid point");
    let c = s.config(id);
    assert_eq!(c.axis_values, values);
    for p in solver_core::Param::ALL {
        assert_eq!(c.params.get(p).to_bits(), s.base.get(p).to_bits(), "{p}");
    }
    let paper = Study::load(&root.join("paper-alpha.toml")).unwrap();
    assert_eq!(paper.baseline_point().map(|(id, _)| id), Some(1), "alpha 0.5, 1, 1.5");
    let text = std::fs::read_to_string(root.join("paper-alpha.toml")).unwrap();
    let off = Study::from_toml(&text.replace("[0.5, 1.0, 1.5]", "[0.5, 1.5]"), "off.toml").unwrap();
    assert!(off.baseline_point().is_none(), "no alpha of 1");
    let lhs = Study::load(&root.join("mounts-lhs.toml")).unwrap();
    assert!(lhs.baseline_point().is_none(), "a sampled design has no grid point");
}

/// A folder of this test process's own under the system's temporary folder.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("study-spec-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_study_file_above_the_size_limit_is_refused_before_parsing() {
    // Valid TOML (comments) one byte over the limit: refused by its size, with the
    // file, the size and the limit, not parsed (a parse would say `name` is missing).
    let dir = scratch("oversized");
    let f = dir.join("big.toml");
    let line = "# a comment line of a study file, forty-nine bytes\n";
    let n = study_spec::MAX_FILE_BYTES as usize / line.len() + 1;
    std::fs::write(&f, line.repeat(n)).unwrap();
    let size = std::fs::metadata(&f).unwrap().len();
    assert!(size > study_spec::MAX_FILE_BYTES);
    let err = Study::load(&f).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err.kind, study_spec::ErrorKind::TooLarge { .. }), "{msg}");
    assert!(msg.contains(&f.display().to_string()), "{msg}");
    assert!(msg.contains(&format!("{size} bytes")), "{msg}");
    assert!(msg.contains("limit of 1048576 bytes"), "{msg}");
    // At the limit itself it is read (and parsed: here `name` is missing).
    std::fs::write(&f, " ".repeat(study_spec::MAX_FILE_BYTES as usize)).unwrap();
    let err = Study::load(&f).unwrap_err();
    assert!(matches!(err.kind, study_spec::ErrorKind::Toml(_)), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_folder_or_a_device_is_refused_as_a_study_file() {
    let dir = scratch("folder");
    let err = Study::load(&dir).unwrap_err();
    assert!(err.to_string().contains("is a directory, not a study file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
    #[cfg(unix)]
    {
        // An endless device: refused from its metadata, nothing read.
        let err = Study::load(Path::new("/dev/zero")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("/dev/zero: "), "{msg}");
        assert!(msg.contains("is a character device, not a study file"), "{msg}");
    }
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_without_blocking() {
    // Opening a FIFO for reading blocks until a writer comes: the study is refused
    // from its metadata before it is opened. Loaded on a thread of its own, so that
    // a load that blocks fails the test (after a generous 30 s) instead of hanging it.
    let dir = scratch("fifo");
    let fifo = dir.join("study.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
    assert!(made.success());
    let (tx, rx) = std::sync::mpsc::channel();
    let path = fifo.clone();
    std::thread::spawn(move || {
        let _ = tx.send(Study::load(&path).map(|_| ()).map_err(|e| e.to_string()));
    });
    match rx.recv_timeout(std::time::Duration::from_secs(30)) {
        Ok(Err(msg)) => {
            assert!(msg.contains("is a FIFO (named pipe), not a study file"), "{msg}")
        }
        Ok(Ok(())) => panic!("a FIFO validated"),
        Err(_) => {
            // Unblock the reader (a writer that goes at once) before failing.
            let _ = std::fs::OpenOptions::new().write(true).open(&fifo);
            panic!("loading a FIFO blocked for 30 s");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_long_value_of_the_wrong_type_is_shown_cut() {
    // A 5 MB string where a number goes: the message shows 80 of its characters and
    // its length, once, not the whole of it three times (source line, carets, value).
    let long = "x".repeat(5_000_000);
    let text = format!(
        "name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[model.params]\nm_s = \"{long}\"\n"
    );
    let msg = Study::from_toml(&text, "s.toml").unwrap_err().to_string();
    assert!(msg.len() < 2000, "{} bytes of message:\n{}", msg.len(), &msg[..2000]);
    assert!(msg.contains(&format!("\"{}...\" (5000000 characters)", "x".repeat(80))), "{msg}");
    assert!(msg.contains("line 6"), "{msg}");
    // And a long value that is refused by validation: cut as well.
    let text = format!(
        "name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[rank]\norder = \"{long}\"\n"
    );
    let msg = Study::from_toml(&text, "s.toml").unwrap_err().to_string();
    assert!(msg.len() < 2000, "{} bytes of message", msg.len());
    assert!(msg.contains("(5000002 characters)"), "{msg}");
}
