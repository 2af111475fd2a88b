//! `lagoon amussel-feed` against real UDP clients on 127.0.0.1, one in Rust and one in plain
//! Python (`scripts/interop/amussel_feed_client.py`, the standard library's socket and json):
//! the client hears every aMussel each period, says it has docked one, and that aMussel's
//! battery then rises by eq. 2.5 (θ-scaled) in the next packets while the others go on
//! discharging by eq. 2.4; released, it sinks where the aPad let it go.

use std::collections::BTreeMap;
use std::io::BufRead;
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use lagoon_bridge::feed::{AmusselPacket, Packet};
use lagoon_planner::battery::{charged, discharged, simulated_minutes};
use lagoon_planner::mission::start_state;
use lagoon_planner::scenario::PlannerScenario;

/// A free UDP port on 127.0.0.1.
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

struct Feed(Child);

impl Drop for Feed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// An aMussel packet from its JSON.
fn amussel(json: &[u8]) -> AmusselPacket {
    match serde_json::from_slice(json).expect("a feed packet") {
        Packet::Amussel(p) => p,
        other => panic!("not an aMussel packet: {other:?}"),
    }
}

/// The next aMussel packet, skipping none.
fn next(socket: &UdpSocket) -> AmusselPacket {
    let mut buf = [0u8; 4096];
    let (len, _) = socket
        .recv_from(&mut buf)
        .expect("a packet within the timeout");
    amussel(&buf[..len])
}

/// The scenario both tests run, and the feed's seed.
const SCENARIO: &str = "assets/scenarios/vil-pool.ron";
const SEED: u64 = 4;
/// The client docks aMussel 3 on aPad 1 at (12, 5) and releases it at (14, 5).
const DOCKED: u32 = 3;
const DOCK_AT: [f64; 2] = [12.0, 5.0];
const RELEASE_AT: [f64; 2] = [14.0, 5.0];

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENARIO)
}

/// The feed on `bind`, sending to `client`.
fn feed(bind: &str, client: &str) -> Feed {
    Feed(
        Command::new(env!("CARGO_BIN_EXE_lagoon"))
            .args(["amussel-feed", "--scenario"])
            .arg(scenario_path())
            .args(["--seed", &SEED.to_string(), "--bind", bind, "--to", client])
            .args(["--realtime-factor", "20", "--duration-s", "200"])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    )
}

/// An `apad_status` datagram: aPad 1 holds `docked`, at `at`.
fn status(docked: &[u32], at: [f64; 2]) -> String {
    serde_json::json!({
        "type": "apad_status", "apad_id": 1, "docked": docked,
        "position": {"x_m": at[0], "y_m": at[1]},
    })
    .to_string()
}

/// What a client heard, in order: the first period (every aMussel at its drawn home with its
/// drawn battery); from the status on, aMussel [`DOCKED`] charging by eq. 2.5 at the aPad's
/// position for four periods while aMussel 5 discharges by eq. 2.4; released, it sinks
/// where it was let go.
fn check(packets: &[AmusselPacket]) {
    let text = std::fs::read_to_string(scenario_path()).unwrap();
    let planner: PlannerScenario = lagoon::scenario::Scenario::from_ron_str(&text, "vil-pool")
        .unwrap()
        .mission
        .unwrap();
    let start = start_state(&planner, SEED);
    let n = planner.world.amussels;
    let minutes = simulated_minutes(1.0, planner.mission.time_scale);

    for (k, p) in packets[..n].iter().enumerate() {
        assert_eq!(p.agent_id, k as u32 + 1);
        assert_eq!((p.sequence, p.time_s), (0, 0.0));
        assert_eq!(p.battery, start.batteries[k]);
        assert_eq!(
            [p.position.x_m, p.position.y_m],
            [start.homes[k].x, start.homes[k].y]
        );
        assert_eq!(p.position.depth_m, 2.5, "vil-pool's flat seabed");
        assert!(!p.charging && p.docked_at.is_none());
    }
    let docked_from = packets
        .iter()
        .find(|p| p.agent_id == DOCKED && p.charging)
        .expect("the aMussel reported charging")
        .sequence;
    let mut by_period: BTreeMap<u64, Vec<&AmusselPacket>> = BTreeMap::new();
    for p in packets {
        by_period.entry(p.sequence).or_default().push(p);
    }
    let at = |seq: u64, id: u32| -> &AmusselPacket {
        by_period[&seq]
            .iter()
            .find(|p| p.agent_id == id)
            .unwrap_or_else(|| panic!("aMussel {id} in period {seq}"))
    };
    for seq in docked_from..docked_from + 4 {
        let (now, then) = (at(seq, DOCKED), at(seq + 1, DOCKED));
        assert!(then.charging && then.docked_at == Some(1) && then.surfaced);
        assert_eq!([then.position.x_m, then.position.y_m], DOCK_AT);
        assert_eq!(
            then.battery,
            charged(now.battery, minutes),
            "eq. 2.5 over one period"
        );
        assert!(then.battery > now.battery);
        let (now, then) = (at(seq, 5), at(seq + 1, 5));
        assert!(!then.charging);
        assert_eq!(then.battery, discharged(now.battery, minutes), "eq. 2.4");
        assert!(then.battery < now.battery);
    }
    let released = packets
        .iter()
        .filter(|p| p.agent_id == DOCKED && p.sequence > docked_from)
        .find(|p| !p.charging)
        .expect("released");
    assert!(released.docked_at.is_none() && !released.surfaced);
    assert_eq!(released.position.depth_m, 2.5);
    assert!(
        (released.position.x_m - RELEASE_AT[0]).abs() <= 0.005 * 2.0 + 1e-9,
        "drifts from {} m: {released:?}",
        RELEASE_AT[0]
    );
}

#[test]
fn a_docked_amussel_charges_by_eq_2_5_and_the_others_discharge() {
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    client
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let feed_addr = format!("127.0.0.1:{}", free_port());
    let _feed = feed(&feed_addr, &client.local_addr().unwrap().to_string());
    let n = 12;
    let mut packets: Vec<AmusselPacket> = (0..n).map(|_| next(&client)).collect();

    // Dock aMussel 3 on aPad 1, then follow the packets for a few periods.
    client
        .send_to(status(&[DOCKED], DOCK_AT).as_bytes(), &feed_addr)
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(40);
    let mut docked_from = None;
    loop {
        assert!(Instant::now() < deadline, "never charged for five periods");
        let p = next(&client);
        if p.agent_id == DOCKED && p.charging && docked_from.is_none() {
            docked_from = Some(p.sequence);
        }
        let seq = p.sequence;
        packets.push(p);
        if docked_from.is_some_and(|d| seq >= d + 5) {
            break;
        }
    }
    // Released 2 m on: it stops charging and sinks there.
    client
        .send_to(status(&[], RELEASE_AT).as_bytes(), &feed_addr)
        .unwrap();
    loop {
        assert!(Instant::now() < deadline, "never released");
        let p = next(&client);
        let done = p.agent_id == DOCKED && !p.charging;
        packets.push(p);
        if done {
            break;
        }
    }
    check(&packets);
}

#[test]
fn a_python_client_docks_and_releases_an_amussel() {
    let feed_addr = format!("127.0.0.1:{}", free_port());
    let mut client = Command::new("/usr/bin/python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/interop/amussel_feed_client.py"))
        .args(["--feed", &feed_addr, "--dock", &DOCKED.to_string(), "--at"])
        .args(DOCK_AT.map(|v| v.to_string()))
        .arg("--release-at")
        .args(RELEASE_AT.map(|v| v.to_string()))
        .stdout(Stdio::piped())
        .spawn()
        .expect("/usr/bin/python3");
    let mut stdout = std::io::BufReader::new(client.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let port = line
        .trim()
        .strip_prefix("ready ")
        .unwrap_or_else(|| panic!("the client said {line:?}"));
    let _feed = feed(&feed_addr, &format!("127.0.0.1:{port}"));
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut rest).unwrap();
    assert!(client.wait().unwrap().success(), "the Python client failed");
    let heard: Vec<serde_json::Value> =
        serde_json::from_str(rest.lines().last().unwrap_or_default()).expect("its packets");
    let packets: Vec<AmusselPacket> = heard
        .iter()
        .map(|p| amussel(p.to_string().as_bytes()))
        .collect();
    check(&packets);
}
