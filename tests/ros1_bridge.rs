//! `lagoon dock --ros` against a real ROS 1 master: Debian's `roscore` on 127.0.0.1 and a
//! rospy node (`scripts/interop/ros1_controller.py`, system python3). The node receives the
//! camera and pose topics with the documented frame ids and simulated-time stamps; as the
//! external controller its `Twist` drives the aPad forward; lock step gives the same log twice.

use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, killpg};
use nix::unistd::Pid;
use serde_json::Value;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// One test at a time runs a master, a rospy node and a rendering `lagoon`: on two cores,
/// three at once starve each other's timing.
static ROS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ROS.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A fresh directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-ros1-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A `roscore` on a free port of 127.0.0.1, stopped (with its rosmaster and rosout) on drop.
struct Roscore {
    child: Child,
    uri: String,
    home: PathBuf,
}

impl Roscore {
    /// Starts one; the caller holds [`ROS`] so that one test at a time runs a master.
    fn start(name: &str) -> Self {
        // A port below Linux's ephemeral range (32768–60999), so no other process's
        // client or server socket is handed it between this check and roscore's bind.
        let port = (0..200)
            .map(|k| 20_000 + ((std::process::id() % 100) as u16 * 97 + k * 13) % 12_000)
            .find(|&p| TcpListener::bind(("127.0.0.1", p)).is_ok())
            .expect("a free port below 32768");
        let home = temp_dir(name);
        let uri = format!("http://127.0.0.1:{port}");
        let mut child = Command::new("roscore")
            .args(["-p", &port.to_string()])
            .env("ROS_HOME", &home)
            .env("ROS_MASTER_URI", &uri)
            .env("ROS_IP", "127.0.0.1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("roscore (Debian's ros-core; run scripts/setup.sh)");
        let start = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "roscore did not start"
            );
            assert!(
                child.try_wait().ok().flatten().is_none(),
                "roscore exited (port {port} taken?)"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        std::thread::sleep(Duration::from_secs(1));
        assert!(
            child.try_wait().ok().flatten().is_none(),
            "roscore exited (port {port} taken?)"
        );
        // rosout registers once the master is up.
        std::thread::sleep(Duration::from_secs(1));
        Self { child, uri, home }
    }

    fn env(&self, c: &mut Command) {
        c.env("ROS_MASTER_URI", &self.uri)
            .env("ROS_IP", "127.0.0.1")
            .env("ROS_HOME", &self.home);
    }
}

impl Drop for Roscore {
    fn drop(&mut self) {
        let _ = killpg(Pid::from_raw(self.child.id() as i32), Signal::SIGINT);
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.child.try_wait() {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = killpg(Pid::from_raw(self.child.id() as i32), Signal::SIGKILL);
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.home);
    }
}

/// Starts the rospy node: `count` odometry messages, answering each with surge `drive`;
/// `extra` arguments after.
fn node(core: &Roscore, count: u32, drive: Option<f64>, extra: &[&str]) -> Child {
    let mut c = Command::new("/usr/bin/python3");
    c.arg(Path::new(ROOT).join("scripts/interop/ros1_controller.py"))
        .args(["--count", &count.to_string(), "--timeout", "120"]);
    if let Some(u) = drive {
        c.args(["--drive", &u.to_string()]);
    }
    c.args(extra);
    core.env(&mut c);
    c.stdout(Stdio::piped())
        .spawn()
        .expect("Debian's /usr/bin/python3 with rospy (run scripts/setup.sh)")
}

/// What the node printed last.
fn summary(node: Child) -> Value {
    let out = node.wait_with_output().unwrap();
    assert!(out.status.success(), "the rospy node failed");
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last().unwrap_or_default()).expect("its JSON summary")
}

/// `lagoon dock` on the calm scenario for `seconds`, thresholder only, on `core` with
/// `ros_args`.
fn dock(core: &Roscore, out: &Path, seconds: u32, ros_args: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lagoon"));
    c.args(["dock", "--scenario"])
        .arg(Path::new(ROOT).join("assets/scenarios/dock-calm.ron"))
        .args([
            "--no-detector",
            "--duration-s",
            &seconds.to_string(),
            "--out",
        ])
        .arg(out)
        .args(["--ros", &core.uri])
        .args(ros_args);
    core.env(&mut c);
    let output = c.output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success() || output.status.code() == Some(3),
        "lagoon dock failed (not only 'not docked'):\n{stderr}"
    );
    output
}

/// Every `/vision/detections` message the node heard is the finds of `/vision/state` at the
/// same stamp: one `Detection2D` per box (the thresholder's first, then the detector's),
/// centre and size in raw-frame pixels of `apad/kinect_optical`, one hypothesis of class 0 with
/// its score. Returns how many finds there were in all.
fn detections_match_the_vision_state(s: &Value) -> usize {
    let states = s["vision"].as_array().unwrap();
    let detections = s["detections"].as_array().unwrap();
    assert!(!detections.is_empty(), "no /vision/detections heard");
    let mut finds = 0;
    for d in detections {
        let t = d["t"].as_u64().unwrap();
        assert_eq!(d["frame"], "apad/kinect_optical");
        let Some(state) = states.iter().find(|v| v["stamp_ns"].as_u64() == Some(t)) else {
            continue;
        };
        let mut expected = Vec::new();
        for (key, score) in [
            ("threshold_box_raw_px", Some(1.0)),
            ("detector_box_raw_px", state["detector_score"].as_f64()),
        ] {
            if let Some(b) = state[key].as_array() {
                let b: Vec<f64> = b.iter().map(|v| v.as_f64().unwrap()).collect();
                let centre = [(b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0];
                expected.push((centre, [b[2] - b[0], b[3] - b[1]], score.unwrap()));
            }
        }
        let got = d["finds"].as_array().unwrap();
        assert_eq!(got.len(), expected.len(), "at {t} ns: {d} vs {state}");
        for (g, (centre, size, score)) in got.iter().zip(expected) {
            let close = |v: &Value, w: [f64; 2]| {
                (0..2).all(|k| (v[k].as_f64().unwrap() - w[k]).abs() < 1e-3)
            };
            assert!(
                close(&g["center"], centre) && close(&g["size"], size),
                "{g} vs {state}"
            );
            assert_eq!(
                (g["t"].as_u64(), g["frame"].as_str()),
                (Some(t), Some("apad/kinect_optical"))
            );
            let results = g["results"].as_array().unwrap();
            assert_eq!(results.len(), 1, "{g}");
            assert_eq!(results[0][0], 0, "class id: {g}");
            assert!(
                (results[0][1].as_f64().unwrap() - score).abs() < 1e-6,
                "{g}"
            );
            finds += 1;
        }
    }
    finds
}

fn rows(out: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(out.join("samples.csv"))
        .unwrap()
        .records()
        .map(Result::unwrap)
        .collect()
}

#[test]
fn a_rospy_controller_drives_the_apad_in_lock_step_and_the_run_repeats() {
    let _one = one_at_a_time();
    let core = Roscore::start("core-lock");
    let out = temp_dir("lock");
    let mut logs = Vec::new();
    let mut seen = Vec::new();
    for run in 0..2 {
        let dir = out.join(format!("run{run}"));
        let listener = node(&core, 30, Some(0.3), &[]);
        dock(
            &core,
            &dir,
            3,
            &[
                "--ros-control",
                "external",
                "--lock-step",
                "--ros-timeout-s",
                "30",
            ],
        );
        seen.push(summary(listener));
        logs.push(std::fs::read(dir.join("samples.csv")).unwrap());
    }
    assert_eq!(logs[0], logs[1], "lock step: the same samples.csv twice");
    // (The cap is not yet in view in these 3 s: the arrays are empty, and typed all the same.)
    detections_match_the_vision_state(&seen[0]);

    let s = &seen[0];
    let odom = s["odom"].as_array().unwrap();
    assert_eq!(odom.len(), 30, "every tick's odometry");
    // Stamps are the simulated clock: whole-nanosecond steps, so k × 100 ms exactly.
    let stamps: Vec<u64> = odom.iter().map(|o| o["t"].as_u64().unwrap()).collect();
    for (k, o) in odom.iter().enumerate() {
        assert_eq!(stamps[k], k as u64 * 100_000_000, "tick {k}");
        assert_eq!(
            (o["frame"].as_str(), o["child"].as_str()),
            (Some("world"), Some("apad/base_link"))
        );
    }
    let clock: Vec<u64> = s["clock"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_u64().unwrap())
        .collect();
    // (The node may subscribe to /clock after the first tick; /apad/odom is latched.)
    assert!(
        clock.ends_with(&stamps[1..]),
        "/clock each tick: {clock:?} vs {stamps:?}"
    );
    let images = s["image"].as_array().unwrap();
    let image_stamps: Vec<u64> = images.iter().map(|i| i["t"].as_u64().unwrap()).collect();
    assert!(
        image_stamps.ends_with(&stamps[1..]),
        "a frame each tick: {image_stamps:?}"
    );
    for image in images {
        assert_eq!(image["frame"], "apad/kinect_optical");
        assert_eq!(image["encoding"], "rgb8");
        assert_eq!(image["size"], serde_json::json!([640, 480]));
        assert_eq!(
            (image["step"].as_u64(), image["bytes"].as_u64()),
            (Some(1920), Some(921_600))
        );
    }
    // The aPad's own gauges: its pack draining, its four docks open and empty.
    let battery = s["battery"].as_array().unwrap();
    assert!(battery.len() >= 29, "{} battery messages", battery.len());
    let charge: Vec<f64> = battery
        .iter()
        .map(|b| b["percentage"].as_f64().unwrap())
        .collect();
    assert!(charge.iter().all(|c| *c > 0.0 && *c <= 1.0), "{charge:?}");
    assert!(
        charge.windows(2).all(|w| w[1] <= w[0]),
        "the pack drains: {charge:?}"
    );
    assert!(charge.last() < charge.first(), "{charge:?}");
    let volts = battery[0]["voltage"].as_f64().unwrap();
    assert!((10.5..=16.8).contains(&volts), "{volts} V");
    assert_eq!(battery[0]["frame"], "apad/base_link");
    let docks = s["docks"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .as_array()
        .unwrap();
    assert_eq!(docks.len(), 4);
    for (i, d) in docks.iter().enumerate() {
        assert_eq!(d["index"], i);
        assert_eq!(
            (d["slot_occupied"].as_bool(), d["latched"].as_bool()),
            (Some(false), Some(false))
        );
    }
    let info = &s["camera_info"][0];
    assert_eq!(info["frame"], "apad/kinect_optical");
    assert_eq!(info["K"][8], 1.0);

    // The controller's 0.3 m/s surge is what the aPad was given from the second tick on, and
    // it moved: the log's true track runs ≈ forward.
    let rows = rows(&out.join("run0"));
    assert_eq!(rows.len(), 30);
    for row in &rows[1..] {
        assert_eq!(
            (&row[12], &row[13], &row[14]),
            ("0.3000", "0.0000", "0.0000")
        );
    }
    let at = |r: &csv::StringRecord| [r[1].parse::<f64>().unwrap(), r[2].parse::<f64>().unwrap()];
    let (first, last) = (at(&rows[0]), at(&rows[29]));
    let heading: f64 = rows[0][3].parse().unwrap();
    let moved = [last[0] - first[0], last[1] - first[1]];
    let forward = moved[0] * heading.cos() + moved[1] * heading.sin();
    assert!(forward > 0.3, "moved {moved:?}, {forward} m forward");
    assert!(
        forward > 0.9 * moved[0].hypot(moved[1]),
        "moved {moved:?} off the heading"
    );
    let truth = s["truth"].as_array().unwrap();
    let last_truth = &truth.last().unwrap()["xy"];
    assert!(
        (last_truth[0].as_f64().unwrap() - last[0]).abs() < 1e-3,
        "{last_truth} vs {last:?}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_free_running_lagoon_controlled_run_is_heard_and_waits_for_no_one() {
    let _one = one_at_a_time();
    let core = Roscore::start("core-free");
    let out = temp_dir("free");
    let listener = node(&core, 70, None, &[]);
    std::thread::sleep(Duration::from_secs(2));
    let wall = Instant::now();
    dock(&core, &out, 8, &["--realtime-factor", "2"]);
    let wall_s = wall.elapsed().as_secs_f64();
    let s = summary(listener);
    assert!(wall_s >= 4.0, "paced at twice real time: {wall_s} s");
    // In 8 s the cap comes into view (33 finds when this was written).
    let finds = detections_match_the_vision_state(&s);
    assert!(finds >= 10, "{finds} finds on /vision/detections");
    let odom = s["odom"].as_array().unwrap();
    assert_eq!(odom.len(), 70);
    let rows = rows(&out);
    // Lagoon's own controller drove: its speed references are in the log.
    assert!(rows.iter().any(|r| !r[12].is_empty()));
    for o in odom {
        let t = o["t"].as_u64().unwrap() as i64;
        let k = (t as f64 / 1e8).round() as i64;
        assert!((t - k * 100_000_000).abs() < 1_000, "a tick's time: {t} ns");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_external_controller_closes_the_shutter() {
    let _one = one_at_a_time();
    let core = Roscore::start("core-shutter");
    let out = temp_dir("shutter");
    let listener = node(&core, 8, Some(0.0), &["--shutter-at", "3"]);
    dock(
        &core,
        &out,
        3,
        &["--ros-control", "external", "--realtime-factor", "0.5"],
    );
    let s = summary(listener);
    assert_eq!(s["odom"].as_array().unwrap().len(), 8);
    let rows = rows(&out);
    let closing: Vec<bool> = rows.iter().map(|r| &r[15] == "1").collect();
    let first = closing
        .iter()
        .position(|c| *c)
        .expect("the shutter was closed");
    assert!(first >= 3, "closed only after the command: tick {first}");
    assert!(
        closing[first..].iter().all(|c| *c),
        "and stays closed: {closing:?}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// A rospy node from `scripts/interop/` that prints `ready` once it has subscribed and a
/// JSON summary last.
struct ReadyNode {
    child: Child,
    stdout: std::io::BufReader<std::process::ChildStdout>,
}

impl ReadyNode {
    /// Starts `script` with `args` on `core` and waits for its `ready`.
    fn start(core: &Roscore, script: &str, args: &[&str]) -> Self {
        let mut c = Command::new("/usr/bin/python3");
        c.arg(Path::new(ROOT).join("scripts/interop").join(script))
            .args(args);
        core.env(&mut c);
        let mut child = c
            .stdout(Stdio::piped())
            .spawn()
            .expect("Debian's /usr/bin/python3 with rospy (run scripts/setup.sh)");
        let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
        let mut line = String::new();
        std::io::BufRead::read_line(&mut stdout, &mut line).unwrap();
        assert_eq!(line.trim(), "ready", "{script} did not start");
        Self { child, stdout }
    }

    /// `ros1_fleet_driver.py` with `args`.
    fn fleet_driver(core: &Roscore, args: &[&str]) -> Self {
        Self::start(
            core,
            "ros1_fleet_driver.py",
            &[args, &["--timeout", "120"]].concat(),
        )
    }

    /// Asks it to stop (SIGTERM), once what it should hear has had time to arrive.
    fn terminate(&self) {
        std::thread::sleep(Duration::from_secs(1));
        nix::sys::signal::kill(Pid::from_raw(self.child.id() as i32), Signal::SIGTERM).unwrap();
    }

    /// Its JSON summary, once it has exited.
    fn summary(mut self) -> Value {
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut self.stdout, &mut rest).unwrap();
        assert!(self.child.wait().unwrap().success(), "the node failed");
        serde_json::from_str(rest.lines().last().unwrap_or_default()).unwrap()
    }
}

/// `lagoon run --ros` on `core` with `args`, into `out`.
fn lagoon_run(core: &Roscore, out: &Path, args: &[&str]) {
    let mut run = Command::new(env!("CARGO_BIN_EXE_lagoon"));
    run.arg("run")
        .args(args)
        .arg("--out")
        .arg(out)
        .args(["--ros", &core.uri]);
    core.env(&mut run);
    let output = run.output().unwrap();
    assert!(
        output.status.success(),
        "lagoon run --ros failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// aPad 1's rows of a run's `trajectory.csv`.
fn apad_track(out: &Path) -> Vec<[f64; 2]> {
    csv::Reader::from_path(out.join("trajectory.csv"))
        .unwrap()
        .records()
        .map(Result::unwrap)
        .filter(|r| &r[1] == "apad1")
        .map(|r| [r[2].parse().unwrap(), r[3].parse().unwrap()])
        .collect()
}

/// `lagoon run --ros`: a rospy node sends aPad 1 a goal 3 m north; the aPad goes there (its
/// logged true track ends within 0.5 m of it), and the node hears its odometry (world →
/// apad_1/base_link, stamped every 100 ms of simulated time exactly), its true pose, its
/// battery, aMussel 1's battery, the clock and every vessel's and tracked body's frame on /tf.
#[test]
fn a_rospy_node_sends_an_apad_to_a_goal_in_a_physics_run() {
    let _one = one_at_a_time();
    let core = Roscore::start("core-run");
    let out = temp_dir("run");
    let driver = ReadyNode::fleet_driver(
        &core,
        &["--apad", "1", "--goal", "0", "3", "--count", "150"],
    );
    lagoon_run(&core, &out, &["--seconds", "20", "--realtime-factor", "4"]);
    let s = driver.summary();

    // The aPad went to the goal: its last logged true position is near (0, 3).
    let [x, y] = *apad_track(&out).last().unwrap();
    assert!(x.hypot(y - 3.0) < 0.5, "the aPad ended at ({x:.2}, {y:.2})");

    assert_eq!(s["odom_count"], 150, "{s}");
    let (first, last) = (&s["first"], &s["last"]);
    assert_eq!(
        (first["frame"].as_str(), first["child"].as_str()),
        (Some("world"), Some("apad_1/base_link"))
    );
    // Stamps are the engine's whole-nanosecond clock: multiples of 100 ms exactly.
    for o in [first, last] {
        assert_eq!(o["t"].as_u64().unwrap() % 100_000_000, 0, "{o}");
    }
    assert!(
        last["y"].as_f64().unwrap() > 2.0,
        "the estimate moved north: {last}"
    );
    assert_eq!(s["truth"]["frame"], "world");
    // A live subscriber may miss a message or two while it connects (149 seen once in CI).
    assert!(s["clock"].as_u64().unwrap() >= 145, "{s}");
    let tf: Vec<&str> = s["tf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    for frame in [
        "world->apad_1/base_link",
        "world->amussel_1",
        "world->buoy",
        "world->debris",
    ] {
        assert!(tf.contains(&frame), "{frame} in {tf:?}");
    }
    let battery = &s["battery"];
    assert_eq!(battery["frame"], "apad_1/base_link");
    let percentage = battery["percentage"].as_f64().unwrap();
    assert!(percentage > 0.0 && percentage <= 1.0, "{battery}");
    let amussel = &s["amussel_battery"];
    assert_eq!(amussel["frame"], "amussel_1");
    let percentage = amussel["percentage"].as_f64().unwrap();
    assert!(percentage > 0.0 && percentage <= 1.0, "{amussel}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `lagoon run --ros --lock-step`: a rospy node answers every one of aPad 1's 31 odometry
/// messages (3 s at 10 Hz, both ends) with a 0.3 m/s surge; the run waits for each answer, so
/// twice from the same seed gives the same `trajectory.csv`, and the aPad went forward.
#[test]
fn a_lock_step_physics_run_repeats_and_goes_where_it_was_driven() {
    let _one = one_at_a_time();
    let core = Roscore::start("core-run-lock");
    let out = temp_dir("run-lock");
    let mut logs = Vec::new();
    for run in 0..2 {
        let dir = out.join(format!("run{run}"));
        let driver =
            ReadyNode::fleet_driver(&core, &["--apad", "1", "--drive", "0.3", "--count", "31"]);
        lagoon_run(
            &core,
            &dir,
            &["--seconds", "3", "--lock-step", "--ros-timeout-s", "30"],
        );
        let s = driver.summary();
        assert_eq!(s["odom_count"], 31, "{s}");
        assert_eq!(s["last"]["t"], 3_000_000_000u64, "{s}");
        logs.push(std::fs::read(dir.join("trajectory.csv")).unwrap());
    }
    assert_eq!(logs[0], logs[1], "lock step: the same trajectory.csv twice");
    let track = apad_track(&out.join("run0"));
    let (first, last) = (track[0], *track.last().unwrap());
    let moved = (last[0] - first[0]).hypot(last[1] - first[1]);
    assert!(moved > 0.3, "driven at 0.3 m/s for 3 s, moved {moved:.2} m");
    let _ = std::fs::remove_dir_all(&out);
}

/// `lagoon mission --ros`: a physics mission (one aPad, one aMussel, 300 s) published live,
/// the planner driving. A rospy node, waited for (`--ros-wait-for` its name), hears every planner
/// event of `events.csv` in order, the fleet once per simulated second (`/clock`, `/tf` with
/// both vessels, the aPad's odometry, both batteries, the aMussel's true pose) and the aPad's
/// orders on `/mission/apads`.
#[test]
fn a_physics_mission_is_heard_live_on_ros1() {
    let _one = one_at_a_time();
    let core = Roscore::start("core-mission");
    let out = temp_dir("mission");
    let listener = ReadyNode::start(&core, "ros1_mission_listener.py", &[]);

    let mut mission = Command::new(env!("CARGO_BIN_EXE_lagoon"));
    mission
        .args(["mission", "--scenario"])
        .arg(Path::new(ROOT).join("tests/missions/one-amussel.ron"))
        .args(["--method", "greedy", "--seed", "0", "--fidelity", "physics"])
        .args(["--mission-s", "300", "--out"])
        .arg(&out)
        .args(["--ros", &core.uri])
        .args(["--ros-wait-for", "lagoon_test_mission_listener"]);
    core.env(&mut mission);
    let output = mission.output().unwrap();
    assert!(
        output.status.success(),
        "lagoon mission --ros failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    listener.terminate();
    let s = listener.summary();

    // Every planner event, in order, as events.csv has them.
    let events: Vec<csv::StringRecord> = csv::Reader::from_path(out.join("events.csv"))
        .unwrap()
        .records()
        .map(Result::unwrap)
        .collect();
    let heard = s["events"].as_array().unwrap();
    assert!(events.len() >= 2, "{} events", events.len());
    assert_eq!(heard.len(), events.len(), "{heard:?}");
    for (h, e) in heard.iter().zip(&events) {
        assert_eq!(h["kind"].as_str(), Some(&e[2]), "{h} vs {e:?}");
        assert_eq!(h["amussel"].as_u64(), e[3].parse().ok(), "{h} vs {e:?}");
        let t: f64 = e[0].parse().unwrap();
        assert!(
            (h["t_s"].as_f64().unwrap() - t).abs() < 1e-3,
            "{h} vs {e:?}"
        );
    }
    // The fleet once per simulated second.
    let counts = &s["counts"];
    let per_second = counts["/clock"].as_u64().unwrap();
    assert!((300..=302).contains(&per_second), "{counts}");
    for topic in [
        "/tf",
        "/apad_1/odom",
        "/apad_1/battery",
        "/amussel_1/battery",
        "/ground_truth/amussel_1/pose",
        "/mission/apads",
        "/mission/amussels",
    ] {
        assert_eq!(
            counts[topic].as_u64(),
            Some(per_second),
            "{topic}: {counts}"
        );
    }
    let cycles = std::fs::read_to_string(out.join("cycles.csv")).unwrap();
    assert_eq!(
        counts["/planner/cycles"].as_u64().unwrap_or(0) as usize,
        cycles.lines().count() - 1
    );
    let clock: Vec<u64> = s["clock"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_u64().unwrap())
        .collect();
    // The first tick (0.1 s), then every whole second of the engine's nanosecond clock.
    assert_eq!(clock[0], 100_000_000);
    for (k, t) in clock.iter().enumerate().skip(1) {
        assert_eq!(*t, k as u64 * 1_000_000_000, "{clock:?}");
    }
    let odom = s["odom"].as_array().unwrap();
    let stamps: Vec<u64> = odom.iter().map(|o| o["t"].as_u64().unwrap()).collect();
    assert_eq!(stamps, clock, "the odometry at each clock tick");
    assert_eq!(
        (odom[0]["frame"].as_str(), odom[0]["child"].as_str()),
        (Some("world"), Some("apad_1/base_link"))
    );
    let tf: Vec<&str> = s["tf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    assert_eq!(tf, ["world->amussel_1", "world->apad_1/base_link"]);
    for (key, frame) in [
        ("apad_battery", "apad_1/base_link"),
        ("amussel_battery", "amussel_1"),
    ] {
        let b = &s[key];
        assert_eq!(b["frame"], frame, "{b}");
        let p = b["percentage"].as_f64().unwrap();
        assert!(p > 0.0 && p <= 1.0, "{b}");
    }
    assert_eq!(s["amussel_truth"]["frame"], "world");
    // The planner's orders: the aPad went for the aMussel and docked it.
    let orders: Vec<&str> = s["orders"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o.as_str().unwrap())
        .collect();
    assert!(orders.len() >= 2, "{orders:?}");
    let _ = std::fs::remove_dir_all(&out);
}
