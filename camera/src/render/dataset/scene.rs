//! The embedded randomised docking scene: one aPad looking over a dock, 0–4 aMussels in
//! view at 0.3–15 m, distractors, and randomised sea, sun, clouds, glare, water, tube
//! effects, pan angle, aPad motion and camera (RGB or IR). A [`SceneBase`] (a scenario's
//! world) replaces the random sea state, sun, aPad placement, aMussels and distractors with
//! its own. Frame `i` of seed `s` depends only on `(s, i)` (and the base), so shards and
//! reruns reproduce it exactly.

use std::f32::consts::{PI, TAU};

use lagoon_engine::SunSpec;
use lagoon_engine::angles::wrap_pi;
use lagoon_engine::rapier3d::glamx::glam::{Vec2, Vec3};
use lagoon_engine::rng::{RngStreams, StreamRng};
use lagoon_engine::waves::{Spectrum, WaveClock, WaveSpec, Wavefield};
use lagoon_vessels::geometry as g;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::render::kinect::{KinectModel, Sensor};
use crate::render::scenes::floating_apad;
use crate::render::snapshot::{
    ApadState, CameraState, Distractor, DistractorKind, Environment, MusselState, Pose, WaveState,
    WorldSnapshot,
};

/// Water depth of the scene (m).
pub const DEPTH_M: f32 = 5.0;
/// Range of aMussel distances from the camera (m).
pub const MUSSEL_RANGE_M: (f32, f32) = (0.3, 15.0);

/// Which split a frame belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// 80 %.
    Train,
    /// 10 %.
    Val,
    /// 10 %.
    Test,
}

impl Split {
    /// All splits in file order.
    pub const ALL: [Split; 3] = [Split::Train, Split::Val, Split::Test];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

/// A fixed world to randomise around, e.g. a scenario file's. What it holds is the same in
/// every frame; the wave phases and time, which dock the camera looks over, the pan jitter,
/// the aPad's wave-driven roll and pitch, its motion, the camera (RGB or IR), clouds,
/// turbidity, water colour, glare strength, droplets, splash, vignetting, exposure and each
/// aMussel's sink and tilt are still drawn per frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneBase {
    /// What it is, recorded as the dataset's scene (e.g. the scenario's name and file).
    pub name: String,
    /// The sea state.
    pub waves: WaveSpec,
    /// Water depth for the waves' dispersion (m).
    pub depth_m: f32,
    /// The sun.
    pub sun: SunSpec,
    /// Position of the camera's aPad (m, world east/north).
    pub apad_xy_m: [f32; 2],
    /// Its heading (rad, counter-clockwise from east).
    pub apad_yaw_rad: f32,
    /// aMussel positions (m, world east/north); each floats at its waterline.
    pub mussels_xy_m: Vec<[f32; 2]>,
    /// Distractors; each floats on the local surface (the pose's z is replaced).
    pub distractors: Vec<Distractor>,
}

/// Significant (or regular) height (m), peak period (s) and direction (degrees) of a sea
/// state; zeros for calm water.
fn sea_figures(spec: &WaveSpec) -> (f32, f32, f32) {
    match *spec {
        WaveSpec::Calm => (0.0, 0.0, 0.0),
        WaveSpec::Regular {
            height_m,
            period_s,
            direction_deg,
        } => (height_m, period_s, direction_deg),
        WaveSpec::Irregular {
            hs_m,
            tp_s,
            direction_deg,
            ..
        } => (hs_m, tp_s, direction_deg),
    }
}

/// The randomised parameters of one frame, recorded in the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneParams {
    /// Significant wave height (m); 0 is calm.
    pub hs_m: f32,
    /// Peak period (s).
    pub tp_s: f32,
    /// Mean wave direction of travel (degrees CCW from east).
    pub wave_direction_deg: f32,
    /// Sun azimuth (degrees CCW from east) and elevation (degrees).
    pub sun: SunSpec,
    /// Whether the sun was placed in front of the camera (within ±25° of its heading).
    pub facing_sun: bool,
    /// Dock the camera looks over.
    pub dock: usize,
    /// Pan angle (rad).
    pub pan_rad: f32,
    /// Lighting, water and tube conditions drawn.
    pub environment: Environment,
    /// aPad heading (rad CCW from east), roll and pitch (rad).
    pub apad_rpy_rad: [f32; 3],
    /// Number of aMussels placed towards the view.
    pub mussels: usize,
    /// Number of distractors.
    pub distractors: usize,
    /// Simulated time of the wave phases (s).
    pub time_s: f64,
}

/// One frame of the randomised scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFrame {
    /// What the renderer draws.
    pub snapshot: WorldSnapshot,
    /// Which camera renders it.
    pub sensor: Sensor,
    /// Sensor-noise seed.
    pub noise_seed: u64,
    /// Its split.
    pub split: Split,
    /// The parameters drawn.
    pub params: SceneParams,
}

/// Frame `index` of the embedded randomised docking scene for `seed`.
pub fn sample_frame(seed: u64, index: u64, kinect: &KinectModel) -> SceneFrame {
    sample_frame_on(None, seed, index, kinect)
}

/// Frame `index` for `seed` of the embedded randomised scene (`base` `None`) or of `base`
/// with the rest randomised. The draws come in a fixed order from one stream per frame
/// (sea, aPad, camera, sun, sensor, environment, aMussels, distractors, noise seed); a
/// base's fixed parts are drawn all the same, so that the rest does not shift.
pub fn sample_frame_on(
    base: Option<&SceneBase>,
    seed: u64,
    index: u64,
    kinect: &KinectModel,
) -> SceneFrame {
    let streams = RngStreams::new(seed);
    let mut rng = streams.stream(&format!("dataset.frame.{index}"));
    let split = match streams
        .stream(&format!("dataset.split.{index}"))
        .random::<f32>()
    {
        u if u < 0.8 => Split::Train,
        u if u < 0.9 => Split::Val,
        _ => Split::Test,
    };
    let sea = sample_sea(&mut rng, base);
    let clock = sea.field.at_time(sea.time_s);
    let (apad, apad_rpy_rad) = sample_apad(&mut rng, &clock, base);
    let (camera, dock) = sample_camera(&mut rng);
    let cam = kinect.camera_pose_on(&apad.world_from_body, camera.pan_rad, Sensor::Rgb);
    let axis = cam.rotation().z_axis;
    let view = View {
        position: Vec3::from_array(cam.position_m),
        heading: axis.y.atan2(axis.x),
    };
    let (sun, facing_sun) = sample_sun(&mut rng, view.heading, base);
    let sensor = if sun.elevation_deg < -3.0 || rng.random::<f32>() < 0.25 {
        Sensor::Ir
    } else {
        Sensor::Rgb
    };
    let environment = Environment::random(
        &mut rng,
        sea.figures.0,
        camera.angular_velocity_rad_s != [0.0; 3],
    );
    let mussels = sample_mussels(&mut rng, &clock, base, (&apad, dock), view);
    let distractors = sample_distractors(&mut rng, &clock, base, view);
    let (hs_m, tp_s, wave_direction_deg) = sea.figures;
    let params = SceneParams {
        hs_m,
        tp_s,
        wave_direction_deg,
        sun,
        facing_sun,
        dock,
        pan_rad: camera.pan_rad,
        environment,
        apad_rpy_rad,
        mussels: mussels.len(),
        distractors: distractors.len(),
        time_s: sea.time_s,
    };
    let snapshot = WorldSnapshot {
        time_s: sea.time_s,
        camera,
        apads: vec![apad],
        mussels,
        waves: WaveState::of(&sea.field, sea.time_s),
        sun,
        environment,
        distractors,
    };
    SceneFrame {
        snapshot,
        sensor,
        noise_seed: rng.random(),
        split,
        params,
    }
}

/// The sea of one frame and the time of its phases.
struct Sea {
    field: Wavefield,
    time_s: f64,
    /// Significant height (m), peak period (s) and direction (degrees) for the manifest.
    figures: (f32, f32, f32),
}

/// Where the camera is (m, world) and where it looks (rad, counter-clockwise from east).
#[derive(Clone, Copy)]
struct View {
    position: Vec3,
    heading: f32,
}

/// A sea state (calm in 15 % of frames, else JONSWAP with Hs up to 0.5 m), or the base's,
/// at a random time in 0–1000 s.
fn sample_sea(rng: &mut StreamRng, base: Option<&SceneBase>) -> Sea {
    let calm = rng.random::<f32>() < 0.15;
    let hs_m = if calm {
        0.0
    } else {
        0.5 * rng.random::<f32>().powf(1.3)
    };
    let tp_s = rng.random_range(1.2..4.0);
    let wave_direction_deg = rng.random_range(0.0..360.0);
    let spec = if calm {
        WaveSpec::Calm
    } else {
        WaveSpec::Irregular {
            hs_m,
            tp_s,
            direction_deg: wave_direction_deg,
            spreading_s: rng.random_range(2.0..20.0),
            components: 24,
            spectrum: Spectrum::Jonswap {
                gamma: rng.random_range(1.0..5.0),
            },
        }
    };
    let (spec, depth_m, figures) = match base {
        Some(b) => (b.waves.clone(), b.depth_m, sea_figures(&b.waves)),
        None => (spec, DEPTH_M, (hs_m, tp_s, wave_direction_deg)),
    };
    let field = Wavefield::from_spec(&spec, depth_m, rng);
    let time_s = rng.random_range(0.0..1000.0);
    Sea {
        field,
        time_s,
        figures,
    }
}

/// The aPad riding the waves: heave on the local surface, roll and pitch from its slope
/// (with ±0.6° jitter), any heading (or the base's place and heading); and its
/// `[yaw, roll, pitch]` (rad).
fn sample_apad(
    rng: &mut StreamRng,
    clock: &WaveClock<'_>,
    base: Option<&SceneBase>,
) -> (ApadState, [f32; 3]) {
    let yaw = rng.random_range(0.0..TAU);
    let (apad_xy, yaw) = base.map_or(([0.0, 0.0], yaw), |b| (b.apad_xy_m, b.apad_yaw_rad));
    let mut apad = floating_apad(clock, apad_xy, yaw);
    let d = 0.3;
    let [ax, ay] = apad_xy;
    let sx = (clock.elevation_m(ax + d, ay) - clock.elevation_m(ax - d, ay)) / (2.0 * d);
    let sy = (clock.elevation_m(ax, ay + d) - clock.elevation_m(ax, ay - d)) / (2.0 * d);
    let (sin_y, cos_y) = yaw.sin_cos();
    let along = sx * cos_y + sy * sin_y;
    let across = -sx * sin_y + sy * cos_y;
    let jitter = 0.6f32.to_radians();
    let roll = 0.6 * across.atan() + rng.random_range(-jitter..jitter);
    let pitch = -0.6 * along.atan() + rng.random_range(-jitter..jitter);
    apad.world_from_body =
        Pose::from_position_rpy(apad.world_from_body.position_m, roll, pitch, yaw);
    (apad, [yaw, roll, pitch])
}

/// The dock the camera looks over, the pan towards it (±0.06 rad) and, in half the frames,
/// a hull rotation rate for motion blur.
fn sample_camera(rng: &mut StreamRng) -> (CameraState, usize) {
    let dock = rng.random_range(0..g::DOCK_COUNT);
    let pan_rad = g::dock_angle_rad(dock) + rng.random_range(-0.06..0.06);
    let camera = CameraState {
        apad: 0,
        pan_rad,
        angular_velocity_rad_s: if rng.random::<f32>() < 0.5 {
            [
                rng.random_range(-0.4..0.4),
                rng.random_range(-0.4..0.4),
                rng.random_range(-0.2..0.2),
            ]
        } else {
            [0.0; 3]
        },
    };
    (camera, dock)
}

/// The sun (or the base's): a quarter of the frames face it, low suns and night are
/// frequent; and whether it lies within ±25° of the camera's `heading`.
fn sample_sun(rng: &mut StreamRng, heading: f32, base: Option<&SceneBase>) -> (SunSpec, bool) {
    let elevation_deg = match rng.random::<f32>() {
        u if u < 0.12 => rng.random_range(-25.0..-5.0),
        u if u < 0.45 => rng.random_range(0.0..15.0),
        _ => rng.random_range(15.0..75.0),
    };
    let facing_sun = rng.random::<f32>() < 0.25;
    let azimuth = if facing_sun {
        heading + rng.random_range(-25.0f32..25.0).to_radians()
    } else {
        rng.random_range(0.0..TAU)
    };
    match base {
        Some(b) => {
            let off = wrap_pi(b.sun.azimuth_deg.to_radians() - heading);
            (b.sun, off.abs() < 25.0f32.to_radians())
        }
        None => (
            SunSpec {
                azimuth_deg: azimuth.to_degrees().rem_euclid(360.0),
                elevation_deg,
            },
            facing_sun,
        ),
    }
}

/// 0–4 aMussels, mostly in front of the camera, nearer ones more often; the first one
/// docked in `dock` of `apad` one time in ten; or the base's.
fn sample_mussels(
    rng: &mut StreamRng,
    clock: &WaveClock<'_>,
    base: Option<&SceneBase>,
    (apad, dock): (&ApadState, usize),
    view: View,
) -> Vec<MusselState> {
    let count = match rng.random::<f32>() {
        u if u < 0.15 => 0,
        u if u < 0.5 => 1,
        u if u < 0.75 => 2,
        u if u < 0.9 => 3,
        _ => 4,
    };
    if let Some(b) = base {
        return b
            .mussels_xy_m
            .iter()
            .enumerate()
            .map(|(i, &[x, y])| floating_mussel(rng, clock, i, Vec2::new(x, y)))
            .collect();
    }
    let bow = (apad.world_from_body.rotation() * Vec3::X)
        .truncate()
        .normalize_or_zero();
    (0..count)
        .map(|i| {
            let xy = if i == 0 && rng.random::<f32>() < 0.1 {
                let slot = g::dock_to_body(dock, g::DOCK_SLOT_CENTRE);
                apad.world_from_body.transform_point(slot).truncate()
            } else {
                place_outside_hull(rng, view, apad.world_from_body.position(), (bow.y, bow.x))
            };
            floating_mussel(rng, clock, i, xy)
        })
        .collect()
}

/// aMussel `i` floating at `xy` at its waterline (most within ±1 cm, some up to 20 cm
/// lower), tilted up to 8°, any yaw.
fn floating_mussel(rng: &mut StreamRng, clock: &WaveClock<'_>, i: usize, xy: Vec2) -> MusselState {
    let sink = match rng.random::<f32>() {
        u if u < 0.7 => rng.random_range(-0.01..0.01),
        _ => rng.random_range(0.0..0.2),
    };
    let tilt = 8.0f32.to_radians();
    let z = clock.elevation_m(xy.x, xy.y) - g::AMUSSEL_FLOAT_WATERLINE_Z_M - sink;
    MusselState {
        id: i as u32,
        world_from_body: Pose::from_position_rpy(
            [xy.x, xy.y, z],
            rng.random_range(-tilt..tilt),
            rng.random_range(-tilt..tilt),
            rng.random_range(0.0..TAU),
        ),
    }
}

/// 0–5 floating distractors (debris, lily pads, red buoys at 1.5–25 m, pontoons at
/// 12–40 m) within ±0.7 rad of the view; or the base's, on the local surface.
fn sample_distractors(
    rng: &mut StreamRng,
    clock: &WaveClock<'_>,
    base: Option<&SceneBase>,
    view: View,
) -> Vec<Distractor> {
    let n_distractors = rng.random_range(0..=5);
    if let Some(b) = base {
        return b
            .distractors
            .iter()
            .map(|d| {
                let [x, y, _] = d.world_from_body.position_m;
                let mut d = *d;
                d.world_from_body.position_m[2] = clock.elevation_m(x, y);
                d
            })
            .collect();
    }
    (0..n_distractors)
        .map(|_| {
            let kind = match rng.random_range(0..4) {
                0 => DistractorKind::Debris,
                1 => DistractorKind::LilyPad,
                2 => DistractorKind::RedBuoy,
                _ => DistractorKind::Pontoon,
            };
            let range = if kind == DistractorKind::Pontoon {
                rng.random_range(12.0..40.0)
            } else {
                rng.random_range(1.5..25.0)
            };
            let a = view.heading + rng.random_range(-0.7..0.7);
            let (x, y) = (
                view.position.x + range * a.cos(),
                view.position.y + range * a.sin(),
            );
            Distractor {
                kind,
                world_from_body: Pose::from_position_rpy(
                    [x, y, clock.elevation_m(x, y)],
                    0.0,
                    0.0,
                    rng.random_range(0.0..TAU),
                ),
                scale: rng.random_range(0.7..1.4),
            }
        })
        .collect()
}

/// A horizontal position at 0.3–15 m from the camera, within ±35° of its heading (one in
/// six anywhere around), outside the aPad hull and its prongs.
fn place_outside_hull(
    rng: &mut StreamRng,
    view: View,
    apad: Vec3,
    (sin_h, cos_h): (f32, f32),
) -> Vec2 {
    let (cam, heading) = (view.position, view.heading);
    let (lo, hi) = MUSSEL_RANGE_M;
    let keep_out = g::APAD_LENGTH_M / 2.0 + 0.3 + g::AMUSSEL_CAP_RADIUS_M;
    loop {
        let r = lo + (hi - lo) * rng.random::<f32>().powi(2);
        let spread = if rng.random::<f32>() < 1.0 / 6.0 {
            PI
        } else {
            35.0f32.to_radians()
        };
        let a = heading + rng.random_range(-spread..spread);
        let p = cam.truncate() + r * Vec2::new(a.cos(), a.sin());
        let rel = p - apad.truncate();
        let (lx, ly) = (
            rel.x * cos_h + rel.y * sin_h,
            -rel.x * sin_h + rel.y * cos_h,
        );
        if lx.abs().max(ly.abs()) > keep_out {
            return p;
        }
    }
}
