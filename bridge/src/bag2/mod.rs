//! ROS 2 bags: a directory holding one MCAP file (profile `ros2`, `ros2msg` schemas, CDR
//! messages, uncompressed chunks) and the `metadata.yaml` that `ros2 bag` and the `rosbags`
//! reader look for (written as JSON, which is YAML). The bag is built in a hidden sibling
//! directory and renamed into place by [`Ros2Bag::finish`]; a bag dropped unfinished leaves
//! nothing.

pub mod dock;
pub mod fleet;
pub mod msgs;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use mcap::write::{WriteOptions, Writer};
use serde::Serialize;
use thiserror::Error;

pub use msgs::Message;

/// Why a bag could not be written.
#[derive(Debug, Error)]
pub enum BagError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("ROS 2 bag MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("CDR encoding: {0}")]
    Cdr(#[from] cdr::Error),
    #[error("bag metadata: {0}")]
    Json(#[from] serde_json::Error),
    #[error("encoding a frame: {0}")]
    Image(#[from] image::ImageError),
}

/// A topic of a bag, as [`Ros2Bag::topic`] returned it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Topic(usize);

struct TopicInfo {
    name: String,
    type_name: &'static str,
    channel: u16,
    count: u64,
}

/// A ROS 2 bag being written.
pub struct Ros2Bag {
    dir: PathBuf,
    partial: PathBuf,
    file_name: String,
    writer: Option<Writer<BufWriter<File>>>,
    topics: Vec<TopicInfo>,
    schemas: BTreeMap<&'static str, u16>,
    /// First and last log time (ns).
    span_ns: Option<(u64, u64)>,
    sequence: u32,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl Ros2Bag {
    /// Starts the bag directory `dir` (its parent must exist; an old bag there is replaced on
    /// [`Ros2Bag::finish`]).
    pub fn create(dir: &Path) -> Result<Self, BagError> {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "bag".into());
        let partial = dir.with_file_name(format!(".{name}.partial"));
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(io(&partial))?;
        }
        std::fs::create_dir(&partial).map_err(io(&partial))?;
        let file_name = format!("{name}_0.mcap");
        let path = partial.join(&file_name);
        let file = File::create(&path).map_err(io(&path))?;
        let writer = WriteOptions::new()
            .profile("ros2")
            .compression(None)
            .create(BufWriter::new(file))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            partial,
            file_name,
            writer: Some(writer),
            topics: Vec::new(),
            schemas: BTreeMap::new(),
            span_ns: None,
            sequence: 0,
        })
    }

    /// Adds topic `name` (e.g. `/apad/pose`) of message type `M`.
    pub fn topic<M: Message>(&mut self, name: &str) -> Result<Topic, BagError> {
        let writer = self.writer.as_mut().expect("an unfinished bag");
        let schema = match self.schemas.get(M::NAME) {
            Some(&id) => id,
            None => {
                let id = writer.add_schema(M::NAME, "ros2msg", msgs::schema(M::NAME).as_bytes())?;
                self.schemas.insert(M::NAME, id);
                id
            }
        };
        let channel = writer.add_channel(schema, name, "cdr", &BTreeMap::new())?;
        self.topics.push(TopicInfo {
            name: name.to_owned(),
            type_name: M::NAME,
            channel,
            count: 0,
        });
        Ok(Topic(self.topics.len() - 1))
    }

    /// Writes `message` on `topic`, logged at `time_ns` (simulated time); messages must come
    /// in time order.
    pub fn write<M: Message>(
        &mut self,
        topic: Topic,
        time_ns: u64,
        message: &M,
    ) -> Result<(), BagError> {
        let info = &mut self.topics[topic.0];
        debug_assert_eq!(info.type_name, M::NAME, "topic {}", info.name);
        let bytes = cdr::serialize::<_, _, cdr::CdrLe>(message, cdr::Infinite)?;
        self.writer
            .as_mut()
            .expect("an unfinished bag")
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: info.channel,
                    sequence: self.sequence,
                    log_time: time_ns,
                    publish_time: time_ns,
                },
                &bytes,
            )?;
        info.count += 1;
        self.sequence += 1;
        self.span_ns = Some(match self.span_ns {
            Some((first, last)) => (first.min(time_ns), last.max(time_ns)),
            None => (time_ns, time_ns),
        });
        Ok(())
    }

    /// Writes the MCAP summary and `metadata.yaml`, and renames the bag into place.
    pub fn finish(mut self) -> Result<(), BagError> {
        let mut writer = self.writer.take().expect("an unfinished bag");
        writer.finish()?;
        let file = writer.into_inner();
        let path = self.partial.join(&self.file_name);
        file.into_inner()
            .map_err(|e| BagError::Io {
                path: path.clone(),
                source: e.into_error(),
            })?
            .sync_all()
            .map_err(io(&path))?;
        let metadata = self.metadata();
        let meta_path = self.partial.join("metadata.yaml");
        std::fs::write(&meta_path, serde_json::to_string_pretty(&metadata)?)
            .map_err(io(&meta_path))?;
        if self.dir.exists() {
            std::fs::remove_dir_all(&self.dir).map_err(io(&self.dir))?;
        }
        std::fs::rename(&self.partial, &self.dir).map_err(io(&self.dir))
    }

    fn metadata(&self) -> Metadata {
        let (first, last) = self.span_ns.unwrap_or((0, 0));
        let count: u64 = self.topics.iter().map(|t| t.count).sum();
        let starting_time = Since {
            nanoseconds_since_epoch: first,
        };
        let duration = Nanoseconds {
            nanoseconds: last - first,
        };
        Metadata {
            rosbag2_bagfile_information: Information {
                version: 5,
                storage_identifier: "mcap",
                relative_file_paths: vec![self.file_name.clone()],
                duration,
                starting_time,
                message_count: count,
                topics_with_message_count: self
                    .topics
                    .iter()
                    .map(|t| TopicCount {
                        message_count: t.count,
                        topic_metadata: TopicMetadata {
                            name: t.name.clone(),
                            type_name: t.type_name,
                            serialization_format: "cdr",
                            offered_qos_profiles: "",
                        },
                    })
                    .collect(),
                compression_format: "",
                compression_mode: "",
                files: vec![FileInfo {
                    path: self.file_name.clone(),
                    starting_time,
                    duration,
                    message_count: count,
                }],
            },
        }
    }
}

impl Drop for Ros2Bag {
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}

/// `metadata.yaml` (rosbag2 version 5).
#[derive(Serialize)]
struct Metadata {
    rosbag2_bagfile_information: Information,
}

#[derive(Serialize)]
struct Information {
    version: u32,
    storage_identifier: &'static str,
    relative_file_paths: Vec<String>,
    duration: Nanoseconds,
    starting_time: Since,
    message_count: u64,
    topics_with_message_count: Vec<TopicCount>,
    compression_format: &'static str,
    compression_mode: &'static str,
    files: Vec<FileInfo>,
}

#[derive(Clone, Copy, Serialize)]
struct Nanoseconds {
    nanoseconds: u64,
}

#[derive(Clone, Copy, Serialize)]
struct Since {
    nanoseconds_since_epoch: u64,
}

#[derive(Serialize)]
struct TopicCount {
    message_count: u64,
    topic_metadata: TopicMetadata,
}

#[derive(Serialize)]
struct TopicMetadata {
    name: String,
    #[serde(rename = "type")]
    type_name: &'static str,
    serialization_format: &'static str,
    offered_qos_profiles: &'static str,
}

#[derive(Serialize)]
struct FileInfo {
    path: String,
    starting_time: Since,
    duration: Nanoseconds,
    message_count: u64,
}
