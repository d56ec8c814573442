//! Every bad model file of `crates/model/tests/bad/` through the binary: `gearvib check` must
//! exit with 1, print the file with line and column, the key path and the message that the
//! file's `# expect: L:C key.path | message` lines name, and never panic.

use std::path::Path;
use std::process::Command;

#[test]
fn gearvib_check_reports_every_bad_model_precisely() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/model/tests/bad");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(files.len() >= 15, "the issue asks for at least 15 distinct bad files");
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_gearvib")).arg("check").arg(file).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let name = file.display();
        assert_eq!(out.status.code(), Some(1), "{name}: exit code\n{stderr}");
        assert!(!stderr.contains("panicked"), "{name} panicked:\n{stderr}");
        assert!(out.stdout.is_empty(), "{name}: nothing on stdout for an invalid model");
        for expect in text.lines().filter_map(|l| l.strip_prefix("# expect: ")) {
            let (location, message) = expect.split_once(" | ").unwrap_or((expect, ""));
            let (line_col, key) = location.split_once(' ').unwrap_or((location, ""));
            let key = key.trim();
            let located = if key.is_empty() {
                format!("{}:{line_col}", file.display())
            } else {
                format!("{}:{line_col} ({key})", file.display())
            };
            assert!(stderr.contains(&located), "{name}: expected `{located}` in\n{stderr}");
            assert!(stderr.contains(message.trim()), "{name}: expected `{message}` in\n{stderr}");
        }
    }
}

/// Plausibility through the binary: `--no-plausibility` turns a refusal into a warning, and
/// `simulate` refuses a model without operating speed before any work, naming the key.
#[test]
fn plausibility_refusals_warnings_and_the_switch() {
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/model/tests/bad/plausibility_contact_ratio.toml");
    let gearvib = || Command::new(env!("CARGO_BIN_EXE_gearvib"));
    let out = gearvib().arg("check").arg("--no-plausibility").arg(&bad).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("warning: mesh `m1`: the transverse contact ratio is 0.751931 < 1"), "{stderr}");
    assert!(stderr.contains("(accepted: plausibility checks are off)"), "{stderr}");

    // The same gears at their standard centre distance, with no [operating] section.
    let text = std::fs::read_to_string(&bad).unwrap().replace("axis = [0.108, 0.0]", "axis = [0.105, 0.0]");
    let dir = std::env::temp_dir().join(format!("gearvib-plausibility-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("no-speed.toml");
    std::fs::write(&model, text).unwrap();
    let out = gearvib().arg("simulate").arg(&model).arg("--out").arg(dir.join("out")).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error: operating.speed_rpm is not given in the model (its default is 0)"), "{stderr}");
    assert!(!stderr.contains("panicked") && !dir.join("out").exists(), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
