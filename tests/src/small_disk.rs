//! A small filesystem that a test fills up: a tmpfs of a given size mounted on a fresh
//! directory (needs root), a filler file that takes what is left, and the mount removed when
//! dropped, also when the test panics.

use std::ffi::CString;
use std::fs::{self, File};
use std::io::{ErrorKind, Write};
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// A mounted tmpfs.
pub struct SmallDisk {
    mount_point: PathBuf,
}

impl SmallDisk {
    /// A tmpfs of `bytes` for the calling test, or `None` when it must skip (see
    /// [`crate::root::may_run`]). Panics if mounting fails as root.
    pub fn for_test(bytes: u64) -> Option<Self> {
        if !crate::root::may_run("mounting a small filesystem") {
            return None;
        }
        Some(Self::mount(bytes).unwrap_or_else(|e| panic!("mounting a tmpfs of {bytes} bytes: {e}")))
    }

    fn mount(bytes: u64) -> std::io::Result<Self> {
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let mount_point =
            std::env::temp_dir().join(format!("geonav-small-disk-{}-{}", std::process::id(), NEXT.fetch_add(1, Ordering::Relaxed)));
        fs::create_dir_all(&mount_point)?;
        let cstr = |s: &[u8]| CString::new(s).expect("no NUL");
        let (source, target, fstype) = (cstr(b"tmpfs"), cstr(mount_point.as_os_str().as_bytes()), cstr(b"tmpfs"));
        let data = cstr(format!("size={bytes},mode=0755").as_bytes());
        // SAFETY: every pointer is a NUL-terminated string that outlives the call.
        let rc = unsafe { libc::mount(source.as_ptr(), target.as_ptr(), fstype.as_ptr(), 0, data.as_ptr().cast()) };
        if rc != 0 {
            let e = std::io::Error::last_os_error();
            let _ = fs::remove_dir(&mount_point);
            return Err(e);
        }
        Ok(Self { mount_point })
    }

    pub fn path(&self) -> &Path {
        &self.mount_point
    }

    /// Bytes free for a file's data (whole blocks).
    pub fn free_bytes(&self) -> u64 {
        let target = CString::new(self.mount_point.as_os_str().as_bytes()).expect("no NUL");
        // SAFETY: statvfs writes into the zeroed struct; the path is NUL-terminated.
        let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
        assert_eq!(unsafe { libc::statvfs(target.as_ptr(), &mut st) }, 0, "statvfs {}", self.mount_point.display());
        st.f_bavail as u64 * st.f_frsize as u64
    }

    /// Fills the disk until `leave` bytes are free (or, with 0, until a write fails with
    /// ENOSPC), with a filler file that [`SmallDisk::free`] removes.
    pub fn fill(&self, leave: u64) {
        let mut f = File::create(self.filler()).expect("creating the filler");
        let chunk = vec![0xA5u8; 1 << 20];
        loop {
            let free = self.free_bytes();
            if free <= leave {
                break;
            }
            // Whole 4 KiB blocks, at most a MiB at a time, so as not to overshoot `leave`.
            let n = ((free - leave).div_ceil(4096) * 4096).min(chunk.len() as u64) as usize;
            match f.write_all(&chunk[..n]) {
                Ok(()) => {}
                Err(e) if e.raw_os_error() == Some(libc::ENOSPC) || e.kind() == ErrorKind::StorageFull => break,
                Err(e) => panic!("filling {}: {e}", self.mount_point.display()),
            }
        }
    }

    /// Removes the filler.
    pub fn free(&self) {
        fs::remove_file(self.filler()).expect("removing the filler");
    }

    fn filler(&self) -> PathBuf {
        self.mount_point.join("filler")
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let target = CString::new(self.mount_point.as_os_str().as_bytes()).expect("no NUL");
        // SAFETY: a NUL-terminated path; MNT_DETACH unmounts even while something is open.
        unsafe { libc::umount2(target.as_ptr(), libc::MNT_DETACH) };
        let _ = fs::remove_dir(&self.mount_point);
    }
}
