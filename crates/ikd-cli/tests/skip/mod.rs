//! Parts of a test that the machine may not allow (real-time priority, a Python with
//! iceoryx2), skipped so that a test passes where ikd works, and said so where it is seen.
#![allow(dead_code)] // each test binary uses one of the two

use std::io::Write;

/// Reports that `section` did not run, and why, on the terminal itself: the test harness
/// shows what a passing test prints (`eprintln!`) only with `--nocapture`, and a pass that
/// skipped work is to say so in every run. Written to the process's stderr directly, which
/// the harness does not capture.
pub fn skipped(section: &str, why: &str) {
    let _ = writeln!(std::io::stderr(), "SKIPPED {section}: {why}");
}

/// [`skipped`] for a section that CI is to run: under CI (the `CI` environment variable set,
/// as `.ci/run` does) the skip fails the test instead, so that CI never passes without it.
pub fn skipped_outside_ci(section: &str, why: &str) {
    assert!(
        std::env::var_os("CI").is_none(),
        "{section} was skipped under CI, which is to run it: {why}"
    );
    skipped(section, why);
}
