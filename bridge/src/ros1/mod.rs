//! The live ROS 1 bridge: a docking run published on a ROS 1 master as it happens, and
//! optionally driven by an external controller's `geometry_msgs/Twist`.
//!
//! The client is `roslibrust` (its `ros1` backend: a pure-Rust XML-RPC/TCPROS node, no ROS
//! install to build or link against; the message types are generated at build time from
//! the vendored `.msg` files in `bridge/ros1_msgs/`). It is async (tokio); the bridge owns a
//! small runtime and offers a blocking API to the simulation's loop.
//!
//! Topics and frames are those of [`crate::tick`]; every stamp is simulated time, also
//! published on `/clock` first each tick (run nodes with `use_sim_time`).
//!
//! In lock-step mode each tick's state is published and the next tick waits for the
//! controller's answer: one `Twist` on [`topics::CMD_VEL`] received after the publish (the
//! latest, if several came). A controller that answers every `/apad/odom` once makes the run
//! deterministic for a seed. `/apad/odom` is latched in lock step, so a controller that
//! subscribes late still gets the state to answer; so the bridge does not lose the first
//! answer, the controller should advertise `/apad/cmd_vel` and wait for the bridge's
//! subscription before it subscribes to `/apad/odom`.

/// `$publisher.publish($message)` awaited, its error naming `$topic` (inside an async block
/// that returns `Result<_, Ros1Error>`).
macro_rules! publish {
    ($publisher:expr, $message:expr, $topic:expr) => {
        $publisher
            .publish($message)
            .await
            .map_err(ros(format!("publishing {}", $topic)))?
    };
}

mod convert;
pub mod fleet;

#[allow(
    clippy::all,
    non_snake_case,
    non_camel_case_types,
    dead_code,
    unused_imports
)]
pub mod msgs {
    //! ROS 1 message types generated from `bridge/ros1_msgs/`.
    include!(concat!(env!("OUT_DIR"), "/ros1_msgs.rs"));
}

use std::sync::mpsc;
use std::time::Duration;

use roslibrust::ros1::{NodeHandle, Publisher};
use thiserror::Error;

use crate::tick::{TickState, topics};
use msgs::{geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs, vision_msgs};

/// Why the bridge failed.
#[derive(Debug, Error)]
pub enum Ros1Error {
    #[error("ROS 1 bridge: {what}: {detail}")]
    Ros { what: String, detail: String },
    #[error(
        "ROS 1 bridge (lock step): no command on {topic} within {timeout_s} s of the state at \
         {time_s:.2} s",
        topic = topics::CMD_VEL
    )]
    NoCommand { time_s: f64, timeout_s: f64 },
    #[error(
        "ROS 1 bridge (lock step): no command for aPad {apad} (/apad_{apad}/cmd_vel, goal or \
         hold) within {timeout_s} s of the state at {time_s:.2} s"
    )]
    NoFleetCommand {
        apad: u32,
        time_s: f64,
        timeout_s: f64,
    },
    #[error("ROS 1 bridge: starting its runtime: {0}")]
    Runtime(#[from] std::io::Error),
}

fn ros<E: std::fmt::Display>(what: impl Into<String>) -> impl FnOnce(E) -> Ros1Error {
    let what = what.into();
    move |e| Ros1Error::Ros {
        what,
        detail: e.to_string(),
    }
}

/// Who drives the aPad.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Lagoon's docking controller; the bridge only publishes.
    Lagoon,
    /// An external controller's `Twist` on [`topics::CMD_VEL`] replaces the docking
    /// controller's speed reference, and its `Bool` on [`topics::SHUTTER`], once one comes,
    /// the shutter's closing on the slot sensor.
    External { lock_step: bool },
}

/// How to reach the master and who drives.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeParams {
    /// e.g. `http://127.0.0.1:11311`.
    pub master_uri: String,
    /// The node's name (global).
    pub node_name: String,
    pub control: Control,
    /// Longest wall-clock wait for the controller (s).
    pub timeout_s: f64,
}

struct Publishers {
    clock: Publisher<rosgraph_msgs::Clock>,
    tf: Publisher<tf2_msgs::TFMessage>,
    image: Publisher<sensor_msgs::Image>,
    camera_info: Publisher<sensor_msgs::CameraInfo>,
    odom: Publisher<nav_msgs::Odometry>,
    estimate: Publisher<geometry_msgs::PoseStamped>,
    apad_truth: Publisher<geometry_msgs::PoseStamped>,
    amussel_truth: Publisher<geometry_msgs::PoseStamped>,
    speed_reference: Publisher<geometry_msgs::TwistStamped>,
    phase: Publisher<std_msgs::String>,
    vision: Publisher<std_msgs::String>,
    detections: Publisher<vision_msgs::Detection2DArray>,
    battery: Publisher<sensor_msgs::BatteryState>,
    docks: Publisher<std_msgs::String>,
}

/// A connected bridge.
pub struct Ros1Bridge {
    runtime: tokio::runtime::Runtime,
    _node: NodeHandle,
    publishers: Publishers,
    commands: Option<mpsc::Receiver<geometry_msgs::Twist>>,
    shutter_commands: Option<mpsc::Receiver<std_msgs::Bool>>,
    shutter: Option<bool>,
    control: Control,
    timeout: Duration,
    latest: Option<[f64; 3]>,
    sequence: u32,
    /// Simulated time of the last state published (s).
    published_s: Option<f64>,
}

impl Ros1Bridge {
    /// Registers the node with the master, advertises every topic and, for an external
    /// controller, subscribes to [`topics::CMD_VEL`].
    pub fn connect(params: &BridgeParams) -> Result<Self, Ros1Error> {
        let (runtime, node) = start_node(&params.master_uri, &params.node_name)?;
        let _guard = runtime.enter();
        let lock_step = params.control == (Control::External { lock_step: true });
        let publishers = runtime.block_on(async {
            macro_rules! advertise {
                ($topic:expr) => {
                    advertise!($topic, false)
                };
                ($topic:expr, $latching:expr) => {
                    node.advertise($topic, 16, $latching)
                        .await
                        .map_err(ros(format!("advertising {}", $topic)))?
                };
            }
            Ok::<_, Ros1Error>(Publishers {
                clock: advertise!(topics::CLOCK),
                tf: advertise!(topics::TF),
                image: advertise!(topics::IMAGE_RAW),
                camera_info: advertise!(topics::CAMERA_INFO),
                // Latched in lock step: a controller that subscribes after the first tick
                // still gets the state it must answer.
                odom: advertise!(topics::ODOM, lock_step),
                estimate: advertise!(topics::POSE_ESTIMATE),
                apad_truth: advertise!(topics::APAD_TRUTH),
                amussel_truth: advertise!(topics::AMUSSEL_TRUTH),
                speed_reference: advertise!(topics::SPEED_REFERENCE),
                phase: advertise!(topics::PHASE),
                vision: advertise!(topics::VISION),
                detections: advertise!(topics::DETECTIONS),
                battery: advertise!(topics::BATTERY),
                docks: advertise!(topics::DOCKS),
            })
        })?;
        let external = params.control != Control::Lagoon;
        let commands = external
            .then(|| subscribe::<geometry_msgs::Twist>(&runtime, &node, topics::CMD_VEL))
            .transpose()?;
        let shutter_commands = external
            .then(|| subscribe::<std_msgs::Bool>(&runtime, &node, topics::SHUTTER))
            .transpose()?;
        Ok(Self {
            runtime,
            _node: node,
            publishers,
            commands,
            shutter_commands,
            shutter: None,
            control: params.control,
            timeout: Duration::from_secs_f64(params.timeout_s),
            latest: None,
            sequence: 0,
            published_s: None,
        })
    }

    /// Whether an external controller drives the aPad.
    pub fn external(&self) -> bool {
        matches!(self.control, Control::External { .. })
    }

    /// Publishes one tick: `/clock` first, then everything else at the tick's time.
    pub fn publish(&mut self, tick: &TickState) -> Result<(), Ros1Error> {
        let m = convert::Messages::new(tick, self.sequence);
        self.sequence = self.sequence.wrapping_add(1);
        let p = &self.publishers;
        self.runtime.block_on(async {
            publish!(p.clock, &m.clock, topics::CLOCK);
            publish!(p.tf, &m.tf, topics::TF);
            if let Some((image, info)) = &m.camera {
                publish!(p.image, image, topics::IMAGE_RAW);
                publish!(p.camera_info, info, topics::CAMERA_INFO);
            }
            publish!(p.estimate, &m.estimate, topics::POSE_ESTIMATE);
            publish!(p.apad_truth, &m.apad_truth, topics::APAD_TRUTH);
            publish!(p.amussel_truth, &m.amussel_truth, topics::AMUSSEL_TRUTH);
            if let Some(reference) = &m.speed_reference {
                publish!(p.speed_reference, reference, topics::SPEED_REFERENCE);
            }
            publish!(p.phase, &m.phase, topics::PHASE);
            publish!(p.vision, &m.vision, topics::VISION);
            publish!(p.detections, &m.detections, topics::DETECTIONS);
            publish!(p.battery, &m.battery, topics::BATTERY);
            publish!(p.docks, &m.docks, topics::DOCKS);
            // Last: a lock-step controller answers the odometry, so it must find the rest
            // of the tick already sent.
            publish!(p.odom, &m.odom, topics::ODOM);
            Ok::<_, Ros1Error>(())
        })?;
        self.published_s = Some(tick.time_ns as f64 * 1e-9);
        Ok(())
    }

    /// The external controller's latest shutter command (`true`: close), if it sent any.
    pub fn shutter(&mut self) -> Option<bool> {
        if let Some(commands) = &self.shutter_commands {
            while let Ok(command) = commands.try_recv() {
                self.shutter = Some(command.data);
            }
        }
        self.shutter
    }

    /// The external controller's speed reference `[u, v, r]` (body; m/s, m/s, rad/s) for the
    /// coming tick: in lock step the latest received since the last [`Self::publish`]
    /// (waiting for it, none before the first publish), else the latest received at all.
    /// `None` under [`Control::Lagoon`], and before any command.
    pub fn command(&mut self) -> Result<Option<[f64; 3]>, Ros1Error> {
        let Some(commands) = &self.commands else {
            return Ok(None);
        };
        let as_reference = |t: geometry_msgs::Twist| [t.linear.x, t.linear.y, t.angular.z];
        if let (Control::External { lock_step: true }, Some(time_s)) =
            (self.control, self.published_s)
        {
            let first = commands
                .recv_timeout(self.timeout)
                .map_err(|_| Ros1Error::NoCommand {
                    time_s,
                    timeout_s: self.timeout.as_secs_f64(),
                })?;
            self.latest = Some(as_reference(first));
        }
        while let Ok(twist) = commands.try_recv() {
            self.latest = Some(as_reference(twist));
        }
        Ok(self.latest)
    }
}

/// The master to reach: `given`, or when empty `ROS_MASTER_URI`, or
/// `http://127.0.0.1:11311`.
pub fn master_uri(given: &str) -> String {
    match given {
        "" => std::env::var("ROS_MASTER_URI").unwrap_or_else(|_| "http://127.0.0.1:11311".into()),
        uri => uri.to_owned(),
    }
}

/// A small runtime and a node registered with the master at `master_uri` as `node_name`.
fn start_node(
    master_uri: &str,
    node_name: &str,
) -> Result<(tokio::runtime::Runtime, NodeHandle), Ros1Error> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let node = runtime
        .block_on(NodeHandle::new(master_uri, node_name))
        .map_err(ros(format!("registering with the master at {master_uri}")))?;
    Ok((runtime, node))
}

/// Subscribes to `topic` and forwards its messages to a channel the loop reads without
/// waiting.
fn subscribe<T: roslibrust::RosMessageType>(
    runtime: &tokio::runtime::Runtime,
    node: &NodeHandle,
    topic: &str,
) -> Result<mpsc::Receiver<T>, Ros1Error> {
    let mut subscriber = runtime
        .block_on(node.subscribe::<T>(topic, 16))
        .map_err(ros(format!("subscribing to {topic}")))?;
    let (tx, rx) = mpsc::channel();
    runtime.spawn(async move {
        while let Some(message) = subscriber.next().await {
            if let Ok(m) = message
                && tx.send(m).is_err()
            {
                break;
            }
        }
    });
    Ok(rx)
}
