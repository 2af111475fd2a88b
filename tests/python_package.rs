//! The `lagoon` Python package (`python/`, installed into the venv by `scripts/setup.sh`):
//! its pytest suite (`python/tests`) in the venv, against this build's `lagoon` binary.

use std::process::Command;

use lagoon_camera::vision::runtime::repo_root;

#[allow(dead_code)] // the interop helpers this suite does not use
mod common;

#[test]
fn the_python_package_passes_its_pytest_suite() {
    let root = repo_root();
    let output = Command::new(common::venv_python())
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "-p",
            "no:warnings",
        ])
        .arg(root.join("python/tests"))
        .env("LAGOON_BIN", env!("CARGO_BIN_EXE_lagoon"))
        .current_dir("/")
        .output()
        .expect("run pytest");
    let stdout = String::from_utf8_lossy(&output.stdout);
    println!("{stdout}");
    assert!(
        output.status.success(),
        "pytest failed:\n{stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );
}
