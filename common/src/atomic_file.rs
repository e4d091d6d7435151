//! Crash-safe file replacement: write a temp file beside the target, fsync it, rename it over
//! the target, fsync the directory. A reader sees the old file or the new one, never a torn
//! one, and a failed write (a full disk, say) leaves no temp file behind.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error_context::{Context, IoError};

/// Replaces `path` with `bytes`, atomically; the error names the path.
pub fn replace_file(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    write_atomic(path, &[bytes]).context_of(|| format!("writing {}", path.display()))
}

/// The name this process writes `path` under until the rename: its extension replaced by
/// `tmp.<pid>` (`step-7.safetensors` -> `step-7.tmp.<pid>`), so that the writer of a file a
/// killed process left behind can be told ([`writer_pid`]).
pub fn temp_path(path: &Path) -> PathBuf {
    path.with_extension(format!("tmp.{}", std::process::id()))
}

/// The pid of the process that was writing the temp file named `name` ([`temp_path`]), or
/// `None` if `name` is not one.
pub fn writer_pid(name: &str) -> Option<u32> {
    let (_, pid) = name.rsplit_once(".tmp.")?;
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Replaces `path` with the concatenation of `parts`, atomically.
pub fn write_atomic(path: &Path, parts: &[&[u8]]) -> std::io::Result<()> {
    let pending = PendingFile::new(temp_path(path), path);
    let mut f = File::create(pending.path())?;
    for part in parts {
        f.write_all(part)?;
    }
    drop(f);
    pending.commit()
}

/// A file being written under a temporary name beside its final one, for writers that need a
/// path (a plotting backend, say): [`PendingFile::commit`] fsyncs it and renames it into place;
/// dropped without a commit, it is removed.
pub struct PendingFile {
    temp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl PendingFile {
    /// Writing goes to `temp` (beside `target`, on the same filesystem) until the commit.
    pub fn new(temp: PathBuf, target: &Path) -> Self {
        Self { temp, target: target.to_path_buf(), committed: false }
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// Fsyncs the written file, renames it over the target and fsyncs the directory.
    pub fn commit(mut self) -> std::io::Result<()> {
        File::open(&self.temp)?.sync_all()?;
        fs::rename(&self.temp, &self.target)?;
        self.committed = true;
        if let Some(dir) = self.target.parent().filter(|d| !d.as_os_str().is_empty()) {
            File::open(dir)?.sync_all()?;
        }
        Ok(())
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temp_behind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.bin");
        write_atomic(&p, &[b"old"]).unwrap();
        write_atomic(&p, &[b"ne", b"w"]).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"new");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(write_atomic(&dir.path().join("missing/f.bin"), &[b"x"]).is_err());
    }

    #[test]
    fn the_writer_of_a_temp_file_is_read_back_from_its_name() {
        let temp = temp_path(Path::new("/run/step-000000000007.replay.safetensors"));
        let name = temp.file_name().unwrap().to_str().unwrap();
        assert_eq!(name, format!("step-000000000007.replay.tmp.{}", std::process::id()));
        assert_eq!(writer_pid(name), Some(std::process::id()));
        for not_temp in ["step-7.safetensors", "step-7.tmp.", "step-7.tmp.12a", "step-7.tmp.-3", "step-7.tmp.99999999999"] {
            assert_eq!(writer_pid(not_temp), None, "{not_temp}");
        }
    }

    #[test]
    fn a_pending_file_not_committed_is_removed_and_the_target_kept() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("f.png");
        fs::write(&target, b"old").unwrap();
        let pending = PendingFile::new(dir.path().join("f.tmp.png"), &target);
        fs::write(pending.path(), b"half").unwrap();
        drop(pending);
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
        assert_eq!(fs::read(&target).unwrap(), b"old");
        let pending = PendingFile::new(dir.path().join("f.tmp.png"), &target);
        fs::write(pending.path(), b"new").unwrap();
        pending.commit().unwrap();
        assert_eq!((fs::read(&target).unwrap(), fs::read_dir(dir.path()).unwrap().count()), (b"new".to_vec(), 1));
    }
}
