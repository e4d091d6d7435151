//! Tests that need root (network namespaces, mounts): as root they run; otherwise they skip
//! with one line saying why, unless `CI=true`, where a test that cannot run fails rather than
//! pass silently.

/// Whether the calling test can run; `needs` says what it needs root for. The test is named
/// by its thread, as the test harness names it.
pub fn may_run(needs: &str) -> bool {
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("this test");
    // SAFETY: geteuid has no preconditions and cannot fail.
    if unsafe { libc::geteuid() } == 0 {
        return true;
    }
    assert!(std::env::var("CI").as_deref() != Ok("true"), "{test} needs root for {needs}, and CI=true does not skip it");
    eprintln!("skipped {test}: it needs root for {needs} (run as root; CI=true makes this a failure)");
    false
}
