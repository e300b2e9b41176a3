//! Shared helpers of bomi's fuzz targets: the parsers that take a path get the fuzz
//! input as files in a scratch folder of their own.

use std::path::{Path, PathBuf};

/// A scratch folder for this fuzzing process (under `$TMPDIR`; set it to a tmpfs such as
/// `/dev/shm` for speed), created on first use.
pub fn scratch_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bomi-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create the fuzz scratch folder");
    dir
}

/// Writes `bytes` to `name` in the scratch folder and returns its path.
pub fn scratch_file(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch_dir().join(name);
    std::fs::write(&path, bytes).expect("write a fuzz scratch file");
    path
}

/// Removes `path` if it exists (a leftover of the previous input).
pub fn remove(path: &Path) {
    let _ = std::fs::remove_file(path);
}

/// Splits an input into at most `n` parts at NUL bytes (the last part keeps the rest).
pub fn parts(data: &[u8], n: usize) -> Vec<&[u8]> {
    data.splitn(n, |&b| b == 0).collect()
}
