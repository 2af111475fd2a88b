//! Text for the plots and the contact sheet: DejaVu Sans from Debian's `fonts-dejavu-core`
//! (installed by `scripts/setup.sh`), registered with plotters at run time. Without the file
//! the outputs carry no text, only the colours the README lists.

use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

/// Where Debian installs DejaVu Sans.
const DEJAVU_SANS: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// plotters' family name the font is registered under.
pub const FAMILY: &str = "sans-serif";

/// Whether text can be drawn. The first call reads the font and registers it (its bytes
/// live for the rest of the process, as plotters requires).
pub fn available() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        std::fs::read(DEJAVU_SANS)
            .is_ok_and(|bytes| register_font(FAMILY, FontStyle::Normal, bytes.leak()).is_ok())
    })
}
