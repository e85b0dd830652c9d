//! Native dense dual active-set QP solver (Goldfarb-Idnani family), hot-started and allocation-free.
#![warn(missing_docs)]
