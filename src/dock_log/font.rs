//! Text for the plots and the contact sheet: DejaVu Sans, registered with plotters at run
//! time. Looked up in order: `LAGOON_FONT` (a TrueType file), `assets/fonts/DejaVuSans.ttf`
//! under Lagoon's home ([`lagoon_camera::home`]), where Debian (`fonts-dejavu-core`,
//! installed by `scripts/setup.sh`), Fedora and Arch install it, then what fontconfig's
//! `fc-match` names. Without one the outputs carry no text, only the colours the README
//! lists; `lagoon paths` says which file is used.

use std::path::PathBuf;
use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

/// The environment variable naming the font file.
pub const FONT_VAR: &str = "LAGOON_FONT";

/// Where distributions install DejaVu Sans: Debian and Ubuntu, Fedora, Arch.
const SYSTEM_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// plotters' family name the font is registered under.
pub const FAMILY: &str = "sans-serif";

/// The font file in use and how it was found, e.g. `from LAGOON_FONT`; `None` when text
/// cannot be drawn. The first call reads the font and registers it (its bytes live for the
/// rest of the process, as plotters requires).
pub fn source() -> Option<&'static (PathBuf, String)> {
    static REGISTERED: OnceLock<Option<(PathBuf, String)>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            candidates().find(|(path, _)| {
                std::fs::read(path).is_ok_and(|bytes| {
                    register_font(FAMILY, FontStyle::Normal, bytes.leak()).is_ok()
                })
            })
        })
        .as_ref()
}

/// Whether text can be drawn (see [`source`]).
pub fn available() -> bool {
    source().is_some()
}

/// Font files to try, in order, each with how it was found; fontconfig is asked only when
/// the others fail. A `LAGOON_FONT` that cannot be used is not replaced by another.
fn candidates() -> Box<dyn Iterator<Item = (PathBuf, String)>> {
    if let Some(path) = std::env::var_os(FONT_VAR).filter(|v| !v.is_empty()) {
        return Box::new(std::iter::once((path.into(), format!("from {FONT_VAR}"))));
    }
    let home = lagoon_camera::home::Home::locate().ok().map(|home| {
        (
            home.join("assets/fonts/DejaVuSans.ttf"),
            "in Lagoon's home".into(),
        )
    });
    let system = SYSTEM_PATHS
        .iter()
        .map(|p| (PathBuf::from(p), "a system font".into()));
    let fontconfig = std::iter::once_with(|| {
        std::process::Command::new("fc-match")
            .args(["--format=%{file}", "DejaVu Sans"])
            .output()
            .ok()
            .filter(|out| out.status.success() && !out.stdout.is_empty())
            .map(|out| {
                (
                    PathBuf::from(String::from_utf8_lossy(&out.stdout).into_owned()),
                    "named by fontconfig".into(),
                )
            })
    })
    .flatten();
    Box::new(home.into_iter().chain(system).chain(fontconfig))
}
