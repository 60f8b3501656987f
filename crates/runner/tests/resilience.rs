//! Overnight sweeps that survive: kill -9 then resume, damaged parts, edited
//! studies, shards and merge, failed configurations, Ctrl-C.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use common::{cabsweep, repo, study_path};
use std::time::{Duration, Instant};

use runner::manifest::Manifest;
use runner::reader::configs;

fn study(name: &str) -> String {
    study_path(name).display().to_string()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "failed: {}", String::from_utf8_lossy(&o.stderr));
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The finished dataset of `dir` equals that of `reference`: every column, bit for bit.
fn assert_same_dataset(dir: &Path, reference: &Path) {
    let (a, b) = (configs(dir).unwrap(), configs(reference).unwrap());
    assert_eq!(a.height(), b.height());
    assert!(a.equals_missing(&b), "{} differs from {}", dir.display(), reference.display());
}

/// Starts a run and SIGKILLs it once its manifest lists `parts` finished parts.
fn kill_after_parts(study: &str, out: &Path, chunk: &str, parts: usize) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", study, "--out", p(out), "-q", "--chunk-size", chunk])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let done = Manifest::read(out).map(|m| m.parts.len()).unwrap_or(0);
        if done >= parts {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        assert!(Instant::now() < deadline, "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
}

#[test]
fn kill_9_then_resume_equals_an_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, killed) = (tmp.path().join("full"), tmp.path().join("killed"));
    let grid = study("design-grid");
    ok(&cabsweep(&["run", &grid, "--out", p(&full), "-q", "--chunk-size", "300"]));
    kill_after_parts(&grid, &killed, "300", 3);
    let m = Manifest::read(&killed).unwrap();
    assert!(!m.complete && m.rows() < 9261, "killed mid-run: {} rows", m.rows());
    // An unfinished folder is not read as results.
    assert!(configs(&killed).is_err());
    // Without --resume the folder is not touched.
    assert_eq!(cabsweep(&["run", &grid, "--out", p(&killed), "-q"]).status.code(), Some(1));
    ok(&cabsweep(&["run", &grid, "--out", p(&killed), "-q", "--resume"]));
    assert_same_dataset(&killed, &full);
    let s = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    assert_eq!(s(&killed)["drums"], s(&full)["drums"]);
}

#[test]
fn a_truncated_part_is_detected_and_recomputed() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, damaged) = (tmp.path().join("full"), tmp.path().join("damaged"));
    let seat = study("seat-tuning");
    ok(&cabsweep(&["run", &seat, "--out", p(&full), "-q", "--chunk-size", "50"]));
    ok(&cabsweep(&["run", &seat, "--out", p(&damaged), "-q", "--chunk-size", "50"]));
    let part = damaged.join("configs/part-000000000100.parquet");
    let bytes = std::fs::read(&part).unwrap();
    std::fs::write(&part, &bytes[..bytes.len() / 2]).unwrap();
    let o = cabsweep(&["run", &seat, "--out", p(&damaged), "-q", "--resume"]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("recomputing damaged part part-000000000100")
    );
    assert_same_dataset(&damaged, &full);
}

#[test]
fn resume_with_an_edited_study_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    let text = std::fs::read_to_string(study("paper-alpha")).unwrap();
    std::fs::write(&file, &text).unwrap();
    let out = tmp.path().join("out");
    ok(&cabsweep(&["run", p(&file), "--out", p(&out), "-q"]));
    std::fs::write(&file, text.replace("values = [0.5, 1.0, 1.5]", "values = [0.5, 1.0, 2.0]"))
        .unwrap();
    let o = cabsweep(&["run", p(&file), "--out", p(&out), "-q", "--resume"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("different study") && err.contains("study hash"), "{err}");
    assert!(configs(&out).is_ok(), "the earlier results are untouched");
}

#[test]
fn three_shards_merged_equal_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let seat = study("seat-tuning");
    let full = tmp.path().join("full");
    ok(&cabsweep(&["run", &seat, "--out", p(&full), "-q", "--chunk-size", "40"]));
    let shards: Vec<PathBuf> = (0..3).map(|i| tmp.path().join(format!("s{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let shard = format!("{i}/3");
        ok(&cabsweep(&[
            "run",
            &seat,
            "--out",
            p(dir),
            "-q",
            "--chunk-size",
            "40",
            "--shard",
            &shard,
        ]));
        let m = Manifest::read(dir).unwrap();
        assert_eq!((m.shard.len(), m.shard.start), (99, 99 * i as u64));
    }
    // Missing a shard: refused, naming the gap.
    let merged = tmp.path().join("merged");
    let o = cabsweep(&["merge", p(&shards[0]), p(&shards[2]), "--out", p(&merged)]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("99..198 are missing"));
    // Twice the same shard: refused.
    let o = cabsweep(&[
        "merge",
        p(&shards[0]),
        p(&shards[0]),
        p(&shards[1]),
        p(&shards[2]),
        "--out",
        p(&merged),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("covered twice"));
    ok(&cabsweep(&["merge", p(&shards[2]), p(&shards[0]), p(&shards[1]), "--out", p(&merged)]));
    // Chunks are aligned to each shard, so the parts differ, but the dataset is the same.
    assert_same_dataset(&merged, &full);
}

#[test]
fn failed_configurations_are_recorded_and_the_exit_code_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("f");
    let file = repo().join("crates/runner/tests/data/failing.toml");
    let o = cabsweep(&["run", p(&file), "--out", p(&out), "-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    let df = configs(&out).unwrap();
    let status = df.column("status").unwrap().str().unwrap().clone();
    let statuses: Vec<&str> = (0..4).map(|i| status.get(i).unwrap()).collect();
    assert_eq!(&statuses[..3], ["ok", "ok", "ok"]);
    assert!(statuses[3].contains("m_b") && statuses[3].contains("inf"), "{}", statuses[3]);
    let acc = df.column("seat_peak_acc").unwrap().f64().unwrap().clone();
    assert!(acc.get(3).is_none() && acc.get(0).is_some());
    let rank = df.column("rank_28hz").unwrap().u64().unwrap().clone();
    assert_eq!(rank.get(3), Some(4), "a failed configuration ranks last");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["counts"]["failed"], 1);
    assert_eq!(summary["failures"][0]["config_id"], 3);
}

#[test]
fn sigint_saves_what_is_done_and_says_how_to_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("int");
    let grid = study("design-grid");
    let child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", &grid, "--out", p(&out), "-q", "--chunk-size", "300"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while Manifest::read(&out).map(|m| m.parts.len()).unwrap_or(0) < 1 {
        assert!(Instant::now() < deadline, "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    // The shell's builtin kill: present wherever sh is.
    let kill = format!("kill -INT {}", child.id());
    assert!(Command::new("sh").args(["-c", &kill]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--resume"), "{err}");
    let m = Manifest::read(&out).unwrap();
    assert!(!m.complete && !m.parts.is_empty());
    for part in &m.parts {
        runner::dataset::verify_part(&out, part).unwrap();
    }
}

#[test]
fn an_io_error_names_the_path_and_leaves_no_part() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("io");
    std::fs::create_dir_all(&out).unwrap();
    // The parts folder cannot be created: a file stands in its way.
    std::fs::write(out.join("configs"), b"not a folder").unwrap();
    let o = cabsweep(&["run", &study("paper-alpha"), "--out", p(&out), "-q", "--resume"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&out.join("configs").display().to_string()), "{err}");
}
