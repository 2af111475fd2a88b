//! `samples.csv`: one row per camera tick of a docking attempt (every [`LoopSample`]).
//! README.md ("`samples.csv`") documents the columns for users.

use std::io;
use std::path::Path;

use super::DockLogError;
use crate::closed_loop::LoopSample;
use crate::output::CsvFile;

/// The columns of `samples.csv`, in order. Empty fields mean "none this tick".
///
/// | column | unit, format |
/// |---|---|
/// | `time_s` | simulated time of the tick (s, 2 decimals) |
/// | `x_m`, `y_m` | aPad position, world ENU, ground truth (m, 4 decimals) |
/// | `heading_rad` | aPad heading from east counter-clockwise, ground truth (rad, 4 decimals) |
/// | `phase` | controller phase after the tick: `Idle`, `Transit`, `Pan`, `Search`, `Approach`, `Grasp`, `Docked`, `Undock`, `Failed(Timeout)`, `Failed(MissedGrasp)` |
/// | `sensor` | camera docked with: `Rgb` by day, `Ir` at night |
/// | `threshold_ex`, `threshold_ey` | thresholder's find (hue/CLAHE or IR), normalised upright image coordinates (−1..1, x right, y down; 4 decimals); empty when none |
/// | `detector_ex`, `detector_ey` | detector's best find, same coordinates; empty when none or no detector |
/// | `tracked_ex`, `tracked_ey` | fused tracker's position, same coordinates; empty when not tracking |
/// | `u_ref_m_s`, `v_ref_m_s`, `r_ref_rad_s` | controller's body-frame speed reference: surge, sway (m/s), yaw rate (rad/s), 4 decimals; empty = hold position |
/// | `shutter_closing` | the chosen dock's shutter commanded closed: `1`, else `0` |
/// | `amussel_x_m`, `amussel_y_m` | nearest aMussel's position, world ENU, ground truth (m, 4 decimals) |
/// | `amussel_distance_m` | its horizontal distance from the aPad, ground truth (m, 3 decimals) |
pub const SAMPLE_COLUMNS: [&str; 19] = [
    "time_s",
    "x_m",
    "y_m",
    "heading_rad",
    "phase",
    "sensor",
    "threshold_ex",
    "threshold_ey",
    "detector_ex",
    "detector_ey",
    "tracked_ex",
    "tracked_ey",
    "u_ref_m_s",
    "v_ref_m_s",
    "r_ref_rad_s",
    "shutter_closing",
    "amussel_x_m",
    "amussel_y_m",
    "amussel_distance_m",
];

/// The row of `sample`, one field per [`SAMPLE_COLUMNS`] entry.
pub fn sample_row(s: &LoopSample) -> [String; SAMPLE_COLUMNS.len()] {
    let offset =
        |v: Option<[f64; 2]>, i: usize| v.map_or(String::new(), |e| format!("{:.4}", e[i]));
    let nu = |i: usize| {
        s.command
            .nu_ref
            .map_or(String::new(), |e| format!("{:.4}", e[i]))
    };
    [
        format!("{:.2}", s.time_s),
        format!("{:.4}", s.truth.apad_m[0]),
        format!("{:.4}", s.truth.apad_m[1]),
        format!("{:.4}", s.truth.heading_rad),
        format!("{:?}", s.phase),
        format!("{:?}", s.sensor),
        offset(s.vision.threshold, 0),
        offset(s.vision.threshold, 1),
        offset(s.vision.detector, 0),
        offset(s.vision.detector, 1),
        offset(s.vision.tracked, 0),
        offset(s.vision.tracked, 1),
        nu(0),
        nu(1),
        nu(2),
        u8::from(s.command.shutter_closing).to_string(),
        format!("{:.4}", s.truth.nearest_amussel_m[0]),
        format!("{:.4}", s.truth.nearest_amussel_m[1]),
        format!("{:.3}", s.truth.nearest_amussel_distance_m),
    ]
}

/// Writes `samples.csv` at `path` (atomically): the header, then one row per sample.
pub fn write_samples(path: &Path, samples: &[LoopSample]) -> Result<(), DockLogError> {
    let write = || -> io::Result<()> {
        let mut csv = CsvFile::create(path, SAMPLE_COLUMNS)?;
        for s in samples {
            csv.record(sample_row(s))?;
        }
        csv.commit()
    };
    write().map_err(DockLogError::io(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dock_log::tests::sample;
    use lagoon_camera::render::Sensor;
    use lagoon_vessels::docking::{Failure, Phase};

    #[test]
    fn a_row_formats_every_column() {
        let mut s = sample(1.25);
        assert_eq!(
            sample_row(&s).join(","),
            "1.25,0.1250,0.0000,0.3000,Approach,Rgb,-0.1000,0.0000,-0.0900,0.0100,-0.0950,0.0050,\
             0.2000,0.0000,0.0500,0,2.0000,1.0000,1.875"
        );
        s.vision.detector = None;
        s.sensor = Sensor::Ir;
        s.phase = Phase::Failed(Failure::Timeout);
        s.command.shutter_closing = true;
        s.command.nu_ref = None;
        assert_eq!(
            sample_row(&s).join(","),
            "1.25,0.1250,0.0000,0.3000,Failed(Timeout),Ir,-0.1000,0.0000,,,-0.0950,0.0050,\
             ,,,1,2.0000,1.0000,1.875"
        );
    }
}
