//! `lagoon paths`: which home, model, ONNX Runtime, calibration and font this binary uses,
//! how each was found, and whether it loads (the model through ONNX Runtime, the
//! calibration parsed, the font registered).

use std::path::{Path, PathBuf};

use clap::Args;
use lagoon::dock_log::font;
use lagoon_camera::home::Home;
use lagoon_camera::vision::Detector;
use lagoon_camera::vision::measurement::{CALIBRATION, MeasurementModel};
use lagoon_camera::vision::runtime::find_library;
use serde::Serialize;

#[derive(Args)]
pub struct PathsArgs {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// One thing the binary looks up at run time.
#[derive(Serialize)]
struct Found {
    what: &'static str,
    path: Option<PathBuf>,
    /// How it was found, e.g. `from LAGOON_HOME`.
    found_by: Option<String>,
    /// Why it cannot be used; `None` when it loads.
    error: Option<String>,
}

impl Found {
    fn new(what: &'static str, path: &Path, found_by: impl ToString) -> Self {
        Self {
            what,
            path: Some(path.to_path_buf()),
            found_by: Some(found_by.to_string()),
            error: None,
        }
    }

    fn missing(what: &'static str, error: impl ToString) -> Self {
        Self {
            what,
            path: None,
            found_by: None,
            error: Some(error.to_string()),
        }
    }

    /// `self`, failed with `result`'s error if it has one.
    fn checked<T, E: ToString>(mut self, result: Result<T, E>) -> Self {
        self.error = result.err().map(|e| e.to_string());
        self
    }
}

pub fn run(args: &PathsArgs) -> anyhow::Result<()> {
    let found = look_up();
    if args.json {
        println!("{}", serde_json::to_string(&found)?);
    } else {
        for f in &found {
            let path = f
                .path
                .as_ref()
                .map_or("-".into(), |p| p.display().to_string());
            let how = f
                .found_by
                .as_ref()
                .map_or(String::new(), |h| format!(" ({h})"));
            let state = f
                .error
                .as_ref()
                .map_or("ok".into(), |e| format!("not usable: {e}"));
            println!("{:<12} {path}{how}: {state}", f.what);
        }
    }
    let failed: Vec<&str> = found
        .iter()
        .filter(|f| f.error.is_some())
        .map(|f| f.what)
        .collect();
    anyhow::ensure!(failed.is_empty(), "not usable: {}", failed.join(", "));
    Ok(())
}

fn look_up() -> Vec<Found> {
    let home = match Home::locate() {
        Ok(home) => home,
        Err(e) => return vec![Found::missing("home", e)],
    };
    let mut found = vec![Found::new("home", &home.dir, &home.found_by)];
    let library = find_library(None, &home.dir);
    match &library {
        Ok(path) => {
            let how = if std::env::var_os("ORT_DYLIB_PATH").is_some_and(|v| Path::new(&v) == path) {
                "from ORT_DYLIB_PATH"
            } else if path.starts_with(&home.dir) {
                "in the home's .venv"
            } else {
                "beside the executable"
            };
            found.push(Found::new("onnxruntime", path, how));
        }
        Err(e) => found.push(Found::missing("onnxruntime", e)),
    }
    let model = Detector::default_model(&home.dir);
    let loaded = match &library {
        Ok(library) => Detector::load(&model, library, 1)
            .map(drop)
            .map_err(|e| e.to_string()),
        Err(_) => Err("ONNX Runtime is needed to load it".to_string()),
    };
    found.push(Found::new("model", &model, "in the home").checked(loaded));
    let calibration = home.join(CALIBRATION);
    found.push(
        Found::new("calibration", &calibration, "in the home")
            .checked(MeasurementModel::load(&calibration)),
    );
    found.push(match font::source() {
        Some((path, how)) => Found::new("font", path, how),
        None => Found::missing(
            "font",
            format!(
                "no DejaVu Sans found (set {} to a TrueType file); plots carry no text",
                font::FONT_VAR
            ),
        ),
    });
    found
}
