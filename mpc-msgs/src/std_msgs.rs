//! `std_msgs`: `Header`, `MultiArrayDimension`, `MultiArrayLayout`, `Float64MultiArray`.

use super::{separator, RosMessage, Time};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use serde::{Deserialize, Serialize};

macro_rules! time_def {
    () => {
        "int32 sec\nuint32 nanosec\n"
    };
}
macro_rules! header_def {
    () => {
        "builtin_interfaces/Time stamp\nstring frame_id\n"
    };
}
pub(crate) use {header_def, time_def};
macro_rules! dimension_def {
    () => {
        "string label\nuint32 size\nuint32 stride\n"
    };
}
macro_rules! layout_def {
    () => {
        "std_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n"
    };
}

/// Full concatenated definition of `std_msgs/Header`.
const HEADER_DEFINITION: &str = concat!(
    header_def!(),
    separator!(),
    "MSG: builtin_interfaces/Time\n",
    time_def!()
);

/// `std_msgs/msg/Header`: a timestamp and a coordinate frame id.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time.
    pub stamp: Time,
    /// Frame this data is associated with.
    pub frame_id: String,
}

impl Header {
    pub(crate) fn write(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.stamp.write(w);
        w.string("header.frame_id", &self.frame_id)
    }

    pub(crate) fn read_into(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.stamp = Time::read(r)?;
        r.string_into("header.frame_id", &mut self.frame_id)
    }
}

impl RosMessage for Header {
    const TYPE_NAME: &'static str = "std_msgs/msg/Header";
    const DEFINITION: &'static str = HEADER_DEFINITION;
    const TYPE_HASH: &'static str =
        "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.write(w)
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.read_into(r)
    }
}

/// `std_msgs/msg/MultiArrayDimension`: one dimension of a multi-array layout.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// Label of the dimension.
    pub label: String,
    /// Size of the dimension.
    pub size: u32,
    /// Stride of the dimension.
    pub stride: u32,
}

impl MultiArrayDimension {
    fn write(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        w.string("dim[].label", &self.label)?;
        w.u32(self.size);
        w.u32(self.stride);
        Ok(())
    }

    fn read_into(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        r.string_into("dim[].label", &mut self.label)?;
        self.size = r.u32("dim[].size")?;
        self.stride = r.u32("dim[].stride")?;
        Ok(())
    }
}

impl RosMessage for MultiArrayDimension {
    const TYPE_NAME: &'static str = "std_msgs/msg/MultiArrayDimension";
    const DEFINITION: &'static str = dimension_def!();
    const TYPE_HASH: &'static str =
        "RIHS01_5e773a60a4c7fc8a54985f307c7837aa2994252a126c301957a24e31282c9cbe";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.write(w)
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.read_into(r)
    }
}

/// `std_msgs/msg/MultiArrayLayout`: dimensions and data offset of a multi-array.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// Dimensions, outermost first.
    pub dim: Vec<MultiArrayDimension>,
    /// Padding elements at the front of `data`.
    pub data_offset: u32,
}

impl MultiArrayLayout {
    fn write(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        w.sequence_len("layout.dim", self.dim.len())?;
        for d in &self.dim {
            d.write(w)?;
        }
        w.u32(self.data_offset);
        Ok(())
    }

    fn read_into(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        // A dimension is at least a 4-byte label length plus size and stride.
        let count = r.sequence_len("layout.dim", 12)?;
        self.dim.truncate(count);
        for i in 0..count {
            if i == self.dim.len() {
                self.dim.push(MultiArrayDimension::default());
            }
            self.dim[i].read_into(r)?;
        }
        self.data_offset = r.u32("layout.data_offset")?;
        Ok(())
    }
}

impl RosMessage for MultiArrayLayout {
    const TYPE_NAME: &'static str = "std_msgs/msg/MultiArrayLayout";
    const DEFINITION: &'static str = concat!(
        layout_def!(),
        separator!(),
        "MSG: std_msgs/MultiArrayDimension\n",
        dimension_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_4c66e6f78e740ac103a94cf63259f968e48c617e7699e829b63c21a5cb50dac6";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.write(w)
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.read_into(r)
    }
}

/// `std_msgs/msg/Float64MultiArray`: the diagnostics, reference and command topics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// Layout (usually empty: a flat vector).
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f64>,
}

impl Float64MultiArray {
    /// A flat array (empty layout) holding `data`.
    pub fn from_slice(data: &[f64]) -> Self {
        Self {
            layout: MultiArrayLayout::default(),
            data: data.to_vec(),
        }
    }
}

impl RosMessage for Float64MultiArray {
    const TYPE_NAME: &'static str = "std_msgs/msg/Float64MultiArray";
    const DEFINITION: &'static str = concat!(
        "std_msgs/MultiArrayLayout layout\nfloat64[] data\n",
        separator!(),
        "MSG: std_msgs/MultiArrayLayout\n",
        layout_def!(),
        separator!(),
        "MSG: std_msgs/MultiArrayDimension\n",
        dimension_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.layout.write(w)?;
        w.f64_sequence("data", &self.data)
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.layout.read_into(r)?;
        r.f64_sequence_into("data", &mut self.data)
    }
}
