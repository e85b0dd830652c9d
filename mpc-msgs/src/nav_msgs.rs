//! `nav_msgs`: `Path`, the poses a frame should pass through, each with its own stamp (what
//! planners publish and RViz and Foxglove draw as a line).

use super::{separator, Header, PoseStamped, RosMessage};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use crate::geometry_msgs::{quaternion_def, vector3_def};
use serde::{Deserialize, Serialize};

/// `nav_msgs/msg/Path`: poses in `header.frame_id`, each stamped with the time it is for.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Time and the frame of the path.
    pub header: Header,
    /// The poses, in time order.
    pub poses: Vec<PoseStamped>,
}

impl RosMessage for Path {
    const TYPE_NAME: &'static str = "nav_msgs/msg/Path";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
        separator!(),
        "MSG: std_msgs/Header\n",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
        separator!(),
        "MSG: builtin_interfaces/Time\n",
        "int32 sec\nuint32 nanosec\n",
        separator!(),
        "MSG: geometry_msgs/PoseStamped\n",
        "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        separator!(),
        "MSG: geometry_msgs/Pose\n",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        separator!(),
        "MSG: geometry_msgs/Point\n",
        vector3_def!(),
        separator!(),
        "MSG: geometry_msgs/Quaternion\n",
        quaternion_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.header.write(w)?;
        w.sequence_len("poses", self.poses.len())?;
        for p in &self.poses {
            p.write_fields(w)?;
        }
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.header.read_into(r)?;
        // A stamped pose is at least a stamp, an empty frame id and seven doubles.
        r.sequence_into("poses", 8 + 4 + 56, &mut self.poses, |r, p| {
            p.read_fields(r)
        })
    }
}
