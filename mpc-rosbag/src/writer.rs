//! Writes a rosbag2 bag folder: `metadata.yaml` + `<name>_0.mcap`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use crate::error::BagError;
use crate::metadata::{
    BagInfo, FileInfo, MetadataFile, Nanoseconds, QosField, SinceEpoch, TopicMetadata,
    TopicWithCount, METADATA_FILE, METADATA_VERSION,
};
use crate::msgs::RosMessage;
use crate::qos::{profiles_yaml, QosProfile};

/// Chunk compression of the MCAP file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChunkCompression {
    /// Uncompressed chunks.
    None,
    /// zstd, as `ros2 bag record` writes by default.
    #[default]
    Zstd,
    /// lz4.
    Lz4,
}

/// Options of [`BagWriter::create_with`].
#[derive(Debug, Clone)]
pub struct WriterOptions {
    /// Chunk compression (default zstd).
    pub compression: ChunkCompression,
    /// Target uncompressed chunk size in bytes (default 768 KiB, rosbag2's).
    pub chunk_size: u64,
    /// `ros_distro` written to `metadata.yaml` (default `jazzy`).
    pub ros_distro: String,
    /// `custom_data` key/values written to `metadata.yaml`.
    pub custom_data: BTreeMap<String, String>,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            compression: ChunkCompression::Zstd,
            chunk_size: 768 * 1024,
            ros_distro: "jazzy".to_string(),
            custom_data: BTreeMap::new(),
        }
    }
}

/// A topic registered with a [`BagWriter`]; writing another message type to it does not compile.
#[derive(Debug)]
pub struct Topic<M> {
    index: usize,
    _message: PhantomData<fn(&M)>,
}

impl<M> Clone for Topic<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Topic<M> {}

/// A topic registered with [`BagWriter::add_raw_topic`], written with already-encoded CDR.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawTopic {
    index: usize,
}

/// Description of a topic whose type this crate does not model.
#[derive(Debug, Clone)]
pub struct TopicSpec {
    /// Topic name, starting with `/`.
    pub name: String,
    /// ROS type, e.g. `geometry_msgs/msg/Twist`.
    pub type_name: String,
    /// Concatenated `.msg` definition (MCAP schema, encoding `ros2msg`).
    pub definition: String,
    /// RIHS01 type hash (may be empty if unknown).
    pub type_hash: String,
    /// Offered QoS profiles.
    pub qos: Vec<QosProfile>,
}

struct WriterTopic {
    spec: TopicSpec,
    channel_id: u16,
    count: u64,
}

/// What a finished bag holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagSummary {
    /// The bag folder.
    pub path: PathBuf,
    /// The MCAP file inside it.
    pub mcap_path: PathBuf,
    /// Messages per topic, in registration order.
    pub topics: Vec<(String, u64)>,
    /// Messages over all topics.
    pub message_count: u64,
    /// First message's timestamp, ns (0 for an empty bag).
    pub starting_time_ns: u64,
    /// Last minus first timestamp, ns.
    pub duration_ns: u64,
}

/// Writes one rosbag2 recording (MCAP storage) message by message.
///
/// Call [`finish`](Self::finish) to complete the MCAP summary and write `metadata.yaml`, and to
/// learn about any error doing so. Dropping an unfinished writer finishes it too (so an early
/// return still leaves a readable bag), but can only print such an error to stderr.
///
/// Writes go through a buffered file and the MCAP chunk buffer; encoding reuses one scratch
/// buffer, so the steady state allocates only when a chunk is flushed.
pub struct BagWriter {
    dir: PathBuf,
    mcap_path: PathBuf,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    topics: Vec<WriterTopic>,
    scratch: Vec<u8>,
    bounds: Option<(u64, u64)>,
    options: WriterOptions,
}

impl BagWriter {
    /// Creates the bag folder `dir` (which must not exist) with default options; see
    /// [`create_with`](Self::create_with).
    pub fn create(dir: impl AsRef<Path>) -> Result<Self, BagError> {
        Self::create_with(dir, WriterOptions::default())
    }

    /// Creates the bag folder `dir` (which must not exist; its parent is created if needed)
    /// and in it `<dir name>_0.mcap`, its header written.
    ///
    /// # Errors
    ///
    /// [`BagError::AlreadyExists`] when `dir` exists; [`BagError::Io`] or [`BagError::Mcap`]
    /// naming the folder or file that could not be created.
    pub fn create_with(dir: impl AsRef<Path>, options: WriterOptions) -> Result<Self, BagError> {
        let dir = dir.as_ref().to_path_buf();
        if dir.exists() {
            return Err(BagError::AlreadyExists { path: dir });
        }
        std::fs::create_dir_all(&dir).map_err(|e| BagError::io(&dir, e))?;
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "rosbag2".to_string());
        let mcap_path = dir.join(format!("{name}_0.mcap"));
        let file = File::create_new(&mcap_path).map_err(|e| BagError::io(&mcap_path, e))?;
        let compression = match options.compression {
            ChunkCompression::None => None,
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
        };
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("mpc-rosbag ", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .chunk_size(Some(options.chunk_size))
            // Compress in the calling thread: no worker threads competing with the control loop.
            .compression_threads(0)
            .create(BufWriter::new(file))
            .map_err(|e| BagError::mcap(&mcap_path, e))?;
        Ok(Self {
            dir,
            mcap_path,
            mcap: Some(mcap),
            topics: Vec::new(),
            scratch: Vec::with_capacity(1024),
            bounds: None,
            options,
        })
    }

    /// The bag folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Registers a topic of a modelled message type, with `qos` as its one offered profile.
    /// Errors as [`add_raw_topic`](Self::add_raw_topic).
    pub fn add_topic<M: RosMessage>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Topic<M>, BagError> {
        let raw = self.add_raw_topic(TopicSpec {
            name: name.to_string(),
            type_name: M::TYPE_NAME.to_string(),
            definition: M::DEFINITION.to_string(),
            type_hash: M::TYPE_HASH.to_string(),
            qos: vec![*qos],
        })?;
        Ok(Topic {
            index: raw.index,
            _message: PhantomData,
        })
    }

    /// Registers a topic described by hand (any type, payloads encoded by the caller): writes
    /// its schema and channel records. O(topics) for the duplicate check.
    ///
    /// # Errors
    ///
    /// [`BagError::InvalidTopic`] naming the topic when its name is not absolute (`/` and at
    /// least one character), is registered already, or its type is not `package/msg/Type`;
    /// [`BagError::Mcap`] when the records cannot be written.
    pub fn add_raw_topic(&mut self, spec: TopicSpec) -> Result<RawTopic, BagError> {
        let invalid = |problem: &str| BagError::InvalidTopic {
            topic: spec.name.clone(),
            problem: problem.to_string(),
        };
        if !spec.name.starts_with('/') || spec.name.len() < 2 {
            return Err(invalid(
                "a recorded topic name must be absolute, e.g. `/joint_states`",
            ));
        }
        if self.topics.iter().any(|t| t.spec.name == spec.name) {
            return Err(invalid("registered twice"));
        }
        if spec.type_name.split('/').count() != 3 {
            return Err(invalid("type must be `package/msg/Type`"));
        }
        let qos_yaml = profiles_yaml(&spec.qos).map_err(|e| invalid(&e.to_string()))?;
        let path = self.mcap_path.clone();
        let mcap = self
            .mcap
            .as_mut()
            .ok_or_else(|| invalid("writer already finished"))?;
        let schema_id = mcap
            .add_schema(&spec.type_name, "ros2msg", spec.definition.as_bytes())
            .map_err(|e| BagError::mcap(&path, e))?;
        let metadata = BTreeMap::from([
            ("offered_qos_profiles".to_string(), qos_yaml),
            ("topic_type_hash".to_string(), spec.type_hash.clone()),
        ]);
        let channel_id = mcap
            .add_channel(schema_id, &spec.name, "cdr", &metadata)
            .map_err(|e| BagError::mcap(&path, e))?;
        self.topics.push(WriterTopic {
            spec,
            channel_id,
            count: 0,
        });
        Ok(RawTopic {
            index: self.topics.len() - 1,
        })
    }

    /// Encodes `msg` and writes it at `time_ns` (log and publish time; sim time in this project).
    /// Timestamps need not increase. O(encoded size).
    ///
    /// `topic` must come from this writer: a handle of another writer is refused only when its
    /// index is not one of this writer's.
    ///
    /// # Errors
    ///
    /// [`BagError::Encode`] naming the topic and field (a sequence too long for CDR);
    /// [`BagError::InvalidTopic`] for a foreign handle; [`BagError::Mcap`] or [`BagError::Io`]
    /// naming the MCAP file when writing fails.
    pub fn write<M: RosMessage>(
        &mut self,
        topic: Topic<M>,
        time_ns: u64,
        msg: &M,
    ) -> Result<(), BagError> {
        let mut scratch = std::mem::take(&mut self.scratch);
        let encoded = msg.encode(&mut scratch).map_err(|source| BagError::Encode {
            topic: self.topic_name(topic.index),
            source,
        });
        let result = encoded.and_then(|()| self.write_index(topic.index, time_ns, &scratch));
        self.scratch = scratch;
        result
    }

    /// Writes an already CDR-encoded payload (encapsulation header included); not checked.
    /// Errors as [`write`](Self::write), without `Encode`.
    pub fn write_raw(&mut self, topic: RawTopic, time_ns: u64, cdr: &[u8]) -> Result<(), BagError> {
        self.write_index(topic.index, time_ns, cdr)
    }

    fn topic_name(&self, index: usize) -> String {
        self.topics
            .get(index)
            .map(|t| t.spec.name.clone())
            .unwrap_or_else(|| format!("#{index}"))
    }

    fn write_index(&mut self, index: usize, time_ns: u64, data: &[u8]) -> Result<(), BagError> {
        let Some(topic) = self.topics.get_mut(index) else {
            return Err(BagError::InvalidTopic {
                topic: format!("#{index}"),
                problem: "handle does not belong to this writer".to_string(),
            });
        };
        let Some(mcap) = self.mcap.as_mut() else {
            return Err(BagError::InvalidTopic {
                topic: topic.spec.name.clone(),
                problem: "writer already finished".to_string(),
            });
        };
        let header = mcap::records::MessageHeader {
            channel_id: topic.channel_id,
            // rosbag2 numbers messages per channel from 1.
            sequence: (topic.count + 1) as u32,
            log_time: time_ns,
            publish_time: time_ns,
        };
        mcap.write_to_known_channel(&header, data)
            .map_err(|e| BagError::mcap(&self.mcap_path, e))?;
        topic.count += 1;
        self.bounds = Some(match self.bounds {
            None => (time_ns, time_ns),
            Some((a, b)) => (a.min(time_ns), b.max(time_ns)),
        });
        Ok(())
    }

    /// Completes the MCAP file (summary, footer), flushes it to disk (`fsync`) and writes
    /// `metadata.yaml` (through a temporary file renamed into place).
    ///
    /// # Errors
    ///
    /// [`BagError::Yaml`], [`BagError::Mcap`] or [`BagError::Io`], naming the file.
    pub fn finish(mut self) -> Result<BagSummary, BagError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<BagSummary, BagError> {
        let Some(mut mcap) = self.mcap.take() else {
            return Err(BagError::InvalidTopic {
                topic: String::new(),
                problem: "writer already finished".to_string(),
            });
        };
        let (start, end) = self.bounds.unwrap_or((0, 0));
        let info = self.bag_info(start, end - start);
        let metadata_path = self.dir.join(METADATA_FILE);
        let yaml = serde_norway::to_string(&MetadataFile {
            rosbag2_bagfile_information: info,
        })
        .map_err(|source| BagError::Yaml {
            path: metadata_path.clone(),
            source,
        })?;
        // rosbag2's MCAP plugin embeds the same metadata as an MCAP metadata record.
        let embedded = yaml
            .strip_prefix("rosbag2_bagfile_information:\n")
            .unwrap_or(&yaml)
            .to_string();
        mcap.write_metadata(&mcap::records::Metadata {
            name: "rosbag2".to_string(),
            metadata: BTreeMap::from([("serialized_metadata".to_string(), embedded)]),
        })
        .map_err(|e| BagError::mcap(&self.mcap_path, e))?;
        mcap.finish()
            .map_err(|e| BagError::mcap(&self.mcap_path, e))?;
        let file = mcap
            .into_inner()
            .into_inner()
            .map_err(|e| BagError::io(&self.mcap_path, e.into_error()))?;
        file.sync_all()
            .map_err(|e| BagError::io(&self.mcap_path, e))?;
        let tmp = self.dir.join("metadata.yaml.tmp");
        std::fs::write(&tmp, yaml).map_err(|e| BagError::io(&tmp, e))?;
        std::fs::rename(&tmp, &metadata_path).map_err(|e| BagError::io(&metadata_path, e))?;
        Ok(BagSummary {
            path: self.dir.clone(),
            mcap_path: self.mcap_path.clone(),
            topics: self
                .topics
                .iter()
                .map(|t| (t.spec.name.clone(), t.count))
                .collect(),
            message_count: self.topics.iter().map(|t| t.count).sum(),
            starting_time_ns: start,
            duration_ns: end - start,
        })
    }

    fn bag_info(&self, start: u64, duration: u64) -> BagInfo {
        let file_name = self
            .mcap_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let count: u64 = self.topics.iter().map(|t| t.count).sum();
        BagInfo {
            version: METADATA_VERSION,
            storage_identifier: "mcap".to_string(),
            duration: Nanoseconds {
                nanoseconds: duration,
            },
            starting_time: SinceEpoch {
                nanoseconds_since_epoch: start,
            },
            message_count: count,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|t| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: t.spec.name.clone(),
                        type_name: t.spec.type_name.clone(),
                        serialization_format: "cdr".to_string(),
                        offered_qos_profiles: QosField::List(
                            t.spec
                                .qos
                                .iter()
                                .filter_map(|q| serde_norway::to_value(q).ok())
                                .collect(),
                        ),
                        type_description_hash: t.spec.type_hash.clone(),
                    },
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![file_name.clone()],
            files: vec![FileInfo {
                path: file_name,
                starting_time: SinceEpoch {
                    nanoseconds_since_epoch: start,
                },
                duration: Nanoseconds {
                    nanoseconds: duration,
                },
                message_count: count,
            }],
            custom_data: if self.options.custom_data.is_empty() {
                None
            } else {
                Some(self.options.custom_data.clone())
            },
            ros_distro: Some(self.options.ros_distro.clone()),
        }
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.mcap.is_some() {
            if let Err(e) = self.finish_inner() {
                eprintln!("mpc-rosbag: finishing bag on drop failed: {e}");
            }
        }
    }
}
