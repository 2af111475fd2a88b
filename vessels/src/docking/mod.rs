//! The visual-servoing docking controller (SPEC §2, thesis §2.5, Fig. 2.13): a pure state
//! machine with explicit time that turns the tracked cap position `ê = (ê_x, ê_y)` into
//! body-frame speed references, shutter and pan commands. It sees the tracker's output
//! only — never ground truth.
//!
//! Image coordinates: scaled to `[−1, 1]`, origin at the image centre, x to the right,
//! y **down**, after the sideways mount has been rotated out.
//!
//! References (eqs. 2.6–2.9), with the yaw sign converted to Lagoon's z-up body frame (a
//! cap to the right of the image centre lies clockwise of the dock axis, so the hull must
//! turn clockwise, `r < 0`):
//!
//! ```text
//! u_ref = k1 · exp(−ê_x² / (2σ²))
//! r_ref = −k2 · tanh(a · ê_x)
//! [u v]_ref = R(α) [u_ref 0]ᵀ,   α = i_dock · π/2
//! ```

pub mod transit;

use lagoon_engine::angles::wrap_pi;
use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::docks::ShutterCommand;
use crate::primitives::dock_speed_reference;

/// Which of Table 2.2's parameter sets a docking uses (a scenario's `docking_parameters`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParameterSet {
    #[default]
    Calm,
    Turbulent,
}

impl ParameterSet {
    /// The controller's parameters.
    pub fn docking(self) -> DockingParams {
        match self {
            Self::Calm => DockingParams::calm(),
            Self::Turbulent => DockingParams::turbulent(),
        }
    }

    /// The set's name on the command line and in logs: `calm` or `turbulent`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Calm => "calm",
            Self::Turbulent => "turbulent",
        }
    }
}

impl std::str::FromStr for ParameterSet {
    type Err = String;

    /// `calm` or `turbulent`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "calm" => Ok(Self::Calm),
            "turbulent" => Ok(Self::Turbulent),
            _ => Err(format!("expected `calm` or `turbulent`, got `{s}`")),
        }
    }
}

/// A cap last tracked below this image y has left the view towards the slot.
const GRASP_BOTTOM_Y: f32 = 0.85;
/// How long a final approach goes on blind after the cap left the view that way (s).
const GRASP_BLIND_S: f64 = 3.0;

/// A search turn lasts this many times a turn at the reference rate (the hull's yaw
/// lags its reference).
const SEARCH_TURN_MARGIN: f32 = 1.2;

/// Transit ends once the dock axis points within this of the target's bearing (rad).
const TRANSIT_ALIGNED_RAD: f32 = 0.15;
/// Transit ends within this of its last goal (m).
const TRANSIT_ARRIVED_M: f32 = 0.4;
/// Gains of the transit: yaw towards the target (1/s), speed towards the goal (1/s).
const TRANSIT_YAW_GAIN_1_S: f32 = 1.0;
const TRANSIT_SPEED_GAIN_1_S: f32 = 0.5;

/// Controller parameters (Table 2.2 plus the timing Lagoon needs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DockingParams {
    /// Peak approach speed `k1` (m/s).
    pub k1_m_s: f32,
    /// Peak yaw rate `k2` (rad/s).
    pub k2_rad_s: f32,
    /// Width `σ` of the speed bell in image x (normalised image units).
    pub sigma: f32,
    /// Steepness `a` of the yaw-rate tanh.
    pub a: f32,
    /// Yaw rate while searching (rad/s).
    pub search_yaw_rate_rad_s: f32,
    /// Image y (normalised, down positive) past which the final approach (Grasp) starts:
    /// 25 % of the image height from the bottom edge is y = 0.5 (the thesis' threshold).
    pub grasp_threshold_y: f32,
    /// Time in Approach before a find at the grasp threshold counts (s). *Lagoon*: a cap
    /// comes down the image as the hull closes in; one that appears there at once is glint.
    pub grasp_min_approach_s: f32,
    /// Image y above which a final approach whose shutter has not started closing goes back
    /// to Approach: the cap is far again (a false find, a wave). *Lagoon*
    pub grasp_abort_y: f32,
    /// Approach speed of the final approach (m/s).
    pub grasp_speed_m_s: f32,
    /// Time allowed from the start of the final approach to a confirmed capture (s).
    pub grasp_timeout_s: f32,
    /// Backing-away speed while undocking (m/s) and its duration (s).
    pub undock_speed_m_s: f32,
    pub undock_time_s: f32,
    /// Give up after this long without docking (s).
    pub timeout_s: f32,
    /// Transit towards a reported position: speed through the water (m/s), and the range
    /// from the target at which docking proper (Pan, Search) starts (m). *Lagoon*: inside
    /// the ROI's ≈ 6 m.
    pub transit_speed_m_s: f32,
    pub transit_stop_m: f32,
    /// How many times a docking that began with a transit goes back to transit (a new
    /// plan from the reported position, [`transit::TransitPlan::reapproach`]) after a
    /// whole search turn without a find. *Lagoon*: the original's glare failure is a
    /// search that never sees the cap; approaching again from another side ends it.
    #[serde(default = "default_reapproaches")]
    pub reapproaches: u32,
}

fn default_reapproaches() -> u32 {
    1
}

impl DockingParams {
    /// The calm-water set of Table 2.2.
    pub fn calm() -> Self {
        Self {
            k1_m_s: 0.25,
            k2_rad_s: 0.35,
            sigma: 0.245,
            a: 1.0,
            search_yaw_rate_rad_s: 0.3,
            grasp_threshold_y: 0.5,
            grasp_min_approach_s: 1.0,
            grasp_abort_y: 0.2,
            grasp_speed_m_s: 0.1,
            grasp_timeout_s: 8.0,
            undock_speed_m_s: 0.15,
            undock_time_s: 6.0,
            timeout_s: 180.0,
            transit_speed_m_s: 0.4,
            transit_stop_m: 4.0,
            reapproaches: default_reapproaches(),
        }
    }

    /// The turbulent-water set of Table 2.2.
    pub fn turbulent() -> Self {
        Self {
            k1_m_s: 0.3,
            k2_rad_s: 0.4,
            sigma: 0.35,
            search_yaw_rate_rad_s: 0.4,
            // *Lagoon*: waves toss the cap in and out of view; a brisker final approach
            // reaches the slot before the chop carries it off.
            grasp_speed_m_s: 0.25,
            ..Self::calm()
        }
    }

    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("k1_m_s", self.k1_m_s),
            ("k2_rad_s", self.k2_rad_s),
            ("sigma", self.sigma),
            ("a", self.a),
            ("search_yaw_rate_rad_s", self.search_yaw_rate_rad_s),
            ("grasp_timeout_s", self.grasp_timeout_s),
            ("grasp_min_approach_s", self.grasp_min_approach_s),
            ("undock_time_s", self.undock_time_s),
            ("timeout_s", self.timeout_s),
            ("transit_stop_m", self.transit_stop_m),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(
                    field,
                    format!("a positive number, got {v}"),
                ));
            }
        }
        for (field, v) in [
            ("grasp_speed_m_s", self.grasp_speed_m_s),
            ("undock_speed_m_s", self.undock_speed_m_s),
            ("transit_speed_m_s", self.transit_speed_m_s),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(FieldError::new(
                    field,
                    format!("a speed in [0, 1] m/s, got {v}"),
                ));
            }
        }
        for (field, v) in [
            ("grasp_threshold_y", self.grasp_threshold_y),
            ("grasp_abort_y", self.grasp_abort_y),
        ] {
            if !(v.is_finite() && (-1.0..=1.0).contains(&v)) {
                return Err(FieldError::new(
                    field,
                    format!("an image y in [−1, 1], got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Surge reference `u_ref(ê_x)` (m/s), eq. 2.6.
    pub fn surge_m_s(&self, e_x: f32) -> f32 {
        self.k1_m_s * (-e_x * e_x / (2.0 * self.sigma * self.sigma)).exp()
    }

    /// One whole search turn at `search_yaw_rate_rad_s`, with [`SEARCH_TURN_MARGIN`] for
    /// the hull to spin up (s).
    pub fn search_turn_s(&self) -> f32 {
        std::f32::consts::TAU / self.search_yaw_rate_rad_s * SEARCH_TURN_MARGIN
    }

    /// Yaw-rate reference `r_ref(ê_x)` (rad/s, z up), eq. 2.7 with Lagoon's sign.
    pub fn yaw_rate_rad_s(&self, e_x: f32) -> f32 {
        -self.k2_rad_s * (self.a * e_x).tanh()
    }
}

/// Where the controller is in Fig. 2.13.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Phase {
    /// Holding position; nothing to dock.
    Idle,
    /// Heading for the target's reported position, the chosen dock turned towards it.
    Transit,
    /// Turning the Kinect to look over the chosen dock.
    Pan,
    /// Rotating in place until the tracker reports a cap.
    Search,
    /// Visual servoing towards the cap.
    Approach,
    /// Final approach at grasp speed; the shutter closes once the slot sensor sees the
    /// aMussel in the slot. *Lagoon*: the thesis closes at the grasp threshold; Lagoon's
    /// assumed mount sees the cap there still ≈ 0.5 m out, beyond the arm's 0.18 m reach.
    Grasp,
    /// Captured and locked: charging may start.
    Docked,
    /// Shutter open, backing away.
    Undock,
    /// Gave up.
    Failed(Failure),
}

/// Why a docking attempt ended without a capture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Failure {
    /// `timeout_s` passed.
    Timeout,
    /// The shutter closed but the slot sensor never confirmed a capture.
    MissedGrasp,
}

/// What the controller knows each tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Simulation time (s).
    pub time_s: f64,
    /// Tracked cap position `ê` (normalised image coordinates), `None` when the tracker
    /// outputs nothing.
    pub target: Option<[f32; 2]>,
    /// The pan mechanism is still moving.
    pub pan_moving: bool,
    /// The chosen dock's slot sensor sees an aMussel in the slot.
    pub in_slot: bool,
    /// The chosen dock's slot sensor reports a latched capture.
    pub captured: bool,
    /// Where to go before docking proper, from the target's reported position (see
    /// [`crate::transit`]); `None` when nothing was reported.
    pub transit: Option<TransitGoal>,
}

/// The transit's current goal and the reported target, relative to the aPad (from its
/// navigation estimate): ranges (m) and bearings from the bow (rad, CCW).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransitGoal {
    pub goal_range_m: f32,
    pub goal_bearing_rad: f32,
    pub target_bearing_rad: f32,
    /// The goal is the last one: docking proper starts there.
    pub last: bool,
}

/// What the controller asks of the vessel this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Body-frame speed reference `[u v r]` (m/s, m/s, rad/s); `None` = hold position.
    pub nu_ref: Option<[f32; 3]>,
    /// Shutter command for the chosen dock.
    pub shutter: ShutterCommand,
}

/// One entry of the phase timeline.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PhaseChange {
    pub time_s: f64,
    pub phase: Phase,
}

/// The docking state machine for one aPad and one chosen dock.
#[derive(Clone, Debug)]
pub struct DockingController {
    params: DockingParams,
    dock: usize,
    phase: Phase,
    started_s: Option<f64>,
    phase_since_s: f64,
    /// The shutter has been told to close in this Grasp (latched until the phase ends).
    closing: bool,
    /// When and where (image y) the target was last tracked.
    last_seen: Option<(f64, f32)>,
    /// Transits begun again after a fruitless search turn, and how many more may be.
    reapproaches: u32,
    reapproaches_left: u32,
    timeline: Vec<PhaseChange>,
}

impl DockingController {
    /// An idle controller for `dock` (0..3).
    pub fn new(params: DockingParams, dock: usize) -> Self {
        Self {
            params,
            dock,
            phase: Phase::Idle,
            started_s: None,
            phase_since_s: 0.0,
            closing: false,
            last_seen: None,
            reapproaches: 0,
            reapproaches_left: 0,
            timeline: Vec::new(),
        }
    }

    /// The chosen dock.
    pub fn dock(&self) -> usize {
        self.dock
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Every phase entered so far, with its time.
    pub fn timeline(&self) -> &[PhaseChange] {
        &self.timeline
    }

    /// Transits begun again after a fruitless search turn so far: each time this grows
    /// the caller replaces its transit plan ([`transit::TransitPlan::reapproach`]).
    pub fn reapproaches(&self) -> u32 {
        self.reapproaches
    }

    /// Starts docking at `time_s`: with a transit to make, that first; then pan to the
    /// dock and search (and with a transit, after a whole turn without a find, transit
    /// again, up to `reapproaches` times).
    pub fn start(&mut self, time_s: f64, transit: bool) {
        self.started_s = Some(time_s);
        self.reapproaches_left = if transit { self.params.reapproaches } else { 0 };
        self.enter(if transit { Phase::Transit } else { Phase::Pan }, time_s);
    }

    /// The dock axis' angle from the target's bearing (rad, wrapped to ±π).
    fn dock_off_rad(&self, g: &TransitGoal) -> f32 {
        let alpha = self.dock as f32 * std::f32::consts::FRAC_PI_2;
        wrap_pi(g.target_bearing_rad - alpha)
    }

    /// Starts undocking at `time_s`: open the shutter and back away.
    pub fn undock(&mut self, time_s: f64) {
        self.enter(Phase::Undock, time_s);
    }

    fn enter(&mut self, phase: Phase, time_s: f64) {
        if self.phase != phase {
            self.phase = phase;
            self.phase_since_s = time_s;
            self.closing = false;
            self.timeline.push(PhaseChange { time_s, phase });
        }
    }

    /// Advances the state machine with this tick's observation.
    pub fn update(&mut self, obs: &Observation) -> Command {
        let t = obs.time_s;
        let in_phase_s = (t - self.phase_since_s) as f32;
        let attempting = matches!(
            self.phase,
            Phase::Transit | Phase::Pan | Phase::Search | Phase::Approach | Phase::Grasp
        );
        if attempting
            && self
                .started_s
                .is_some_and(|s0| (t - s0) as f32 > self.params.timeout_s)
        {
            self.enter(Phase::Failed(Failure::Timeout), t);
        }
        match self.phase {
            Phase::Transit => match obs.transit {
                Some(g) if !g.last || g.goal_range_m > TRANSIT_ARRIVED_M => {}
                Some(g) if self.dock_off_rad(&g).abs() > TRANSIT_ALIGNED_RAD => {}
                _ => self.enter(Phase::Pan, t),
            },
            Phase::Pan if !obs.pan_moving => self.enter(Phase::Search, t),
            Phase::Search if obs.target.is_some() && !obs.pan_moving => {
                self.enter(Phase::Approach, t)
            }
            Phase::Search
                if self.reapproaches_left > 0 && in_phase_s > self.params.search_turn_s() =>
            {
                self.reapproaches_left -= 1;
                self.reapproaches += 1;
                self.enter(Phase::Transit, t)
            }
            Phase::Approach => match obs.target {
                None => self.enter(Phase::Search, t),
                Some([_, e_y])
                    if e_y >= self.params.grasp_threshold_y
                        && in_phase_s >= self.params.grasp_min_approach_s =>
                {
                    self.enter(Phase::Grasp, t)
                }
                Some(_) => {}
            },
            Phase::Grasp if obs.captured => self.enter(Phase::Docked, t),
            Phase::Grasp if in_phase_s > self.params.grasp_timeout_s => {
                self.enter(Phase::Failed(Failure::MissedGrasp), t)
            }
            Phase::Grasp
                if !self.closing
                    && obs
                        .target
                        .is_some_and(|[_, e_y]| e_y < self.params.grasp_abort_y) =>
            {
                self.enter(Phase::Approach, t)
            }
            Phase::Grasp
                if !self.closing
                    && !obs.in_slot
                    && obs.target.is_none()
                    && !self.blind_final_approach(t) =>
            {
                self.enter(Phase::Search, t)
            }
            Phase::Grasp => self.closing |= obs.in_slot,
            Phase::Undock if in_phase_s > self.params.undock_time_s => self.enter(Phase::Idle, t),
            _ => {}
        }
        if let Some([_, e_y]) = obs.target {
            self.last_seen = Some((t, e_y));
        }
        self.command(obs)
    }

    /// The cap left the bottom of the view towards the slot less than
    /// [`GRASP_BLIND_S`] ago: keep creeping in without it.
    fn blind_final_approach(&self, t: f64) -> bool {
        self.last_seen
            .is_some_and(|(seen_s, e_y)| e_y >= GRASP_BOTTOM_Y && t - seen_s < GRASP_BLIND_S)
    }

    fn command(&self, obs: &Observation) -> Command {
        let p = &self.params;
        let open = |nu_ref| Command {
            nu_ref,
            shutter: ShutterCommand::Open,
        };
        match self.phase {
            Phase::Transit => open(obs.transit.map(|g| {
                let speed = if g.last && g.goal_range_m <= TRANSIT_ARRIVED_M {
                    0.0
                } else {
                    (TRANSIT_SPEED_GAIN_1_S * g.goal_range_m).clamp(0.05, p.transit_speed_m_s)
                };
                let (s, c) = g.goal_bearing_rad.sin_cos();
                let yaw =
                    (TRANSIT_YAW_GAIN_1_S * self.dock_off_rad(&g)).clamp(-p.k2_rad_s, p.k2_rad_s);
                [speed * c, speed * s, yaw]
            })),
            Phase::Idle | Phase::Pan | Phase::Failed(_) => open(None),
            Phase::Search => open(Some([0.0, 0.0, p.search_yaw_rate_rad_s])),
            Phase::Approach => {
                let e_x = obs.target.map_or(0.0, |[x, _]| x);
                open(Some(dock_speed_reference(
                    self.dock,
                    p.surge_m_s(e_x),
                    p.yaw_rate_rad_s(e_x),
                )))
            }
            Phase::Grasp => {
                let e_x = obs.target.map_or(0.0, |[x, _]| x);
                Command {
                    nu_ref: Some(dock_speed_reference(
                        self.dock,
                        p.grasp_speed_m_s,
                        p.yaw_rate_rad_s(e_x),
                    )),
                    shutter: if self.closing {
                        ShutterCommand::Close
                    } else {
                        ShutterCommand::Open
                    },
                }
            }
            Phase::Docked => Command {
                nu_ref: None,
                shutter: ShutterCommand::Close,
            },
            Phase::Undock => open(Some(dock_speed_reference(
                self.dock,
                -p.undock_speed_m_s,
                0.0,
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(time_s: f64, target: Option<[f32; 2]>) -> Observation {
        Observation {
            time_s,
            target,
            pan_moving: false,
            in_slot: false,
            captured: false,
            transit: None,
        }
    }

    #[test]
    fn references_follow_eqs_2_6_to_2_9() {
        let p = DockingParams::calm();
        assert!((p.surge_m_s(0.0) - 0.25).abs() < 1e-6);
        // ê_x = σ: exp(−1/2).
        assert!((p.surge_m_s(0.245) - 0.25 * (-0.5f32).exp()).abs() < 1e-6);
        assert!((p.yaw_rate_rad_s(0.5) + 0.35 * 0.5f32.tanh()).abs() < 1e-6);
        assert!(
            p.yaw_rate_rad_s(-0.5) > 0.0,
            "a cap left of centre turns the hull left (CCW)"
        );
        let mut c = DockingController::new(p, 1);
        c.start(0.0, false);
        c.update(&obs(0.1, None));
        c.update(&obs(0.2, Some([0.0, 0.0])));
        let cmd = c.update(&obs(0.3, Some([0.0, 0.0])));
        let [u, v, r] = cmd.nu_ref.unwrap();
        // Dock 1 sits at α = π/2: the approach is a pure sway to the left.
        assert!(
            u.abs() < 1e-6 && (v - 0.25).abs() < 1e-6 && r.abs() < 1e-6,
            "{u} {v} {r}"
        );
    }

    #[test]
    fn walks_through_the_state_machine() {
        let mut c = DockingController::new(DockingParams::turbulent(), 0);
        assert_eq!(c.phase(), Phase::Idle);
        c.start(0.0, false);
        let panning = Observation {
            pan_moving: true,
            ..obs(0.1, Some([0.0, 0.0]))
        };
        assert_eq!(c.update(&panning).nu_ref, None);
        assert_eq!(c.phase(), Phase::Pan);
        let cmd = c.update(&obs(0.2, None));
        assert_eq!(c.phase(), Phase::Search);
        assert_eq!(cmd.nu_ref, Some([0.0, 0.0, 0.4]));
        c.update(&obs(0.3, Some([0.2, -0.3])));
        assert_eq!(c.phase(), Phase::Approach);
        c.update(&obs(0.4, None));
        assert_eq!(
            c.phase(),
            Phase::Search,
            "a lost target goes back to Search"
        );
        c.update(&obs(0.5, Some([0.1, 0.2])));
        c.update(&obs(0.6, Some([0.05, 0.55])));
        assert_eq!(
            c.phase(),
            Phase::Approach,
            "a find at the grasp line at once is not trusted"
        );
        let cmd = c.update(&obs(1.6, Some([0.05, 0.55])));
        assert_eq!(c.phase(), Phase::Grasp);
        assert_eq!(
            cmd.shutter,
            ShutterCommand::Open,
            "the final approach starts with the shutter open"
        );
        assert!(
            (cmd.nu_ref.unwrap()[0] - 0.25).abs() < 1e-6,
            "turbulent grasp speed"
        );
        c.update(&obs(1.65, Some([0.05, 0.1])));
        assert_eq!(c.phase(), Phase::Approach, "the cap is far again");
        c.update(&obs(2.7, Some([0.05, 0.6])));
        assert_eq!(c.phase(), Phase::Grasp);
        let cmd = c.update(&obs(2.8, Some([0.05, 0.97])));
        assert_eq!(cmd.shutter, ShutterCommand::Open, "nothing in the slot yet");
        let in_slot = Observation {
            in_slot: true,
            ..obs(2.85, None)
        };
        let cmd = c.update(&in_slot);
        assert_eq!(cmd.shutter, ShutterCommand::Close);
        let cmd = c.update(&obs(2.9, Some([0.05, 0.7])));
        assert_eq!(cmd.shutter, ShutterCommand::Close, "closing is latched");
        let captured = Observation {
            captured: true,
            ..obs(3.0, None)
        };
        let cmd = c.update(&captured);
        assert_eq!(c.phase(), Phase::Docked);
        assert_eq!((cmd.nu_ref, cmd.shutter), (None, ShutterCommand::Close));
        c.undock(10.0);
        let cmd = c.update(&obs(10.1, None));
        assert_eq!(cmd.shutter, ShutterCommand::Open);
        assert!(
            cmd.nu_ref.unwrap()[0] < 0.0,
            "undocking backs away from dock 0"
        );
        c.update(&obs(17.0, None));
        assert_eq!(c.phase(), Phase::Idle);
        let phases: Vec<Phase> = c.timeline().iter().map(|p| p.phase).collect();
        assert_eq!(
            phases,
            [
                Phase::Pan,
                Phase::Search,
                Phase::Approach,
                Phase::Search,
                Phase::Approach,
                Phase::Grasp,
                Phase::Approach,
                Phase::Grasp,
                Phase::Docked,
                Phase::Undock,
                Phase::Idle
            ]
        );
    }

    #[test]
    fn times_out_and_reports_missed_grasps() {
        let p = DockingParams {
            timeout_s: 5.0,
            ..DockingParams::calm()
        };
        let mut c = DockingController::new(p, 2);
        c.start(0.0, false);
        for i in 1..=60 {
            c.update(&obs(f64::from(i) * 0.1, None));
        }
        assert_eq!(c.phase(), Phase::Failed(Failure::Timeout));
        let mut c = DockingController::new(DockingParams::calm(), 2);
        c.start(0.0, false);
        c.update(&obs(0.1, None));
        c.update(&obs(0.2, Some([0.0, 0.0])));
        c.update(&obs(1.3, Some([0.0, 0.6])));
        assert_eq!(c.phase(), Phase::Grasp);
        c.update(&obs(1.4, None));
        assert_eq!(
            c.phase(),
            Phase::Search,
            "lost before the shutter closes: search"
        );
        c.update(&obs(1.5, Some([0.0, 0.2])));
        c.update(&obs(2.5, Some([0.0, 0.6])));
        let in_slot = Observation {
            in_slot: true,
            ..obs(2.6, Some([0.0, 0.96]))
        };
        let cmd = c.update(&in_slot);
        assert_eq!(cmd.shutter, ShutterCommand::Close);
        c.update(&obs(2.7, None));
        assert_eq!(c.phase(), Phase::Grasp, "closing on a cap now out of view");
        c.update(&obs(10.6, None));
        assert_eq!(c.phase(), Phase::Failed(Failure::MissedGrasp));
    }

    #[test]
    fn a_cap_gone_out_of_the_bottom_is_followed_in_blind() {
        let mut c = DockingController::new(DockingParams::calm(), 0);
        c.start(0.0, false);
        c.update(&obs(0.1, None));
        c.update(&obs(0.2, Some([0.0, 0.0])));
        c.update(&obs(1.3, Some([0.0, 0.6])));
        c.update(&obs(1.4, Some([0.0, 0.95])));
        let cmd = c.update(&obs(1.5, None));
        assert_eq!(c.phase(), Phase::Grasp, "creeping on towards the slot");
        assert!(cmd.nu_ref.unwrap()[0] > 0.0);
        c.update(&obs(4.5, None));
        assert_eq!(c.phase(), Phase::Search, "nothing reached the slot in 3 s");
    }

    #[test]
    fn transits_to_a_reported_position_then_searches() {
        let mut c = DockingController::new(DockingParams::calm(), 1);
        c.start(0.0, true);
        assert_eq!(c.phase(), Phase::Transit);
        let goal = |time_s, goal_range_m, target_bearing_rad, last| Observation {
            transit: Some(TransitGoal {
                goal_range_m,
                goal_bearing_rad: 0.0,
                target_bearing_rad,
                last,
            }),
            ..obs(time_s, None)
        };
        // A goal 4 m dead ahead: move ahead at transit speed and turn dock 1 (port) to the
        // target.
        let [u, v, r] = c.update(&goal(0.1, 4.0, 0.0, true)).nu_ref.unwrap();
        assert!((u - 0.4).abs() < 1e-6 && v.abs() < 1e-6, "{u} {v}");
        assert!(r < 0.0, "dock 1 faces port: turn clockwise, got {r}");
        c.update(&goal(0.2, 0.3, std::f32::consts::FRAC_PI_2, false));
        assert_eq!(c.phase(), Phase::Transit, "a waypoint on the way");
        c.update(&goal(0.3, 0.3, 0.5, true));
        assert_eq!(c.phase(), Phase::Transit, "still turning the dock to it");
        c.update(&goal(0.4, 0.3, std::f32::consts::FRAC_PI_2 + 0.05, true));
        assert_eq!(c.phase(), Phase::Pan);
    }

    #[test]
    fn a_fruitless_search_turn_after_a_transit_transits_again_once() {
        let params = DockingParams::calm();
        let turn = f64::from(params.search_turn_s());
        let mut c = DockingController::new(params, 0);
        c.start(0.0, true);
        c.update(&obs(0.1, None)); // no goal left: transit ends
        assert_eq!(c.phase(), Phase::Pan);
        c.update(&obs(0.2, None));
        assert_eq!(c.phase(), Phase::Search);
        c.update(&obs(0.2 + turn - 0.1, None));
        assert_eq!(c.phase(), Phase::Search, "the turn is not over");
        c.update(&obs(0.2 + turn + 0.1, None));
        assert_eq!(c.phase(), Phase::Transit);
        assert_eq!(c.reapproaches(), 1);
        c.update(&obs(30.0, None));
        c.update(&obs(30.1, None));
        assert_eq!(c.phase(), Phase::Search);
        c.update(&obs(30.1 + 2.0 * turn, None));
        assert_eq!(c.phase(), Phase::Search, "one re-approach only");
        // Without a transit (nothing reported) the search goes on.
        let mut c = DockingController::new(params, 0);
        c.start(0.0, false);
        c.update(&obs(0.1, None));
        c.update(&obs(0.1 + 2.0 * turn, None));
        assert_eq!(c.phase(), Phase::Search);
        assert_eq!(c.reapproaches(), 0);
    }

    #[test]
    fn rejects_bad_parameters() {
        let bad = DockingParams {
            sigma: 0.0,
            ..DockingParams::calm()
        };
        assert_eq!(bad.validate().unwrap_err().path, "sigma");
        DockingParams::turbulent().validate().unwrap();
    }
}
