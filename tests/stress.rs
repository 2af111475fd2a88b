//! Scripted stress runs: every invariant stops a run that breaks it, with its name; the
//! timeline's sea ramp is one wavefield the renderer draws as the engine computes it; one
//! seed gives one report; bad timelines are refused before anything runs.

use std::path::{Path, PathBuf};

mod common;

use lagoon::closed_loop::LoopError;
use lagoon::invariants::{Bounds, Invariant};
use lagoon::mission::kits::MeasuredKit;
use lagoon::scenario::Scenario;
use lagoon::stress::rounds::{Rounds, RoundsParams};
use lagoon_camera::render::capture::world_snapshot;
use lagoon_camera::render::scenes::floating_mussel;
use lagoon_camera::render::snapshot::Environment;
use lagoon_camera::render::{KinectModel, Renderer, Sensor, label_frame};
use lagoon_camera::vision::measurement::MeasurementModel;
use lagoon_engine::rapier3d::math::Vector;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-stress-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs `lagoon stress` on `scenario` at physics fidelity; exit status and `report.json`.
fn stress(scenario: &Path, out: &Path, extra: &[&str]) -> (Option<i32>, Value, String) {
    let output = common::lagoon(
        &["stress", "--fidelity", "physics", "--json"],
        scenario,
        out,
        extra,
    );
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let report = std::fs::read_to_string(out.join("report.json"))
        .unwrap_or_else(|e| panic!("report.json: {e}\n{stderr}"));
    (
        output.status.code(),
        serde_json::from_str(&report).expect("report JSON"),
        stderr,
    )
}

#[test]
fn each_invariant_stops_the_run_that_breaks_it_and_is_named() {
    for invariant in [
        "speed",
        "height",
        "below_seabed",
        "penetration",
        "acceleration",
        "unaccounted",
    ] {
        let scenario = root().join(format!("tests/stress/break-{invariant}.ron"));
        let out = out_dir(invariant);
        let (status, report, stderr) = stress(&scenario, &out, &[]);
        assert_eq!(
            status,
            Some(4),
            "{invariant}: exit 4 on a violation\n{stderr}"
        );
        assert_eq!(report["violations"], 1, "{invariant}");
        let v = &report["first_violation"];
        assert_eq!(v["invariant"], invariant, "{v}");
        assert!(
            stderr.contains(&format!("invariant `{invariant}` broken at t = ")),
            "{stderr}"
        );
        let stopped = v["time_s"].as_f64().unwrap();
        assert!(
            report["sim_s"].as_f64().unwrap() <= stopped + 1e-6,
            "the run stops at the first violation: {report}"
        );
        // The run's last seconds are kept for replay, ending with the violation.
        let bytes = std::fs::read(out.join("last-30s.mcap")).expect("last-30s.mcap");
        let mut topics = Vec::new();
        for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
            topics.push(message.expect("a message").channel.topic.clone());
        }
        assert_eq!(topics.last().map(String::as_str), Some("/stress/violation"));
        assert!(topics.iter().any(|t| t == "/stress/bodies"), "{topics:?}");
        // The official readers take it too (CRCs, every message against its schema).
        let log = common::python("foxglove_check.py", &[&out.join("last-30s.mcap")]);
        assert_eq!(log["messages"]["/stress/violation"], 1, "{log}");
        let _ = std::fs::remove_dir_all(&out);
    }
}

#[test]
fn a_state_that_is_not_finite_stops_the_next_step() {
    let path = root().join("tests/stress/break-speed.ron");
    let mut scenario = Scenario::load(&path).unwrap();
    scenario.objects.clear();
    scenario.watch = true;
    let mut sim = scenario
        .build(path.parent().unwrap(), "break-speed")
        .unwrap();
    sim.step().expect("a healthy step");
    let handle = sim.fleet.apads()[0].handle();
    // As a broken model would leave it: a position that is not a number.
    sim.world.physics_mut().bodies[handle].set_translation(Vector::new(f32::NAN, 0.0, 0.0), true);
    let err = sim.step().expect_err(&format!(
        "a NaN position: {:?}",
        sim.world.physics().bodies[handle].translation()
    ));
    let lagoon::simulation::StepError::Violation(v) = err else {
        panic!("{err}")
    };
    assert_eq!(v.invariant, Invariant::Finite);
    assert_eq!(v.body, "apad1");
}

#[test]
fn the_squall_ramps_and_one_seed_gives_one_report() {
    let scenario = root().join("assets/scenarios/stress-squall.ron");
    let run = |name: &str| {
        let out = out_dir(name);
        let (status, report, stderr) =
            stress(&scenario, &out, &["--duration-s", "300", "--ros2-bag"]);
        assert_eq!(status, Some(0), "{stderr}");
        let text = std::fs::read(out.join("report.json")).unwrap();
        for file in ["stress.mcap", "timeline.png"] {
            assert!(out.join(file).is_file(), "{file}");
        }
        // The official readers take the log: CRCs, every message against its schema, UTC
        // from the scenario's start; the bodies once per simulated second.
        let log = common::python("foxglove_check.py", &[&out.join("stress.mcap")]);
        assert_eq!(log["first_log_time_ns"], 1_539_261_787_349_000_000u64);
        assert_eq!(log["messages"]["/stress/bodies"], 301, "{log}");
        assert_eq!(log["messages"]["/tf"], 301, "{log}");
        // The ROS 2 bag reads with `rosbags`: the logged bodies' true poses once per second,
        // the timeline's entries and the attempts as JSON.
        let bag = common::python("ros2_bag_check.py", &[&out.join("stress_ros2")]);
        let topics = &bag["topics"];
        assert_eq!(topics["/tf"]["count"], 301, "{topics}");
        let frames = topics["/tf"]["frames"].as_array().unwrap();
        assert!(frames.len() >= 2, "{frames:?}");
        for topic in ["/stress/conditions", "/stress/timeline", "/stress/attempts"] {
            assert_eq!(topics[topic]["type"], "std_msgs/msg/String", "{topic}");
        }
        assert_eq!(
            topics["/stress/attempts"]["count"].as_u64(),
            report["attempts"].as_array().map(|a| a.len() as u64)
        );
        assert!(
            !out.join("last-30s.mcap").exists(),
            "no violation, no replay"
        );
        let _ = std::fs::remove_dir_all(&out);
        (report, text)
    };
    let (report, first) = run("squall-a");
    let (_, second) = run("squall-b");
    assert_eq!(
        first, second,
        "the same seed gives the same report, byte for byte"
    );
    assert_eq!(report["violations"], 0);
    let windows = report["windows"].as_array().unwrap();
    assert_eq!(windows.len(), 2, "calm, then the ramp: {windows:?}");
    assert_eq!(
        windows[1]["changes"],
        serde_json::json!(["sea", "wind", "current", "camera"])
    );
    let hs = |w: &Value| w["hs_m"][1].as_f64().unwrap();
    assert_eq!(hs(&windows[0]), 0.0);
    // 240 s into the 600 s ramp to Hs 0.5 m: Hs² has risen by 240/600 of 0.25 m².
    let expected = (0.25f64 * 240.0 / 600.0).sqrt();
    assert!(
        (hs(&windows[1]) - expected).abs() < 0.03,
        "{} vs {expected}",
        hs(&windows[1])
    );
    let docked: u64 = windows.iter().map(|w| w["docked"].as_u64().unwrap()).sum();
    assert!(docked >= 2, "the aPad keeps docking: {windows:?}");
    assert!(report["attempts"].as_array().unwrap().len() >= 2);
}

#[test]
fn at_the_middle_of_a_sea_ramp_the_renderer_draws_the_engines_water() {
    let text = r#"Scenario(
        name: "ramp",
        world: World(
            area: [(-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (-20.0, 20.0)],
            seabed: Flat(depth_m: 5.0),
            waves: Regular(height_m: 0.1, period_s: 2.0, direction_deg: 0.0),
        ),
        apads: [(id: 1, position_m: (0.0, 0.0))],
        timeline: [(at_s: 0.0, ramp_s: 20.0, set: Sea(Irregular(hs_m: 0.5, tp_s: 3.0,
            direction_deg: 20.0, components: 32)))],
    )"#;
    let scenario = Scenario::from_ron_str(text, "ramp.ron").unwrap();
    let mut sim = scenario.build(Path::new("."), "ramp.ron").unwrap();
    while sim.world.time_s() < 10.0 {
        sim.step().unwrap();
    }
    let kinect = KinectModel::default();
    let environment = Environment {
        vignetting: 0.0,
        ..Environment::default()
    };
    // Caps along the camera's view, afloat on the engine's surface or 0.35 m below it, at
    // the first instant after 10 s (mid-ramp) when the water there is more than 0.1 m off
    // still water somewhere, so that a flat sea would hide an afloat cap or show a sunk one.
    let (snapshot, expected) = loop {
        let mut snapshot = world_snapshot(
            &sim.world,
            &sim.fleet,
            sim.fleet.apads()[0].id(),
            (&kinect, Sensor::Rgb),
            environment,
            Vec::new(),
        )
        .unwrap();
        let camera = kinect.camera_pose(&snapshot, Sensor::Rgb);
        let axis = camera.rotation().z_axis;
        let heading = axis.y.atan2(axis.x);
        let clock = sim.world.wavefield().at_time(sim.world.time_s());
        let mut spread = 0.0f32;
        let mut expected = Vec::new();
        snapshot.mussels.clear();
        for (i, (range, side)) in [
            (2.0f32, -0.6f32),
            (2.6, 0.5),
            (3.3, -0.3),
            (4.0, 0.6),
            (4.8, 0.0),
        ]
        .into_iter()
        .enumerate()
        {
            for (k, sink) in [0.0f32, 0.35].into_iter().enumerate() {
                let along = range + 0.5 * k as f32;
                let xy = [
                    camera.position_m[0] + along * heading.cos() - side * heading.sin(),
                    camera.position_m[1] + along * heading.sin() + side * heading.cos(),
                ];
                spread = spread.max(clock.elevation_m(xy[0], xy[1]).abs());
                let id = (2 * i + k) as u32;
                snapshot
                    .mussels
                    .push(floating_mussel(&clock, id, xy, sink, 0.0));
                expected.push((id, sink == 0.0));
            }
        }
        if spread > 0.1 {
            break (snapshot, expected);
        }
        assert!(
            sim.world.time_s() < 13.0,
            "the sampled points never saw the waves: |η| up to {spread} m"
        );
        sim.step().unwrap();
    };
    assert_eq!(
        sim.world.wavefield().components().len(),
        33,
        "both seas at the midpoint"
    );
    let mut renderer = Renderer::new(kinect).unwrap();
    let frame = renderer.render(&snapshot, Sensor::Rgb, 1, true).unwrap();
    let caps = label_frame(&snapshot, &frame).unwrap().caps;
    for (id, afloat) in expected {
        let cap = caps
            .iter()
            .find(|c| c.mussel_id == id)
            .expect("every cap in view");
        if afloat {
            assert!(
                cap.visible_fraction > 0.6,
                "cap {id} afloat is seen: {cap:?}"
            );
        } else {
            assert!(
                cap.visible_pixels == 0,
                "cap {id} 0.35 m down is under the water: {cap:?}"
            );
        }
    }
}

#[test]
fn the_docking_loop_switches_to_ir_when_the_sun_sets_during_an_approach() {
    let path = root().join("assets/scenarios/dock-calm.ron");
    let mut scenario = Scenario::load(&path).unwrap();
    scenario.world.sun.elevation_deg = 2.0;
    let dusk = "(at_s: 0.0, ramp_s: 10.0, set: Sun((azimuth_deg: 200.0, elevation_deg: -2.0)))";
    scenario.timeline = ron::from_str(&format!("[{dusk}]")).unwrap();
    scenario.watch = true;
    let sim = scenario.build(path.parent().unwrap(), "dock-calm").unwrap();
    let model = std::sync::Arc::new(
        MeasurementModel::load(&root().join("assets/calibration/vision-measurement.json")).unwrap(),
    );
    let kit = MeasuredKit::new(&scenario, model).labelled();
    let mut rounds = Rounds::new(sim, kit, 0, RoundsParams::default()).unwrap();
    let mut sensors = Vec::new();
    while rounds.sim().world.time_s() < 200.0 {
        match rounds.tick() {
            Ok(()) => {}
            Err(LoopError::Violation(v)) => panic!("{v}"),
            Err(e) => panic!("{e}"),
        }
        if let Some((attempt, samples)) = rounds.take_ended() {
            sensors.extend(samples.iter().map(|s| (s.time_s, s.sensor)));
            assert_eq!(attempt.sensor, Sensor::Rgb, "it started by day");
            break;
        }
    }
    let switch = sensors
        .iter()
        .position(|&(_, s)| s == Sensor::Ir)
        .expect("IR after sunset");
    assert!(sensors[..switch].iter().all(|&(_, s)| s == Sensor::Rgb));
    let at = sensors[switch].0;
    assert!(
        (at - 5.0).abs() < 0.2,
        "the sun crosses the horizon at 5 s, IR from {at} s"
    );
    assert!(
        sensors[switch..].iter().all(|&(_, s)| s == Sensor::Ir),
        "IR from then on"
    );
}

#[test]
fn bad_timelines_are_refused_where_they_are_written() {
    let scenario = |timeline: &str| {
        format!(
            "Scenario(\n    name: \"t\",\n    world: World(\n        area: [(-9.0, -9.0), (9.0, -9.0), (9.0, 9.0), (-9.0, 9.0)],\n        seabed: Flat(depth_m: 3.0),\n    ),\n    apads: [(id: 1, position_m: (0.0, 0.0))],\n    timeline: [\n{timeline}\n    ],\n)"
        )
    };
    let cases = [
        (
            "        (at_s: 5.0, ramp_s: 10.0, set: Sea(Irregular(hs_m: 2.0, tp_s: 1.0, direction_deg: 0.0))),",
            "timeline[0].set.hs_m",
            "1/7",
        ),
        (
            "        (at_s: 0.0, ramp_s: 30.0, set: Sea(Regular(height_m: 0.1, period_s: 2.0, direction_deg: 0.0))),\n        (at_s: 10.0, set: Sea(Calm)),",
            "timeline[1].at_s",
            "after the previous one has ended",
        ),
        (
            "        (at_s: 1.0, ramp_s: 2.0, set: Fault(ThrusterLoss(apad: 1, thruster: 0, effectiveness: 0.0))),",
            "timeline[0].ramp_s",
            "at once",
        ),
        (
            "        (at_s: 1.0, set: Fault(ThrusterLoss(apad: 7, thruster: 0, effectiveness: 0.0))),",
            "timeline[0].set.apad",
            "7",
        ),
        (
            "        (at_s: 1.0, set: Sun((azimuth_deg: 0.0, elevation_deg: 95.0))),",
            "timeline[0].set",
            "elevation",
        ),
        (
            "        (at_s: 1.0, set: Camera((droplets: 3.0))),",
            "timeline[0].set.droplets",
            "[0, 1]",
        ),
        (
            "        (at_s: -1.0, set: Camera((droplets: 0.5))),",
            "timeline[0].at_s",
            "≥ 0",
        ),
        (
            "        (at_s: 1.0, set: Debris((name: \"apad1\", shape: Cuboid(half_extents_m: (0.2, 0.2, 0.2)), mass_kg: 1.0, position_m: (2.0, 2.0, 0.0)))),",
            "timeline[0].set.name",
            "apad1",
        ),
        (
            "        (at_s: 1.0, set: Debris((name: \"log\", shape: Cuboid(half_extents_m: (0.2, 0.2, 0.2)), mass_kg: 1.0, position_m: (90.0, 2.0, 0.0)))),",
            "timeline[0].set.position_m",
            "area",
        ),
    ];
    for (timeline, field, says) in cases {
        let text = scenario(timeline);
        let err = Scenario::from_ron_str(&text, "t.ron")
            .expect_err(field)
            .to_string();
        assert!(err.contains(&format!("`{field}`")), "{field}: {err}");
        assert!(err.contains(says), "{field}: {err}");
        // Located at the entry: line 9 is the timeline's first entry.
        let line: usize = err.split(':').nth(1).unwrap().parse().unwrap();
        assert!(line >= 9, "{err}");
    }
}

#[test]
fn invariant_bounds_in_a_scenario_are_checked() {
    let path = root().join("tests/stress/break-height.ron");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("height_margin_m: 0.3", "height_margin_m: -1.0");
    let err = Scenario::from_ron_str(&text, "bad.ron")
        .unwrap_err()
        .to_string();
    assert!(err.contains("`invariants.height_margin_m`"), "{err}");
    assert_eq!(Bounds::default().validate(), Ok(()));
}

#[test]
fn debris_appears_when_the_timeline_says_and_the_camera_draws_it() {
    let text = r#"Scenario(
        name: "debris",
        world: World(
            area: [(-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (-20.0, 20.0)],
            seabed: Flat(depth_m: 3.0),
        ),
        apads: [(id: 1, position_m: (0.0, 0.0))],
        objects: [(name: "buoy", shape: Cylinder(radius_m: 0.15, height_m: 0.6), mass_kg: 5.0,
            position_m: (-5.0, 3.0, 0.0))],
        timeline: [(at_s: 1.0, set: Debris((name: "plank", shape: Cuboid(half_extents_m:
            (0.4, 0.1, 0.03)), mass_kg: 0.8, position_m: (3.0, 0.5, 0.0))))],
    )"#;
    let scenario = Scenario::from_ron_str(text, "debris.ron").unwrap();
    let mut sim = scenario.build(Path::new("."), "debris.ron").unwrap();
    let kinds = |sim: &lagoon::simulation::Simulation| {
        sim.distractors().iter().map(|d| d.kind).collect::<Vec<_>>()
    };
    use lagoon_camera::render::snapshot::DistractorKind;
    assert_eq!(kinds(&sim), [DistractorKind::RedBuoy]);
    while sim.world.time_s() < 2.0 {
        sim.step().unwrap();
    }
    assert_eq!(
        kinds(&sim),
        [DistractorKind::RedBuoy, DistractorKind::Debris]
    );
    assert!(sim.tracked.iter().any(|t| t.name == "plank"), "logged too");
    let plank = sim.distractors()[1];
    let [x, y, z] = plank.world_from_body.position_m;
    assert!(
        (x - 3.0).abs() < 0.2 && (y - 0.5).abs() < 0.2,
        "where it appeared: {x}, {y}"
    );
    assert!(z.abs() < 0.05, "on the water: z = {z}");
}
