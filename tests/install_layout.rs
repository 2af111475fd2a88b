//! The binary finds its data at run time, not where it was built: copied under a prefix
//! (`bin/lagoon`, `share/lagoon/assets`, ONNX Runtime beside the executable) it uses that
//! tree; `LAGOON_HOME` overrides the search and a wrong one is refused; `lagoon paths`
//! says which file each lookup chose and how, after loading it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lagoon_camera::vision::runtime::{find_library, repo_root};
use serde_json::Value;

/// `prefix/bin/lagoon` (a hard link of the built binary), `prefix/share/lagoon/assets` (a
/// link to the repository's), ONNX Runtime linked beside the executable.
fn install(prefix: &Path) -> PathBuf {
    let _ = std::fs::remove_dir_all(prefix);
    std::fs::create_dir_all(prefix.join("bin")).expect("bin");
    std::fs::create_dir_all(prefix.join("share/lagoon")).expect("share");
    let exe = prefix.join("bin/lagoon");
    let built = Path::new(env!("CARGO_BIN_EXE_lagoon"));
    std::fs::hard_link(built, &exe)
        .or_else(|_| std::fs::copy(built, &exe).map(drop))
        .expect("install the binary");
    std::os::unix::fs::symlink(
        repo_root().join("assets"),
        prefix.join("share/lagoon/assets"),
    )
    .expect("assets");
    let library = find_library(None, &repo_root()).expect("run scripts/setup.sh first");
    let name = library.file_name().expect("library name");
    std::os::unix::fs::symlink(&library, prefix.join("bin").join(name)).expect("library");
    exe
}

/// `exe args…` from `/` with ORT_DYLIB_PATH and the home variables cleared, then `env`.
fn run(exe: &Path, args: &[&str], env: &[(&str, &Path)]) -> Output {
    let mut command = Command::new(exe);
    command
        .args(args)
        .current_dir("/")
        .env_remove("ORT_DYLIB_PATH")
        .env_remove("LAGOON_HOME")
        .env_remove("LAGOON_FONT");
    for (key, value) in env {
        command.env(key, value);
    }
    command.output().expect("lagoon runs")
}

/// `lagoon paths --json`'s entries by name, and its exit status.
fn paths(exe: &Path, env: &[(&str, &Path)]) -> (std::collections::BTreeMap<String, Value>, bool) {
    let output = run(exe, &["paths", "--json"], env);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let found: Vec<Value> = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| {
        panic!(
            "paths --json: {e}: {stdout}{}",
            String::from_utf8_lossy(&output.stderr)
        )
    });
    let by_name = found
        .into_iter()
        .map(|v| (v["what"].as_str().expect("what").to_string(), v))
        .collect();
    (by_name, output.status.success())
}

#[test]
fn an_installed_copy_finds_its_own_tree_and_says_so() {
    let prefix = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("install-layout");
    let exe = install(&prefix);
    let share = prefix.join("share/lagoon");

    let (found, ok) = paths(&exe, &[]);
    assert!(ok, "{found:?}");
    let entry = |name: &str, key: &str| found[name][key].as_str().unwrap_or_default().to_string();
    assert_eq!(entry("home", "path"), share.display().to_string());
    assert!(
        entry("home", "found_by").starts_with("beside the executable"),
        "{found:?}"
    );
    assert!(entry("onnxruntime", "path").starts_with(&prefix.join("bin").display().to_string()));
    assert_eq!(entry("onnxruntime", "found_by"), "beside the executable");
    for (name, file) in [
        ("model", "assets/models/amussel_ssdlite.onnx"),
        ("calibration", "assets/calibration/vision-measurement.json"),
    ] {
        assert_eq!(entry(name, "path"), share.join(file).display().to_string());
        assert!(found[name]["error"].is_null(), "{name}: {found:?}");
    }

    // The copy runs a physics mission from `/` on the calibration of its own tree.
    let out = prefix.join("mission");
    let scenario = repo_root().join("assets/scenarios/vil-pool.ron");
    let output = run(
        &exe,
        &[
            "mission",
            "--scenario",
            &scenario.to_string_lossy(),
            "--method",
            "greedy",
            "--seed",
            "1",
            "--fidelity",
            "physics",
            "--mission-s",
            "60",
            "--out",
            &out.to_string_lossy(),
        ],
        &[],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(out.join("summary.json").is_file());

    // LAGOON_HOME wins; a directory without the assets is refused, never replaced.
    let (found, ok) = paths(&exe, &[("LAGOON_HOME", &repo_root())]);
    assert!(ok, "{found:?}");
    assert_eq!(found["home"]["path"], repo_root().display().to_string());
    assert_eq!(found["home"]["found_by"], "from LAGOON_HOME");
    let wrong = prefix.join("bin");
    let (found, ok) = paths(&exe, &[("LAGOON_HOME", &wrong)]);
    assert!(!ok);
    let error = found["home"]["error"].as_str().expect("an error");
    assert!(
        error.contains("LAGOON_HOME") && error.contains(&wrong.display().to_string()),
        "{error}"
    );

    // A font asked for by name is used or reported, not replaced by a system font.
    let (found, ok) = paths(&exe, &[("LAGOON_FONT", Path::new("/nonexistent.ttf"))]);
    assert!(!ok);
    assert!(found["font"]["error"].as_str().is_some(), "{found:?}");
    let system = Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf");
    let (found, _) = paths(&exe, &[("LAGOON_FONT", system)]);
    assert_eq!(found["font"]["found_by"], "from LAGOON_FONT");

    std::fs::remove_dir_all(&prefix).expect("clean up");
}
