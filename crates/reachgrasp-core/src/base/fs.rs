//! Files that are complete or absent: every output is written to a temporary name in its
//! destination folder, synced, and renamed over the target only when complete.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::error::{Error, InputError, IoContext, Result};

/// An output folder that cannot be created or written to is bad input (a flag or a file
/// names it), not an internal failure: exit code 2 with the folder named.
fn unusable(dir: &Path, e: std::io::Error) -> Error {
    InputError::new(dir, "output", format!("cannot write here: {e}")).into()
}

/// Makes `path` atomically: `make` fills a temporary path in the same folder (with the same
/// extension, for writers that pick a format by it), which is renamed over `path` only when
/// `make` succeeds, and removed otherwise. Generic over the error so that a caller's own
/// error type (the harness's, with its table and plot failures) passes through unchanged.
pub fn produce_atomically<E: From<Error>>(path: &Path, make: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| E::from(unusable(dir, e)))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    // Unique per process and call, so two writers of one file (threads of one process
    // included) never share a temporary; the last rename wins with a complete file.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp: PathBuf = dir.join(format!(".{name}.tmp-{}-{n}{ext}", std::process::id()));
    match make(&tmp) {
        Ok(()) => Ok(std::fs::rename(&tmp, path).at(path)?),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Writes `path` atomically through a buffered writer, flushed and synced before the rename.
pub fn write_atomically<E: From<Error>>(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>) -> Result<(), E> {
    produce_atomically(path, |tmp| {
        let dir = tmp.parent().unwrap_or(Path::new("."));
        let f = File::create(tmp).map_err(|e| E::from(unusable(dir, e)))?;
        let mut w = BufWriter::new(f);
        write(&mut w)?;
        w.flush().at(tmp)?;
        Ok(w.get_ref().sync_all().at(tmp)?)
    })
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically(path, |w| w.write_all(bytes).at(path))
}

/// Reads a text file; a missing or unreadable file is bad input naming it.
pub fn read_input(path: &Path, what: &str) -> Result<String, InputError> {
    std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", format!("cannot read {what}: {e}")))
}

/// Checks that `dir` exists or can be created and that a file can be written in it (a probe
/// written and removed); an unusable folder is bad input naming it.
pub fn check_writable(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| unusable(dir, e))?;
    let probe = dir.join(format!(".reachgrasp-probe-{}", std::process::id()));
    File::create(&probe).map_err(|e| unusable(dir, e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}
