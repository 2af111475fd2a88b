//! The workspace's one writer of Foxglove logs, on the Foxglove SDK (`foxglove` crate). Each
//! log is an SDK [`Context`] of its own whose sinks are
//! - an MCAP file: LZ4 chunks of ≈ 1 MiB buffered and written as they fill, into a
//!   temporary file that [`FoxgloveLog::finish`] renames into place (nothing appears at the
//!   path before; a dropped, unfinished log leaves nothing);
//! - with [`Live`], a Foxglove WebSocket server ([`live`]) that the Foxglove app (or any
//!   client of the protocol) connects to while the run goes on.
//!
//! Typed channels ([`FoxgloveLog::channel`]) carry the SDK's messages and schemas
//! (protobuf): Foxglove's own (`foxglove.CompressedImage`, …) or Lagoon's, derived with
//! `#[derive(foxglove::Encode)]`. JSON channels ([`FoxgloveLog::json_channel`]) carry a
//! JSON schema. Log times are absolute UTC from the scenario's start ([`clock`]).

pub mod clock;
pub mod live;

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use foxglove::messages::{FrameTransform, FrameTransforms, Quaternion, Vector3};
use foxglove::{
    Channel, ChannelBuilder, Context, Encode, McapCompression, McapWriteOptions, McapWriter,
    McapWriterHandle, PartialMetadata, RawChannel, Schema,
};
use mcap::write::NoSeek;
use serde_json::Value;
use thiserror::Error;

use crate::output::AtomicFile;
pub use clock::{LogClock, StartUtc, sim_ns};
use lagoon_bridge::bag2::fleet::VesselState;
pub use live::{Live, LiveServer};

/// Why a log could not be written.
#[derive(Debug, Error)]
pub enum FoxgloveLogError {
    #[error("{}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("Foxglove log: {0}")]
    Foxglove(#[from] foxglove::FoxgloveError),
    #[error("encoding a log message: {0}")]
    Json(#[from] serde_json::Error),
}

/// The temporary MCAP file, remembering its first write error: the SDK's sinks report
/// errors only to its own tracing, so [`FoxgloveLog`] reads them back from here.
struct Latched {
    file: AtomicFile,
    failure: Arc<Mutex<Option<io::Error>>>,
}

impl Latched {
    fn latch<T>(&self, result: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &result {
            let mut failure = self.failure.lock().unwrap_or_else(|p| p.into_inner());
            failure.get_or_insert_with(|| io::Error::new(e.kind(), e.to_string()));
        }
        result
    }
}

impl Write for Latched {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let result = self.file.write(buf);
        self.latch(result)
    }

    fn flush(&mut self) -> io::Result<()> {
        let result = self.file.flush();
        self.latch(result)
    }
}

/// A Foxglove log being written.
pub struct FoxgloveLog {
    path: PathBuf,
    context: Arc<Context>,
    mcap: McapWriterHandle<NoSeek<Latched>>,
    failure: Arc<Mutex<Option<io::Error>>>,
    live: Option<LiveServer>,
    clock: LogClock,
}

impl FoxgloveLog {
    /// Starts the log at `path` (its directory must exist) on `clock`; with `live`, also
    /// serves it over the Foxglove WebSocket protocol from now on.
    pub fn create(
        path: &Path,
        clock: LogClock,
        live: Option<&Live>,
    ) -> Result<Self, FoxgloveLogError> {
        let io_error = |source| FoxgloveLogError::Io {
            path: path.to_path_buf(),
            source,
        };
        let failure = Arc::new(Mutex::new(None));
        let file = Latched {
            file: AtomicFile::create(path).map_err(io_error)?,
            failure: failure.clone(),
        };
        let context = Context::new();
        let options = McapWriteOptions::new()
            .compression(Some(McapCompression::Lz4))
            .disable_seeking(true);
        let mcap = McapWriter::with_options(options)
            .context(&context)
            .create(NoSeek::new(file))?;
        let live = live.map(|l| l.start(&context)).transpose()?;
        Ok(Self {
            path: path.to_path_buf(),
            context,
            mcap,
            failure,
            live,
            clock,
        })
    }

    /// The log's clock.
    pub fn clock(&self) -> &LogClock {
        &self.clock
    }

    /// The live server, when the log is served.
    pub fn live(&self) -> Option<&LiveServer> {
        self.live.as_ref()
    }

    /// A typed channel on `topic`: its schema and encoding are `T`'s.
    pub fn channel<T: Encode>(&self, topic: &str) -> Channel<T> {
        ChannelBuilder::new(topic).context(&self.context).build()
    }

    /// A JSON channel on `topic` whose messages are described by `schema` (a JSON schema)
    /// named `schema_name`.
    pub fn json_channel(
        &self,
        topic: &str,
        schema_name: &str,
        schema: &Value,
    ) -> Result<Arc<RawChannel>, FoxgloveLogError> {
        let schema = Schema::new(schema_name, "jsonschema", serde_json::to_vec(schema)?);
        Ok(ChannelBuilder::new(topic)
            .context(&self.context)
            .message_encoding("json")
            .schema(schema)
            .build_raw()?)
    }

    /// Logs `message` on `channel` at simulated time `time_s`.
    pub fn log<T: Encode>(
        &self,
        channel: &Channel<T>,
        time_s: f64,
        message: &T,
    ) -> Result<(), FoxgloveLogError> {
        channel.log_with_time(message, self.clock.ns(time_s));
        self.check()
    }

    /// Logs the JSON `message` on `channel` at simulated time `time_s`.
    pub fn log_json(
        &self,
        channel: &RawChannel,
        time_s: f64,
        message: &Value,
    ) -> Result<(), FoxgloveLogError> {
        let bytes = serde_json::to_vec(message)?;
        channel.log_with_meta(
            &bytes,
            PartialMetadata::with_log_time(self.clock.ns(time_s)),
        );
        self.check()
    }

    /// Tells live clients the simulated time `time_s` has come (their playback clock).
    pub fn tick(&self, time_s: f64) {
        if let Some(live) = &self.live {
            live.broadcast_time(self.clock.ns(time_s));
        }
    }

    /// The first error writing the MCAP file, if any.
    fn check(&self) -> Result<(), FoxgloveLogError> {
        let mut failure = self.failure.lock().unwrap_or_else(|p| p.into_inner());
        match failure.take() {
            Some(source) => Err(FoxgloveLogError::Io {
                path: self.path.clone(),
                source,
            }),
            None => Ok(()),
        }
    }

    /// Writes the summary, renames the file into place and stops the live server.
    pub fn finish(self) -> Result<(), FoxgloveLogError> {
        if let Some(live) = self.live {
            live.stop();
        }
        let file = self.mcap.close()?.into_inner();
        if let Some(source) = file
            .failure
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
        {
            return Err(FoxgloveLogError::Io {
                path: self.path,
                source,
            });
        }
        file.file.commit().map_err(|source| FoxgloveLogError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

/// One JSON channel: its topic, and the name and JSON schema of its messages.
pub struct JsonTopic<'a> {
    pub topic: &'a str,
    pub schema_name: &'a str,
    pub schema: Value,
}

impl<'a> JsonTopic<'a> {
    /// `topic` named for itself (without the leading `/`) with the schema of any JSON
    /// object.
    pub fn object(topic: &'a str) -> Self {
        Self {
            topic,
            schema_name: topic.trim_start_matches('/'),
            schema: serde_json::json!({ "type": "object" }),
        }
    }
}

/// A log of JSON channels numbered in order from 0 (the mission's and the stress runs'),
/// and a typed `/tf` of the bodies' true frames in `world` for Foxglove's 3D panel.
pub struct JsonLog {
    log: FoxgloveLog,
    channels: Vec<Arc<RawChannel>>,
    tf: Channel<FrameTransforms>,
}

/// The topic of [`JsonLog::frames`] (`foxglove.FrameTransforms`).
pub const TF_TOPIC: &str = "/tf";

/// A body's true frame in `world`: its name (the child frame id), position (m, ENU) and
/// rotation `[x, y, z, w]`.
pub type BodyFrame<'a> = (&'a str, [f64; 3], [f64; 4]);

impl JsonLog {
    /// Starts the log at `path` with `topics` (see [`FoxgloveLog::create`]).
    pub fn create(
        path: &Path,
        clock: LogClock,
        topics: &[JsonTopic],
        live: Option<&Live>,
    ) -> Result<Self, FoxgloveLogError> {
        let log = FoxgloveLog::create(path, clock, live)?;
        let channels = topics
            .iter()
            .map(|t| log.json_channel(t.topic, t.schema_name, &t.schema))
            .collect::<Result<_, _>>()?;
        let tf = log.channel(TF_TOPIC);
        Ok(Self { log, channels, tf })
    }

    /// Each of `topics` as a channel of any JSON object (see [`JsonTopic::object`]).
    pub fn objects(
        path: &Path,
        clock: LogClock,
        topics: &[&str],
        live: Option<&Live>,
    ) -> Result<Self, FoxgloveLogError> {
        let topics: Vec<JsonTopic> = topics.iter().map(|t| JsonTopic::object(t)).collect();
        Self::create(path, clock, &topics, live)
    }

    /// The log's clock.
    pub fn clock(&self) -> &LogClock {
        self.log.clock()
    }

    /// The live server, when the log is served.
    pub fn live(&self) -> Option<&LiveServer> {
        self.log.live()
    }

    /// Writes `messages` (channel number, message) logged at `time_s` (simulated, s).
    pub fn write(
        &mut self,
        time_s: f64,
        messages: impl IntoIterator<Item = (usize, Value)>,
    ) -> Result<(), FoxgloveLogError> {
        for (channel, message) in messages {
            self.log
                .log_json(&self.channels[channel], time_s, &message)?;
        }
        self.log.tick(time_s);
        Ok(())
    }

    /// Logs `bodies`' true frames at `time_s` on [`TF_TOPIC`].
    pub fn frames<'a>(
        &self,
        time_s: f64,
        bodies: impl IntoIterator<Item = BodyFrame<'a>>,
    ) -> Result<(), FoxgloveLogError> {
        let timestamp = Some(self.log.clock.timestamp(time_s));
        let transforms = bodies
            .into_iter()
            .map(|(name, [x, y, z], [qx, qy, qz, qw])| FrameTransform {
                timestamp,
                parent_frame_id: WORLD_FRAME.into(),
                child_frame_id: name.into(),
                translation: Some(Vector3 { x, y, z }),
                rotation: Some(Quaternion {
                    x: qx,
                    y: qy,
                    z: qz,
                    w: qw,
                }),
            })
            .collect();
        self.log
            .log(&self.tf, time_s, &FrameTransforms { transforms })
    }

    /// Writes the summary and renames the file into place.
    pub fn finish(self) -> Result<(), FoxgloveLogError> {
        self.log.finish()
    }
}

/// The frame id of the world (ENU, m) in every log.
pub const WORLD_FRAME: &str = "world";

/// The true frames of `states` (those in the world), named as their ROS 2 bag topics.
pub fn true_frames(states: &[VesselState]) -> impl Iterator<Item = BodyFrame<'_>> {
    states
        .iter()
        .filter_map(|s| s.truth.map(|(p, q)| (s.name.as_str(), p, q)))
}
