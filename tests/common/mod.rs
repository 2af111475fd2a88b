//! Helpers shared by the integration tests: the `lagoon` binary on a scenario, and the
//! field's own tools in the repository's venv (`scripts/setup.sh` installs them) that check
//! Lagoon's files.

// Each test binary that includes this module uses some of its helpers, not all.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use lagoon_camera::vision::runtime::repo_root;
use serde_json::Value;

/// `lagoon <command…> --scenario <scenario> --out <out> <extra…>`, run to its end.
pub fn lagoon(
    command: &[&str],
    scenario: &Path,
    out: &Path,
    extra: &[&str],
) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_lagoon"))
        .args(command)
        .arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("lagoon runs")
}

/// The venv's Python; panics when `scripts/setup.sh` has not made it.
pub fn venv_python() -> PathBuf {
    let python = repo_root().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run scripts/setup.sh first",
        python.display()
    );
    python
}

/// Runs `scripts/interop/<script>` with the venv's Python from `/` (so nothing resolves
/// against the working directory) and returns the JSON object it prints last; panics with
/// its stderr when it fails.
pub fn python<A: AsRef<std::ffi::OsStr>>(script: &str, args: &[A]) -> Value {
    let root = repo_root();
    let output = Command::new(venv_python())
        .arg(root.join("scripts/interop").join(script))
        .args(args)
        .current_dir("/")
        .output()
        .expect("run python");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{script} failed:\n{}{stdout}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_str(stdout.lines().last().unwrap_or_default()).expect("JSON last line")
}

/// Runs pytest on `target` (a file or folder) with the venv's Python from `/`, with `envs`
/// set; panics with its output when a test fails.
pub fn pytest(target: &Path, envs: &[(&str, &Path)]) {
    let output = Command::new(venv_python())
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "-p",
            "no:warnings",
        ])
        .arg(target)
        .envs(envs.iter().copied())
        .current_dir("/")
        .output()
        .expect("run pytest");
    let stdout = String::from_utf8_lossy(&output.stdout);
    println!("{stdout}");
    assert!(
        output.status.success(),
        "pytest {} failed:\n{stdout}{}",
        target.display(),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The README section headed `heading` (e.g. ``#### `samples.csv` ``), up to the next
/// heading of its level or above.
pub fn readme_section(heading: &str) -> String {
    let readme = std::fs::read_to_string(repo_root().join("README.md")).expect("README.md");
    let start = readme
        .find(heading)
        .unwrap_or_else(|| panic!("README.md has no {heading}"));
    let rest = &readme[start + heading.len()..];
    let level = heading.split(' ').next().unwrap_or("#").len();
    let end = rest
        .match_indices("\n#")
        .find(|(i, _)| rest[i + 1..].chars().take_while(|&c| c == '#').count() <= level)
        .map_or(rest.len(), |(i, _)| i);
    rest[..end].to_string()
}

/// The names in the first column of a section's tables (`| `name` | ...`), in order.
pub fn documented_names(section: &str) -> Vec<String> {
    section
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once('`'))
        .map(|(name, _)| name.to_string())
        .collect()
}
