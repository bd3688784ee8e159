//! Writing a file so that it either appears whole or not at all.

use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::Error;

/// Distinguishes the temporary files of one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// How many names to try before giving up on creating a temporary file.
const ATTEMPTS: u32 = 100;

/// Removes the temporary file unless it has been renamed into place.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

fn file_error(path: &Path, e: &io::Error) -> Error {
    Error::WriteFile {
        path: path.to_path_buf(),
        kind: e.kind(),
        message: e.to_string(),
    }
}

/// Creates a new temporary file in `path`'s directory, lets `fill` write it, syncs it and
/// renames it to `path`. On any error the temporary file is removed and `path` is untouched.
/// [`Error::Write`] from `fill` becomes [`Error::WriteFile`] naming `path`.
pub(super) fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut File) -> Result<(), Error>,
) -> Result<(), Error> {
    if path.file_name().is_none() {
        return Err(file_error(
            path,
            &io::Error::new(io::ErrorKind::InvalidInput, "the path names no file"),
        ));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let (mut file, guard) = create_temp(dir).map_err(|e| file_error(path, &e))?;
    let result = fill(&mut file).map_err(|e| match e {
        Error::Write { kind, message } => Error::WriteFile {
            path: path.to_path_buf(),
            kind,
            message,
        },
        other => other,
    });
    result?;
    file.sync_all().map_err(|e| file_error(path, &e))?;
    drop(file);
    fs::rename(&guard.path, path).map_err(|e| file_error(path, &e))?;
    let mut guard = guard;
    guard.armed = false;
    Ok(())
}

/// A new, empty file `.mortonmesh-<pid>-<n>.tmp` in `dir`.
fn create_temp(dir: &Path) -> io::Result<(File, TempGuard)> {
    let pid = std::process::id();
    let mut last = None;
    for _ in 0..ATTEMPTS {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut name = OsString::from(".mortonmesh-");
        name.push(format!("{pid}-{n}.tmp"));
        let path = dir.join(name);
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(f) => return Ok((f, TempGuard { path, armed: true })),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| io::Error::other("no free temporary file name")))
}
