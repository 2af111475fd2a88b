//! `lagoon dock --live`: a client of the Foxglove WebSocket protocol on 127.0.0.1
//! (`scripts/interop/foxglove_live_client.py`, `websocket-client`) connects, subscribes to
//! the camera and pose topics and receives them decoded with the advertised schemas, stamped
//! in UTC from the scenario's start; and the run is the same with and without the client,
//! down to the bytes of its MCAP log.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

mod common;

use lagoon::dock_log::mcap_log::topics;

/// Exit status of a docking that ran but did not dock (README "Exit codes").
const NOT_DOCKED: i32 = 3;
/// 2018-10-11T12:43:07.349Z, the default start, in UTC nanoseconds.
const START_NS: u64 = 1_539_261_787_349_000_000;

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-live-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// `lagoon dock` for 3 s of the default scenario into `out`, with `extra` flags.
fn dock(out: &Path, extra: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_lagoon"));
    command
        .args(["dock", "--duration-s", "3", "--out"])
        .arg(out)
        .args(extra);
    command
}

#[test]
fn a_live_client_receives_the_run_and_changes_nothing() {
    let served = out_dir("served");
    let mut run = dock(&served, &["--live", "127.0.0.1:0", "--live-wait"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("lagoon runs");
    // The server prints its address (a free port) before it waits for a client.
    let mut stderr = BufReader::new(run.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(
            stderr.read_line(&mut line).unwrap() > 0,
            "no address printed"
        );
        if let Some(at) = line.find("ws://") {
            break line[at..].split_whitespace().next().unwrap().to_owned();
        }
    };
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let drain = std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));

    let topics_asked = [topics::IMAGE, topics::APAD_ESTIMATE, topics::APAD_POSE];
    let mut client_args = vec![url.as_str(), "--topics"];
    client_args.extend(topics_asked);
    client_args.extend(["--count", "20", "--timeout-s", "120"]);
    let summary = common::python("foxglove_live_client.py", &client_args);
    assert_eq!(
        run.wait().unwrap().code(),
        Some(NOT_DOCKED),
        "3 s is too short to dock"
    );
    drain.join().unwrap().unwrap();

    assert_eq!(summary["server"], "lagoon");
    let advertised: Vec<&str> = summary["advertised"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    let mut all = topics::ALL.to_vec();
    all.sort();
    assert_eq!(advertised, all, "every topic of the log is served");
    for topic in [topics::IMAGE, topics::APAD_ESTIMATE, topics::APAD_POSE] {
        let got = &summary["received"][topic];
        assert_eq!(got["messages"], 20, "{topic}");
        // --live-wait: the client was subscribed before the first tick.
        assert_eq!(got["first_log_time_ns"], START_NS, "{topic}");
        assert_eq!(
            got["last_log_time_ns"],
            START_NS + 1_900_000_000,
            "{topic}: 20 ticks of 0.1 s"
        );
        assert_eq!(got["last"]["timestamp_ns"], got["last_log_time_ns"]);
    }
    assert_eq!(summary["received"][topics::IMAGE]["last"]["format"], "jpeg");
    assert_eq!(summary["received"][topics::IMAGE]["last"]["jpeg"], true);
    assert_eq!(
        summary["received"][topics::APAD_ESTIMATE]["last"]["frame_id"],
        "world"
    );
    // The `time` capability: the simulated UTC time is broadcast each tick (it travels apart
    // from the data, so the last ticks' may come after the client stops).
    assert!(
        summary["time_messages"].as_u64().unwrap() >= 10,
        "{summary}"
    );

    // The same run without a server: the same samples, report and log, byte for byte.
    let alone = out_dir("alone");
    let status = dock(&alone, &[]).output().expect("lagoon runs").status;
    assert_eq!(status.code(), Some(NOT_DOCKED));
    for file in ["samples.csv", "dock.mcap"] {
        assert_eq!(
            std::fs::read(served.join(file)).unwrap(),
            std::fs::read(alone.join(file)).unwrap(),
            "{file} differs with a live client"
        );
    }
    let report = |dir: &Path| {
        let mut r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
        for wall in ["wall_s", "real_time_factor"] {
            r.as_object_mut().unwrap().remove(wall);
        }
        r
    };
    assert_eq!(report(&served), report(&alone));
    for dir in [served, alone] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn bad_live_flags_are_refused_before_any_work() {
    let out = out_dir("bad");
    for (flags, expected) in [
        (
            &["--live", "not-an-address"][..],
            "--live: expected an address",
        ),
        (&["--live-wait"][..], "--live-wait needs --live"),
    ] {
        let output = dock(&out, flags).output().expect("lagoon runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{flags:?}");
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
        assert!(!out.exists(), "{flags:?}: nothing written");
    }
}
