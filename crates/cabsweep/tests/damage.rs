//! A careful user's bad day: parts changed behind cabsweep's back, a folder of
//! someone else's files, hand-edited manifests, a second Ctrl-C, a study at the
//! edges of the admissible ranges. Nothing is silently wrong, nothing hangs, nothing
//! cabsweep did not write is removed.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{cabsweep, repo, study_path};
use results::manifest::Manifest;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "failed: {}", String::from_utf8_lossy(&o.stderr));
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Eight bytes in the middle of `path` inverted: the file still parses, its numbers
/// are other numbers (what a flipped disk sector or a stray write does).
fn flip(path: &Path) {
    let mut bytes = std::fs::read(path).unwrap();
    let at = bytes.len() / 2;
    for b in &mut bytes[at..at + 8] {
        *b = !*b;
    }
    std::fs::write(path, bytes).unwrap();
}

/// `cabsweep compare` says `a` and `b` hold the same results.
fn same(a: &Path, b: &Path) {
    let o = cabsweep(&["compare", p(a), p(b)]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
}

#[test]
fn a_changed_part_is_found_by_every_reader_and_recomputed_by_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, damaged) = (tmp.path().join("full"), tmp.path().join("damaged"));
    let seat = study_path("seat-tuning");
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["run", p(&seat), "--out", p(out), "-q", "--chunk-size", "50"];
        args.extend(extra);
        cabsweep(&args)
    };
    ok(&run(&full, &[]));
    ok(&run(&damaged, &[]));
    let part = damaged.join("configs/part-000000000100.parquet");
    flip(&part);
    // Read-only commands: refused, naming the part (compare: 2, it cannot read it).
    let d = p(&damaged);
    for (args, code) in
        [(vec!["rank", d], 1), (vec!["plot", d], 1), (vec!["compare", d, p(&full)], 2)]
    {
        let o = cabsweep(&args);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {}", err(&o));
        assert!(err(&o).contains("part-000000000100.parquet"), "{args:?}: {}", err(&o));
        assert!(err(&o).contains("content changed"), "{args:?}: {}", err(&o));
    }
    // Resume: computed again, the results those of the run that was never damaged.
    let o = run(&damaged, &["--resume"]);
    ok(&o);
    assert!(
        err(&o).contains("part-000000000100.parquet") && err(&o).contains("computing it again")
    );
    same(&damaged, &full);
}

#[test]
fn a_changed_sensitivity_part_is_recomputed_and_a_shard_is_not_merged() {
    let tmp = tempfile::tempdir().unwrap();
    let sobol = repo().join("crates/cabsweep/tests/data/sobol-small.toml");
    let (full, damaged) = (tmp.path().join("full"), tmp.path().join("damaged"));
    let run = |out: &Path, extra: &[&str]| {
        let mut args =
            vec!["run", p(&sobol), "--out", p(out), "-q", "--chunk-size", "512", "--no-plots"];
        args.extend(extra);
        cabsweep(&args)
    };
    ok(&run(&full, &[]));
    ok(&run(&damaged, &[]));
    flip(&damaged.join("sensitivity-evaluations/part-000000001024.parquet"));
    ok(&run(&damaged, &["--resume"]));
    let table = |d: &Path| std::fs::read(d.join("sensitivity.parquet")).unwrap();
    assert_eq!(table(&damaged), table(&full), "sensitivity.parquet");
    same(&damaged, &full);

    // A shard's part changed: the merge, which cannot compute it, refuses and says
    // where to.
    let shards: Vec<_> = (0..2).map(|i| tmp.path().join(format!("s{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        ok(&run(s, &["--shard", &format!("{i}/2")]));
    }
    let first = Manifest::read(&shards[1]).unwrap().sensitivity.unwrap().parts[0].file.clone();
    flip(&shards[1].join("sensitivity-evaluations").join(first));
    let merged = tmp.path().join("merged");
    let o = cabsweep(&["merge", p(&shards[0]), p(&shards[1]), "--out", p(&merged), "-q"]);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(err(&o).contains("content changed") && err(&o).contains("--resume --shard 1/2"));
}

/// A folder of someone else's: a settings file where cabsweep keeps its parts, a
/// figure of their own, notes ending in `.partial`.
fn users_folder(dir: &Path) -> Vec<std::path::PathBuf> {
    let files =
        [dir.join("configs/settings.yaml"), dir.join("plots/mine.svg"), dir.join("notes.partial")];
    for f in &files {
        std::fs::create_dir_all(f.parent().unwrap()).unwrap();
        std::fs::write(f, "mine").unwrap();
    }
    files.to_vec()
}

#[test]
fn force_and_resume_remove_nothing_cabsweep_did_not_write() {
    let tmp = tempfile::tempdir().unwrap();
    let paper = study_path("paper-alpha");
    // A folder of a user's, no manifest: every mode refuses before writing, no lock.
    let theirs = tmp.path().join("theirs");
    let files = users_folder(&theirs);
    for mode in [&[][..], &["--force"], &["--resume"]] {
        let mut args = vec!["run", p(&paper), "--out", p(&theirs), "-q"];
        args.extend(mode);
        let o = cabsweep(&args);
        assert_eq!(o.status.code(), Some(1), "{mode:?}: {}", err(&o));
        assert!(err(&o).contains("did not write"), "{}", err(&o));
        for f in &files {
            assert_eq!(std::fs::read_to_string(f).unwrap(), "mine", "{mode:?}: {}", f.display());
        }
        assert!(!theirs.join(".lock").exists(), "{mode:?} left a lock");
        assert!(!theirs.join("manifest.json").exists());
    }
    // A results folder the user added files to: --force replaces the results and
    // leaves their files; the lock is gone once the run ends.
    let ours = tmp.path().join("ours");
    ok(&cabsweep(&["run", p(&paper), "--out", p(&ours), "-q"]));
    let files = users_folder(&ours);
    ok(&cabsweep(&["run", p(&paper), "--out", p(&ours), "-q", "--force"]));
    ok(&cabsweep(&["run", p(&paper), "--out", p(&ours), "-q", "--resume"]));
    for f in &files {
        assert_eq!(std::fs::read_to_string(f).unwrap(), "mine", "{}", f.display());
    }
    assert!(Manifest::read(&ours).unwrap().complete && !ours.join(".lock").exists());
}

#[test]
fn a_hand_edited_manifest_is_refused_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let paper = study_path("paper-alpha");
    let out = tmp.path().join("out");
    ok(&cabsweep(&["run", p(&paper), "--out", p(&out), "-q", "--no-plots"]));
    let path = out.join("manifest.json");
    let original = std::fs::read_to_string(&path).unwrap();
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut m: serde_json::Value = serde_json::from_str(&original).unwrap();
        f(&mut m);
        std::fs::write(&path, m.to_string()).unwrap();
    };
    for (what, change) in [
        (
            "chunk_size is 0",
            &(|m: &mut serde_json::Value| m["chunk_size"] = 0.into())
                as &dyn Fn(&mut serde_json::Value),
        ),
        ("../../../../decoy/x.parquet", &|m: &mut serde_json::Value| {
            m["configs"]["parts"][0]["file"] = "../../../../decoy/x.parquet".into();
        }),
        ("study_hash", &|m: &mut serde_json::Value| m["study_hash"] = "x".into()),
    ] {
        edit(change);
        for args in
            [vec!["run", p(&paper), "--out", p(&out), "-q", "--resume"], vec!["rank", p(&out)]]
        {
            let o = cabsweep(&args);
            assert_eq!(o.status.code(), Some(1), "{what}, {args:?}: {}", err(&o));
            assert!(err(&o).contains(what), "{what}: {}", err(&o));
        }
    }
}

#[test]
fn a_second_ctrl_c_stops_at_once_and_the_first_says_so() {
    // One chunk of 10000 configurations of a day on one thread (seconds): the first
    // SIGINT is answered on stderr and the run goes on with its chunk; the second
    // stops it with 130 before the chunk is done, which the manifest shows: no part
    // listed (had it waited for the chunk, the part would be saved).
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let study = tmp.path().join("day.toml");
    let day = std::fs::read_to_string(study_path("daily-exposure")).unwrap();
    let cut = day.find("[[axis]]").unwrap();
    let axes = "[[axis]]\nname = \"mount_scale\"\nlinspace = [0.5, 1.5, 100]\nscale = { k_c1 = 1, k_c2 = 1 }\n[[axis]]\nname = \"seat_scale\"\nlinspace = [0.5, 1.5, 100]\nscale = { k_s = 1 }\n";
    std::fs::write(&study, format!("{}{axes}", &day[..cut])).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", p(&study), "--out", p(&out), "--threads", "1", "--chunk-size", "100000"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // stderr line by line, as it comes.
    let stderr = child.stderr.take().unwrap();
    let (tx, lines) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in std::io::BufRead::lines(std::io::BufReader::new(stderr)) {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut text = String::new();
    let mut wait_for = |what: &str| {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !text.contains(what) {
            let left = deadline.saturating_duration_since(Instant::now());
            match lines.recv_timeout(left) {
                Ok(line) => text += &(line + "\n"),
                Err(_) => panic!("no {what:?} on stderr: {text}"),
            }
        }
    };
    // Evaluating once the first manifest is written.
    let deadline = Instant::now() + Duration::from_secs(60);
    while Manifest::read(&out).is_err() {
        assert!(Instant::now() < deadline, "no manifest");
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = child.id();
    let kill = |sig: &str| {
        let c = format!("kill -{sig} {pid}");
        assert!(Command::new("sh").args(["-c", &c]).status().unwrap().success());
    };
    kill("INT");
    wait_for("press Ctrl-C again to stop now");
    assert!(child.try_wait().unwrap().is_none(), "the first waits for the chunk");
    kill("TERM");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    wait_for("--resume");
    assert!(text.contains("chunk in flight is dropped"), "{text}");
    assert!(Manifest::read(&out).unwrap().configs.parts.is_empty(), "the chunk was not saved");
}

#[test]
fn a_study_at_the_edges_of_the_ranges_ends_evaluated_or_failed() {
    // Masses, stiffnesses and lengths at the ends of their admissible ranges, and the
    // fastest and slowest operation: every configuration ends, ok or failed with a
    // reason, and the run in well under a minute (a loop without a bound would not).
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("edges.toml");
    std::fs::write(
        &file,
        r#"
        name = "edges"
        [[drum]]
        frequency = 500.0
        amplitude = 0.1
        [[operation]]
        name = "fast"
        speed_kmh = 100.0
        road = "H"
        hours = 1.0
        [[operation]]
        name = "slow"
        speed_kmh = 0.1
        gd0 = 1e-9
        hours = 1.0
        [[axis]]
        name = "seat_mass"
        values = [1e-3, 1e6]
        set = "m_s"
        [[axis]]
        name = "drum_stiffness"
        values = [1.0, 1e10]
        set = "k_d"
        [[axis]]
        name = "seat_at"
        values = [-20.0, 20.0]
        set = "l1"
        "#,
    )
    .unwrap();
    let out = tmp.path().join("out");
    let start = Instant::now();
    let o = cabsweep(&["run", p(&file), "--out", p(&out), "-q"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", err(&o));
    assert!(start.elapsed() < Duration::from_secs(60), "{:?}", start.elapsed());
    let df = results::reader::configs(&out).unwrap();
    let status = df.column("status").unwrap().str().unwrap().clone();
    assert_eq!(df.height(), 8);
    for s in status.iter() {
        let s = s.unwrap();
        assert!(s == "ok" || s.len() > 10, "a failure says why: {s:?}");
    }
}

#[test]
fn a_merge_into_results_names_the_option_that_exists_and_stops_on_ctrl_c() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = study_path("design-grid");
    let shards: Vec<_> = (0..2).map(|i| tmp.path().join(format!("s{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        let shard = format!("{i}/2");
        ok(&cabsweep(&["run", p(&grid), "--out", p(s), "-q", "--shard", &shard]));
    }
    let merged = tmp.path().join("merged");
    let args = ["merge", p(&shards[0]), p(&shards[1]), "--out", p(&merged), "-q"];
    ok(&cabsweep(&args));
    let o = cabsweep(&args);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(err(&o).contains("--force") && !err(&o).contains("--resume"), "{}", err(&o));
    // SIGINT while merging: 130, the merged folder left incomplete. The signal is
    // sent once the merge has begun to replace the folder (its handler is installed
    // before that); the merge's ranking, verification and plots of 9261
    // configurations take far longer than the poll.
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["merge", p(&shards[0]), p(&shards[1]), "--out", p(&merged), "--force"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while Manifest::read(&merged).is_ok_and(|m| m.complete) {
        assert!(Instant::now() < deadline, "the merge never began");
        std::thread::sleep(Duration::from_millis(1));
    }
    let c = format!("kill -INT {}", child.id());
    assert!(Command::new("sh").args(["-c", &c]).status().unwrap().success());
    let status = child.wait().unwrap();
    let mut text = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut text).unwrap();
    assert_eq!(status.code(), Some(130), "{text}");
    assert!(text.contains("merge again with --force"), "{text}");
    assert!(!Manifest::read(&merged).is_ok_and(|m| m.complete), "not marked complete");
}

/// One digit of the number that follows `key` (e.g. `"a8": `) first in the JSON
/// file `path` changed (the first digit past its point, to another digit): the file
/// still parses, one value is another (what a hand edit does: an A(8) of 0.7658
/// made 0.2658).
fn one_digit(path: &Path, key: &str) {
    let mut text = std::fs::read_to_string(path).unwrap();
    let from = text.find(key).unwrap_or_else(|| panic!("no {key:?} in {}", path.display()));
    let value = from + key.len();
    assert!(text.as_bytes()[value].is_ascii_digit(), "a number after {key:?}");
    let at = value + text[value..].find('.').unwrap() + 1;
    let d = text.as_bytes()[at];
    assert!(d.is_ascii_digit(), "a digit past the point");
    let other = char::from(b'0' + (d - b'0' + 5) % 10);
    text.replace_range(at..=at, &other.to_string());
    std::fs::write(path, text).unwrap();
}

/// `o` exited with `code`, its stderr naming `file` and saying that it changed.
fn refused(o: &Output, code: i32, file: &str, what: &str) {
    assert_eq!(o.status.code(), Some(code), "{what}: {}", err(o));
    assert!(err(o).contains(file), "{what}: names {file}: {}", err(o));
}

#[test]
fn a_one_digit_edit_of_the_summary_is_refused_by_every_reader_and_written_again_by_resume() {
    // The summary is what the report, the plots and rank's answer are written from:
    // a number changed in it would be reported as found. Three configurations.
    let tmp = tempfile::tempdir().unwrap();
    let paper = study_path("paper-alpha");
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&cabsweep(&["run", p(&paper), "--out", p(&a), "-q"]));
    ok(&cabsweep(&["run", p(&paper), "--out", p(&b), "-q"]));
    one_digit(&b.join("summary.json"), "\"seat_combined_peak_28hz\": ");
    let d = p(&b);
    for (args, code) in [
        (vec!["report", d], 1),
        (vec!["rank", d], 1),
        (vec!["plot", d], 1),
        (vec!["compare", p(&a), d], 2),
    ] {
        let o = cabsweep(&args);
        refused(&o, code, "summary.json", &format!("{args:?}"));
        assert!(err(&o).contains("content changed"), "{args:?}: {}", err(&o));
    }
    // Resume: not "complete: nothing to compute", but finished again, saying so.
    let o = cabsweep(&["run", p(&paper), "--out", d, "-q", "--resume"]);
    ok(&o);
    assert!(err(&o).contains("summary.json") && err(&o).contains("finishing again"), "{}", err(&o));
    same(&a, &b);
    ok(&cabsweep(&["report", d]));
}

#[test]
fn a_bound_edited_in_the_manifests_study_is_refused_naming_the_manifest() {
    // The manifest keeps the study's text and its hash: a bound changed in the text
    // (0.11 to 0.19) would make `rank` say "under sag_s<=0.19" over the rows the run
    // found feasible under 0.11. Three configurations.
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("bounded.toml");
    let paper = std::fs::read_to_string(study_path("paper-alpha")).unwrap();
    std::fs::write(&study, format!("{paper}\n[constraints]\nsag_s = {{ max = 0.11 }}\n")).unwrap();
    let out = tmp.path().join("out");
    ok(&cabsweep(&["run", p(&study), "--out", p(&out), "-q"]));
    let path = out.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let text = m["study_toml"].as_str().unwrap().to_owned();
    assert!(text.contains("max = 0.11"));
    m["study_toml"] = text.replace("max = 0.11", "max = 0.19").into();
    std::fs::write(&path, m.to_string()).unwrap();
    let d = p(&out);
    for (args, code) in [
        (vec!["rank", d], 1),
        (vec!["report", d], 1),
        (vec!["plot", d], 1),
        (vec!["compare", d, d], 2),
        (vec!["run", p(&study), "--out", d, "-q", "--resume"], 1),
    ] {
        let o = cabsweep(&args);
        refused(&o, code, "manifest.json", &format!("{args:?}"));
        assert!(err(&o).contains("study_hash"), "{args:?}: {}", err(&o));
    }
}

#[test]
fn report_and_compare_refuse_a_damaged_curves_table_or_configs_part() {
    // The report is drawn from the tables and the summary, and stands for the parts:
    // it checks every file of the folder; compare compares curves.parquet too.
    let tmp = tempfile::tempdir().unwrap();
    let paper = study_path("paper-alpha");
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&cabsweep(&["run", p(&paper), "--out", p(&a), "-q", "--no-plots"]));
    ok(&cabsweep(&["run", p(&paper), "--out", p(&b), "-q", "--no-plots"]));
    for file in ["curves.parquet", "configs/part-000000000000.parquet"] {
        let path = b.join(file);
        let whole = std::fs::read(&path).unwrap();
        flip(&path);
        for (args, code) in [(vec!["report", p(&b)], 1), (vec!["compare", p(&a), p(&b)], 2)] {
            let o = cabsweep(&args);
            refused(&o, code, file, &format!("{args:?}"));
            assert!(err(&o).contains("content changed"), "{args:?}: {}", err(&o));
        }
        std::fs::write(&path, whole).unwrap();
    }
    same(&a, &b);
}

#[test]
fn compare_help_names_every_table_it_compares() {
    let o = cabsweep(&["compare", "--help"]);
    ok(&o);
    let help = String::from_utf8_lossy(&o.stdout);
    for name in results::reader::COMPARED.iter().chain(&["summary.json"]) {
        assert!(help.contains(name), "{name} in:\n{help}");
    }
}

#[test]
fn a_changed_figure_is_refused_by_report_and_drawn_again_by_resume() {
    // The report inlines the figures of plots/: a number changed in an SVG would be
    // shown as drawn from the results. Three configurations.
    let tmp = tempfile::tempdir().unwrap();
    let paper = study_path("paper-alpha");
    let out = tmp.path().join("out");
    ok(&cabsweep(&["run", p(&paper), "--out", p(&out), "-q"]));
    let m = Manifest::read(&out).unwrap();
    let name = m.plots.keys().find(|n| n.ends_with(".svg")).expect("a figure listed").clone();
    let path = out.join("plots").join(&name);
    let mut svg = std::fs::read_to_string(&path).unwrap();
    let at = svg.find(|c: char| c.is_ascii_digit()).unwrap();
    let other = if &svg[at..=at] == "7" { "3" } else { "7" };
    svg.replace_range(at..=at, other);
    std::fs::write(&path, svg).unwrap();
    let o = cabsweep(&["report", p(&out)]);
    refused(&o, 1, &name, "report");
    assert!(err(&o).contains("content changed"), "{}", err(&o));
    let o = cabsweep(&["run", p(&paper), "--out", p(&out), "-q", "--resume"]);
    ok(&o);
    assert!(err(&o).contains(&name) && err(&o).contains("finishing again"), "{}", err(&o));
    ok(&cabsweep(&["report", p(&out)]));
}

#[test]
fn a_seat_far_stiffer_than_the_band_is_a_warning_and_no_deviation() {
    // A 1 g seat on 1e10 N/m without a dashpot (each within its range): a mode at
    // 503 kHz, 6291 times the band's top. The study is valid with a warning; the two
    // routes' modes differ by up to 8e-5, within the 2.5e-4 that double precision
    // resolves on it (16 eps (f_max / f_min)^2), so the fast route's numbers stand
    // (exit 0, none replaced), and the reference route's day is bounded (its
    // quadrature capped at 20000 intervals in n log n: seconds, not a minute).
    let tmp = tempfile::tempdir().unwrap();
    let day = std::fs::read_to_string(study_path("daily-exposure")).unwrap();
    let (from, to) = (day.find("[model.params]").unwrap(), day.find("[[axis]]").unwrap());
    let text = format!(
        "name = \"stiff\"\n[model]\npreset = \"reference\"\n[model.params]\nm_s = 1e-3\nk_s = 1e10\nc_s = 0.0\n{}",
        &day[from + "[model.params]\n".len()..to]
    );
    let file = tmp.path().join("stiff.toml");
    std::fs::write(&file, text).unwrap();
    let out = tmp.path().join("out");
    let start = Instant::now();
    let o = cabsweep(&["run", p(&file), "--out", p(&out), "--no-plots"]);
    let elapsed = start.elapsed();
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(err(&o).contains("the seat on its suspension: its own frequency"), "{}", err(&o));
    let v = common::summary(&out).verification;
    let w = v.worst.unwrap();
    assert_eq!(v.replaced, 0);
    assert!(w.relative_deviation.0 > 1e-6 && !w.replaced, "{w:?}");
    let f_hi = (1e10f64 / 1e-3).sqrt() / std::f64::consts::TAU;
    assert!(w.resolution > 16.0 * f64::EPSILON * (f_hi / 10.0).powi(2), "{w:?}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("within what double precision resolves on config 0"), "{stdout}");
    // About 4 s in a release build, twice that here; 15.6 s (release) before.
    assert!(elapsed < Duration::from_secs(30), "{elapsed:?}");
}
