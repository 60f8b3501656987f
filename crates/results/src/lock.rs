//! The exclusive lock of a results folder: one writer at a time.
//!
//! `run` and `merge` hold it for as long as they write. It is an advisory lock
//! (`flock`) on the file `.lock`, so the operating system releases it when the
//! holder exits, however it exits (`kill -9` included): a lock is never left
//! stale. The file names the holder (pid, host, start time) for the message a
//! second writer gets.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read as _, Seek as _, Write as _};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

use crate::layout::LOCK;

/// The lock on a results folder, held until dropped.
#[derive(Debug)]
pub struct FolderLock {
    _file: File,
    path: PathBuf,
}

/// This machine's host name, as far as it can be told without C calls.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|h| h.trim().to_owned())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown-host".to_owned())
}

impl FolderLock {
    /// Takes the lock of folder `dir` (which must exist), or fails naming its holder.
    ///
    /// The lock file is removed when the lock is let go ([`Drop`]), so a folder keeps
    /// no `.lock` between runs. A process that opened the file just before it was
    /// removed may then lock a file no longer in the folder: after locking, the file
    /// locked must still be the one at the path, else the lock is taken again.
    pub fn acquire(dir: &Path) -> Result<Self> {
        let path = dir.join(LOCK);
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| Error::io("opening the lock file", &path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    // The holder's note is informative only: an unreadable one is not
                    // an error.
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    return Err(Error::Locked {
                        dir: dir.to_owned(),
                        holder: if holder.is_empty() { "holder unknown" } else { holder }
                            .to_owned(),
                    });
                }
                Err(TryLockError::Error(e)) => return Err(Error::io("locking", &path, e)),
            }
            if !same_file(&file, &path) {
                continue;
            }
            let since = utc_time(std::time::SystemTime::now());
            let note =
                format!("pid {} on host {}, since {since}\n", std::process::id(), host_name());
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| file.write_all(note.as_bytes()))
                .map_err(|e| Error::io("writing", &path, e))?;
            return Ok(Self { _file: file, path });
        }
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for FolderLock {
    /// Removes the lock file, still holding the lock (the file is closed after).
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether the open `file` is the file at `path` now (same device and inode).
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// `t` as a UTC date and time, `2026-12-19 21:04:05 UTC`.
pub fn utc_time(t: std::time::SystemTime) -> String {
    let secs = t.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rest) = (secs / 86_400, secs % 86_400);
    // Days since 1970-01-01 to a civil date (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_with_the_holder_named_until_the_first_lets_go() {
        let tmp = tempfile::tempdir().unwrap();
        let first = FolderLock::acquire(tmp.path()).unwrap();
        let err = FolderLock::acquire(tmp.path()).unwrap_err().to_string();
        assert!(err.contains(&format!("pid {}", std::process::id())), "{err}");
        assert!(err.contains(&host_name()), "{err}");
        drop(first);
        assert!(FolderLock::acquire(tmp.path()).is_ok());
    }

    #[test]
    fn the_lock_file_is_removed_with_the_lock_and_taken_again_after() {
        let tmp = tempfile::tempdir().unwrap();
        let first = FolderLock::acquire(tmp.path()).unwrap();
        assert!(tmp.path().join(LOCK).exists());
        drop(first);
        assert!(!tmp.path().join(LOCK).exists(), "no .lock is left behind");
        let again = FolderLock::acquire(tmp.path()).unwrap();
        assert!(FolderLock::acquire(tmp.path()).is_err());
        drop(again);
    }

    #[test]
    fn dates_are_civil_utc() {
        // Against dates worked out by hand: the epoch, a leap day, the end of a year.
        let at = |s: u64| utc_time(std::time::UNIX_EPOCH + std::time::Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(at(951_782_400 + 3661), "2000-02-29 01:01:01 UTC");
        assert_eq!(at(1_798_761_599), "2026-12-31 23:59:59 UTC");
    }
}
