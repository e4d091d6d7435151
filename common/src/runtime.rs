//! Process-level settings that make the numeric roles (learner, actor, distiller) fast here,
//! applied once at start-up, before any other thread exists.
//!
//! - **Compute threads.** Candle's CPU matmul runs on as many threads as `RAYON_NUM_THREADS`
//!   says (default: one per core), and its thread pool spin-waits: with two threads and any other
//!   busy process on a 2-core machine, element-wise ops became up to 100x slower. Processes that
//!   share cores must run one compute thread each; `train.threads = 1` is the default.
//! - **Allocator.** glibc maps and unmaps every buffer over 128 KiB; raising the mmap and trim
//!   thresholds keeps the per-update tensors in the heap.
//! - **Denormal floats** (`train.flush_denormals`, on by default). After some thousands of
//!   updates, Adam's second moments of rarely-active weights decay into the denormal range
//!   (below `f32::MIN_POSITIVE`, about 1.18e-38): a trained learner held 12% denormals in its
//!   critic's moments, and x86 handles arithmetic on them in microcode, several times slower
//!   (the fused Adam step went from 7% to 41% of a learner's time). Flushing sets the CPU's
//!   flush-to-zero and denormals-are-zero modes (FTZ and DAZ in MXCSR on x86-64, FZ in FPCR on
//!   aarch64): a result below 1.18e-38 becomes 0, and so does such an input. Nothing geonav
//!   computes needs values that small (Adam's `eps` is 1e-8), so results change only in the
//!   last bits of values that were already negligible. PyTorch offers the same switch
//!   (`torch.set_flush_denormal`). The mode is per thread; threads started afterwards inherit
//!   it from their parent (Linux copies the floating-point control state on `clone`), which is
//!   why [`configure`] must run before Candle's or rayon's threads exist.

/// Sets the compute threads (0 leaves the default), tunes the allocator and, when
/// `flush_denormals`, flushes denormal floats on this thread and every thread started after it.
/// Call at the start of `main`, before any other thread exists.
pub fn configure(threads: usize, flush_denormals: bool) {
    if threads > 0 {
        // SAFETY: called from `main` before any thread is spawned, so nothing reads the
        // environment concurrently.
        unsafe { std::env::set_var("RAYON_NUM_THREADS", threads.to_string()) };
    }
    tune_malloc();
    set_flush_denormals(flush_denormals);
}

/// The compute threads Candle will use.
pub fn compute_threads() -> usize {
    candle_core::utils::get_num_threads()
}

/// Turns flush-to-zero and denormals-are-zero on or off for the calling thread (and the
/// threads it starts later). Returns whether the mode is now what was asked: false on a CPU
/// architecture where geonav does not know the control register (a log line says so once).
pub fn set_flush_denormals(on: bool) -> bool {
    let done = fp_mode::set(on);
    if !done && on {
        tracing::info!("train.flush_denormals: not supported on this CPU architecture; denormal floats stay as they are");
    }
    done
}

/// Whether the calling thread flushes denormal floats to zero.
pub fn denormals_flushed() -> bool {
    fp_mode::get()
}

#[cfg(target_arch = "x86_64")]
mod fp_mode {
    use std::arch::asm;

    /// MXCSR's flush-to-zero (bit 15) and denormals-are-zero (bit 6).
    const FTZ_DAZ: u32 = (1 << 15) | (1 << 6);

    fn read() -> u32 {
        let mut csr = 0u32;
        // SAFETY: stmxcsr stores the SSE control register into the given 4-byte location.
        unsafe { asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack, preserves_flags)) };
        csr
    }

    pub fn set(on: bool) -> bool {
        let csr = if on { read() | FTZ_DAZ } else { read() & !FTZ_DAZ };
        // SAFETY: ldmxcsr loads the SSE control register; only the FTZ and DAZ bits change,
        // the rounding mode and exception masks stay as they were.
        unsafe { asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly, preserves_flags)) };
        true
    }

    pub fn get() -> bool {
        read() & FTZ_DAZ == FTZ_DAZ
    }
}

#[cfg(target_arch = "aarch64")]
mod fp_mode {
    use std::arch::asm;

    /// FPCR's flush-to-zero bit (FZ, bit 24): denormal inputs and results become zero.
    const FZ: u64 = 1 << 24;

    fn read() -> u64 {
        let fpcr: u64;
        // SAFETY: reading FPCR has no side effects.
        unsafe { asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack, preserves_flags)) };
        fpcr
    }

    pub fn set(on: bool) -> bool {
        let fpcr = if on { read() | FZ } else { read() & !FZ };
        // SAFETY: only the FZ bit of FPCR changes.
        unsafe { asm!("msr fpcr, {}", in(reg) fpcr, options(nomem, nostack, preserves_flags)) };
        true
    }

    pub fn get() -> bool {
        read() & FZ == FZ
    }
}

#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
mod fp_mode {
    pub fn set(on: bool) -> bool {
        !on
    }

    pub fn get() -> bool {
        false
    }
}

/// Raises glibc's mmap and trim thresholds so that the per-update tensors stay in the heap
/// (process-wide; safe to call at any time, as a library embedding the trainer does).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn tune_malloc() {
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

/// Nothing to tune outside glibc.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn tune_malloc() {}

/// Share of denormal values (nonzero, below `f32::MIN_POSITIVE` in magnitude) in some buffers:
/// `(denormals, total)`.
pub fn count_denormals<'a>(buffers: impl IntoIterator<Item = &'a [f32]>) -> (u64, u64) {
    let (mut denormal, mut total) = (0u64, 0u64);
    for b in buffers {
        denormal += b.iter().filter(|x| x.is_subnormal()).count() as u64;
        total += b.len() as u64;
    }
    (denormal, total)
}

#[cfg(test)]
mod tests {
    use std::hint::black_box;

    use super::*;

    /// 1e-30 * 1e-10 = 1e-40 is a denormal f32; flushed, it is 0. A denormal input times 1 is
    /// 0 as well (denormals-are-zero).
    fn denormal_product_is_zero() -> bool {
        let product = black_box(1e-30f32) * black_box(1e-10f32);
        let input = black_box(1e-40f32) * black_box(1.0f32);
        product == 0.0 && input == 0.0
    }

    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    #[test]
    fn flush_is_in_effect_on_threads_started_after_it() {
        // Each test runs on its own thread, so the mode set here stays here.
        let on = std::thread::spawn(|| {
            assert!(set_flush_denormals(true));
            assert!(denormals_flushed());
            // A thread started afterwards (as Candle's and the learner's are) inherits it.
            std::thread::spawn(|| (denormals_flushed(), denormal_product_is_zero())).join().unwrap()
        })
        .join()
        .unwrap();
        assert_eq!(on, (true, true), "flush not in effect on a later thread");
    }

    #[test]
    fn flush_off_keeps_denormals() {
        let off = std::thread::spawn(|| {
            set_flush_denormals(false);
            std::thread::spawn(|| (denormals_flushed(), denormal_product_is_zero())).join().unwrap()
        })
        .join()
        .unwrap();
        assert_eq!(off, (false, false), "denormals flushed with the switch off");
        let product = std::thread::spawn(|| {
            set_flush_denormals(false);
            black_box(1e-30f32) * black_box(1e-10f32)
        })
        .join()
        .unwrap();
        assert!(product.is_subnormal(), "1e-30 * 1e-10 = {product:e}, expected a denormal");
    }

    #[test]
    fn counts_denormals() {
        let a = [0.0f32, 1e-40, 1.0, -1e-39];
        let b = [f32::MIN_POSITIVE, 2e-45];
        assert_eq!(count_denormals([&a[..], &b[..]]), (3, 6));
    }
}
