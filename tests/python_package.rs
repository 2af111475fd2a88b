//! The `lagoon` Python package (`python/`, installed into the venv by `scripts/setup.sh`):
//! its pytest suite (`python/tests`) in the venv, against this build's `lagoon` binary.

use std::path::Path;

use lagoon_camera::vision::runtime::repo_root;

mod common;

#[test]
fn the_python_package_passes_its_pytest_suite() {
    common::pytest(
        &repo_root().join("python/tests"),
        &[("LAGOON_BIN", Path::new(env!("CARGO_BIN_EXE_lagoon")))],
    );
}
