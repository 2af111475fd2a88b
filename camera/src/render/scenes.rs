//! Named fixed scenes: the golden-image references and the render benchmark.

use lagoon_engine::SunSpec;
use lagoon_engine::rng::RngStreams;
use lagoon_engine::waves::{Spectrum, WaveClock, WaveSpec, Wavefield};
use lagoon_vessels::geometry as g;

use super::kinect::Sensor;
use super::snapshot::{
    ApadState, CameraState, Distractor, DistractorKind, Environment, MusselState, Pose, WaveState,
    WorldSnapshot,
};

/// Water depth of the fixed scenes (m).
pub const SCENE_DEPTH_M: f32 = 5.0;

/// The fixed scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixedScene {
    /// Flat water, sun high behind the camera.
    Calm,
    /// An irregular sea (Hs 0.3 m), droplets and splash on the tube.
    Waves,
    /// The same sea, facing a low sun: glint and glare.
    Glare,
    /// The IR camera at night on a light sea.
    IrNight,
}

impl FixedScene {
    /// All of them.
    pub const ALL: [FixedScene; 4] = [
        FixedScene::Calm,
        FixedScene::Waves,
        FixedScene::Glare,
        FixedScene::IrNight,
    ];

    /// File-name stem.
    pub fn name(self) -> &'static str {
        match self {
            FixedScene::Calm => "calm",
            FixedScene::Waves => "waves",
            FixedScene::Glare => "glare",
            FixedScene::IrNight => "ir-night",
        }
    }

    /// The camera it is rendered with.
    pub fn sensor(self) -> Sensor {
        if self == FixedScene::IrNight {
            Sensor::Ir
        } else {
            Sensor::Rgb
        }
    }

    /// The sea of the scene and the time (s) it is frozen at.
    pub fn sea(self) -> (Wavefield, f64) {
        let sea = |hs_m| WaveSpec::Irregular {
            hs_m,
            tp_s: 2.5,
            direction_deg: 30.0,
            spreading_s: 10.0,
            components: 32,
            spectrum: Spectrum::Jonswap { gamma: 3.3 },
        };
        let spec = match self {
            FixedScene::Calm => WaveSpec::Calm,
            FixedScene::Waves | FixedScene::Glare => sea(0.3),
            FixedScene::IrNight => sea(0.15),
        };
        let field = Wavefield::from_spec(
            &spec,
            SCENE_DEPTH_M,
            &mut RngStreams::new(11).stream("waves"),
        );
        (field, 12.0)
    }

    /// The snapshot.
    pub fn snapshot(self) -> WorldSnapshot {
        let (sun, env) = match self {
            FixedScene::Calm => (
                SunSpec {
                    azimuth_deg: 150.0,
                    elevation_deg: 45.0,
                },
                Environment::default(),
            ),
            FixedScene::Waves => (
                SunSpec {
                    azimuth_deg: 120.0,
                    elevation_deg: 35.0,
                },
                Environment {
                    droplets: 0.3,
                    splash: 0.25,
                    tube_seed: 7,
                    ..Environment::default()
                },
            ),
            FixedScene::Glare => (
                SunSpec {
                    azimuth_deg: 5.0,
                    elevation_deg: 18.0,
                },
                Environment {
                    glare_strength: 1.3,
                    droplets: 0.2,
                    tube_seed: 3,
                    cloud_cover: 0.1,
                    ..Environment::default()
                },
            ),
            FixedScene::IrNight => (
                SunSpec {
                    azimuth_deg: 200.0,
                    elevation_deg: -25.0,
                },
                Environment {
                    cloud_cover: 0.5,
                    ..Environment::default()
                },
            ),
        };
        let (field, t) = self.sea();
        let clock = field.at_time(t);
        let waves = WaveState::of(&field, t);
        let apad = floating_apad(&clock, [0.0, 0.0], 0.0);
        let mussels = [(2.0, 0.35), (4.5, -1.1), (9.0, 1.8)]
            .into_iter()
            .enumerate()
            .map(|(i, (x, y))| floating_mussel(&clock, i as u32, [x, y], 0.0, 0.0))
            .collect();
        let distractor = |kind, x: f32, y: f32, yaw: f32| Distractor {
            kind,
            world_from_body: Pose::from_position_rpy(
                [x, y, clock.elevation_m(x, y)],
                0.0,
                0.0,
                yaw,
            ),
            scale: 1.0,
        };
        let distractors = vec![
            distractor(DistractorKind::LilyPad, 3.0, -0.6, 0.0),
            distractor(DistractorKind::RedBuoy, 7.0, 2.6, 0.0),
            distractor(DistractorKind::Debris, 3.6, 1.1, 0.7),
            distractor(DistractorKind::Pontoon, 22.0, -5.0, 0.3),
        ];
        WorldSnapshot {
            time_s: t,
            camera: CameraState {
                apad: 0,
                pan_rad: 0.0,
                angular_velocity_rad_s: [0.0; 3],
            },
            apads: vec![apad],
            mussels,
            waves,
            sun,
            environment: env,
            distractors,
        }
    }
}

/// An aPad floating at still-water draft on the local surface at `xy`, heading `yaw_rad`.
pub fn floating_apad(waves: &WaveClock<'_>, xy: [f32; 2], yaw_rad: f32) -> ApadState {
    let z = waves.elevation_m(xy[0], xy[1]) - g::apad_draft_m(1025.0);
    ApadState {
        world_from_body: Pose::from_position_rpy([xy[0], xy[1], z], 0.0, 0.0, yaw_rad),
        shutter_closed: [0.0; 4],
    }
}

/// An aMussel floating at its design waterline at `xy`, `sink_m` lower (positive sinks it),
/// tilted by `tilt_rad` about world x.
pub fn floating_mussel(
    waves: &WaveClock<'_>,
    id: u32,
    xy: [f32; 2],
    sink_m: f32,
    tilt_rad: f32,
) -> MusselState {
    let z = waves.elevation_m(xy[0], xy[1]) - g::AMUSSEL_FLOAT_WATERLINE_Z_M - sink_m;
    MusselState {
        id,
        world_from_body: Pose::from_position_rpy([xy[0], xy[1], z], tilt_rad, 0.0, 0.0),
    }
}
