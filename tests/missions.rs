//! Missions on the physical testbed: the planner's agents drive rapier aPads that dock,
//! charge and redeploy aMussels through the docking loop seeing through the vision's
//! measurement model (`physics` fidelity), against the discrete-event model (`des`).

mod common;

use lagoon_vessels::{AmusselId, ApadId};
use std::path::Path;
use std::sync::Arc;

use lagoon::mission::kits::MeasuredKit;
use lagoon::mission::{Fidelity, MissionRun, RunId, run_des, run_physical};
use lagoon::scenario::Scenario;
use lagoon::scenario::ShoreCharger;
use lagoon_camera::vision::measurement::MeasurementModel;
use lagoon_planner::battery::{CHARGE_HIGH_PER_MIN, charged};
use lagoon_planner::mission::{Event, Method};
use lagoon_vessels::battery::ChargerSpec;
use lagoon_vessels::{FaultKind, FaultSpec};

fn scenario(name: &str) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/missions")
            .join(name),
    )
    .expect("test mission loads")
}

fn model() -> Arc<MeasurementModel> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/calibration/vision-measurement.json");
    Arc::new(MeasurementModel::load(&path).expect("the committed calibration loads"))
}

fn physics(s: &Scenario, method: Method, seed: u64) -> MissionRun {
    let kit = MeasuredKit::new(s, model());
    run_physical(
        s,
        ("test", Path::new(".")),
        RunId::new(method, seed, Fidelity::Physics),
        kit,
        |_: &lagoon::mission::physics::MissionView| true,
    )
    .expect("the mission runs")
}

const GREEDY: Method = Method::Single(lagoon_planner::heuristics::Heuristic::Greedy);

/// `s` with `kind` striking at `at_s`.
fn add_fault(s: &mut Scenario, at_s: f64, kind: FaultKind) {
    s.faults.push(FaultSpec { at_s, kind });
}

/// The text of the one-aMussel test mission, for edited copies.
fn one_amussel_text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/one-amussel.ron"),
    )
    .expect("readable")
}

/// `lagoon mission --method greedy --seed 0 --json` of `scenario` at `fidelity` into `out`,
/// with `extra` arguments.
fn lagoon_mission(
    scenario: &Path,
    fidelity: &str,
    out: &Path,
    extra: &[&str],
) -> std::process::Output {
    let command = [
        "mission",
        "--method",
        "greedy",
        "--seed",
        "0",
        "--json",
        "--fidelity",
        fidelity,
    ];
    common::lagoon(&command, scenario, out, extra)
}

fn events_of<'a>(r: &'a MissionRun, kind: &str) -> Vec<&'a Event> {
    r.result.events.iter().filter(|e| e.kind == kind).collect()
}

#[test]
fn two_apads_dock_charge_and_redeploy_every_amussel() {
    let s = scenario("two-apads.ron");
    let mission = s.mission.as_ref().expect("a mission section");
    let run = physics(&s, GREEDY, 0);
    let r = &run.result;
    // Every aMussel was docked by contact (the dock's slot sensor latched it) at least once.
    for id in 1..=mission.world.amussels as u32 {
        assert!(
            events_of(&run, "docked").iter().any(|e| e.amussel == id),
            "aMussel {id} was never docked: {:?}",
            r.events
        );
    }
    let captures = run.attempts.iter().filter(|a| a.captured).count();
    assert_eq!(captures, events_of(&run, "docked").len());
    // No aPad lets go of a catch because an aMussel charging in the other aPad's dock
    // reported that it charges: every shed aMussel was aboard no other aPad then.
    for shed in events_of(&run, "shed") {
        let aboard_other = |e: &&Event| e.amussel == shed.amussel && e.apad != shed.apad;
        let docked = events_of(&run, "docked")
            .into_iter()
            .filter(aboard_other)
            .filter(|e| e.t_s <= shed.t_s)
            .count();
        let undocked = events_of(&run, "undocked")
            .into_iter()
            .filter(aboard_other)
            .filter(|e| e.t_s <= shed.t_s)
            .count();
        assert_eq!(docked, undocked, "{shed:?} was aboard the other aPad");
    }
    assert!(
        r.cycles.len() >= 2,
        "each aPad finishes a cycle: {:?}",
        r.cycles
    );
    // Its battery rose through the coils per eq. 2.5 at θ between docking and release: never
    // faster than eq. 2.5 allows (the rate of its top segment bounds every step), and up to
    // the full threshold the planner waits for.
    let min_per_s = mission.mission.time_scale / 60.0;
    for undocked in events_of(&run, "undocked") {
        let docked = events_of(&run, "docked")
            .into_iter()
            .rev()
            .find(|d| d.amussel == undocked.amussel && d.t_s < undocked.t_s)
            .expect("released after a docking");
        let dt_min = (undocked.t_s - docked.t_s) * min_per_s;
        let rise = undocked.battery - docked.battery;
        assert!(
            undocked.battery > mission.mission.full_threshold,
            "aMussel {} released at {:.3}",
            undocked.amussel,
            undocked.battery
        );
        assert!(
            rise <= CHARGE_HIGH_PER_MIN * dt_min + 1e-3
                && undocked.battery <= charged(docked.battery, dt_min) + 0.02,
            "aMussel {}: {:.3} → {:.3} in {dt_min:.1} simulated min is faster than eq. 2.5",
            undocked.amussel,
            docked.battery,
            undocked.battery
        );
    }
    // Charging keeps them sensing longer than leaving them alone.
    let none = physics(&s, Method::None, 0);
    assert!(events_of(&none, "docked").is_empty());
    assert!(
        r.indices.uptime_pct > none.result.indices.uptime_pct + 5.0,
        "uptime {:.2} % vs {:.2} % without charging",
        r.indices.uptime_pct,
        none.result.indices.uptime_pct
    );
}

#[test]
fn one_amussel_mission_makes_the_same_planner_events_at_des_and_physics() {
    let s = scenario("one-amussel.ron");
    let mission = s.mission.as_ref().expect("a mission section");
    let method = GREEDY;
    let des = run_des(mission, method, 0, 0).expect("des runs");
    let phys = physics(&s, method, 0);
    let seq = |r: &MissionRun| -> Vec<(&'static str, u32)> {
        r.result
            .events
            .iter()
            .map(|e| (e.kind, e.amussel))
            .collect()
    };
    let (a, b) = (seq(&des), seq(&phys));
    // Docking takes time on the testbed, so fewer cycles fit: compare the common prefix,
    // at least two whole cycles (surfaced, docked, undocked).
    let n = a.len().min(b.len());
    assert!(n >= 6, "des {a:?}, physics {b:?}");
    assert_eq!(a[..n], b[..n]);
}

/// Mean ground speed over the cycles that start after `t_s` (m per thruster second).
fn speed_after(r: &MissionRun, t_s: f64) -> f64 {
    let after: Vec<_> = r
        .result
        .cycles
        .iter()
        .filter(|c| c.start_s >= t_s)
        .collect();
    let m: f64 = after.iter().map(|c| c.indices.movement_m).sum();
    let s: f64 = after.iter().map(|c| c.indices.movement_s).sum();
    m / s
}

/// The scenario with both front thrusters of aPad 1 at `effectiveness` from 100 s.
fn front_thrusters_at(effectiveness: f32) -> Scenario {
    let mut s = scenario("one-amussel.ron");
    for thruster in [0, 1] {
        add_fault(
            &mut s,
            100.0,
            FaultKind::ThrusterLoss {
                apad: ApadId(1),
                thruster,
                effectiveness,
            },
        );
    }
    s
}

#[test]
fn two_dead_front_thrusters_slow_the_apad_and_the_mission_goes_on() {
    let method = GREEDY;
    // Two thrusters of four left: the aPad can no longer make surge, sway and yaw at once,
    // and it captures in few attempts, but the planner goes on planning and sending it
    // out. One seed's ground speed is chaotic (0.47-0.92 of the healthy one over seeds
    // 0-3): their mean ratio is compared.
    let seeds = 0..4u64;
    let mut ratios = Vec::new();
    for seed in seeds {
        let healthy = physics(&scenario("one-amussel.ron"), method, seed);
        let failed = physics(&front_thrusters_at(0.0), method, seed);
        assert!(
            failed
                .result
                .cycles
                .iter()
                .filter(|c| c.start_s >= 100.0)
                .count()
                >= 2,
            "seed {seed}: the mission goes on after the failure: {:?}",
            failed.result.cycles.len()
        );
        ratios.push(speed_after(&failed, 100.0) / speed_after(&healthy, 100.0));
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    eprintln!("ground speed with dead thrusters / healthy: {ratios:.3?}");
    assert!(
        mean < 0.8,
        "ground speed with dead thrusters / healthy: {ratios:.3?}"
    );
}

#[test]
fn weakened_thrusters_are_made_up_for_and_the_apad_docks_on() {
    let method = GREEDY;
    let healthy = physics(&scenario("one-amussel.ron"), method, 0);
    // Both front thrusters at a quarter of their thrust: the allocation still reaches the
    // planner's 0.3 m/s reference and every docking after the fault captures (seeds 0-3).
    let weak = physics(&front_thrusters_at(0.25), method, 0);
    let after: Vec<_> = weak.attempts.iter().filter(|a| a.start_s > 100.0).collect();
    assert!(
        !after.is_empty() && after.iter().all(|a| a.captured),
        "every docking after the fault captures: {after:?}"
    );
    let ratio = speed_after(&weak, 100.0) / speed_after(&healthy, 100.0);
    assert!((0.95..1.05).contains(&ratio), "speed ratio {ratio:.3}");
}

#[test]
fn a_capture_counts_only_once_the_amussel_reports_it_is_charging() {
    // Which aMussel a dock caught is learnt from the aMussels' own reports (it senses the
    // coils' current), never from the world: with every link down around the first
    // capture, the aPad cannot tell, lets it go and collects it again later.
    let method = GREEDY;
    let healthy = physics(&scenario("one-amussel.ron"), method, 0);
    let first = healthy
        .attempts
        .iter()
        .find(|a| a.captured)
        .expect("the healthy mission docks");
    let mut s = scenario("one-amussel.ron");
    add_fault(
        &mut s,
        first.end_s - 5.0,
        FaultKind::CommLoss { duration_s: 30.0 },
    );
    let deaf = physics(&s, method, 0);
    let unheard = deaf
        .attempts
        .iter()
        .find(|a| a.final_phase == lagoon_vessels::docking::Phase::Docked)
        .expect("the slot still latches");
    assert!(
        !unheard.captured,
        "a latch nobody reported is not a docking: {unheard:?}"
    );
    assert!(
        !events_of(&deaf, "shed").is_empty(),
        "{:?}",
        deaf.result.events
    );
    assert!(
        deaf.attempts
            .iter()
            .any(|a| a.captured && a.start_s > first.end_s + 25.0),
        "collected again once the links are back: {:?}",
        deaf.attempts
    );
}

#[test]
fn one_seed_reproduces_a_physics_mission_bit_for_bit() {
    let s = scenario("one-amussel.ron");
    let method = Method::Single(lagoon_planner::heuristics::Heuristic::Cautious);
    let (a, b) = (physics(&s, method, 3), physics(&s, method, 3));
    let bits = |r: &MissionRun| {
        (
            r.result
                .events
                .iter()
                .map(|e| (e.t_s.to_bits(), e.kind, e.battery.to_bits()))
                .collect::<Vec<_>>(),
            r.result.indices.to_array().map(f64::to_bits),
            r.result
                .uptime_pct
                .iter()
                .map(|u| u.to_bits())
                .collect::<Vec<_>>(),
        )
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(
        bits(&a),
        bits(&physics(&s, method, 4)),
        "another seed, another mission"
    );
}

#[test]
fn a_mission_scenario_names_its_faults_by_the_mission_fleet() {
    let text = one_amussel_text();
    let bad = text.replace(
        "    mission: PlannerScenario(",
        "    faults: [(at_s: 10.0, kind: ThrusterLoss(apad: 2, thruster: 0, effectiveness: 0.5))],\n    mission: PlannerScenario(",
    );
    let e = Scenario::from_ron_str(&bad, "bad.ron").expect_err("aPad 2 does not exist");
    assert!(e.to_string().starts_with("bad.ron:"), "{e}");
    assert!(e.to_string().contains("faults[0]"), "{e}");
    let listed = text.replace(
        "    mission: PlannerScenario(",
        "    apads: [(id: 1, position_m: (0.0, 0.0))],\n    mission: PlannerScenario(",
    );
    let e = Scenario::from_ron_str(&listed, "listed.ron").expect_err("fleet from the mission");
    assert!(e.to_string().contains("`apads`"), "{e}");
}

/// The one-aMussel mission with `insert` (one line) after its line `after`, refused at
/// physics and pixel fidelity before any output, located at `field` on the inserted line
/// and naming `mention`; the discrete-event model runs it.
fn refused_at_the_physical_fidelities(
    tag: &str,
    after: &str,
    insert: &str,
    field: &str,
    mention: &str,
) {
    let text = one_amussel_text();
    let edited = text.replace(&format!("{after}\n"), &format!("{after}\n{insert}\n"));
    assert_ne!(edited, text);
    let line = 1 + edited.lines().position(|l| l == insert).unwrap();
    let dir = std::env::temp_dir().join(format!("lagoon-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{tag}.ron"));
    std::fs::write(&file, &edited).unwrap();
    let out = dir.join("out");
    let run = |fidelity: &str| lagoon_mission(&file, fidelity, &out, &["--mission-s", "60"]);
    for fidelity in ["physics", "pixels"] {
        let refused = run(fidelity);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success(), "{fidelity} ran: {stderr}");
        let at = format!("{}:{line}:13: `{field}`", file.display());
        assert!(stderr.contains(&at), "{fidelity}: {stderr}");
        assert!(stderr.contains(mention), "{fidelity}: {stderr}");
        assert!(
            !out.exists(),
            "{fidelity}: --out was created before the refusal"
        );
    }
    let des = run("des");
    assert!(
        des.status.success(),
        "{}",
        String::from_utf8_lossy(&des.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A drift beyond the eddies the vessels accept (0.5 m/s).
#[test]
fn a_drift_beyond_the_eddies_is_refused_at_physics_fidelity() {
    refused_at_the_physical_fidelities(
        "drift",
        "            amussels: 1,",
        "            drift_m_s: 0.8,",
        "mission.world.drift_m_s",
        "0.5 m/s",
    );
}

/// The discrete-event model's speed-factor failure (the testbed's thrusters fail through
/// `faults`).
#[test]
fn a_speed_factor_failure_is_refused_at_physics_fidelity_before_any_output() {
    refused_at_the_physical_fidelities(
        "speed-factor",
        "            docks: 4,",
        "            thruster_failure: Some((at_s: 100.0, speed_factor: 0.1)),",
        "mission.fleet.thruster_failure",
        "faults",
    );
}

/// README.md documents the mission's outputs field by field: `summary.json`'s keys (and
/// its indices') and every CSV's columns are the documented ones, in the files' order.
fn documented_as_the_readme_says(out: &Path, report: &serde_json::Value) {
    let documented =
        |file: &str| common::documented_names(&common::readme_section(&format!("#### `{file}`")));
    let keys: Vec<String> = report.as_object().unwrap().keys().cloned().collect();
    assert_eq!(documented("summary.json"), keys, "summary.json's keys");
    let indices = common::readme_section("#### `summary.json`");
    for index in report["indices"].as_object().unwrap().keys() {
        assert!(indices.contains(&format!("`{index}` (")), "indices.{index}");
    }
    for file in ["cycles.csv", "events.csv", "amussels.csv", "dockings.csv"] {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        let header: Vec<String> = text
            .lines()
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect();
        let mut rows = documented(file);
        // One `fitness_<heuristic>` column per heuristic the method selects among.
        if let Some(at) = rows.iter().position(|r| r == "fitness_<heuristic>") {
            let arms = ["greedy", "cautious", "rescue", "rush", "random-heuristic"];
            let fitness: Vec<String> = header[at.min(header.len())..].to_vec();
            assert!(!fitness.is_empty(), "{file}: no fitness column");
            for f in &fitness {
                let arm = f
                    .strip_prefix("fitness_")
                    .unwrap_or_else(|| panic!("{file}: {f}"));
                assert!(arms.contains(&arm), "{file}: {f}");
            }
            rows.splice(at..=at, fitness);
        }
        assert_eq!(rows, header, "{file}'s columns");
    }
    let topics = common::readme_section("#### `mission.mcap`");
    for topic in [
        "/mission/apads",
        "/mission/amussels",
        "/planner/events",
        "/planner/cycles",
    ] {
        assert!(topics.contains(&format!("| `{topic}` |")), "{topic}");
    }
}

#[test]
fn lagoon_mission_writes_its_logs_and_a_json_report() {
    let out = std::env::temp_dir().join(format!("lagoon-mission-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/one-amussel.ron");
    let output = lagoon_mission(
        &scenario,
        "physics",
        &out,
        &["--mission-s", "300", "--ros2-bag"],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    let report: serde_json::Value =
        serde_json::from_str(stdout.lines().last().expect("a JSON line")).expect("JSON");
    for key in [
        "fidelity",
        "uptime_mean_pct",
        "movement_s",
        "cycles",
        "charged",
        "sim_s",
        "wall_s",
    ] {
        assert!(!report[key].is_null(), "{key} in {report}");
    }
    assert_eq!(report["fidelity"], "physics");
    documented_as_the_readme_says(&out, &report);
    assert!(
        (report["sim_s"].as_f64().unwrap() - 300.0).abs() < 0.2,
        "{report}"
    );
    // The MCAP log: the vessels once per simulated second, every planner event.
    let bytes = std::fs::read(out.join("mission.mcap")).expect("mission.mcap");
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    let mut last_ns = 0;
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let message = message.expect("a message");
        assert!(message.log_time >= last_ns, "log times in order");
        last_ns = message.log_time;
        if message.channel.topic != "/tf" {
            serde_json::from_slice::<serde_json::Value>(&message.data).expect("JSON messages");
        }
        *counts.entry(message.channel.topic.clone()).or_default() += 1;
    }
    assert!(
        (300..=302).contains(&counts["/mission/apads"]),
        "{counts:?}"
    );
    let events = std::fs::read_to_string(out.join("events.csv")).expect("events.csv");
    assert_eq!(
        counts["/planner/events"],
        events.lines().count() - 1,
        "{counts:?}"
    );
    assert_eq!(
        report["charged"].as_u64().unwrap() as usize,
        events.lines().filter(|l| l.contains(",docked,")).count()
    );
    for png in [
        "mission_top.png",
        "mission_batteries.png",
        "mission_weights.png",
    ] {
        let image = image::open(out.join(png)).expect("a PNG");
        assert!(image.width() >= 600, "{png}");
    }
    // The field's reader agrees: the official `mcap` package reads every message; with its
    // CRCs checked, each against its channel's JSON schema, logged in UTC from the
    // scenario's start (2018-10-11T12:43:07.349Z by default).
    let foxglove = common::python("foxglove_check.py", &[&out.join("mission.mcap")]);
    let first_ns = foxglove["first_log_time_ns"].as_u64().unwrap();
    let start_ns = 1_539_261_787_349_000_000u64;
    assert!(
        (start_ns..start_ns + 1_000_000_000).contains(&first_ns),
        "{foxglove}"
    );
    assert_eq!(
        foxglove["messages"]["/planner/events"],
        counts["/planner/events"]
    );
    let checked = common::python("mission_mcap_check.py", &[&out]);
    assert_eq!(
        checked["events"].as_u64().unwrap() as usize,
        events.lines().count() - 1,
        "{checked}"
    );
    // The ROS 2 bag (`--ros2-bag`) reads with `rosbags`: every vessel's topics once per
    // logged second, every planner event.
    let bag = common::python("ros2_bag_check.py", &[&out.join("mission_ros2")]);
    let topics = &bag["topics"];
    let apads = counts["/mission/apads"] as u64;
    for (topic, msgtype) in [
        ("/tf", "tf2_msgs/msg/TFMessage"),
        ("/ground_truth/apad_1/pose", "geometry_msgs/msg/PoseStamped"),
        ("/apad_1/pose_estimate", "geometry_msgs/msg/PoseStamped"),
        ("/apad_1/battery", "sensor_msgs/msg/BatteryState"),
        (
            "/ground_truth/amussel_1/pose",
            "geometry_msgs/msg/PoseStamped",
        ),
        ("/amussel_1/battery", "sensor_msgs/msg/BatteryState"),
    ] {
        assert_eq!(topics[topic]["type"], msgtype, "{topic}");
        assert_eq!(topics[topic]["count"], apads, "{topic}");
    }
    assert_eq!(
        topics["/planner/events"]["count"].as_u64().unwrap() as usize,
        events.lines().count() - 1
    );
    assert_eq!(
        topics["/tf"]["frames"],
        serde_json::json!(["world->amussel_1", "world->apad_1"])
    );
    let dockings = std::fs::read_to_string(out.join("dockings.csv")).expect("dockings.csv");
    assert_eq!(
        dockings.lines().count() - 1,
        report["docking_attempts"].as_u64().unwrap() as usize
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_amussel_carried_off_is_reported_lost() {
    let mut s = scenario("one-amussel.ron");
    add_fault(
        &mut s,
        0.0,
        FaultKind::AmusselDrift {
            amussel: AmusselId(1),
            velocity_m_s: (0.1, 0.0),
        },
    );
    let run = physics(&s, GREEDY, 0);
    assert!(
        events_of(&run, "docked").is_empty(),
        "{:?}",
        run.result.events
    );
    let lost = events_of(&run, "lost");
    assert_eq!(lost.len(), 1, "{:?}", run.result.events);
    assert_eq!(lost[0].amussel, 1);
    let failed = run
        .attempts
        .iter()
        .filter(|a| !a.captured && a.amussel == AmusselId(1))
        .count();
    assert!(failed >= 3, "{:?}", run.attempts);
}

#[test]
fn a_gps_dropout_degrades_navigation_and_the_mission_goes_on() {
    let mut s = scenario("one-amussel.ron");
    add_fault(
        &mut s,
        50.0,
        FaultKind::SensorDropout {
            apad: ApadId(1),
            sensor: lagoon_vessels::faults::Sensor::Gps,
            duration_s: 300.0,
        },
    );
    // The navigation error (estimate − truth, m) in the dropout and after it, seen by the
    // mission's observer.
    let (mut during, mut after) = (0.0_f32, 0.0_f32);
    let observe = |v: &lagoon::mission::physics::MissionView| {
        let a = &v.sim.fleet.apads()[0];
        if let Some(p) = a.pose(&v.sim.world) {
            let [x, y] = a.estimate().position_m;
            let e = (x - p.translation.x).hypot(y - p.translation.y);
            if (60.0..350.0).contains(&v.time_s) {
                during = during.max(e);
            } else if v.time_s > 400.0 {
                after = after.max(e);
            }
        }
        true
    };
    let method = GREEDY;
    let run = run_physical(
        &s,
        ("test", Path::new(".")),
        RunId::new(method, 0, Fidelity::Physics),
        MeasuredKit::new(&s, model()),
        observe,
    )
    .expect("the mission runs");
    assert!(
        during > 2.0,
        "dead reckoning drifts without GPS: {during:.2} m"
    );
    assert!(after < 0.5, "GPS back: {after:.2} m");
    assert!(
        run.attempts.iter().any(|a| a.captured && a.start_s > 50.0),
        "{:?}",
        run.attempts
    );
}

/// The events of `one-amussel.ron`'s physics mission (greedy, seed 3) up to `until_s`, its
/// aPad starting at `charge` and recharging at `charger` if given.
fn one_amussel_events(charge: f32, charger: Option<ShoreCharger>, until_s: f64) -> Vec<Event> {
    one_amussel_watched(charge, charger, |v| v.time_s < until_s)
}

/// [`one_amussel_events`], the mission shown to `go_on` after every tick until it says stop.
fn one_amussel_watched(
    charge: f32,
    charger: Option<ShoreCharger>,
    mut go_on: impl FnMut(&lagoon::mission::physics::MissionView) -> bool,
) -> Vec<Event> {
    let s = scenario("one-amussel.ron");
    let mission = s.mission.as_ref().expect("a mission");
    let (mut physical, start) = lagoon::mission::mission_scenario(&s, mission, 3);
    physical.apads[0].battery.charge = charge;
    let sim = physical.build(Path::new("."), "test").expect("builds");
    let part = lagoon_planner::partition::partition(mission, &start.homes, &start.batteries, 3)
        .expect("partition");
    let agents = lagoon_planner::mission::zone_agents(mission, &part, &start.homes, GREEDY, 3, 0);
    let kit = MeasuredKit::new(&s, model());
    let mut m =
        lagoon::mission::physics::PhysicsMission::new(mission, sim, kit, (&start, part), agents)
            .with_shore_charger(charger);
    while m.tick().expect("ticks") && go_on(&m.view()) {}
    m.view().events.to_vec()
}

/// An aPad whose own battery runs out is reported once, when it happens: an event `flat`
/// (aMussel 0, the aPad's charge), which a healthy aPad never logs.
#[test]
fn an_apad_whose_battery_runs_out_is_reported_stranded() {
    let flat_events = |charge: f32| -> Vec<Event> {
        let mut events = one_amussel_events(charge, None, 120.0);
        events.retain(|e| e.kind == "flat");
        events
    };
    // 0.2 % of 207 Wh lasts about 45 s at the computer's and the Kinect's 32 W alone.
    let flat = flat_events(0.002);
    assert_eq!(flat.len(), 1, "{flat:?}");
    let e = &flat[0];
    assert_eq!((e.apad, e.amussel, e.battery), (1, 0, 0.0));
    assert!((20.0..60.0).contains(&e.t_s), "flat at {} s", e.t_s);
    assert!(flat_events(1.0).is_empty());
}

/// A 2 kW shore charger at the origin (5 m south of the aPad's start) with `reach_m`: go
/// below 0.3, charge to 0.95.
fn shore_charger(reach_m: f32) -> ShoreCharger {
    ShoreCharger {
        charger: ChargerSpec {
            position_m: (0.0, 0.0),
            reach_m,
            power_w: 2000.0,
        },
        recharge_below: 0.3,
        recharge_to: 0.95,
        reserve: 0.05,
    }
}

/// With a shore charger, an aPad whose own gauge reads below its threshold goes to it
/// before its next order (event `recharging`), charges there until the gauge reads 0.95
/// (`recharged`), then collects its aMussel; one starting full never goes.
#[test]
fn a_low_apad_recharges_at_the_shore_charger_and_goes_back_to_work() {
    // 5 m south of the aPad's start; 2 kW, so that 0.25 → 0.95 takes some 270 s.
    let charger = shore_charger(3.0);
    let events = |charge: f32| one_amussel_events(charge, Some(charger), f64::INFINITY);
    let low = events(0.25);
    let kinds: Vec<&str> = low.iter().map(|e| e.kind).collect();
    assert_eq!(kinds[..2], ["recharging", "recharged"], "{low:?}");
    let (left, charged) = (&low[0], &low[1]);
    assert_eq!((left.apad, left.amussel), (1, 0));
    assert!(
        left.t_s < 1.0 && (left.battery - 0.25).abs() < 0.01,
        "{left:?}"
    );
    assert!(charged.battery >= 0.95, "{charged:?}");
    // 0.7 of 207 Wh at 2 kW less the aPad's own 32 W: about 265 s, plus the 5 m there.
    let took = charged.t_s - left.t_s;
    assert!((265.0..400.0).contains(&took), "charged in {took} s");
    assert!(
        kinds[2..].contains(&"docked"),
        "then it collects the aMussel: {kinds:?}"
    );
    assert!(!kinds.contains(&"flat") && !kinds.contains(&"charger_missed"));
    let full = events(1.0);
    assert!(
        full.iter().all(|e| e.amussel != 0),
        "a full aPad never recharges: {full:?}"
    );
}

/// A charger whose 5 cm reach the aPad, holding station at it, keeps leaving and
/// re-entering: its current comes and goes, and the aPad stays plugged in until it is
/// charged. (It gives up only after `CHARGER_TIMEOUT_S` without current in a row; a first
/// version counted the minute from plugging in and gave up at 99 s with the pack at 0.45.)
#[test]
fn a_charge_current_that_comes_and_goes_keeps_the_apad_plugged_in() {
    let charger = shore_charger(0.05);
    let events = one_amussel_events(0.25, Some(charger), f64::INFINITY);
    let kinds: Vec<&str> = events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds[..2], ["recharging", "recharged"], "{events:?}");
    assert!(events[1].battery >= 0.95, "{events:?}");
    assert!(!kinds.contains(&"charger_missed"), "{kinds:?}");
}

/// An aPad whose gauge falls below the charger's threshold on its way to an aMussel turns
/// back to charge before it docks (the collection fails and the aMussel sinks again), then
/// goes back for it.
#[test]
fn an_apad_that_runs_low_on_its_way_turns_back_to_charge() {
    let charger = shore_charger(3.0);
    let events = one_amussel_events(0.3005, Some(charger), f64::INFINITY);
    let first = |kind: &str| events.iter().find(|e| e.kind == kind).map(|e| e.t_s);
    let (left, docked) = (first("recharging"), first("docked"));
    let (Some(left), Some(docked)) = (left, docked) else {
        panic!("no recharge or no docking: {events:?}");
    };
    assert!(
        left > 0.0 && left < docked,
        "it went to charge at {left} s, docked at {docked} s: {events:?}"
    );
    assert!(
        events[0].kind == "surfaced" && events[0].t_s == 0.0,
        "{events:?}"
    );
    assert!(first("recharged").is_some_and(|t| t < docked), "{events:?}");
}

/// An aPad whose way to the charger, at the drain its own gauge has shown while moving,
/// would bring it there with less than the charger's `reserve` recharges first and then
/// carries the order out: with a reserve of 0.9 (from 0.7, the gauge never below the
/// threshold) it leaves for the charger once it has docked its aMussel, putting off the
/// order to charge it there, and carries it home only after charging. A reserve of 0 lets
/// it go straight home.
#[test]
fn an_apad_short_of_range_to_the_charger_recharges_first() {
    let events_with = |reserve: f32| {
        let mut charger = shore_charger(3.0);
        // Never below the threshold: only the range can send it.
        charger.recharge_below = 0.05;
        charger.reserve = reserve;
        one_amussel_events(0.7, Some(charger), f64::INFINITY)
    };
    let first =
        |events: &[Event], kind: &str| events.iter().find(|e| e.kind == kind).map(|e| e.t_s);
    let short = events_with(0.9);
    let kinds: Vec<&str> = short.iter().map(|e| e.kind).collect();
    let (Some(docked), Some(left), Some(charged), Some(home)) = (
        first(&short, "docked"),
        first(&short, "recharging"),
        first(&short, "recharged"),
        first(&short, "undocked"),
    ) else {
        panic!("{kinds:?}: {short:?}");
    };
    assert!(
        docked <= left && left < charged && charged < home,
        "{short:?}"
    );
    let ample = events_with(0.0);
    assert!(first(&ample, "undocked").is_some(), "{ample:?}");
    assert!(first(&ample, "recharging").is_none(), "{ample:?}");
}

/// The thesis protocol runs on the testbed: every thesis method from the seed's start state
/// at physics fidelity, `fidelity` in its report, each stochastic method run `--runs` times,
/// and a deterministic heuristic's row is the per-cycle means of the very mission `physics`
/// runs (same seed, bit for bit).
#[test]
fn the_thesis_protocol_runs_on_the_testbed() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/one-amussel.ron");
    let out = std::env::temp_dir().join(format!("lagoon-thesis-physics-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = common::lagoon(
        &[
            "benchmark-planners",
            "--protocol",
            "thesis",
            "--fidelity",
            "physics",
        ],
        &file,
        &out,
        &["--runs", "2", "--first-seed", "0", "--json"],
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(stdout.lines().last().expect("a JSON line")).expect("JSON");
    assert_eq!(report["fidelity"], "physics");
    let methods = report["methods"].as_array().expect("methods");
    let s = scenario("one-amussel.ron");
    let names: Vec<&str> = methods
        .iter()
        .map(|m| m["method"].as_str().unwrap())
        .collect();
    let thesis: Vec<&str> = Method::thesis(s.mission.as_ref().unwrap())
        .iter()
        .map(|m| m.name())
        .collect();
    assert_eq!(names, thesis);
    let row = |name: &str| methods.iter().find(|m| m["method"] == name).unwrap();
    assert_eq!(
        row("roulette")["replicate_scores"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    let greedy = physics(&s, GREEDY, 0).result.cycle_means();
    assert_eq!(
        row("greedy")["cycle_means"]["uptime_pct"].as_f64(),
        Some(greedy.uptime_pct)
    );
    assert!(out.join("one-amussel-thesis.md").exists());
    let _ = std::fs::remove_dir_all(&out);
}

/// An aPad whose way to the charger grows short while it charges its aMussel in place goes
/// then, not when the order ends, and takes the charging up again once recharged: with a
/// reserve of 0.69 (from 0.7; the way fitted when it docked) it leaves while its aMussel is
/// still below the full threshold and still aboard, and releases it only after recharging.
#[test]
fn an_apad_whose_range_runs_short_while_it_charges_in_place_recharges_then() {
    let mut charger = shore_charger(3.0);
    charger.recharge_below = 0.05;
    charger.reserve = 0.69;
    let mut left_with = None;
    let events = one_amussel_watched(0.7, Some(charger), |v| {
        if left_with.is_none() && v.events.iter().any(|e| e.kind == "recharging") {
            left_with = Some((v.tasks[0], v.knowledge[0].battery));
        }
        true
    });
    let first = |kind: &str| events.iter().find(|e| e.kind == kind).map(|e| e.t_s);
    let (Some(docked), Some(left), Some(charged), Some(home)) = (
        first("docked"),
        first("recharging"),
        first("recharged"),
        first("undocked"),
    ) else {
        panic!("{events:?}");
    };
    assert!(
        docked < left && left < charged && charged < home,
        "{events:?}"
    );
    let (task, battery) = left_with.expect("it left");
    assert_eq!(task, "recharging");
    assert!(
        battery < 0.99,
        "its aMussel read {battery} when it left: {events:?}"
    );
}
