//! A run served live over the Foxglove WebSocket protocol (`--live [ADDR]`): the log's
//! channels, as they are written, to every client subscribed to them (the Foxglove app:
//! "Open connection", `ws://127.0.0.1:8765`). Serving changes nothing in the run: the
//! messages a client gets are those the MCAP file gets, and a slow client loses messages,
//! never holds up the simulation. Loopback by default; never a non-local address unless
//! the user names one.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{Context, FoxgloveError, WebSocketServer, WebSocketServerHandle};

/// Foxglove's default port for a WebSocket connection.
pub const DEFAULT_PORT: u16 = 8765;
/// The address `--live` serves on when given bare.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Where and how to serve a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Live {
    /// The address to listen on; port 0 takes a free one (printed at the start).
    pub addr: SocketAddr,
    /// Wait before the run starts until a client has subscribed to a channel.
    pub wait_for_client: bool,
}

impl Live {
    /// Parses `--live`'s value: `HOST:PORT`, `HOST` (port 8765) or empty (127.0.0.1:8765).
    pub fn parse(text: &str, wait_for_client: bool) -> Result<Self, String> {
        let text = if text.is_empty() { DEFAULT_ADDR } else { text };
        let addr = text
            .parse::<SocketAddr>()
            .or_else(|_| {
                text.parse::<std::net::IpAddr>()
                    .map(|ip| SocketAddr::new(ip, DEFAULT_PORT))
            })
            .map_err(|_| {
                format!("--live: expected an address such as {DEFAULT_ADDR} or 127.0.0.1:0, got {text:?}")
            })?;
        Ok(Self {
            addr,
            wait_for_client,
        })
    }

    /// Starts serving `context`'s channels.
    pub(super) fn start(&self, context: &Arc<Context>) -> Result<LiveServer, FoxgloveError> {
        let subscriptions = Arc::new(Subscriptions::default());
        let handle = WebSocketServer::new()
            .name("lagoon")
            .bind(self.addr.ip().to_string(), self.addr.port())
            .capabilities([Capability::Time])
            .listener(subscriptions.clone())
            .context(context)
            .start_blocking()?;
        let addr = SocketAddr::new(self.addr.ip(), handle.port());
        eprintln!("live: serving the run on ws://{addr} (Foxglove: Open connection)");
        Ok(LiveServer {
            handle,
            addr,
            wait_for_client: self.wait_for_client,
            subscriptions,
        })
    }
}

/// Counts the clients' subscriptions (for [`LiveServer::wait_for_client`]).
#[derive(Default)]
struct Subscriptions(AtomicUsize);

impl ServerListener for Subscriptions {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
}

/// A running live server.
pub struct LiveServer {
    handle: WebSocketServerHandle,
    addr: SocketAddr,
    wait_for_client: bool,
    subscriptions: Arc<Subscriptions>,
}

impl LiveServer {
    /// The address it listens on (the port chosen when 0 was asked for).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.handle.client_count()
    }

    /// With [`Live::wait_for_client`], blocks until a client has subscribed to a channel or
    /// `stop` is raised (SIGINT); false when stopped.
    pub fn wait_for_client(&self, stop: &AtomicBool) -> bool {
        if !self.wait_for_client {
            return true;
        }
        eprintln!(
            "live: waiting for a client to subscribe on ws://{}",
            self.addr
        );
        while self.subscriptions.0.load(Ordering::Relaxed) == 0 {
            if stop.load(Ordering::Relaxed) {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        true
    }

    /// Tells the clients the log's time (UTC ns).
    pub(super) fn broadcast_time(&self, unix_ns: u64) {
        self.handle.broadcast_time(unix_ns);
    }

    /// Stops the server; its clients see the connection close.
    pub(super) fn stop(self) {
        self.handle.stop().wait_blocking();
    }
}
