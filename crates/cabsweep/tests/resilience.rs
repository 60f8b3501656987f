//! Overnight runs that survive, in every phase: kill -9 then resume, damaged
//! parts, edited studies, other numbers, shards and merge, a second writer,
//! failed configurations, Ctrl-C; and the exit codes of bad arguments.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use common::{cabsweep, repo, study_path};
use std::time::{Duration, Instant};

use results::manifest::Manifest;
use results::reader::configs;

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

/// Parts listed by the manifest of `dir`, over every phase (0 before it exists).
fn parts_done(dir: &Path) -> usize {
    Manifest::read(dir)
        .map(|m| m.configs.parts.len() + m.sensitivity.map_or(0, |s| s.parts.len()))
        .unwrap_or(0)
}

/// The shipped-with-the-tests study `crates/cabsweep/tests/data/<name>.toml`.
fn test_study(name: &str) -> String {
    repo().join(format!("crates/cabsweep/tests/data/{name}.toml")).display().to_string()
}

/// `cabsweep compare` says `a` and `b` hold the same results.
fn assert_same_results(a: &Path, b: &Path) {
    let o = cabsweep(&["compare", p(a), p(b)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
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
        let done = parts_done(out);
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
    let rows = m.configs.rows();
    assert!(!m.complete && rows < 9261, "killed mid-run: {rows} rows");
    // An unfinished folder is not read as results.
    assert!(configs(&killed).is_err());
    // Without --resume the folder is not touched.
    assert_eq!(cabsweep(&["run", &grid, "--out", p(&killed), "-q"]).status.code(), Some(1));
    let o = cabsweep(&["run", &grid, "--out", p(&killed), "-q", "--resume"]);
    ok(&o);
    // 9261 configurations in chunks of 300: 31 parts, those listed kept.
    let (kept, all) = (m.configs.parts.len(), 9261_usize.div_ceil(300));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("kept {kept} of {all} parts, computed {}", all - kept)), "{err}");
    assert_same_dataset(&killed, &full);
    assert_eq!(common::summary(&killed).rankings, common::summary(&full).rankings);
}

/// Every file under `dir` with its inode and modification time: a file written
/// again (under a temporary name, then renamed) has another inode.
fn files_as_they_are(dir: &Path) -> Vec<(PathBuf, u64, std::time::SystemTime)> {
    use std::os::unix::fs::MetadataExt as _;
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            let meta = std::fs::metadata(&path).unwrap();
            if meta.is_dir() {
                todo.push(path);
            } else {
                out.push((path, meta.ino(), meta.modified().unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn resume_of_a_complete_folder_computes_and_draws_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("done");
    let paper = study("paper-alpha");
    ok(&cabsweep(&["run", &paper, "--out", p(&out), "-q"]));
    let before = files_as_they_are(&out);
    assert!(before.iter().any(|f| f.0.ends_with("report.html")), "a complete folder");
    let o = cabsweep(&["run", &paper, "--out", p(&out), "-q", "--resume"]);
    assert_eq!(o.status.code(), Some(0));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("complete: nothing to compute"), "{err}");
    assert!(o.stdout.is_empty(), "printed: {}", String::from_utf8_lossy(&o.stdout));
    // Not a file written, the manifest, summary, ranks, plots and report included.
    assert_eq!(files_as_they_are(&out), before);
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
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("damaged part") && err.contains("part-000000000100"), "{err}");
    assert!(err.contains("computing it again"), "{err}");
    // A complete folder with a damaged part is not complete: every part but that
    // one kept.
    let all = Manifest::read(&damaged).unwrap().configs.len().div_ceil(50) as usize;
    assert!(err.contains(&format!("kept {} of {all} parts, computed 1", all - 1)), "{err}");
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
        assert_eq!((m.configs.len(), m.configs.start), (99, 99 * i as u64));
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
    // The ranks are a table of their own: the merge copies the shards' parts byte for
    // byte (the verification replaced no row here) and writes no rank into them.
    let summary = common::summary(&merged);
    assert_eq!(summary.verification.replaced, 0, "{:?}", summary.verification);
    let mut copied = 0;
    for dir in &shards {
        for part in Manifest::read(dir).unwrap().configs.parts {
            let read = |d: &PathBuf| std::fs::read(d.join("configs").join(&part.file)).unwrap();
            assert!(read(dir) == read(&merged), "{} differs from its shard's", part.file);
            let df = results::store::read_part(&dir.join("configs").join(&part.file), None);
            let df = df.unwrap();
            assert!(df.get_column_names().iter().all(|c| !c.starts_with("rank_")), "{df:?}");
            copied += 1;
        }
    }
    assert_eq!(copied, 9, "3 shards of 99 in chunks of 40");
    let ranks = results::reader::ranks(&merged).unwrap();
    assert_eq!(ranks.height(), 297);
}

#[test]
fn failed_configurations_are_recorded_and_the_exit_code_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("f");
    let file = test_study("failing");
    let o = cabsweep(&["run", &file, "--out", p(&out), "-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    let df = configs(&out).unwrap();
    let status = df.column("status").unwrap().str().unwrap().clone();
    let statuses: Vec<&str> = (0..4).map(|i| status.get(i).unwrap()).collect();
    assert_eq!(&statuses[..3], ["ok", "ok", "ok"]);
    assert!(statuses[3].contains("l2") && statuses[3].contains("singular"), "{}", statuses[3]);
    let acc = df.column("seat_peak_acc").unwrap().f64().unwrap().clone();
    assert!(acc.get(3).is_none() && acc.get(0).is_some());
    let rank = df.column("rank_28hz").unwrap().u64().unwrap().clone();
    assert_eq!(rank.get(3), Some(4), "a failed configuration ranks last");
    let summary = common::summary(&out);
    assert_eq!(summary.counts.failed, 1);
    assert_eq!(summary.failures[0].config_id, 3);
}

#[test]
fn sigint_during_a_sobol_analysis_stops_within_a_chunk_and_resume_finishes_it() {
    // The grid phase (one baseline) is done at once; SIGINT arrives while the
    // Saltelli design is being evaluated, in 12 chunks of 512. The run must stop after
    // the chunks in flight: at most three more parts than the manifest listed once the
    // signal was sent (the chunk being evaluated, the finished one waiting for the
    // writer, the one being written), exit 130, say how to resume, and leave every
    // listed part whole. Resuming then gives the same results as an uninterrupted run,
    // bit for bit.
    let tmp = tempfile::tempdir().unwrap();
    let (out, full) = (tmp.path().join("int"), tmp.path().join("full"));
    let sobol = test_study("sobol-small");
    ok(&cabsweep(&["run", &sobol, "--out", p(&full), "-q", "--chunk-size", "512"]));
    let child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", &sobol, "--out", p(&out), "-q", "--chunk-size", "512"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let sensitivity_parts =
        |d: &Path| Manifest::read(d).ok().and_then(|m| m.sensitivity).map_or(0, |s| s.parts.len());
    while sensitivity_parts(&out) < 1 {
        assert!(Instant::now() < deadline, "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    // The shell's builtin kill: present wherever sh is.
    let kill = format!("kill -INT {}", child.id());
    assert!(Command::new("sh").args(["-c", &kill]).status().unwrap().success());
    let at_signal = sensitivity_parts(&out);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--resume"), "{err}");
    let m = Manifest::read(&out).unwrap();
    let done = m.sensitivity.as_ref().unwrap().parts.len();
    assert!(!m.complete && done <= at_signal + 3 && done < 12, "{at_signal} then {done} parts");
    ok(&cabsweep(&["run", &sobol, "--out", p(&out), "-q", "--resume"]));
    assert_same_results(&out, &full);
}

#[test]
fn kill_9_in_a_sobol_analysis_then_resume_gives_the_same_indices_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, killed) = (tmp.path().join("full"), tmp.path().join("killed"));
    let sobol = test_study("sobol-small");
    ok(&cabsweep(&["run", &sobol, "--out", p(&full), "-q", "--chunk-size", "256"]));
    // 1 grid part, then 24 parts of the design: killed after the grid and 4 of them.
    kill_after_parts(&sobol, &killed, "256", 5);
    let m = Manifest::read(&killed).unwrap();
    let sensitivity = m.sensitivity.as_ref().unwrap();
    assert!(!m.complete && sensitivity.parts.len() < 24);
    let o = cabsweep(&["run", &sobol, "--out", p(&killed), "-q", "--resume"]);
    ok(&o);
    // Per phase: the grid's one part, the design's in chunks of 256.
    let (kept, all) = (sensitivity.parts.len(), sensitivity.len().div_ceil(256) as usize);
    let said = format!(
        "configurations: kept 1 of 1 part, computed 0; sensitivity evaluations: kept {kept} of {all} parts, computed {}",
        all - kept
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&said), "{said:?} in {err}");
    let table = |d: &Path| std::fs::read(d.join("sensitivity.parquet")).unwrap();
    assert_eq!(table(&killed), table(&full), "sensitivity.parquet differs");
    assert_same_results(&killed, &full);
}

#[test]
fn a_sobol_analysis_does_not_depend_on_threads_chunks_or_shards() {
    // The same study on 2 threads in chunks of 1000, on 1 thread in chunks of 333, and
    // as 3 shards in chunks of 500 merged: the same evaluations and the same
    // sensitivity.parquet, bit for bit (the Poisson bootstrap's weights depend only on
    // the seed, the design row and the resample).
    let tmp = tempfile::tempdir().unwrap();
    let sobol = test_study("sobol-small");
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&cabsweep(&["run", &sobol, "--out", p(&a), "-q", "--chunk-size", "1000", "--threads", "2"]));
    ok(&cabsweep(&["run", &sobol, "--out", p(&b), "-q", "--chunk-size", "333", "--threads", "1"]));
    assert_same_results(&a, &b);
    let shards: Vec<PathBuf> = (0..3).map(|i| tmp.path().join(format!("s{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let shard = format!("{i}/3");
        let args = ["run", &sobol, "--out", p(dir), "-q", "--chunk-size", "500", "--shard", &shard];
        let o = cabsweep(&args);
        ok(&o);
        assert!(!dir.join("sensitivity.parquet").exists(), "a shard computes no indices");
        assert!(!dir.join("plots").exists(), "a shard draws no plots");
    }
    // Given out of order: two of the three grid slices (one configuration) are
    // empty and start where the third does.
    let merged = tmp.path().join("merged");
    let o = cabsweep(&[
        "merge",
        "--out",
        p(&merged),
        "--quiet",
        p(&shards[2]),
        p(&shards[0]),
        p(&shards[1]),
    ]);
    ok(&o);
    assert!(o.stdout.is_empty(), "--quiet: {}", String::from_utf8_lossy(&o.stdout));
    assert_same_results(&merged, &a);
    let summary = common::summary(&merged);
    assert_eq!(summary.compute.shards.len(), 3);
    assert!(summary.compute.threads >= 3);
    assert!(matches!(summary.sensitivity, Some(results::summary::SensitivitySummary::Sobol(_))));
    assert!(merged.join("plots").exists(), "the merge draws the plots");
    // A merged folder resumed: every evaluation is there (in the shards' chunks),
    // nothing is computed again and the results stay the same.
    ok(&cabsweep(&["run", &sobol, "--out", p(&merged), "-q", "--resume", "--no-plots"]));
    assert_same_results(&merged, &a);
}

#[test]
fn a_second_writer_is_refused_while_the_first_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("busy");
    let grid = study("design-grid");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["run", &grid, "--out", p(&out), "-q", "--chunk-size", "100", "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while parts_done(&out) < 1 {
        assert!(Instant::now() < deadline, "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = cabsweep(&["run", &grid, "--out", p(&out), "-q", "--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("pid {}", child.id())), "{err}");
    // --force is refused too: it would delete what the first is writing.
    let o = cabsweep(&["run", &grid, "--out", p(&out), "-q", "--force"]);
    assert_eq!(o.status.code(), Some(1));
    child.kill().unwrap();
    child.wait().unwrap();
    // The lock died with its holder.
    ok(&cabsweep(&["run", &study("paper-alpha"), "--out", p(&out), "-q", "--force", "--no-plots"]));
}

#[test]
fn resume_with_other_numerics_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let paper = study("paper-alpha");
    ok(&cabsweep(&["run", &paper, "--out", p(&out), "-q", "--no-plots"]));
    let path = out.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    m["numerics"] = serde_json::json!("Scalar/0000000000000000");
    std::fs::write(&path, m.to_string()).unwrap();
    let o = cabsweep(&["run", &paper, "--out", p(&out), "-q", "--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("Scalar/0000000000000000") && err.contains("--force"), "{err}");
}

#[test]
fn force_does_not_wipe_another_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("shared");
    let seat = study("seat-tuning");
    ok(&cabsweep(&["run", &seat, "--out", p(&out), "-q", "--shard", "0/2"]));
    let o = cabsweep(&["run", &seat, "--out", p(&out), "-q", "--shard", "1/2", "--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("holds shard 0/2"), "{err}");
    assert_eq!(Manifest::read(&out).unwrap().shard.index, 0, "shard 0 is untouched");
}

#[test]
fn bad_arguments_exit_with_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let paper = study("paper-alpha");
    for shard in ["3/2", "x", "1/0"] {
        let o = cabsweep(&["run", &paper, "--out", p(&out), "-q", "--shard", shard]);
        assert_eq!(o.status.code(), Some(2), "--shard {shard}");
    }
    let grid = tmp.path().join("grid");
    ok(&cabsweep(&["run", &test_study("one-value-axis"), "--out", p(&grid), "-q", "--no-plots"]));
    let o = cabsweep(&["rank", p(&grid), "--drum", "99hz"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("28hz"));
    for axes in ["alpha,cab_mass_scale", "alpha,nope", "alpha,alpha", "alpha"] {
        let o = cabsweep(&["plot", p(&grid), "--axes", axes]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--axes {axes}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    ok(&cabsweep(&["plot", p(&grid), "--axes", "alpha,seat"]));
}

#[test]
fn studies_too_large_to_hold_are_refused_before_anything_is_allocated() {
    // An axis of 4e9 values and a Sobol design whose size overflows: `validate` and
    // `run` name the key and the value and exit with 2, without allocating them.
    let bad = repo().join("crates/study-spec/tests/data/bad");
    for (file, key) in [
        ("axis-too-many-values.toml", "axis[0].linspace"),
        ("sensitivity-samples-overflow.toml", "sensitivity.samples"),
    ] {
        let path = bad.join(file);
        for cmd in ["validate", "run"] {
            let o = cabsweep(&[cmd, p(&path)]);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd} {file}: {err}");
            assert!(err.contains(key), "{cmd} {file}: {err}");
        }
    }
}

#[test]
fn bench_runs_outside_the_repository() {
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_cabsweep"))
        .args(["bench", "--limit", "16", "--rounds", "1"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("design-grid"));
}

#[test]
fn an_io_error_names_the_path_and_leaves_no_part() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("io");
    ok(&cabsweep(&["run", &study("paper-alpha"), "--out", p(&out), "-q", "--no-plots"]));
    // The parts folder cannot be created again: a file stands in its way.
    std::fs::remove_dir_all(out.join("configs")).unwrap();
    std::fs::write(out.join("configs"), b"not a folder").unwrap();
    let o = cabsweep(&["run", &study("paper-alpha"), "--out", p(&out), "-q", "--resume"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&out.join("configs").display().to_string()), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}
