//! The feed over UDP: packets to every peer each period (paced against the wall clock at a
//! real-time factor), aPad status packets read in between.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use thiserror::Error;

use super::{Change, Feed, Packet};

/// Longest wait for a status packet before the stop flag is looked at again.
const POLL: Duration = Duration::from_millis(50);
/// Largest datagram read.
const MAX_DATAGRAM: usize = 65_507;

/// Where and how fast the feed runs.
#[derive(Clone, Debug, PartialEq)]
pub struct NetParams {
    /// Address the feed sends from and listens on.
    pub bind: SocketAddr,
    /// Where the packets go (aPads, or a broadcast address the user names); every aPad that
    /// sends a status is added.
    pub peers: Vec<SocketAddr>,
    /// Simulated time between an aMussel's packets (s).
    pub period_s: f64,
    /// Simulated seconds per wall-clock second.
    pub realtime_factor: f64,
    /// Simulated time to run for (s); `None` runs until stopped.
    pub duration_s: Option<f64>,
}

/// Why the feed stopped early.
#[derive(Debug, Error)]
pub enum FeedError {
    #[error("binding the feed's UDP socket to {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("sending to {addr}: {source}")]
    Send {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("reading the feed's UDP socket: {0}")]
    Recv(std::io::Error),
    #[error("encoding a packet: {0}")]
    Json(#[from] serde_json::Error),
}

/// What a run of the feed did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Simulated time reached (s).
    pub time_s: f64,
    pub packets_sent: u64,
    pub statuses_received: u64,
    /// Datagrams that were not a status packet, with the sender and why.
    pub rejected: Vec<(SocketAddr, String)>,
    /// What the statuses changed, at the simulated time they arrived (s).
    pub changes: Vec<(f64, Change)>,
}

/// Runs `feed` over UDP until `params.duration_s` or `stop`; `on_change` hears each change.
pub fn serve(
    feed: &mut Feed,
    params: &NetParams,
    stop: &AtomicBool,
    mut on_change: impl FnMut(f64, &Change),
) -> Result<Summary, FeedError> {
    let socket = UdpSocket::bind(params.bind).map_err(|source| FeedError::Bind {
        addr: params.bind,
        source,
    })?;
    socket.set_broadcast(true).map_err(FeedError::Recv)?;
    let mut peers = params.peers.clone();
    let mut summary = Summary::default();
    let period_wall = Duration::from_secs_f64(params.period_s / params.realtime_factor);
    let mut next_send = Instant::now();
    let mut buf = vec![0u8; MAX_DATAGRAM];
    loop {
        let now = Instant::now();
        if now >= next_send {
            for packet in feed.packets() {
                let bytes = serde_json::to_vec(&Packet::Amussel(packet))?;
                for &addr in &peers {
                    socket
                        .send_to(&bytes, addr)
                        .map_err(|source| FeedError::Send { addr, source })?;
                    summary.packets_sent += 1;
                }
            }
            if params.duration_s.is_some_and(|d| feed.time_s() >= d) {
                break;
            }
            feed.advance(params.period_s);
            next_send += period_wall;
            continue;
        }
        if stop.load(Ordering::SeqCst) {
            break;
        }
        socket
            .set_read_timeout(Some(
                (next_send - now).clamp(Duration::from_millis(1), POLL),
            ))
            .map_err(FeedError::Recv)?;
        let (len, from) = match socket.recv_from(&mut buf) {
            Ok(got) => got,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue;
            }
            // A peer that is not listening (ICMP port unreachable) is not the feed's fault.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
            Err(e) => return Err(FeedError::Recv(e)),
        };
        match serde_json::from_slice::<Packet>(&buf[..len]) {
            Ok(Packet::ApadStatus(status)) => {
                summary.statuses_received += 1;
                if !peers.contains(&from) {
                    peers.push(from);
                }
                for change in feed.apply(&status) {
                    on_change(feed.time_s(), &change);
                    summary.changes.push((feed.time_s(), change));
                }
            }
            Ok(Packet::Amussel(_)) => summary.rejected.push((
                from,
                "an aMussel packet; the feed takes aPad statuses".into(),
            )),
            Err(e) => summary.rejected.push((from, e.to_string())),
        }
    }
    summary.time_s = feed.time_s();
    Ok(summary)
}
