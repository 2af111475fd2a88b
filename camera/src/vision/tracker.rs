//! The fusion tracker (thesis §2.5.6): the [`Ekf`] fed with fused hue and detector
//! measurements at a fixed rate, wrapped in the four heuristics:
//!
//! 1. measurements taken while the pan mechanism moves are ignored;
//! 2. outputs outside the region of interest [−1, 1] (either axis) are discarded;
//! 3. it outputs only after N consecutive steps with a detection (6 calm, 3 turbulent);
//! 4. after more than 3 s without measurements it is flushed and starts again.
//!
//! A fifth, Lagoon's own: when both sources report positions more than
//! [`TrackerParams::disagreement_gate`] apart (either axis), one of them has found something
//! else (a red buoy, a glint); the one nearer the filter's prediction is kept, the detector
//! when there is no prediction yet. SPEC §3's variances (ζ ≥ 0.075 against box-centre errors
//! of ≈ 0.005) are far too wide to reject such a blob on their own.
//!
//! A pure struct: time is the `time_s` of each [`TrackerInput`]; nothing reads a clock.

use lagoon_vessels::docking::ParameterSet;

use super::ekf::{Ekf, EkfParams, Measurement};
use super::fusion::fuse;

/// The tracker's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// The estimator's noise settings.
    pub ekf: EkfParams,
    /// Consecutive steps with a detection before the tracker outputs (6 calm, 3 turbulent).
    pub consecutive_detections: u32,
    /// Seconds without a measurement after which the filter is flushed (s). Default 3.
    pub flush_after_s: f64,
    /// Largest per-axis difference between the two sources' positions that fuses them
    /// (normalised units). Default 0.1 (≈ 24 raw px), twenty times their usual disagreement.
    pub disagreement_gate: f64,
}

impl TrackerParams {
    /// Table 2.2's calm-water setting: 6 consecutive detections.
    pub fn calm() -> Self {
        Self {
            ekf: EkfParams::default(),
            consecutive_detections: 6,
            flush_after_s: 3.0,
            disagreement_gate: 0.1,
        }
    }

    /// Table 2.2's turbulent-water setting: 3 consecutive detections.
    pub fn turbulent() -> Self {
        Self {
            consecutive_detections: 3,
            ..Self::calm()
        }
    }

    /// The row of Table 2.2's `set` (its consecutive-detections count).
    pub fn for_set(set: ParameterSet) -> Self {
        match set {
            ParameterSet::Calm => Self::calm(),
            ParameterSet::Turbulent => Self::turbulent(),
        }
    }
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self::calm()
    }
}

/// What the tracker receives at one step (the thesis runs it at 10 Hz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerInput {
    /// Time of this step (s); non-decreasing across calls.
    pub time_s: f64,
    /// Whether the pan mechanism is rotating the Kinect.
    pub pan_moving: bool,
    /// The hue thresholder's measurement, if it found a cap.
    pub hue: Option<Measurement>,
    /// The detector's measurement, if it found a cap.
    pub detector: Option<Measurement>,
}

/// The tracked cap position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerOutput {
    /// `[ê_x, ê_y]` (normalised upright image coordinates, y down).
    pub position: [f64; 2],
    /// `[v_x, v_y]` (units/s).
    pub velocity: [f64; 2],
    /// Position variances `[P_xx, P_yy]` (units²).
    pub variance: [f64; 2],
}

/// The fusion tracker.
#[derive(Clone, Debug, PartialEq)]
pub struct Tracker {
    params: TrackerParams,
    filter: Option<Ekf>,
    /// Time of the filter's state (s).
    state_time_s: f64,
    /// Time of the last measurement used (s).
    last_measurement_s: f64,
    /// Consecutive steps with a detection.
    streak: u32,
    /// Whether the streak reached [`TrackerParams::consecutive_detections`] since the last flush.
    confirmed: bool,
}

impl Tracker {
    /// An empty tracker.
    pub fn new(params: TrackerParams) -> Self {
        Self {
            params,
            filter: None,
            state_time_s: 0.0,
            last_measurement_s: 0.0,
            streak: 0,
            confirmed: false,
        }
    }

    /// Whether the filter holds a state (it has had a measurement since the last flush).
    pub fn is_tracking(&self) -> bool {
        self.filter.is_some()
    }

    /// Consecutive steps with a detection so far.
    pub fn streak(&self) -> u32 {
        self.streak
    }

    /// Forgets the state: the next measurement starts a new track.
    pub fn flush(&mut self) {
        self.filter = None;
        self.streak = 0;
        self.confirmed = false;
    }

    /// The measurements of `input` to fuse: both, or the one the disagreement gate keeps.
    fn agreeing<'a>(
        &self,
        input: &'a TrackerInput,
    ) -> (Option<&'a Measurement>, Option<&'a Measurement>) {
        let (Some(hue), Some(detector)) = (&input.hue, &input.detector) else {
            return (input.hue.as_ref(), input.detector.as_ref());
        };
        let apart = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
        if apart(&hue.e, &detector.e) <= self.params.disagreement_gate {
            return (Some(hue), Some(detector));
        }
        let Some(f) = &self.filter else {
            return (None, Some(detector));
        };
        let x = f.state();
        let dt = input.time_s - self.state_time_s;
        let predicted = [x[0] + x[2] * dt, x[1] + x[3] * dt];
        if apart(&hue.e, &predicted) < apart(&detector.e, &predicted) {
            (Some(hue), None)
        } else {
            (None, Some(detector))
        }
    }

    /// Advances to `input.time_s`, fuses and applies its measurements, and returns the
    /// estimate when the heuristics allow one.
    pub fn step(&mut self, input: &TrackerInput) -> Option<TrackerOutput> {
        let measurement = if input.pan_moving {
            None
        } else {
            let (hue, detector) = self.agreeing(input);
            fuse(hue, detector)
        };
        if self.filter.is_some()
            && input.time_s - self.last_measurement_s > self.params.flush_after_s
        {
            self.flush();
        }
        match measurement {
            Some(z) => {
                self.streak = self.streak.saturating_add(1);
                self.last_measurement_s = input.time_s;
                match &mut self.filter {
                    Some(f) => {
                        f.predict(input.time_s - self.state_time_s);
                        f.update(&z);
                    }
                    None => self.filter = Some(Ekf::new(self.params.ekf, &z)),
                }
                self.state_time_s = input.time_s;
            }
            None => {
                self.streak = 0;
                if let Some(f) = &mut self.filter {
                    f.predict(input.time_s - self.state_time_s);
                    self.state_time_s = input.time_s;
                }
            }
        }
        if self.streak >= self.params.consecutive_detections {
            self.confirmed = true;
        }
        let f = self.filter.as_ref().filter(|_| self.confirmed)?;
        let x = f.state();
        let in_roi = x[..2].iter().all(|c| (-1.0..=1.0).contains(c));
        let p = f.covariance();
        in_roi.then_some(TrackerOutput {
            position: [x[0], x[1]],
            velocity: [x[2], x[3]],
            variance: [p[(0, 0)], p[(1, 1)]],
        })
    }
}
