//! Where Lagoon finds its data at run time: the directory holding `assets/` (the detector
//! model, the vision calibration, the scenarios) and, in a source checkout, the `.venv`
//! with ONNX Runtime. Looked up at run time, so that a binary copied elsewhere, installed
//! with `cargo install --path .`, or an extension module in a Python environment still
//! finds them. In order:
//!
//! 1. `LAGOON_HOME`: used if it holds the assets, refused (never replaced) if it does not;
//! 2. beside the executable: the nearest of its directories' ancestors `A` with `A/assets/`
//!    or `A/share/lagoon/assets/` (a copied tree, or an install under a prefix);
//! 3. the source tree the binary was built from, while it is still there.

use std::ffi::OsString;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::vision::detector::DEFAULT_MODEL;
use crate::vision::error::VisionError;

/// The environment variable naming the home directory.
pub const HOME_VAR: &str = "LAGOON_HOME";

/// A directory is a home when it holds this file.
const MARKER: &str = DEFAULT_MODEL;

/// How the home was found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FoundBy {
    /// `LAGOON_HOME`.
    Variable,
    /// An ancestor of the running executable (its path).
    Executable(PathBuf),
    /// The source tree the binary was built from.
    BuildTree,
}

impl fmt::Display for FoundBy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Variable => write!(f, "from {HOME_VAR}"),
            Self::Executable(exe) => write!(f, "beside the executable {}", exe.display()),
            Self::BuildTree => f.write_str("the source tree the binary was built from"),
        }
    }
}

/// Lagoon's home directory: `dir/assets/…`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Home {
    pub dir: PathBuf,
    pub found_by: FoundBy,
}

impl Home {
    /// Looks the home up from this process's environment and executable.
    pub fn locate() -> Result<Self, VisionError> {
        let build_tree = Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        Self::search(
            std::env::var_os(HOME_VAR),
            std::env::current_exe().ok(),
            &build_tree,
        )
    }

    /// The lookup of [`Home::locate`] on given inputs: the variable's value, the
    /// executable's path and the build tree.
    pub fn search(
        variable: Option<OsString>,
        executable: Option<PathBuf>,
        build_tree: &Path,
    ) -> Result<Self, VisionError> {
        let holds_assets = |dir: &Path| dir.join(MARKER).is_file();
        if let Some(dir) = variable.filter(|v| !v.is_empty()).map(PathBuf::from) {
            return if holds_assets(&dir) {
                Ok(Self {
                    dir,
                    found_by: FoundBy::Variable,
                })
            } else {
                Err(VisionError::HomeInvalid { dir })
            };
        }
        let mut searched = Vec::new();
        if let Some(exe) = executable {
            for ancestor in exe.ancestors().skip(1) {
                for dir in [ancestor.to_path_buf(), ancestor.join("share/lagoon")] {
                    if holds_assets(&dir) {
                        return Ok(Self {
                            dir,
                            found_by: FoundBy::Executable(exe.clone()),
                        });
                    }
                    searched.push(dir);
                }
            }
        }
        if holds_assets(build_tree) {
            return Ok(Self {
                dir: build_tree.to_path_buf(),
                found_by: FoundBy::BuildTree,
            });
        }
        searched.push(build_tree.to_path_buf());
        Err(VisionError::HomeNotFound { searched })
    }

    /// `relative` under the home, e.g. `assets/calibration/vision-measurement.json`.
    pub fn join(&self, relative: impl AsRef<Path>) -> PathBuf {
        self.dir.join(relative)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch directory holding the marker under `at` (relative), if any.
    fn tree(name: &str, at: Option<&str>) -> PathBuf {
        let root = std::env::temp_dir().join(format!("lagoon-home-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("bin")).expect("scratch");
        if let Some(at) = at {
            let marker = root.join(at).join(MARKER);
            std::fs::create_dir_all(marker.parent().expect("parent")).expect("assets");
            std::fs::write(marker, b"model").expect("marker");
        }
        root
    }

    #[test]
    fn the_variable_wins_and_a_wrong_one_is_refused() {
        let home = tree("var", Some("."));
        let other = tree("var-exe", Some("."));
        let found = Home::search(
            Some(home.clone().into()),
            Some(other.join("bin/lagoon")),
            &other,
        )
        .expect("home");
        assert_eq!(
            (found.dir, found.found_by),
            (home.clone(), FoundBy::Variable)
        );
        let wrong = home.join("bin");
        let err = Home::search(Some(wrong.clone().into()), None, &other).expect_err("refused");
        assert!(
            matches!(&err, VisionError::HomeInvalid { dir } if *dir == wrong),
            "{err}"
        );
        assert!(err.to_string().contains(HOME_VAR), "{err}");
        for dir in [home, other] {
            std::fs::remove_dir_all(dir).expect("clean up");
        }
    }

    #[test]
    fn beside_the_executable_then_the_build_tree() {
        let copied = tree("copied", Some("."));
        let installed = tree("installed", Some("share/lagoon"));
        let build = tree("build", Some("."));
        let bare = tree("bare", None);
        let exe = |root: &Path| Some(root.join("bin/lagoon"));
        let found = Home::search(None, exe(&copied), &build).expect("copied");
        assert_eq!(found.dir, copied);
        assert_eq!(
            found.found_by,
            FoundBy::Executable(copied.join("bin/lagoon"))
        );
        let found = Home::search(None, exe(&installed), &build).expect("installed");
        assert_eq!(found.dir, installed.join("share/lagoon"));
        let found = Home::search(Some(OsString::new()), exe(&bare), &build).expect("build");
        assert_eq!(
            (found.dir, found.found_by),
            (build.clone(), FoundBy::BuildTree)
        );
        let err = Home::search(None, exe(&bare), &bare).expect_err("nowhere");
        let VisionError::HomeNotFound { searched } = &err else {
            panic!("{err}");
        };
        assert!(
            searched.contains(&bare.join("bin")) && searched.contains(&bare),
            "{err}"
        );
        for dir in [copied, installed, build, bare] {
            std::fs::remove_dir_all(dir).expect("clean up");
        }
    }
}
