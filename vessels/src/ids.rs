//! Typed vessel ids: the `id` a scenario gives an aPad or aMussel, never its position in the
//! fleet's lists (as rapier's handles are not indices). In RON and JSON they are plain numbers.

use std::fmt;

use serde::{Deserialize, Serialize};

/// An aPad's scenario id (`ApadSpec::id`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ApadId(pub u32);

/// An aMussel's scenario id (`AmusselSpec::id`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct AmusselId(pub u32);

impl fmt::Display for ApadId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl fmt::Display for AmusselId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_plain_numbers_in_files_and_text() {
        assert_eq!(ron::to_string(&ApadId(7)).unwrap(), "7");
        assert_eq!(ron::from_str::<AmusselId>("12").unwrap(), AmusselId(12));
        assert_eq!(format!("{}/{}", ApadId(3), AmusselId(4)), "3/4");
    }
}
