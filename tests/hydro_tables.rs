//! The committed BEM tables of `hydro/` (Capytaine's added mass, radiation damping,
//! excitation, radiation-memory fits and RAO targets) checked by `hydro/test_bem.py` in the
//! repository's venv: symmetry, damping ≥ 0, A(ω) → A∞, the fits against B(ω) and A(ω), and
//! the engine's test box's heave period. Capytaine itself is not needed.

mod common;

use lagoon_camera::vision::runtime::repo_root;

#[test]
fn the_committed_bem_tables_pass_their_checks() {
    let root = repo_root();
    let output = std::process::Command::new(common::venv_python())
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("hydro/test_bem.py"))
        .current_dir("/")
        .output()
        .expect("run pytest");
    assert!(
        output.status.success(),
        "hydro/test_bem.py failed:\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}
