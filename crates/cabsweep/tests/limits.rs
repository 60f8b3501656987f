//! Input read with limits, through the binary: `validate` refuses an endless
//! device, a FIFO, an oversized file and a grid too large to build quickly and
//! under a memory limit (`prlimit --as`, where the system has it), with the
//! message that says why; `run` refuses an `--out` that is no folder, saying so
//! once.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The address space `validate` gets in these tests: far below what reading
/// `/dev/zero` or building the refused grids took (10 GB, 2 GB), and above what the
/// binary maps to start.
const ADDRESS_SPACE: &str = "1000000000";

/// A deadline against hangs only (refusals take milliseconds).
const DEADLINE: Duration = Duration::from_secs(60);

/// Runs `cabsweep args` under the address-space limit (with `prlimit` where it
/// exists), killed and failed if it has not ended by [`DEADLINE`]: its exit code and
/// stderr.
fn limited(args: &[&str]) -> (Option<i32>, String) {
    let bin = env!("CARGO_BIN_EXE_cabsweep");
    let prlimit = Path::new("/usr/bin/prlimit").exists();
    let mut cmd = if prlimit {
        let mut c = Command::new("/usr/bin/prlimit");
        c.arg(format!("--as={ADDRESS_SPACE}")).arg(bin);
        c
    } else {
        Command::new(bin)
    };
    let mut child = cmd
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cabsweep runs");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > DEADLINE {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("cabsweep {args:?} had not ended after {DEADLINE:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    (status.code(), err)
}

#[test]
fn validate_refuses_an_endless_device_at_once() {
    let (code, err) = limited(&["validate", "/dev/zero"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/dev/zero: is a character device, not a study file"), "{err}");
}

#[test]
fn validate_refuses_a_fifo_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("study.toml");
    assert!(Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs").success());
    let (code, err) = limited(&["validate", fifo.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("is a FIFO (named pipe), not a study file"), "{err}");
}

#[test]
fn validate_refuses_an_oversized_file_before_parsing() {
    // 40 MB of values: a 10^7-value axis.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("big.toml");
    let values = vec!["1.0"; 10_000_000].join(",");
    let text = format!(
        "name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[[axis]]\nname = \"a\"\nset = \"k_s\"\nvalues = [{values}]\n"
    );
    std::fs::write(&f, text).unwrap();
    let size = std::fs::metadata(&f).unwrap().len();
    let (code, err) = limited(&["validate", f.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains(&f.display().to_string()), "{err}");
    assert!(err.contains(&format!("is {size} bytes, above the limit of 1048576 bytes")), "{err}");
}

#[test]
fn validate_refuses_a_grid_too_large_before_building_its_axes() {
    // 300 axes of a million values each in 30 kB: 2.4 GB of values, a grid of
    // 10^1800 configurations; refused from the counts as written.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("many-axes.toml");
    let mut text = String::from("name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n");
    for i in 0..300 {
        text.push_str(&format!(
            "[[axis]]\nname = \"a{i}\"\nlinspace = [0.5, 1.5, 1000000]\nscale = {{ k_s = 1 }}\n"
        ));
    }
    std::fs::write(&f, text).unwrap();
    let (code, err) = limited(&["validate", f.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("the grid has more than 1099511627776 configurations"), "{err}");
    // A count beyond an axis's own limit, or not an integer, is refused as written.
    for (n, why) in [("1000000000", "n must be <= 1000000"), ("1e9", "invalid type")] {
        let text = format!(
            "name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[[axis]]\nname = \"a\"\nlinspace = [0.5, 1.5, {n}]\nscale = {{ k_s = 1 }}\n"
        );
        std::fs::write(&f, text).unwrap();
        let (code, err) = limited(&["validate", f.to_str().unwrap()]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains(why), "{n}: {err}");
    }
}

#[test]
fn run_refuses_an_out_that_is_no_folder_saying_so_once() {
    let dir = tempfile::tempdir().unwrap();
    let study = common::study_path("paper-alpha");
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let dangling = dir.path().join("dangling");
    #[cfg(unix)]
    std::os::unix::fs::symlink(dir.path().join("nowhere"), &dangling).unwrap();
    let mut cases = vec![(file.clone(), "is a file, not a folder")];
    if cfg!(unix) {
        cases.push((dangling.clone(), "is a link to nothing"));
    }
    for (out, why) in cases {
        let o = common::cabsweep(&[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(&format!("--out {} {why}", out.display())), "{err}");
        assert!(!err.contains("os error"), "{err}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder", "left as it was");
}
