//! A measurement model of what the docking vision reports, for runs without rendering:
//! per sensor (RGB by day, IR at night) and source (the thresholder — hue/CLAHE or IR — and
//! the SSD detector), the probability that a cap in view is found, binned over horizontal
//! range, sun class and sea state; the position error of a find (bias and σ per axis,
//! normalised upright image units) per range bin; and the rate of false finds per frame with
//! where in the image they appear. Fitted by [`fit`] from the real renderer and the real
//! vision ([`crate::vision::docking::DockingVision`]) on rendered approaches, stored as JSON
//! (`assets/calibration/vision-measurement.json`), drawn from by [`ModelVision`].
//!
//! Misses come in runs (a cap behind a crest or in the glare stays there for a while): per
//! table, `memory_s` is the correlation time of one cap's hit/miss sequence, so a draw
//! `dt` after the last draw on the same cap leans towards that outcome by `exp(−dt/τ)`
//! (a two-state Markov chain whose stationary rate is still the bin's `p_detect`).
//!
//! A find **hits** a cap when its box centre lies inside the cap's projected box grown by
//! half its size on each side (at least [`HIT_MARGIN_MIN_PX`]); a find that hits no cap is
//! **false**. The false-find rate is conditional: `p_false` is the chance of a false find in
//! a frame where the source hit no cap, so a cap is found with exactly `p_detect`.

pub mod fit;
pub mod vision;

use lagoon_fields::FieldError;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::render::Sensor;
use crate::render::capture::CapView;

pub use vision::ModelVision;

/// Layout version of the calibration file.
pub const MODEL_VERSION: u32 = 2;
/// The committed calibration, relative to the repository root (or Lagoon's home).
pub const CALIBRATION: &str = "assets/calibration/vision-measurement.json";
/// Smallest margin (px) by which a cap's projected box is grown to decide a hit.
pub const HIT_MARGIN_MIN_PX: f32 = 8.0;
/// Columns (along `e_x`) of the grid that locates false finds.
pub const FALSE_GRID_X: usize = 4;
/// Rows (along `e_y`, over the region of interest `[−0.5, 1]`) of that grid.
pub const FALSE_GRID_Y: usize = 6;
/// Upper edge of the region of interest in normalised upright `e_y` (its far edge).
pub const ROI_TOP_E_Y: f64 = -0.5;

/// One of the two sources that feed the tracker.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The thresholder: hue/CLAHE on RGB frames, IR at night.
    Threshold,
    /// The SSD detector with its verifier.
    Detector,
}

/// The sun as the camera meets it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SunClass {
    /// Elevation at or above [`MeasurementModel::low_sun_below_deg`], behind or beside the camera.
    HighAway,
    /// High, within [`MeasurementModel::facing_within_deg`] of the optical axis' heading.
    HighFacing,
    /// Low sun, behind or beside the camera.
    LowAway,
    /// Low sun ahead: glint and glare.
    LowFacing,
    /// Sun below the horizon (the IR camera).
    Night,
}

impl SunClass {
    /// The classes a sensor's tables cover.
    pub fn of_sensor(sensor: Sensor) -> &'static [SunClass] {
        match sensor {
            Sensor::Rgb => &[
                SunClass::HighAway,
                SunClass::HighFacing,
                SunClass::LowAway,
                SunClass::LowFacing,
            ],
            Sensor::Ir => &[SunClass::Night],
        }
    }
}

/// The conditions of one frame that the model does not read off a [`CapView`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeasurementConditions {
    /// Significant wave height of the sea (m).
    pub hs_m: f32,
    /// Sun elevation above the horizon (degrees; negative at night).
    pub sun_elevation_deg: f32,
    /// The camera delivers black frames (a dropout): nothing is found, not even a false
    /// find, as the real vision finds nothing in a black frame.
    pub dark: bool,
}

/// One range bin of a table: the evidence and what was fitted from it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeBin {
    /// Frames with a cap in this bin in the region of interest and above water.
    pub frames: u32,
    /// Of those, frames where the source hit the cap.
    pub hits: u32,
    /// `hits / frames` (0 when `frames` is 0: no evidence, no find).
    pub p_detect: f64,
    /// Mean error of a hit's box centre from the cap-centre projection `[e_x, e_y]`
    /// (normalised upright units).
    pub bias: [f64; 2],
    /// Standard deviation of that error per axis (normalised upright units).
    pub sigma: [f64; 2],
}

/// False finds of a table: finds that hit no cap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FalseFinds {
    /// Frames where the source hit no cap.
    pub frames: u32,
    /// Of those, frames with a false find.
    pub false_finds: u32,
    /// `false_finds / frames`.
    pub p_false: f64,
    /// Where their centres fell: counts on a [`FALSE_GRID_X`] × [`FALSE_GRID_Y`] grid over
    /// `e_x ∈ [−1, 1]`, `e_y ∈ [−0.5, 1]`, row-major from the far (top) row.
    pub cells: Vec<u32>,
    /// Median box size of a false find `[width, height]` (raw-frame px).
    pub box_px: [f32; 2],
}

/// The model of one sensor and source in one sun class and sea-state class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    pub sensor: Sensor,
    pub source: Source,
    pub sun: SunClass,
    /// Index into the sea-state classes split by [`MeasurementModel::hs_edges_m`].
    pub hs_class: usize,
    /// One bin per interval of [`MeasurementModel::range_edges_m`].
    pub bins: Vec<RangeBin>,
    pub false_finds: FalseFinds,
    /// Mean score of a hit (1 for the thresholders).
    pub score: f32,
    /// The hit/miss sequence of one cap: its memory and the evidence.
    pub memory: Memory,
}

/// How long a cap's hit or miss is remembered: the correlation between the outcomes of
/// draws on the same cap `dt` apart is `exp(−dt / memory_s)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Memory {
    /// Pairs of consecutive frames with the same cap findable in both.
    pub pairs: u32,
    /// Mean time between the frames of a pair (s).
    pub mean_dt_s: f64,
    /// Correlation of the pairs' outcomes, each less its bin's `p_detect`.
    pub correlation: f64,
    /// Correlation time (s); 0 when the outcomes are taken as independent (a correlation
    /// within twice its standard error of none, or fewer than [`MIN_MEMORY_PAIRS`] pairs).
    pub memory_s: f64,
}

/// Fewest pairs from which a table's [`Memory`] is fitted.
pub const MIN_MEMORY_PAIRS: u32 = 30;

impl Memory {
    /// No memory: every draw independent.
    pub const NONE: Memory = Memory {
        pairs: 0,
        mean_dt_s: 0.0,
        correlation: 0.0,
        memory_s: 0.0,
    };

    /// Correlation of two draws on the same cap `dt_s` apart.
    pub fn rho(&self, dt_s: f64) -> f64 {
        if self.memory_s > 0.0 {
            (-dt_s.max(0.0) / self.memory_s).exp()
        } else {
            0.0
        }
    }

    /// The chance of a hit on a cap whose bin gives `p`, `dt_s` after a draw on it that
    /// hit or missed (`last: (dt_s, hit)`; `None`: never drawn on).
    pub fn p_hit(&self, p: f64, last: Option<(f64, bool)>) -> f64 {
        match last {
            Some((dt_s, hit)) => p + self.rho(dt_s) * (f64::from(u8::from(hit)) - p),
            None => p,
        }
    }
}

/// The whole calibration file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementModel {
    /// [`MODEL_VERSION`].
    pub version: u32,
    /// The command that made the file.
    pub command: String,
    /// Frames rendered to fit it.
    pub frames_rendered: u32,
    /// Edges of the horizontal range bins (m, increasing). A cap nearer than the first
    /// edge takes the first bin; beyond the last it is never found (no evidence).
    pub range_edges_m: Vec<f32>,
    /// Edges between sea-state classes (m of Hs, increasing): class `i` is Hs in
    /// `[edge[i−1], edge[i])`.
    pub hs_edges_m: Vec<f32>,
    /// A sun lower than this is low (degrees).
    pub low_sun_below_deg: f32,
    /// A sun within this of the optical axis' heading faces the camera (degrees).
    pub facing_within_deg: f32,
    /// One per sensor, source, sun class of the sensor and sea-state class.
    pub tables: Vec<Table>,
}

/// Why a calibration file could not be used.
#[derive(Debug, Error)]
pub enum MeasurementError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The file is not the model's JSON; `field` is where the parser stopped.
    #[error("{}: field `{field}`: {message}", path.display())]
    Parse {
        path: PathBuf,
        field: String,
        message: String,
    },
    /// A value is out of its range.
    #[error("{}: field `{field}`: expected {expected}", path.display())]
    Invalid {
        path: PathBuf,
        field: String,
        expected: String,
    },
}

impl MeasurementModel {
    /// Reads and validates a calibration file.
    pub fn load(path: &Path) -> Result<Self, MeasurementError> {
        let text = std::fs::read_to_string(path).map_err(|source| MeasurementError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text, path)
    }

    /// Parses and validates `text`; errors name `path` and the field.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, MeasurementError> {
        let model: Self = serde_json::from_str(text).map_err(|e| {
            let (message, field) = (e.to_string(), error_field(text, &e));
            MeasurementError::Parse {
                path: path.to_path_buf(),
                field: if field.is_empty() {
                    "(top)".into()
                } else {
                    field
                },
                message,
            }
        })?;
        model.validate().map_err(
            |FieldError {
                 path: field,
                 expected,
             }| MeasurementError::Invalid {
                path: path.to_path_buf(),
                field,
                expected,
            },
        )?;
        Ok(model)
    }

    /// Checks every value and that every table is there.
    pub fn validate(&self) -> Result<(), FieldError> {
        let bad = |f: String, e: &str| Err(FieldError::new(f, e));
        if self.version != MODEL_VERSION {
            return bad("version".into(), &format!("{MODEL_VERSION}"));
        }
        let increasing = |v: &[f32]| {
            v.windows(2).all(|w| w[0] < w[1]) && v.iter().all(|x| x.is_finite() && *x >= 0.0)
        };
        if self.range_edges_m.len() < 2 || !increasing(&self.range_edges_m) {
            return bad(
                "range_edges_m".into(),
                "at least two increasing ranges ≥ 0 m",
            );
        }
        if !increasing(&self.hs_edges_m) {
            return bad("hs_edges_m".into(), "increasing wave heights ≥ 0 m");
        }
        if !(0.0..=90.0).contains(&self.low_sun_below_deg) {
            return bad(
                "low_sun_below_deg".into(),
                "an elevation in [0, 90] degrees",
            );
        }
        if !(0.0..=180.0).contains(&self.facing_within_deg) {
            return bad("facing_within_deg".into(), "an angle in [0, 180] degrees");
        }
        let n_bins = self.range_edges_m.len() - 1;
        let n_hs = self.hs_edges_m.len() + 1;
        let probability = |p: f64| (0.0..=1.0).contains(&p);
        let sigma = |s: &[f64; 2]| s.iter().all(|v| v.is_finite() && *v >= 0.0);
        for (i, t) in self.tables.iter().enumerate() {
            let f = |name: &str| format!("tables[{i}].{name}");
            if !SunClass::of_sensor(t.sensor).contains(&t.sun) {
                return bad(
                    f("sun"),
                    &format!(
                        "a sun class of {:?}: {:?}",
                        t.sensor,
                        SunClass::of_sensor(t.sensor)
                    ),
                );
            }
            if t.hs_class >= n_hs {
                return bad(f("hs_class"), &format!("a class below {n_hs}"));
            }
            if t.bins.len() != n_bins {
                return bad(f("bins"), &format!("{n_bins} bins, one per range interval"));
            }
            for (j, b) in t.bins.iter().enumerate() {
                let g = |name: &str| f(&format!("bins[{j}].{name}"));
                if b.hits > b.frames {
                    return bad(g("hits"), "no more than frames");
                }
                if !probability(b.p_detect) {
                    return bad(g("p_detect"), "a probability in [0, 1]");
                }
                if !b.bias.iter().all(|v| v.is_finite()) {
                    return bad(g("bias"), "finite numbers");
                }
                if !sigma(&b.sigma) {
                    return bad(g("sigma"), "standard deviations ≥ 0");
                }
            }
            let ff = &t.false_finds;
            if ff.false_finds > ff.frames {
                return bad(f("false_finds.false_finds"), "no more than frames");
            }
            if !probability(ff.p_false) {
                return bad(f("false_finds.p_false"), "a probability in [0, 1]");
            }
            if ff.cells.len() != FALSE_GRID_X * FALSE_GRID_Y {
                return bad(
                    f("false_finds.cells"),
                    &format!("{} counts", FALSE_GRID_X * FALSE_GRID_Y),
                );
            }
            if ff.p_false > 0.0 && ff.cells.iter().all(|&c| c == 0) {
                return bad(
                    f("false_finds.cells"),
                    "where the false finds fell (p_false > 0)",
                );
            }
            if !ff.box_px.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return bad(f("false_finds.box_px"), "sizes ≥ 0 px");
            }
            if !(0.0..=1.0).contains(&t.score) {
                return bad(f("score"), "a score in [0, 1]");
            }
            let m = &t.memory;
            if !(m.mean_dt_s.is_finite() && m.mean_dt_s >= 0.0) {
                return bad(f("memory.mean_dt_s"), "a time ≥ 0 s");
            }
            if !(-1.0..=1.0).contains(&m.correlation) {
                return bad(f("memory.correlation"), "a correlation in [−1, 1]");
            }
            if !(m.memory_s.is_finite() && m.memory_s >= 0.0) {
                return bad(f("memory.memory_s"), "a time ≥ 0 s");
            }
            let dup = self.tables[..i].iter().any(|o| {
                (o.sensor, o.source, o.sun, o.hs_class) == (t.sensor, t.source, t.sun, t.hs_class)
            });
            if dup {
                return bad(
                    f("sun"),
                    "one table per sensor, source, sun class and hs class",
                );
            }
        }
        for sensor in [Sensor::Rgb, Sensor::Ir] {
            for source in [Source::Threshold, Source::Detector] {
                for &sun in SunClass::of_sensor(sensor) {
                    for hs in 0..n_hs {
                        if self.table(sensor, source, sun, hs).is_none() {
                            return bad(
                                "tables".into(),
                                &format!("a table for {sensor:?} {source:?} {sun:?} hs_class {hs}"),
                            );
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The table of `sensor` and `source` in `sun` and sea-state class `hs_class`.
    pub fn table(
        &self,
        sensor: Sensor,
        source: Source,
        sun: SunClass,
        hs_class: usize,
    ) -> Option<&Table> {
        self.tables
            .iter()
            .find(|t| (t.sensor, t.source, t.sun, t.hs_class) == (sensor, source, sun, hs_class))
    }

    /// The sea-state class of a significant wave height (m).
    pub fn hs_class(&self, hs_m: f32) -> usize {
        self.hs_edges_m.iter().filter(|&&e| hs_m >= e).count()
    }

    /// The sun class of a frame of `sensor`: the IR camera works at night, RGB by day
    /// (`sun_offset_rad` as in [`CapView::sun_offset_rad`]).
    pub fn sun_class(
        &self,
        sensor: Sensor,
        sun_elevation_deg: f32,
        sun_offset_rad: f32,
    ) -> SunClass {
        if sensor == Sensor::Ir {
            return SunClass::Night;
        }
        let low = sun_elevation_deg < self.low_sun_below_deg;
        let facing = sun_offset_rad.abs().to_degrees() < self.facing_within_deg;
        match (low, facing) {
            (false, false) => SunClass::HighAway,
            (false, true) => SunClass::HighFacing,
            (true, false) => SunClass::LowAway,
            (true, true) => SunClass::LowFacing,
        }
    }

    /// The range bin of a horizontal range (m): nearer than the first edge, the first;
    /// `None` at or beyond the last edge.
    pub fn range_bin(&self, range_m: f32) -> Option<usize> {
        let last = *self.range_edges_m.last()?;
        // A NaN range is beyond every edge too.
        if range_m.partial_cmp(&last) != Some(std::cmp::Ordering::Less) {
            return None;
        }
        Some(
            self.range_edges_m[1..]
                .iter()
                .position(|&e| range_m < e)
                .unwrap_or(0),
        )
    }

    /// Whether the model can ever find `cap`: its centre inside the region of interest and
    /// the cap above water (false finds aside).
    pub fn findable(cap: &CapView) -> bool {
        cap.in_roi && cap.above_water && cap.centre.is_some() && cap.projected_bbox_px.is_some()
    }
}

/// The path of the field a serde_json error on `text` is about.
fn error_field(text: &str, e: &serde_json::Error) -> String {
    let offset = byte_offset(text, e.line(), e.column());
    let field = json_path_at(text, offset);
    // serde reports a missing field at the end of the object that lacks it: before its `}`
    // the path still ends at the object's last key.
    if e.to_string().starts_with("missing field") && !text[..offset].trim_end().ends_with('}') {
        parent(&field)
    } else {
        field
    }
}

/// The 0-based byte offset of serde_json's 1-based `line` and `column`.
fn byte_offset(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
}

/// The path (`tables[2].bins[0].frames`) of the JSON value being read at byte `offset`.
fn json_path_at(text: &str, offset: usize) -> String {
    enum Level {
        Object(Option<String>),
        Array(usize),
    }
    let mut stack: Vec<Level> = Vec::new();
    let bytes = text.as_bytes();
    let (mut i, mut key_next) = (0, false);
    while i < offset.min(bytes.len()) {
        match bytes[i] {
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                if key_next && let Some(Level::Object(key)) = stack.last_mut() {
                    *key = Some(text[start..i.min(text.len())].to_string());
                    key_next = false;
                }
            }
            b'{' => {
                stack.push(Level::Object(None));
                key_next = true;
            }
            b'[' => stack.push(Level::Array(0)),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Level::Array(n)) => *n += 1,
                Some(Level::Object(_)) => key_next = true,
                None => {}
            },
            _ => {}
        }
        i += 1;
    }
    let mut path = String::new();
    for level in &stack {
        match level {
            Level::Object(Some(k)) => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Level::Object(None) => {}
            Level::Array(n) => path.push_str(&format!("[{n}]")),
        }
    }
    path
}

/// `a.b[2].c` → `a.b[2]`, `a` → ``.
fn parent(path: &str) -> String {
    path.rfind(['.', '['])
        .map_or_else(String::new, |i| path[..i].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_paths_name_the_field() {
        let text = "{\n  \"a\": 1,\n  \"t\": [\n    {\"b\": [1, 2]},\n    {\"c\": \"x\"}\n  ]\n}";
        let at = |needle: &str| json_path_at(text, text.find(needle).unwrap() + needle.len());
        assert_eq!(at("\"a\": 1"), "a");
        assert_eq!(at("[1, 2"), "t[0].b[1]");
        assert_eq!(at("\"c\": \"x\""), "t[1].c");
        assert_eq!(parent("t[1].c"), "t[1]");
        assert_eq!(parent("a"), "");
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        x: f64,
        y: f64,
    }

    #[derive(Debug, Deserialize)]
    #[allow(dead_code)]
    struct Outer {
        items: Vec<Inner>,
    }

    fn field_of(text: &str) -> String {
        error_field(text, &serde_json::from_str::<Outer>(text).unwrap_err())
    }

    #[test]
    fn serde_errors_are_placed_on_their_field() {
        let pretty = |s: &str| {
            serde_json::to_string_pretty(&serde_json::from_str::<serde_json::Value>(s).unwrap())
                .unwrap()
        };
        assert_eq!(
            field_of(&pretty(
                r#"{"items": [{"x": 1, "y": 2}, {"x": "a", "y": 2}]}"#
            )),
            "items[1].x"
        );
        assert_eq!(
            field_of(&pretty(r#"{"items": [{"x": 1, "y": 2}, {"x": 1}]}"#)),
            "items[1]"
        );
        assert_eq!(
            field_of(&pretty(r#"{"items": [{"x": 1, "y": 2, "z": 3}]}"#)),
            "items[0].z"
        );
        assert_eq!(
            field_of(&pretty(r#"{"items": [{"y": 2, "x": 1}, {"y": 1}]}"#)),
            "items[1]"
        );
    }
}
