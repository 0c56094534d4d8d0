//! [`DirLock`]: one writer per log directory.

use super::LogError;
use std::fs::{self, File, OpenOptions, TryLockError};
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
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let owner = fs::read_to_string(&path)
                    .ok()
                    .and_then(|s| s.trim().parse::<u32>().ok());
                return Err(LogError::Locked {
                    dir: dir.to_path_buf(),
                    owner,
                });
            }
            Err(TryLockError::Error(e)) => return Err(LogError::io(&path, e)),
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
