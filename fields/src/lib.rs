//! Lagoon's validation vocabulary, shared by every crate's validators (a leaf crate: the
//! engine, vessels, camera, planner and the root all use it).
//!
//! - [`FieldError`]: a value a validator refuses — where it is, as a field path such as
//!   `apads[2].gains.kp`, and what was expected (with what was found);
//! - [`locate`]: the 1-based line and column of such a path in the RON text it was read
//!   from, so that a scenario file's error reads `file:line:column`.

mod locate;

pub use locate::locate;

use thiserror::Error;

/// A value a validator refuses: its field path (dot-separated names, `name[i]` for list
/// items, relative to what was validated) and what was expected, with what was found.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("`{path}`: expected {expected}")]
pub struct FieldError {
    /// Where the value is, e.g. `gains.kp`; [`FieldError::within`] and [`FieldError::at`]
    /// prefix the enclosing sections.
    pub path: String,
    /// What was expected, and what was found.
    pub expected: String,
}

impl FieldError {
    /// The error for the field at `path`.
    pub fn new(path: impl Into<String>, expected: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            expected: expected.into(),
        }
    }

    /// The same error seen from the section `section` that holds the field: `gains.kp`
    /// within `controller` is `controller.gains.kp`.
    #[must_use]
    pub fn within(self, section: &str) -> Self {
        Self {
            path: format!("{section}.{}", self.path),
            ..self
        }
    }

    /// The same error seen from the list `list` whose item `index` holds the field:
    /// `gains.kp` at `apads`, 2 is `apads[2].gains.kp`.
    #[must_use]
    pub fn at(self, list: &str, index: usize) -> Self {
        Self {
            path: format!("{list}[{index}].{}", self.path),
            ..self
        }
    }
}

/// `Err` for the field at `path` unless `ok`; `expected` is only built when it fails.
pub fn check(ok: bool, path: &str, expected: impl FnOnce() -> String) -> Result<(), FieldError> {
    if ok {
        Ok(())
    } else {
        Err(FieldError::new(path, expected()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_and_list_items_prefix_the_path() {
        let e = FieldError::new("kp", "a gain ≥ 0, got -1").within("gains");
        assert_eq!(e.path, "gains.kp");
        let e = e.at("apads", 2);
        assert_eq!(e.path, "apads[2].gains.kp");
        assert_eq!(
            e.to_string(),
            "`apads[2].gains.kp`: expected a gain ≥ 0, got -1"
        );
    }

    #[test]
    fn check_builds_the_expectation_only_when_it_fails() {
        assert_eq!(check(true, "x", || unreachable!()), Ok(()));
        assert_eq!(
            check(false, "x", || "a number".into()),
            Err(FieldError::new("x", "a number"))
        );
    }
}
