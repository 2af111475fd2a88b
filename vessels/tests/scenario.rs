//! Scenario entries: RON parsing with defaults, unknown fields rejected, validation paths.

mod common;

use lagoon_vessels::AmusselId;
use lagoon_vessels::scenario::validate_fleet;
use lagoon_vessels::{AmusselSpec, ApadSpec, FaultSpec, Fleet, VesselError};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Lists {
    apads: Vec<ApadSpec>,
    amussels: Vec<AmusselSpec>,
    faults: Vec<FaultSpec>,
}

const TEXT: &str = r#"(
    apads: [
        (id: 1, position_m: (0.0, 0.0)),
        (id: 2, position_m: (10.0, -5.0), heading_deg: 90.0, gains: (kp: (50.0, 50.0, 10.0), ki: (20.0, 20.0, 5.0), integral_limit: (30.0, 30.0, 8.0)), nav_noise: (gps_std_m: 0.5)),
    ],
    amussels: [
        (id: 10, position_m: (3.0, 3.0)),
        (id: 11, position_m: (4.0, 3.0), mode: Surface, batteries: (primary: 0.4, time_scale: 30.0)),
        (id: 12, position_m: (5.0, 3.0), mode: Hover(depth_m: 1.5)),
    ],
    faults: [
        (at_s: 30.0, kind: ThrusterLoss(apad: 2, thruster: 3, effectiveness: 0.2)),
        (at_s: 10.0, kind: SensorDropout(apad: 1, sensor: Gps, duration_s: 5.0)),
        (at_s: 12.0, kind: SensorNoise(apad: 1, sensor: Imu, scale: 4.0)),
        (at_s: 50.0, kind: AmusselDrift(amussel: 10, velocity_m_s: (0.005, -0.003))),
    ],
)"#;

#[test]
fn parses_with_defaults_validates_and_spawns() {
    let lists: Lists = ron::from_str(TEXT).unwrap();
    assert_eq!(lists.apads[0].gains, Default::default());
    assert_eq!(lists.apads[1].nav_noise.gps_rate_hz, 10.0);
    assert_eq!(lists.amussels[1].batteries.secondary, 1.0);
    validate_fleet(&lists.apads, &lists.amussels, &lists.faults).unwrap();
    let mut world = common::calm(4.0);
    let fleet = Fleet::spawn(&mut world, &lists.apads, &lists.amussels, &lists.faults).unwrap();
    assert_eq!(fleet.apads().len(), 2);
    assert_eq!(fleet.amussels().len(), 3);
}

#[test]
fn unknown_fields_are_rejected() {
    let bad = TEXT.replace("heading_deg: 90.0", "heading: 90.0");
    assert!(ron::from_str::<Lists>(&bad).is_err());
}

#[test]
fn invalid_values_name_their_field() {
    let mut lists: Lists = ron::from_str(TEXT).unwrap();
    lists.faults[0] =
        ron::from_str("(at_s: 1.0, kind: ThrusterLoss(apad: 2, thruster: 4, effectiveness: 0.5))")
            .unwrap();
    let path = validate_fleet(&lists.apads, &lists.amussels, &lists.faults)
        .unwrap_err()
        .path;
    assert_eq!(path, "faults[0].kind.thruster");
    lists.faults.clear();
    lists.apads[1].gains.kp[0] = -1.0;
    let path = validate_fleet(&lists.apads, &lists.amussels, &lists.faults)
        .unwrap_err()
        .path;
    assert_eq!(path, "apads[1].gains.kp");
    lists.apads[1].gains.kp[0] = 1.0;
    lists.amussels[2].id = AmusselId(10);
    let path = validate_fleet(&lists.apads, &lists.amussels, &lists.faults)
        .unwrap_err()
        .path;
    assert_eq!(path, "amussels[2].id");
    lists.amussels[2].id = AmusselId(12);
    lists.faults = vec![
        ron::from_str("(at_s: 1.0, kind: AmusselDrift(amussel: 99, velocity_m_s: (0.0, 0.1)))")
            .unwrap(),
    ];
    let mut world = common::calm(4.0);
    let err = Fleet::spawn(&mut world, &lists.apads, &lists.amussels, &lists.faults).unwrap_err();
    assert!(
        matches!(err, VesselError::Invalid(ref e) if e.path == "faults[0].kind.amussel"),
        "{err}"
    );
}
