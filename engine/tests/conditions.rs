//! Conditions changing during a run (scenario timelines): the sea cross-fades as one
//! wavefield, the current and the sun ramp linearly, a bad change is refused.

use std::path::Path;

use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{
    EngineError, SeabedSpec, SunSpec, World, WorldChange, WorldConfig, WorldParams,
};

fn world(waves: WaveSpec) -> World {
    let config = WorldConfig {
        area: vec![(-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0)],
        water_density_kg_m3: 1025.0,
        seabed: SeabedSpec::Flat { depth_m: 5.0 },
        waves,
        current: CurrentSpec::default(),
        wind: WindSpec::default(),
        sun: SunSpec::default(),
    };
    World::new(
        &config,
        WorldParams {
            dt_s: 0.01,
            seed: 3,
        },
        Path::new("."),
    )
    .unwrap()
}

fn sea(hs_m: f32, tp_s: f32) -> WaveSpec {
    WaveSpec::Irregular {
        hs_m,
        tp_s,
        direction_deg: 30.0,
        spreading_s: 10.0,
        components: 32,
        spectrum: Spectrum::Jonswap { gamma: 3.3 },
    }
}

fn run_to(world: &mut World, t_s: f64) {
    while world.time_s() + 1e-9 < t_s {
        world.step();
    }
}

#[test]
fn a_sea_state_ramp_is_one_wavefield_whose_variance_blends_linearly() {
    let mut w = world(sea(0.1, 2.0));
    let hs0 = w.wavefield().significant_height_m();
    w.change(&WorldChange::Sea(sea(0.5, 3.5)), 10.0, Path::new("."))
        .unwrap();
    assert_eq!(
        w.wavefield().components().len(),
        64,
        "both seas, the new one silent"
    );
    assert!((w.wavefield().significant_height_m() - hs0).abs() < 1e-6);
    let mut previous = w.wavefield().at_time(w.time_s()).elevation_m(1.0, 2.0);
    let mut largest_jump = 0.0f32;
    let mut mid = None;
    while w.time_s() < 12.0 {
        w.step();
        let eta = w.wavefield().at_time(w.time_s()).elevation_m(1.0, 2.0);
        largest_jump = largest_jump.max((eta - previous).abs());
        previous = eta;
        if mid.is_none() && w.time_s() >= 5.0 {
            mid = Some((w.time_s() / 10.0, w.wavefield().clone()));
        }
    }
    let (alpha, mid) = mid.unwrap();
    let alpha = alpha as f32;
    assert_eq!(mid.components().len(), 64, "both seas while the ramp lasts");
    let end = w.wavefield();
    assert_eq!(
        end.components().len(),
        32,
        "the target sea alone after the ramp"
    );
    let hs1 = end.significant_height_m();
    assert!((hs1 - 0.5).abs() < 0.05, "target Hs {hs1}");
    let expected = ((1.0 - alpha) * hs0 * hs0 + alpha * hs1 * hs1).sqrt();
    let got = mid.significant_height_m();
    assert!(
        (got - expected).abs() < 1e-4,
        "midpoint Hs {got}, expected {expected}"
    );
    // No phase jumps: 0.01 s steps move the surface by far less than a wave height.
    assert!(
        largest_jump < 0.05,
        "largest step-to-step change {largest_jump} m"
    );
}

#[test]
fn current_wind_and_sun_ramp_linearly_to_their_targets() {
    let mut w = world(WaveSpec::Calm);
    let current = CurrentSpec {
        field: CurrentField::Uniform {
            velocity_m_s: (0.4, -0.2),
        },
        tide: None,
    };
    let dir = Path::new(".");
    w.change(&WorldChange::Current(current), 4.0, dir).unwrap();
    let wind = WindSpec {
        speed_m_s: 12.0,
        direction_deg: 90.0,
        ..WindSpec::default()
    };
    w.change(&WorldChange::Wind(wind), 4.0, dir).unwrap();
    let sun = SunSpec {
        azimuth_deg: 135.0 + 360.0,
        elevation_deg: -5.0,
    };
    w.change(&WorldChange::Sun(sun), 4.0, dir).unwrap();
    run_to(&mut w, 1.0);
    // Between steps the conditions are those of the world's time.
    let alpha = (w.time_s() / 4.0) as f32;
    let [u, v] = w.current_velocity_m_s(0.0, 0.0, -1.0);
    let alpha_now = (w.time_s() / 4.0) as f32;
    assert!(
        (u - 0.4 * alpha_now).abs() < 1e-5 && (v + 0.2 * alpha_now).abs() < 1e-5,
        "({u}, {v}) at α {alpha_now}"
    );
    let [_, wy] = w.wind_velocity_m_s();
    assert!(
        (wy - 12.0 * alpha).abs() < 1e-3,
        "wind north {wy} m/s at α {alpha}"
    );
    assert!((w.sun().azimuth_deg - (135.0 + 360.0 * alpha)).abs() < 1e-2);
    assert!((w.sun().elevation_deg - (45.0 - 50.0 * alpha)).abs() < 1e-3);
    run_to(&mut w, 5.0);
    assert_eq!(w.current_velocity_m_s(10.0, 3.0, 0.0), [0.4, -0.2]);
    assert_eq!(w.sun(), sun);
    assert_eq!(
        w.config().sun,
        SunSpec::default(),
        "config keeps what was built"
    );
}

#[test]
fn a_change_that_would_break_the_world_is_refused() {
    let mut w = world(WaveSpec::Calm);
    let dir = Path::new(".");
    let steep = WaveSpec::Irregular {
        hs_m: 2.0,
        tp_s: 1.0,
        direction_deg: 0.0,
        spreading_s: 10.0,
        components: 32,
        spectrum: Spectrum::Jonswap { gamma: 3.3 },
    };
    let err = w.change(&WorldChange::Sea(steep), 10.0, dir).unwrap_err();
    assert!(
        matches!(&err, EngineError::Invalid(e) if e.expected.contains("steep")),
        "{err:?}"
    );
    // A wave too short for the 0.01 s step.
    let short = WaveSpec::Regular {
        height_m: 0.01,
        period_s: 0.15,
        direction_deg: 0.0,
    };
    assert!(w.change(&WorldChange::Sea(short), 0.0, dir).is_err());
    let night = SunSpec {
        azimuth_deg: 0.0,
        elevation_deg: -120.0,
    };
    assert!(w.change(&WorldChange::Sun(night), 0.0, dir).is_err());
    assert!(
        w.change(&WorldChange::Wind(WindSpec::default()), -1.0, dir)
            .is_err()
    );
    assert!(w.wavefield().components().is_empty(), "nothing was applied");
}
