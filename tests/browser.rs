//! Runs the headless-Chromium page tests (tests/browser/, node's test runner with
//! playwright-core) against the binary this `cargo test` built, so one command runs everything.

use std::path::Path;
use std::process::Command;

#[test]
fn pages_work_in_headless_chromium() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser");
    assert!(
        dir.join("node_modules/playwright-core").exists(),
        "browser test dependencies are missing: run `npm ci` in tests/browser (and install Debian's chromium)"
    );
    let status = Command::new("node")
        .args(["--test", "--test-concurrency=1"])
        .current_dir(&dir)
        .env("TAGSIGHT_BIN", env!("CARGO_BIN_EXE_tagsight"))
        .status()
        .expect("node runs (install Node.js 20 or newer)");
    assert!(
        status.success(),
        "the browser tests failed; screenshots are in artifacts/screenshots/"
    );
}
