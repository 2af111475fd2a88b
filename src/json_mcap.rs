//! The workspace's one MCAP writer of JSON messages (for Foxglove and the `mcap` reader):
//! JSON-schema channels, LZ4 chunks of ≈ 1 MiB buffered and written as they fill, into a
//! temporary file that [`JsonMcap::finish`] renames into place (nothing appears at the
//! path before; a dropped, unfinished log leaves nothing). Log and publish times are the
//! simulated time in nanoseconds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::write::{NoSeek, WriteOptions, Writer};
use mcap::{Compression, records::MessageHeader};
use serde_json::Value;
use thiserror::Error;

use crate::output::AtomicFile;

/// Why a log could not be written.
#[derive(Debug, Error)]
pub enum JsonMcapError {
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("MCAP log: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("encoding a log message: {0}")]
    Json(#[from] serde_json::Error),
}

/// One channel: its topic, and the name and JSON schema of its messages.
pub struct Channel<'a> {
    pub topic: &'a str,
    pub schema_name: &'a str,
    pub schema: Value,
}

/// One channel per topic, each named for its topic (without the leading `/`) with the
/// schema of any JSON object.
pub fn object_channels<'a>(topics: &[&'a str]) -> Vec<Channel<'a>> {
    topics
        .iter()
        .map(|&topic| Channel {
            topic,
            schema_name: topic.trim_start_matches('/'),
            schema: serde_json::json!({ "type": "object" }),
        })
        .collect()
}

/// An MCAP log being written.
pub struct JsonMcap {
    path: PathBuf,
    writer: Writer<NoSeek<AtomicFile>>,
    /// Channel ids, in the order they were given.
    channels: Vec<u16>,
    sequence: u32,
}

impl JsonMcap {
    /// Starts the log at `path` (its directory must exist) with `channels`, numbered in
    /// order from 0.
    pub fn create(path: &Path, channels: &[Channel]) -> Result<Self, JsonMcapError> {
        let file = AtomicFile::create(path).map_err(|source| JsonMcapError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let options = WriteOptions::new()
            .compression(Some(Compression::Lz4))
            .disable_seeking(true)
            .profile("");
        let mut writer = options.create(NoSeek::new(file))?;
        let mut ids = Vec::with_capacity(channels.len());
        for c in channels {
            let schema = serde_json::to_string(&c.schema)?;
            let schema_id = writer.add_schema(c.schema_name, "jsonschema", schema.as_bytes())?;
            ids.push(writer.add_channel(schema_id, c.topic, "json", &BTreeMap::new())?);
        }
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            channels: ids,
            sequence: 0,
        })
    }

    /// Writes `messages` (channel number, message) logged at `time_s` (simulated, s), all
    /// with the same sequence number.
    pub fn write(
        &mut self,
        time_s: f64,
        messages: impl IntoIterator<Item = (usize, Value)>,
    ) -> Result<(), JsonMcapError> {
        let time_ns = time_ns(time_s);
        for (channel, message) in messages {
            self.writer.write_to_known_channel(
                &MessageHeader {
                    channel_id: self.channels[channel],
                    sequence: self.sequence,
                    log_time: time_ns,
                    publish_time: time_ns,
                },
                serde_json::to_string(&message)?.as_bytes(),
            )?;
        }
        self.sequence += 1;
        Ok(())
    }

    /// Writes the summary and renames the file into place.
    pub fn finish(mut self) -> Result<(), JsonMcapError> {
        self.writer.finish()?;
        self.writer
            .into_inner()
            .into_inner()
            .commit()
            .map_err(|source| JsonMcapError::Io {
                path: self.path.clone(),
                source,
            })
    }
}

/// Simulated time `time_s` (s, negative clamped to 0) in nanoseconds.
pub fn time_ns(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

/// `time_s` as a foxglove `Time` (`{sec, nsec}`).
pub fn stamp(time_s: f64) -> Value {
    let ns = time_ns(time_s);
    serde_json::json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}
