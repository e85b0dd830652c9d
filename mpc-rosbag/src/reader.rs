//! Opens a bag (folder, `.mcap` or `.db3`), lists its topics and iterates decoded messages.

use std::borrow::Cow;
use std::collections::HashMap;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use crate::error::BagError;
use crate::metadata::{BagInfo, BagMetadata, MetadataFile, METADATA_FILE};
use crate::msgs::RosMessage;
use crate::topic::TopicInfo;

/// A message as stored: timestamps and the CDR payload.
#[derive(Debug, Clone)]
pub struct RawMessage<'a> {
    /// Time the recorder logged it, ns (sim time in this project's bags).
    pub log_time_ns: u64,
    /// Time it was published, ns (equal to `log_time_ns` where the storage has no such field).
    pub publish_time_ns: u64,
    /// CDR payload, encapsulation header included.
    pub data: Cow<'a, [u8]>,
}

/// A decoded message with its timestamps.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped<M> {
    /// Time the recorder logged it, ns.
    pub log_time_ns: u64,
    /// Time it was published, ns.
    pub publish_time_ns: u64,
    /// The message.
    pub message: M,
}

enum Storage {
    Mcap {
        path: PathBuf,
        data: Vec<u8>,
    },
    #[cfg(feature = "sqlite")]
    Sqlite(crate::sqlite::SqliteFile),
}

/// An opened bag. MCAP files are read into memory once (the bag holds them while it lives);
/// messages are decoded lazily.
pub struct Bag {
    path: PathBuf,
    metadata: Option<BagMetadata>,
    storages: Vec<Storage>,
    topics: Vec<TopicInfo>,
}

impl std::fmt::Debug for Bag {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bag")
            .field("path", &self.path)
            .field("metadata", &self.metadata)
            .field("topics", &self.topics)
            .finish()
    }
}

impl Bag {
    /// Opens a bag folder (with `metadata.yaml`), or a single `.mcap` or `.db3` file.
    ///
    /// Reads every MCAP storage file whole into memory and walks it once (each chunk
    /// decompressed and its CRC checked); topic counts come from the MCAP summary, or from a
    /// second full pass over a file without one: O(bag size) time and memory.
    ///
    /// # Errors
    ///
    /// [`BagError::Io`] for a path that cannot be read; [`BagError::NotABag`] for a folder
    /// without `metadata.yaml` or a file that is not `.mcap`/`.db3`; [`BagError::Yaml`] for a
    /// bad `metadata.yaml`; [`BagError::Unsupported`] for `compression_mode` file or message,
    /// metadata listing no storage file, a storage of another extension, or a `.db3` without
    /// the `sqlite` feature; [`BagError::Mcap`] for a malformed or truncated MCAP file;
    /// `BagError::Sqlite` for an unreadable `.db3`. Each names the file.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        let path = path.as_ref().to_path_buf();
        let meta = std::fs::metadata(&path).map_err(|e| BagError::io(&path, e))?;
        let (metadata, files) = if meta.is_dir() {
            let info = read_metadata(&path)?;
            let files = storage_files(&path, &info)?;
            (Some(info), files)
        } else {
            (None, vec![path.clone()])
        };
        let mut storages = Vec::new();
        for file in files {
            storages.push(open_storage(&path, &file)?);
        }
        let mut bag = Self {
            path,
            metadata: metadata.as_ref().map(BagMetadata::from),
            storages,
            topics: Vec::new(),
        };
        bag.topics = bag.collect_topics(metadata.as_ref())?;
        Ok(bag)
    }

    /// The path the bag was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `metadata.yaml`'s view of the recording (`None` for a bare `.mcap`/`.db3` file).
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// All topics, sorted by name.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// One topic by name (linear search over the topics).
    pub fn topic(&self, name: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.name == name)
    }

    fn require_topic(&self, name: &str) -> Result<&TopicInfo, BagError> {
        self.topic(name).ok_or_else(|| BagError::UnknownTopic {
            path: self.path.clone(),
            topic: name.to_string(),
            available: self.topics.iter().map(|t| t.name.clone()).collect(),
        })
    }

    /// Raw messages of one topic, in storage order (file by file, as recorded; a `.db3` by
    /// timestamp).
    ///
    /// A pass over an MCAP file decompresses all its chunks and skips the other topics'
    /// messages: O(messages of the whole bag) per pass. A `.db3` file's messages of the topic
    /// are loaded into memory when the iterator reaches that file. An item's error (a broken
    /// file) is the last item.
    ///
    /// # Errors
    ///
    /// [`BagError::UnknownTopic`] naming the topic and listing those there are.
    pub fn raw_messages(&self, topic: &str) -> Result<RawMessages<'_>, BagError> {
        self.require_topic(topic)?;
        Ok(RawMessages {
            bag: self,
            topic: topic.to_string(),
            next_storage: 0,
            cursor: None,
        })
    }

    /// Decoded messages of one topic; fails up front if the topic's type is not `M`.
    ///
    /// Costs as [`raw_messages`](Self::raw_messages), plus one allocated `M` per message. A
    /// payload that does not decode is a [`BagError::Decode`] item (topic, index, log time,
    /// field) and the iteration goes on; a broken file ends it.
    ///
    /// # Errors
    ///
    /// [`BagError::UnknownTopic`], or [`BagError::TypeMismatch`] naming the type recorded.
    pub fn messages<M: RosMessage>(&self, topic: &str) -> Result<Messages<'_, M>, BagError> {
        let info = self.require_topic(topic)?;
        if info.type_name != M::TYPE_NAME {
            return Err(BagError::TypeMismatch {
                path: self.path.clone(),
                topic: topic.to_string(),
                expected: M::TYPE_NAME.to_string(),
                found: info.type_name.clone(),
            });
        }
        Ok(Messages {
            raw: self.raw_messages(topic)?,
            index: 0,
            _message: PhantomData,
        })
    }

    /// All decoded messages of one topic, collected into one `Vec`; the first bad one is the
    /// error. Errors as [`messages`](Self::messages) and its items.
    pub fn read_all<M: RosMessage>(&self, topic: &str) -> Result<Vec<Stamped<M>>, BagError> {
        self.messages(topic)?.collect()
    }

    fn collect_topics(&self, info: Option<&BagInfo>) -> Result<Vec<TopicInfo>, BagError> {
        let mut by_name: HashMap<String, TopicInfo> = HashMap::new();
        for storage in &self.storages {
            let found = match storage {
                Storage::Mcap { path, data } => mcap_topics(path, data)?,
                #[cfg(feature = "sqlite")]
                Storage::Sqlite(db) => db.topics()?,
            };
            for t in found {
                match by_name.get_mut(&t.name) {
                    Some(existing) => existing.message_count += t.message_count,
                    None => {
                        by_name.insert(t.name.clone(), t);
                    }
                }
            }
        }
        // Fill what the storage lacks (e.g. rosbags' MCAP writer stores no hash) from metadata.
        if let Some(info) = info {
            for t in &info.topics_with_message_count {
                if let Some(topic) = by_name.get_mut(&t.topic_metadata.name) {
                    if topic.type_hash.is_empty() {
                        topic.type_hash = t.topic_metadata.type_description_hash.clone();
                    }
                    if topic.offered_qos_profiles.is_empty() {
                        topic.offered_qos_profiles =
                            t.topic_metadata.offered_qos_profiles.to_text();
                    }
                }
            }
        }
        let mut topics: Vec<TopicInfo> = by_name.into_values().collect();
        topics.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(topics)
    }
}

fn read_metadata(dir: &Path) -> Result<BagInfo, BagError> {
    let path = dir.join(METADATA_FILE);
    if !path.is_file() {
        return Err(BagError::NotABag {
            path: dir.to_path_buf(),
        });
    }
    let text = std::fs::read_to_string(&path).map_err(|e| BagError::io(&path, e))?;
    let file: MetadataFile = serde_norway::from_str(&text).map_err(|source| BagError::Yaml {
        path: path.clone(),
        source,
    })?;
    let info = file.rosbag2_bagfile_information;
    if !info.compression_mode.is_empty() {
        return Err(BagError::Unsupported {
            path,
            what: format!(
                "compression_mode `{}` ({}) is not supported; decompress with `ros2 bag convert` first",
                info.compression_mode, info.compression_format
            ),
        });
    }
    Ok(info)
}

fn storage_files(dir: &Path, info: &BagInfo) -> Result<Vec<PathBuf>, BagError> {
    let mut names: Vec<String> = info.relative_file_paths.clone();
    if names.is_empty() {
        names = info.files.iter().map(|f| f.path.clone()).collect();
    }
    if names.is_empty() {
        return Err(BagError::Unsupported {
            path: dir.join(METADATA_FILE),
            what: "lists no storage files (relative_file_paths is empty)".to_string(),
        });
    }
    Ok(names
        .into_iter()
        .map(|n| {
            // Versions before 4 stored paths relative to the bag's parent folder.
            let direct = dir.join(&n);
            if direct.exists() {
                direct
            } else {
                Path::new(&n)
                    .file_name()
                    .map(|f| dir.join(f))
                    .unwrap_or(direct)
            }
        })
        .collect())
}

fn open_storage(bag: &Path, file: &Path) -> Result<Storage, BagError> {
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("");
    match ext {
        "mcap" => {
            let data = std::fs::read(file).map_err(|e| BagError::io(file, e))?;
            crate::chunk_guard::check_lengths(file, &data)?;
            Ok(Storage::Mcap {
                path: file.to_path_buf(),
                data,
            })
        }
        "db3" => open_sqlite(file),
        _ if file == bag => Err(BagError::NotABag {
            path: file.to_path_buf(),
        }),
        other => Err(BagError::Unsupported {
            path: file.to_path_buf(),
            what: format!("unknown storage file extension `.{other}` (expected .mcap or .db3)"),
        }),
    }
}

#[cfg(feature = "sqlite")]
fn open_sqlite(file: &Path) -> Result<Storage, BagError> {
    crate::sqlite::SqliteFile::open(file).map(Storage::Sqlite)
}

#[cfg(not(feature = "sqlite"))]
fn open_sqlite(file: &Path) -> Result<Storage, BagError> {
    Err(BagError::Unsupported {
        path: file.to_path_buf(),
        what: "sqlite3 storage needs mpc-rosbag built with the `sqlite` feature".to_string(),
    })
}

/// Topics of one MCAP file: from its summary if it has one, else by scanning it.
fn mcap_topics(path: &Path, data: &[u8]) -> Result<Vec<TopicInfo>, BagError> {
    let summary = mcap::Summary::read(data).map_err(|e| BagError::mcap(path, e))?;
    let mut counts: HashMap<u16, u64> = HashMap::new();
    let channels: Vec<std::sync::Arc<mcap::Channel<'_>>> = match summary {
        Some(s) if s.stats.is_some() && !s.channels.is_empty() => {
            if let Some(stats) = &s.stats {
                counts.extend(stats.channel_message_counts.iter().map(|(k, v)| (*k, *v)));
            }
            s.channels.values().cloned().collect()
        }
        _ => {
            // A valid file written without summary statistics: count by reading everything.
            let mut channels = HashMap::new();
            let mut stream =
                mcap::read::RawMessageStream::new(data).map_err(|e| BagError::mcap(path, e))?;
            while let Some(m) = stream.next() {
                let m = m.map_err(|e| BagError::mcap(path, e))?;
                *counts.entry(m.header.channel_id).or_default() += 1;
                if let Some(c) = stream.get_channel(m.header.channel_id) {
                    channels.insert(c.id, c);
                }
            }
            channels.into_values().collect()
        }
    };
    let mut topics: Vec<TopicInfo> = Vec::new();
    for c in channels {
        let count = counts.get(&c.id).copied().unwrap_or(0);
        // Several channels may share a topic (one per publisher QoS): merge them.
        if let Some(t) = topics.iter_mut().find(|t| t.name == c.topic) {
            t.message_count += count;
            continue;
        }
        let type_name = c
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        let definition = c
            .schema
            .as_ref()
            .map(|s| String::from_utf8_lossy(&s.data).into_owned());
        topics.push(TopicInfo {
            name: c.topic.clone(),
            type_name,
            serialization_format: c.message_encoding.clone(),
            message_count: count,
            offered_qos_profiles: c
                .metadata
                .get("offered_qos_profiles")
                .cloned()
                .unwrap_or_default(),
            type_hash: c
                .metadata
                .get("topic_type_hash")
                .cloned()
                .unwrap_or_default(),
            definition,
        });
    }
    Ok(topics)
}

enum Cursor<'a> {
    Mcap {
        path: &'a Path,
        stream: Box<mcap::read::RawMessageStream<'a>>,
        // channel id → does it carry the topic asked for?
        matches: HashMap<u16, bool>,
    },
    #[cfg(feature = "sqlite")]
    Rows(std::vec::IntoIter<(u64, Vec<u8>)>),
}

/// Iterator over the raw messages of one topic (see [`Bag::raw_messages`]).
pub struct RawMessages<'a> {
    bag: &'a Bag,
    topic: String,
    next_storage: usize,
    cursor: Option<Cursor<'a>>,
}

impl<'a> RawMessages<'a> {
    fn open_next(&mut self) -> Option<Result<Cursor<'a>, BagError>> {
        let storage = self.bag.storages.get(self.next_storage)?;
        self.next_storage += 1;
        Some(match storage {
            Storage::Mcap { path, data } => mcap::read::RawMessageStream::new(data)
                .map(|stream| Cursor::Mcap {
                    path,
                    stream: Box::new(stream),
                    matches: HashMap::new(),
                })
                .map_err(|e| BagError::mcap(path, e)),
            #[cfg(feature = "sqlite")]
            Storage::Sqlite(db) => db
                .messages(&self.topic)
                .map(|rows| Cursor::Rows(rows.into_iter())),
        })
    }
}

impl<'a> Iterator for RawMessages<'a> {
    type Item = Result<RawMessage<'a>, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if self.cursor.is_none() {
                match self.open_next()? {
                    Ok(c) => self.cursor = Some(c),
                    Err(e) => {
                        // Stop after reporting: a broken file ends the iteration.
                        self.next_storage = usize::MAX;
                        return Some(Err(e));
                    }
                }
            }
            let cursor = self.cursor.as_mut()?;
            let item = match cursor {
                Cursor::Mcap {
                    path,
                    stream,
                    matches,
                } => loop {
                    match stream.next() {
                        None => break None,
                        Some(Err(e)) => {
                            self.next_storage = usize::MAX;
                            break Some(Err(BagError::mcap(*path, e)));
                        }
                        Some(Ok(m)) => {
                            let id = m.header.channel_id;
                            let wanted = *matches.entry(id).or_insert_with(|| {
                                stream
                                    .get_channel(id)
                                    .is_some_and(|c| c.topic == self.topic)
                            });
                            if wanted {
                                break Some(Ok(RawMessage {
                                    log_time_ns: m.header.log_time,
                                    publish_time_ns: m.header.publish_time,
                                    data: m.data,
                                }));
                            }
                        }
                    }
                },
                #[cfg(feature = "sqlite")]
                Cursor::Rows(rows) => rows.next().map(|(t, data)| {
                    Ok(RawMessage {
                        log_time_ns: t,
                        publish_time_ns: t,
                        data: Cow::Owned(data),
                    })
                }),
            };
            match item {
                Some(item) => return Some(item),
                None => self.cursor = None,
            }
        }
    }
}

/// Iterator over the decoded messages of one topic (see [`Bag::messages`]).
pub struct Messages<'a, M> {
    raw: RawMessages<'a>,
    index: u64,
    _message: PhantomData<fn() -> M>,
}

impl<M: RosMessage> Iterator for Messages<'_, M> {
    type Item = Result<Stamped<M>, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        let raw = match self.raw.next()? {
            Ok(raw) => raw,
            Err(e) => return Some(Err(e)),
        };
        let index = self.index;
        self.index += 1;
        Some(
            M::decode(&raw.data)
                .map(|message| Stamped {
                    log_time_ns: raw.log_time_ns,
                    publish_time_ns: raw.publish_time_ns,
                    message,
                })
                .map_err(|source| BagError::Decode {
                    path: self.raw.bag.path.clone(),
                    topic: self.raw.topic.clone(),
                    index,
                    log_time_ns: raw.log_time_ns,
                    source,
                }),
        )
    }
}
