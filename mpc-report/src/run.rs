//! One run: the diagnostics time series of one bag, validated against its own layout.

use std::path::{Path, PathBuf};

use mpc_diagnostics::{DiagnosticsLayout, TailField};
use mpc_rosbag::msgs::{Float64MultiArray, JointState};
use mpc_rosbag::Bag;

use crate::error::ReportError;

/// The diagnostics topic the controller publishes.
pub const DIAGNOSTICS_TOPIC: &str = "/mpc_controller/diagnostics";
/// The reference topic the demo records (optional in a bag).
pub const REFERENCE_TOPIC: &str = "/mpc_controller/reference";
/// The joint-state topic (optional in a bag).
pub const JOINT_STATES_TOPIC: &str = "/joint_states";

/// Fields that metrics and plots read; a non-finite value in one of them is an error.
const CHECKED_TAIL: [TailField; 6] = [
    TailField::CycleTimeUs,
    TailField::ApproximateFlag,
    TailField::HoldFlag,
    TailField::DeadlineMissed,
    TailField::MaxSlack,
    TailField::SlackL1,
];

/// The diagnostics of one run, one validated array per cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    name: String,
    layout: DiagnosticsLayout,
    times_s: Vec<f64>,
    /// Row-major, `cycles × layout.len()`.
    values: Vec<f64>,
    joint_state_messages: u64,
    reference_messages: u64,
}

impl RunData {
    /// Builds a run from `(log time ns, diagnostics array)` pairs, checking every array:
    /// its length must match its own nx/nu header, the layout (nx, nu and which fields the
    /// array carries) must not change within the run, and the fields metrics and plots use
    /// (solve time, iterations, solved flag, the state to control blocks, cycle time, the
    /// approximate, hold and deadline flags, max slack and slack L1) must be finite. Copies
    /// the arrays into one `Vec`: O(cycles × array length).
    ///
    /// # Errors
    ///
    /// [`ReportError::BadCycle`] naming `name`, the cycle, its time and the problem (the
    /// header, the length, the changed layout, or the field and its value);
    /// [`ReportError::EmptyRun`] for no array.
    pub fn from_arrays<'a>(
        name: impl Into<String>,
        arrays: impl IntoIterator<Item = (u64, &'a [f64])>,
    ) -> Result<Self, ReportError> {
        let name = name.into();
        let mut layout: Option<DiagnosticsLayout> = None;
        let mut times_s = Vec::new();
        let mut values = Vec::new();
        let mut t0: Option<u64> = None;
        for (cycle, (t_ns, data)) in arrays.into_iter().enumerate() {
            let start = *t0.get_or_insert(t_ns);
            let time_s = t_ns.saturating_sub(start) as f64 * 1e-9;
            let bad = |problem: String| ReportError::BadCycle {
                source_name: name.clone(),
                cycle,
                time_s,
                problem,
            };
            let this = DiagnosticsLayout::from_array(data).map_err(|e| bad(e.to_string()))?;
            match layout {
                None => layout = Some(this),
                Some(l) if l != this => {
                    return Err(bad(format!(
                        "nx = {}, nu = {} differs from the run's first cycle (nx = {}, nu = {})",
                        this.nx(),
                        this.nu(),
                        l.nx(),
                        l.nu()
                    )))
                }
                Some(_) => {}
            }
            if let Some(index) = first_bad_field(&this, data) {
                return Err(bad(format!(
                    "field {} (`{}`) is {}",
                    index,
                    this.field_name(index).unwrap_or_default(),
                    data[index]
                )));
            }
            times_s.push(time_s);
            values.extend_from_slice(data);
        }
        let Some(layout) = layout else {
            return Err(ReportError::EmptyRun {
                path: PathBuf::from(&name),
                topic: DIAGNOSTICS_TOPIC.to_string(),
            });
        };
        Ok(Self {
            name,
            layout,
            times_s,
            values,
            joint_state_messages: 0,
            reference_messages: 0,
        })
    }

    /// Loads the run recorded in a bag (folder, `.mcap` or `.db3`); its name is the bag's
    /// file name without extension. `/joint_states` and `/mpc_controller/reference` are
    /// decoded too when present (so a corrupt message there is reported) and counted.
    ///
    /// Holds the decoded diagnostics messages and the run at once (O(cycles × array length)
    /// memory) and makes one pass over the bag per topic read.
    ///
    /// # Errors
    ///
    /// [`ReportError::Bag`] when the bag cannot be opened or a message of those topics does
    /// not decode or has another type; [`ReportError::MissingDiagnostics`] listing the
    /// topics there are; [`ReportError::EmptyRun`]; [`ReportError::BadCycle`] as
    /// [`from_arrays`](Self::from_arrays), naming the bag's path.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ReportError> {
        let path = path.as_ref();
        let bag = Bag::open(path)?;
        if bag.topic(DIAGNOSTICS_TOPIC).is_none() {
            return Err(ReportError::MissingDiagnostics {
                path: path.to_path_buf(),
                topic: DIAGNOSTICS_TOPIC.to_string(),
                available: bag.topics().iter().map(|t| t.name.clone()).collect(),
            });
        }
        let msgs = bag.read_all::<Float64MultiArray>(DIAGNOSTICS_TOPIC)?;
        if msgs.is_empty() {
            return Err(ReportError::EmptyRun {
                path: path.to_path_buf(),
                topic: DIAGNOSTICS_TOPIC.to_string(),
            });
        }
        let name = path
            .file_stem()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        let mut run = Self::from_arrays(
            path.display().to_string(),
            msgs.iter()
                .map(|m| (m.log_time_ns, m.message.data.as_slice())),
        )?;
        run.name = name;
        if bag.topic(JOINT_STATES_TOPIC).is_some() {
            run.joint_state_messages = count_decoded::<JointState>(&bag, JOINT_STATES_TOPIC)?;
        }
        if bag.topic(REFERENCE_TOPIC).is_some() {
            run.reference_messages = count_decoded::<Float64MultiArray>(&bag, REFERENCE_TOPIC)?;
        }
        Ok(run)
    }

    /// The run's name (the bag's file name without extension, or what was given to
    /// [`from_arrays`](Self::from_arrays) or [`with_name`](Self::with_name)).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Renames the run (e.g. to a scenario name).
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The diagnostics layout (nx, nu) of every cycle.
    pub fn layout(&self) -> DiagnosticsLayout {
        self.layout
    }

    /// Number of cycles (diagnostics messages).
    pub fn cycles(&self) -> usize {
        self.times_s.len()
    }

    /// Time of each cycle since the first diagnostics message, s.
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// The whole diagnostics array of cycle `k`.
    ///
    /// # Panics
    ///
    /// If `k >= cycles()`.
    pub fn cycle(&self, k: usize) -> &[f64] {
        let n = self.layout.len();
        &self.values[k * n..(k + 1) * n]
    }

    /// One field over all cycles, lazily (no allocation). `index` must be below
    /// `layout().len()`; this is not checked (a larger one yields other cycles' values, then
    /// panics).
    pub fn column(&self, index: usize) -> impl ExactSizeIterator<Item = f64> + Clone + '_ {
        let n = self.layout.len();
        (0..self.cycles()).map(move |k| self.values[k * n + index])
    }

    /// One tail field over all cycles, lazily; empty for a field the run's layout does not
    /// carry ([`DiagnosticsLayout::has`]: arrays with 13 tail fields, or the estimator's field
    /// without an estimator).
    pub fn tail_column(&self, field: TailField) -> impl ExactSizeIterator<Item = f64> + Clone + '_ {
        let (n, index) = (self.layout.len(), self.layout.tail(field));
        let cycles = if self.layout.has(field) {
            self.cycles()
        } else {
            0
        };
        (0..cycles).map(move |k| self.values[k * n + index])
    }

    /// `/joint_states` messages in the bag (0 if absent or built from arrays).
    pub fn joint_state_messages(&self) -> u64 {
        self.joint_state_messages
    }

    /// `/mpc_controller/reference` messages in the bag (0 if absent or built from arrays).
    pub fn reference_messages(&self) -> u64 {
        self.reference_messages
    }
}

fn count_decoded<M: mpc_rosbag::RosMessage>(bag: &Bag, topic: &str) -> Result<u64, ReportError> {
    let mut n = 0;
    for m in bag.messages::<M>(topic)? {
        m?;
        n += 1;
    }
    Ok(n)
}

fn first_bad_field(layout: &DiagnosticsLayout, data: &[f64]) -> Option<usize> {
    let head = [
        DiagnosticsLayout::SOLVE_TIME_US,
        DiagnosticsLayout::ITERATIONS,
        DiagnosticsLayout::SOLVED,
    ];
    let blocks = layout.state().start..layout.control().end;
    head.into_iter()
        .chain(blocks)
        .chain(CHECKED_TAIL.iter().map(|f| layout.tail(*f)))
        .find(|&i| !data[i].is_finite())
}
