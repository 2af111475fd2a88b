//! `lagoon amussel-feed` against a real UDP client on 127.0.0.1: the client hears every
//! aMussel each period, says it has docked one, and that aMussel's battery then rises by
//! eq. 2.5 (θ-scaled) in the next packets while the others go on discharging by eq. 2.4;
//! released, it sinks where the aPad let it go.

use std::collections::BTreeMap;
use std::net::UdpSocket;
use std::path::Path;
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

/// The next aMussel packet, skipping none.
fn next(socket: &UdpSocket) -> AmusselPacket {
    let mut buf = [0u8; 4096];
    let (len, _) = socket
        .recv_from(&mut buf)
        .expect("a packet within the timeout");
    match serde_json::from_slice(&buf[..len]).expect("a feed packet") {
        Packet::Amussel(p) => p,
        other => panic!("not an aMussel packet: {other:?}"),
    }
}

#[test]
fn a_docked_amussel_charges_by_eq_2_5_and_the_others_discharge() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario_path = root.join("assets/scenarios/vil-pool.ron");
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    client
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let feed_addr = format!("127.0.0.1:{}", free_port());
    let _feed = Feed(
        Command::new(env!("CARGO_BIN_EXE_lagoon"))
            .args(["amussel-feed", "--scenario"])
            .arg(&scenario_path)
            .args(["--seed", "4", "--bind", &feed_addr, "--to"])
            .arg(client.local_addr().unwrap().to_string())
            .args(["--realtime-factor", "20", "--duration-s", "200"])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let text = std::fs::read_to_string(&scenario_path).unwrap();
    let planner: PlannerScenario = lagoon::scenario::Scenario::from_ron_str(&text, "vil-pool")
        .unwrap()
        .mission
        .unwrap();
    let start = start_state(&planner, 4);
    let n = planner.world.amussels;
    let minutes = simulated_minutes(1.0, planner.mission.time_scale);

    // The first period: every aMussel once, at its drawn home with its drawn battery.
    let first: Vec<AmusselPacket> = (0..n).map(|_| next(&client)).collect();
    for (k, p) in first.iter().enumerate() {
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

    // Dock aMussel 3 on aPad 1, then follow the packets for a few periods.
    let status = |docked: &[u32], x: f64| {
        serde_json::json!({
            "type": "apad_status", "apad_id": 1, "docked": docked,
            "position": {"x_m": x, "y_m": 5.0},
        })
        .to_string()
    };
    client
        .send_to(status(&[3], 12.0).as_bytes(), &feed_addr)
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut by_period: BTreeMap<u64, Vec<AmusselPacket>> = BTreeMap::new();
    let mut docked_from = None;
    while Instant::now() < deadline {
        let p = next(&client);
        if p.agent_id == 3 && p.charging && docked_from.is_none() {
            docked_from = Some(p.sequence);
        }
        let seq = p.sequence;
        by_period.entry(seq).or_default().push(p);
        if docked_from.is_some_and(|d| seq >= d + 4) && by_period[&seq].len() == n {
            break;
        }
    }
    let docked_from = docked_from.expect("aMussel 3 reported charging");
    let at = |seq: u64, id: u32| -> &AmusselPacket {
        by_period[&seq].iter().find(|p| p.agent_id == id).unwrap()
    };
    for seq in docked_from..docked_from + 4 {
        let (now, then) = (at(seq, 3), at(seq + 1, 3));
        assert!(then.charging && then.docked_at == Some(1) && then.surfaced);
        assert_eq!([then.position.x_m, then.position.y_m], [12.0, 5.0]);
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

    // Released 2 m on: it stops charging and sinks there.
    client
        .send_to(status(&[], 14.0).as_bytes(), &feed_addr)
        .unwrap();
    let released = loop {
        let p = next(&client);
        if p.agent_id == 3 && !p.charging {
            break p;
        }
        assert!(
            Instant::now() < deadline + Duration::from_secs(20),
            "never released"
        );
    };
    assert!(released.docked_at.is_none() && !released.surfaced);
    assert_eq!(released.position.depth_m, 2.5);
    assert!(
        (released.position.x_m - 14.0).abs() <= 0.005 * 2.0 + 1e-9,
        "drifts from 14 m"
    );
}
