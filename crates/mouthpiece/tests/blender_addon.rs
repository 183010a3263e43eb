//! The Blender add-on "Rhubarb Lipsync NG" driving our `rhubarb` in real Blender
//! (tools/blender-addon-test.sh). Skips, with a note, without `blender` or `../shared`.

use std::path::Path;
use std::process::Command;

#[test]
fn the_blender_add_on_runs_on_our_rhubarb() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let addon = root.join("../shared/third-party/blender_rhubarb_lipsync_ng-1.8.1");
    if !addon.is_dir() {
        eprintln!(
            "note: {} is missing; skipping the Blender add-on test",
            addon.display()
        );
        return;
    }
    if Command::new("blender").arg("--version").output().is_err() {
        eprintln!("note: blender is not installed (tools/deps.sh); skipping the add-on test");
        return;
    }
    let out = Command::new(root.join("tools/blender-addon-test.sh"))
        .arg(env!("CARGO_BIN_EXE_rhubarb"))
        .output()
        .unwrap();
    let printed = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // Blender and the add-on log a lot; the verdicts are at the end.
    let tail: Vec<&str> = printed.lines().rev().take(60).collect();
    let tail = tail.into_iter().rev().collect::<Vec<_>>().join("\n");
    assert!(out.status.success(), "{tail}");
    assert!(printed.contains("blender add-on test: "), "{tail}");
    for test in [
        "RhubarbCommandWrapperTest.testLipsync_sync",
        "RhubarbCommandWrapperTest.testLipsync_async",
        "RhubarbCommandWrapperTest.testLipsync_cancel_restat",
        "RhubarbParserTest.testStatusLine",
        "CaptureTest.testGetVer",
        "CaptureTest.testCaputre",
        "OurChecks.test_version_is_read_by_the_add_on",
        "OurChecks.test_terminated_run_writes_nothing",
        "OurChecks.test_end_to_end_scene",
    ] {
        assert!(
            printed.lines().any(|l| l == format!("passed: {test}")),
            "{test} did not pass:\n{tail}"
        );
    }
}
