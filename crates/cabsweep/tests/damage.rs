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
    // One chunk of 3000 configurations of a day on one thread takes seconds: the
    // first SIGINT waits for it, the second exits 130 within a second, the chunk not
    // saved.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let study = tmp.path().join("day.toml");
    let day = std::fs::read_to_string(study_path("daily-exposure")).unwrap();
    let cut = day.find("[[axis]]").unwrap();
    let axes = "[[axis]]\nname = \"mount_scale\"\nlinspace = [0.5, 1.5, 60]\nscale = { k_c1 = 1, k_c2 = 1 }\n[[axis]]\nname = \"seat_scale\"\nlinspace = [0.5, 1.5, 50]\nscale = { k_s = 1 }\n";
    std::fs::write(&study, format!("{}{axes}", &day[..cut])).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", p(&study), "--out", p(&out), "--threads", "1", "--chunk-size", "100000"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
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
    std::thread::sleep(Duration::from_millis(200));
    assert!(child.try_wait().unwrap().is_none(), "the first waits for the chunk");
    let second = Instant::now();
    kill("TERM");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            second.elapsed() < Duration::from_secs(1),
            "still running 1 s after the second signal"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    assert_eq!(status.code(), Some(130));
    let mut text = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut text).unwrap();
    assert!(text.contains("press Ctrl-C again to stop now"), "{text}");
    assert!(text.contains("chunk in flight is dropped") && text.contains("--resume"), "{text}");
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
    // SIGINT while merging: 130.
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["merge", p(&shards[0]), p(&shards[1]), "--out", p(&merged), "--force"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Its handler is installed first thing; the merge of 9261 configurations (the
    // verification, the ranking, the plots) takes longer than this.
    std::thread::sleep(Duration::from_millis(300));
    let c = format!("kill -INT {}", child.id());
    assert!(Command::new("sh").args(["-c", &c]).status().unwrap().success());
    let status = child.wait().unwrap();
    // A merge faster than the signal ends 0; one it reaches ends 130, never by the
    // signal itself.
    assert!(matches!(status.code(), Some(0 | 130)), "{status:?}");
}
