//! rosbag2's sqlite3 storage (`.db3`): tables `topics` and `messages` (feature `sqlite`).
//!
//! `topics(id, name, type, serialization_format, offered_qos_profiles[, type_description_hash])`,
//! `messages(id, topic_id, timestamp, data)`. Columns added by later versions are optional.

use std::path::{Path, PathBuf};

use rusqlite::{Connection, OpenFlags};

use crate::error::BagError;
use crate::topic::TopicInfo;

pub(crate) struct SqliteFile {
    path: PathBuf,
    conn: Connection,
}

impl SqliteFile {
    pub(crate) fn open(path: &Path) -> Result<Self, BagError> {
        if !path.is_file() {
            return Err(BagError::io(
                path,
                std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
            ));
        }
        let conn = Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY)
            .map_err(|e| err(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            conn,
        })
    }

    fn has_column(&self, table: &str, column: &str) -> Result<bool, BagError> {
        let mut stmt = self
            .conn
            .prepare(&format!("PRAGMA table_info({table})"))
            .map_err(|e| err(&self.path, e))?;
        let names = stmt
            .query_map([], |row| row.get::<_, String>(1))
            .map_err(|e| err(&self.path, e))?;
        for n in names {
            if n.map_err(|e| err(&self.path, e))? == column {
                return Ok(true);
            }
        }
        Ok(false)
    }

    pub(crate) fn topics(&self) -> Result<Vec<TopicInfo>, BagError> {
        let qos = if self.has_column("topics", "offered_qos_profiles")? {
            "t.offered_qos_profiles"
        } else {
            "''"
        };
        let hash = if self.has_column("topics", "type_description_hash")? {
            "t.type_description_hash"
        } else {
            "''"
        };
        let sql = format!(
            "SELECT t.name, t.type, t.serialization_format, {qos}, {hash}, \
             (SELECT COUNT(*) FROM messages m WHERE m.topic_id = t.id) FROM topics t"
        );
        let mut stmt = self.conn.prepare(&sql).map_err(|e| err(&self.path, e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok(TopicInfo {
                    name: r.get(0)?,
                    type_name: r.get(1)?,
                    serialization_format: r.get(2)?,
                    offered_qos_profiles: r.get::<_, Option<String>>(3)?.unwrap_or_default(),
                    type_hash: r.get::<_, Option<String>>(4)?.unwrap_or_default(),
                    message_count: r.get::<_, i64>(5)?.max(0) as u64,
                    definition: None,
                })
            })
            .map_err(|e| err(&self.path, e))?;
        rows.collect::<Result<Vec<_>, _>>()
            .map_err(|e| err(&self.path, e))
    }

    /// All messages of a topic, ordered by timestamp (rosbag2's play order).
    pub(crate) fn messages(&self, topic: &str) -> Result<Vec<(u64, Vec<u8>)>, BagError> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT m.timestamp, m.data FROM messages m JOIN topics t ON m.topic_id = t.id \
                 WHERE t.name = ?1 ORDER BY m.timestamp, m.id",
            )
            .map_err(|e| err(&self.path, e))?;
        let rows = stmt
            .query_map([topic], |r| {
                Ok((r.get::<_, i64>(0)?.max(0) as u64, r.get(1)?))
            })
            .map_err(|e| err(&self.path, e))?;
        rows.collect::<Result<Vec<_>, _>>()
            .map_err(|e| err(&self.path, e))
    }
}

fn err(path: &Path, source: rusqlite::Error) -> BagError {
    BagError::Sqlite {
        path: path.to_path_buf(),
        source,
    }
}
