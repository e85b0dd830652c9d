//! QP formulations of linear MPC: condensed (cached Hessian) and sparse, soft-constraint slacks, partitioned warm start.
#![warn(missing_docs)]
