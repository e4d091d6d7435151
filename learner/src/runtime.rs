//! Process-level settings that make Candle fast here, applied once at start-up.
//!
//! - **Compute threads.** Candle's CPU matmul runs on as many threads as `RAYON_NUM_THREADS`
//!   says (default: one per core), and its thread pool spin-waits: with two threads and any other
//!   busy process on a 2-core machine, element-wise ops became up to 100x slower. Processes that
//!   share cores must run one compute thread each; `train.threads = 1` is the default.
//! - **Allocator.** glibc maps and unmaps every buffer over 128 KiB; raising the mmap and trim
//!   thresholds keeps the per-update tensors in the heap.

/// Sets the compute threads (0 leaves the default) and tunes the allocator. Call at the start
/// of `main`, before any other thread exists.
pub fn configure(threads: usize) {
    if threads > 0 {
        // SAFETY: called from `main` before any thread is spawned, so nothing reads the
        // environment concurrently.
        unsafe { std::env::set_var("RAYON_NUM_THREADS", threads.to_string()) };
    }
    tune_malloc();
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_malloc() {
    // M_TRIM_THRESHOLD = -1, M_MMAP_THRESHOLD = -3 (glibc's malloc.h).
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_THRESHOLD: i32 = -3;
    unsafe extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    // SAFETY: mallopt only changes allocator tunables.
    unsafe {
        mallopt(M_MMAP_THRESHOLD, 256 << 20);
        mallopt(M_TRIM_THRESHOLD, 512 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_malloc() {}

/// The compute threads Candle will use.
pub fn compute_threads() -> usize {
    candle_core::utils::get_num_threads()
}
