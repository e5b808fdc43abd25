//! What the process does on behalf of the FMUs it loads: their stdout goes to
//! stderr, and libraries they need but do not link can be preloaded.

use crate::Error;
use std::io::Write;
use std::path::Path;

extern "C" {
    fn dup(fd: i32) -> i32;
    fn dup2(from: i32, to: i32) -> i32;
}

/// Points file descriptor 1 at stderr for the rest of the process, so that
/// what FMUs print (the authors' controllers printf their gains every step)
/// cannot mix with a report on stdout; returns the original stdout.
pub fn fmu_stdout_to_stderr() -> Result<std::fs::File, Error> {
    use std::os::fd::FromRawFd;
    std::io::stdout()
        .flush()
        .map_err(|e| Error::new(format!("cannot flush stdout: {e}"), None))?;
    // SAFETY: dup and dup2 only duplicate descriptors; 1 and 2 are open in a
    // CLI process, and the new descriptor is owned by the File returned.
    unsafe {
        let saved = dup(1);
        if saved < 0 || dup2(2, 1) < 0 {
            return Err(Error::new(
                "cannot redirect the FMUs' stdout to stderr",
                None,
            ));
        }
        Ok(std::fs::File::from_raw_fd(saved))
    }
}

/// A library loaded with RTLD_GLOBAL for the rest of the process, so that FMUs
/// loaded later resolve their undefined symbols against it. PythonFMU's Linux
/// binaries need this for libpython (they do not link it; PythonFMU issue #202).
pub struct Preloaded(#[allow(dead_code)] libloading::os::unix::Library);

pub fn preload(path: &Path) -> Result<Preloaded, Error> {
    use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
    // SAFETY: loading a library runs its initialisers; the user asked for this
    // library to be loaded, and it stays loaded while FMUs may use it.
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }
        .map(Preloaded)
        .map_err(|e| Error::new(format!("--preload {}: {e}", path.display()), None))
}
