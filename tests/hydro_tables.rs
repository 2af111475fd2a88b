//! The committed BEM tables of `hydro/` (Capytaine's added mass, radiation damping,
//! excitation, radiation-memory fits and RAO targets) checked by `hydro/test_bem.py` in the
//! repository's venv: symmetry, damping ≥ 0, A(ω) → A∞, the fits against B(ω) and A(ω), and
//! the engine's test box's heave period. Capytaine itself is not needed.

use lagoon_camera::vision::runtime::repo_root;

mod common;

#[test]
fn the_committed_bem_tables_pass_their_checks() {
    common::pytest(&repo_root().join("hydro/test_bem.py"), &[]);
}
