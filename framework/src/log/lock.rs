//! [`DirLock`]: one writer per log directory.

use super::LogError;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of the lock file inside a log directory.
pub const LOCK_FILE: &str = ".lock";

/// An exclusive lock on a log directory, held for as long as the value lives.
///
/// The lock is an advisory `flock` on `DIR/.lock` (which holds the owner's process id, for
/// the message a second writer gets); the system releases it when the owner exits, even
/// on SIGKILL, so a crashed run never leaves a stale lock. The file itself stays.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Creates `dir` if needed and locks it; fails at once with [`LogError::Locked`] when
    /// another writer (in this process or another) holds the lock.
    pub fn acquire(dir: impl AsRef<Path>) -> Result<DirLock, LogError> {
        let dir = dir.as_ref();
        fs::create_dir_all(dir).map_err(|e| LogError::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| LogError::io(&path, e))?;
        match try_lock(&file) {
            Ok(true) => {}
            Ok(false) => {
                let owner = fs::read_to_string(&path)
                    .ok()
                    .and_then(|s| s.trim().parse::<u32>().ok());
                return Err(LogError::Locked {
                    dir: dir.to_path_buf(),
                    owner,
                });
            }
            Err(e) => return Err(LogError::io(&path, e)),
        }
        // Only the holder writes the file, so the id read by a refused writer is the
        // holder's (or nothing, if read between these two calls).
        file.set_len(0)
            .and_then(|()| writeln!(file, "{}", std::process::id()))
            .map_err(|e| LogError::io(&path, e))?;
        Ok(DirLock { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Takes an exclusive `flock` on `file` without waiting: false when another holds it.
/// (`File::try_lock` does the same but needs Rust 1.89, above the workspace's 1.85.)
#[cfg(unix)]
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: `flock` only reads the descriptor, which `file` keeps open for the call.
    let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

/// No lock where `flock` does not exist: a second writer is not detected.
#[cfg(not(unix))]
fn try_lock(_file: &File) -> std::io::Result<bool> {
    Ok(true)
}
