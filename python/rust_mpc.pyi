"""rust_mpc: the rust-mpc model predictive controller, a URDF's dynamics and one-shot MPC solves,
numpy in and numpy out.

- `Controller`: the ros2_control-shaped controller (parameter dict or YAML, a model from
  matrices, a URDF or a Python object of your own, lifecycle, `update(x, t)`, references and
  joint trajectories, live retuning, diagnostics by name, the solver by name).
- `solve`: one MPC cycle's whole plan (`Plan`: u, x, slacks, status, objective).
- `UrdfModel`: mass matrix, bias/gravity/Coriolis torques, forward/inverse dynamics,
  linearisation and its zero-order-hold discretisation, link-frame kinematics by name.
- `simulate`: mpc-sim's closed loop of an arm from its URDF, the run as numpy arrays (and the
  CLI's bag or whole run folder with its report).
- `solvers`, `parameter_table`: the solvers compiled in, the parameter table.

Arrays are float64 (another dtype raises `TypeError`), of the documented shape (another raises
`ValueError` naming the argument and both shapes); lists of numbers are accepted too. States are
interleaved per joint: `[q1, qd1, q2, qd2, ...]`.
"""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
ArrayLike = Union[FloatArray, Sequence[float]]
MatrixLike = Union[FloatArray, Sequence[Sequence[float]]]
ParamValue = Union[bool, int, float, str, Sequence[bool], Sequence[int], Sequence[float], Sequence[str], npt.NDArray[Any]]
PathLike = Union[str, "os.PathLike[str]"]

class ParameterError(ValueError):
    """A parameter (or the configuration it is part of) was refused; nothing changed.

    `parameter` names the field as the parameter table and the YAML spell it (`Q_diag`,
    `state_lower[2]`, `joints`, `solver`, ...)."""

    parameter: str

class MpcError(RuntimeError):
    """A controller call failed: the wrong lifecycle state, or a solver that could not be built."""

class UpdateError(MpcError):
    """`update()` wrote a fallback (hold) command and reports an error (ros2_control's
    return_type::ERROR): a non-finite state value, or `max_consecutive_failures` reached.

    `command` is the command written."""

    command: FloatArray

class TrajectoryError(ValueError):
    """A joint trajectory was refused; what was in force stays.

    `code` is the FollowJointTrajectory result code (-1 INVALID_GOAL, -2 INVALID_JOINTS,
    -3 OLD_HEADER_TIMESTAMP) and `code_name` its name; `field` the argument at fault
    (`joint_names[i]`, `times`, `positions`, `velocities`, `accelerations`, `start_time`,
    `goal_time`, or a tolerance such as `path_tolerance[1].velocity`), `point` the point's
    index and `joint` the joint's name where they apply (else None)."""

    code: int
    code_name: str
    field: Optional[str]
    point: Optional[int]
    joint: Optional[str]

class PanicError(MpcError):
    """A panic inside the Rust library was caught. The controller is poisoned: it refuses every
    call but `cleanup()` and `error()`, which clear it."""

def solvers() -> List[str]:
    """The names of the solvers compiled in (`riccati`, `activeset`, `clarabel`, ...), in the
    order an empty `solver` parameter picks from: the first is the default."""

def parameter_table() -> List[Dict[str, Any]]:
    """The controller's parameter table, in documentation order: one dict per parameter with
    `name`, `type` ("bool", "integer", "double", "string", "integer[]", "double[]",
    "string[]"), `default` (its YAML text; None for a required parameter), `live` (changeable
    while active) and `description`."""

class Controller:
    """The MPC controller with ros2_control's lifecycle:
    `Controller(params)` -> `configure()` -> `activate(x0)` -> `update(x, t)` every cycle ->
    `deactivate()` -> `cleanup()`.

    The parameters are the controller's parameter table (docs/parameters.md): the same names,
    types, defaults and validation as its YAML file. Calls are serialised by a lock;
    `update()` releases the GIL while it solves."""

    def __init__(self, params: Optional[Mapping[str, ParamValue]] = None) -> None:
        """Creates a controller (`on_init`: every parameter at its default) and sets `params`
        (name -> value; 2-D arrays such as `A_data` are read row-major). An unknown name or a
        value of the wrong type raises `ParameterError`; the values as a whole are validated by
        `configure()`."""
    @staticmethod
    def from_yaml(path: PathLike, controller_name: Optional[str] = None) -> "Controller":
        """A controller with the parameters of a YAML file: flat, or ros2_control's
        `<controller_name>: ros__parameters: {...}` (`controller_name` picks one of several).
        Raises `ParameterError` for an unknown key, a value of the wrong type, or a file that
        cannot be read (`parameter` is then `<file>`)."""
    @staticmethod
    def from_yaml_string(text: str, controller_name: Optional[str] = None) -> "Controller":
        """As `from_yaml`, from the YAML text."""
    @property
    def state(self) -> str:
        """The lifecycle state: "unconfigured", "inactive", "active" or "finalized"."""
    @property
    def poisoned(self) -> bool:
        """True once a caught panic has poisoned the controller (cleared by cleanup()/error())."""
    @property
    def state_interfaces(self) -> List[str]:
        """The state interfaces read, in order: `<joint>/position`, `<joint>/velocity`, ..."""
    @property
    def command_interfaces(self) -> List[str]:
        """The command interfaces written, in order: `<joint>/effort`, ..."""
    @property
    def dims(self) -> Optional[Tuple[int, int, int]]:
        """`(nx, nu, N)` of the configured problem; None before configure."""
    @property
    def solver(self) -> Optional[str]:
        """The registered name of the solver in use; None before configure."""

    def set_parameter(self, name: str, value: ParamValue) -> None:
        """Sets one parameter. Unconfigured: any (validated at configure()). Configured: only the
        live ones (Q_diag, R_diag, S_diag, estimator_*_noise), validated now and in force from
        the next update() (a live retune). Raises `ParameterError` naming the parameter."""
    def get_parameter(self, name: str) -> Optional[Union[bool, int, float, str, List[Any]]]:
        """The current value (arrays as lists), None for a required parameter not set yet.
        Raises `ParameterError` for an unknown name."""
    def parameters(self) -> Dict[str, Any]:
        """Every parameter with a value, name -> value."""

    def set_model(self, a: MatrixLike, b: MatrixLike, c: Optional[ArrayLike] = None, *, continuous: bool = False) -> None:
        """The prediction model from matrices: discrete `x+ = A x + B u + c` (A (nx, nx),
        B (nx, nu), c (nx,) or None for 0), or with `continuous=True` `dx/dt = A x + B u + c`,
        discretised exactly (zero-order hold) at the parameter `dt` by configure().
        `A_data`/`B_data` must then be empty. Only while unconfigured."""
    def set_python_model(self, model: Any, x0: ArrayLike, u0: ArrayLike) -> None:
        """The prediction model from a Python object of your own: for prototyping, NOT real
        time (every evaluation takes the GIL inside update()). `model` has a method
        `discrete(x, u, dt) -> (A, B, c)` (x+ ~ A x + B u + c over dt seconds about (x, u)) or
        `continuous(x, u) -> (A, B, c)` (dx/dt ~ A x + B u + c, discretised exactly with a
        zero-order hold); x, u are float64 arrays, the results float64 arrays (or lists) of
        shapes (nx, nx), (nx, nu), (nx,).

        At configure() it is evaluated at (x0, u0) over dt: the prediction model with
        `prediction_model: fixed`, otherwise the first cycle's and the dare terminal weight's.
        With `prediction_model: at_state | along_plan` it is also evaluated in every update()
        (about the measured state and last command, or along the last plan). An exception it
        raises, or a result of the wrong shape, is raised from the update() that called it (at
        configure: from configure(), nothing configured): with at_state that cycle falls back
        as for a failed solve (its fallback command written); with along_plan it happened in
        the preparation after the command (or in activate()'s, then raised from the first
        update()) and the next cycle linearises at its measured state instead. It must not call
        this controller. A_data/B_data must
        be empty. Only while unconfigured; TypeError for an object without either method."""
    def set_urdf(self, path: PathLike, linearize_at: Optional[ArrayLike] = None) -> None:
        """The prediction model from a URDF file: at configure() linearised at rest at the joint
        positions `linearize_at` (None: all zero) with the static-hold effort and discretised
        exactly at `dt`. With `prediction_model: at_state | along_plan` the controller also
        gets the URDF's linearizer (in Rust, allocation-free, the GIL not taken): every update()
        re-linearises the URDF about the measured state (`at_state`) or along the last plan
        (`along_plan`, prepared after the command); the fixed model is then the first cycle's
        and the one a `dare` terminal weight is computed for. The URDF's movable joints must be
        the `joints` parameter, in order (else `ParameterError` for `joints`; an unreadable URDF
        for `robot_description`). Only while unconfigured. Raises `OSError` when the file
        cannot be read."""
    def set_urdf_string(self, xml: str, linearize_at: Optional[ArrayLike] = None) -> None:
        """As `set_urdf`, from the URDF text (e.g. a robot_description)."""
    def set_task(
        self,
        frame: str,
        position_weight: Optional[Union[float, ArrayLike]] = None,
        orientation_weight: Optional[Union[float, ArrayLike]] = None,
    ) -> None:
        """Tracks the pose of the URDF link `frame` along the plan (task space): its position
        error and orientation error (log map) become the controller's six outputs, linearised
        at every stage's planned state each cycle (in Rust, allocation-free, the GIL not
        taken): the output cost is sum_k |p(q_k+1) - p_ref,k|^2_Wp + |log(R_ref,k^T R(q_k+1))|^2_Wo.
        `position_weight` (1/m^2, None: 1e6), `orientation_weight` (1/rad^2, None: 1e4): one
        number for the three axes, or three. Needs the model from a URDF (`set_urdf`, called first) and a solver
        that takes new terms every cycle (`solver: riccati`, or `formulation: sparse`);
        `prediction_model: along_plan` follows the arm's nonlinearity best.

        The task owns the output cost: configure() writes `C_data`, `W_diag`, `output_offset`
        and `output_reference: outputs` for it and raises `ParameterError` naming any of those
        (or `D_data`, `W_data`) you set yourself. Keep the positions' weight in `Q_diag` at 0
        and give the velocities a small one. activate(x0) holds the frame's pose at x0;
        `set_task_pose` / `set_task_path` replace it. Only while unconfigured. Raises
        `ValueError` for an unknown frame (naming the nearest links), a weight of another
        shape than () or (3,), or a negative or non-finite weight (naming it, e.g.
        `position_weight[1]`); `MpcError` without a URDF."""
    def set_task_pose(self, position: ArrayLike, quaternion: ArrayLike) -> None:
        """The pose the `set_task` frame tracks at every stage from the next update():
        `position` (3,) in metres in the URDF's root frame, `quaternion` (4,) a unit quaternion
        [w, x, y, z] (scalar first, as Pinocchio; ROS messages are x, y, z, w). Raises
        `ValueError` for another shape (naming the argument and the shape expected), a
        non-finite value or a quaternion whose norm is further than 1e-6 from 1 (nothing
        changes); `TypeError` for a dtype other than float64; `MpcError` when not configured or
        without a task. Not real time (validates on this thread); the hand-over is wait-free."""
    def set_task_path(self, positions: MatrixLike, quaternions: MatrixLike) -> None:
        """A path of poses for the `set_task` frame, one per stage, in force from the next
        update(): row k is the pose for the state x_k+1, at the prediction grid's time
        t + T + k*dt (t the next update's time, T the control period). `positions` (N, 3) in
        metres in the URDF's root frame, `quaternions` (N, 4) unit quaternions [w, x, y, z].
        Refusals as `set_task_pose`, a row's naming it (e.g. `quaternions[3]`)."""
    def set_expected_period(self, seconds_: float) -> None:
        """The control period T in seconds (1 / the loop rate): each cycle's deadline and the
        first interval of the prediction grid. Default `dt`. Not while active."""

    def configure(self) -> None:
        """on_configure: validates the parameters (`ParameterError` naming the first at fault),
        builds the model, the solver named by `solver` and every buffer. On error the
        controller stays unconfigured."""
    def activate(self, x0: ArrayLike, u: Optional[ArrayLike] = None) -> None:
        """on_activate: `x0` (nx,) becomes the reference to hold, `u` (nu,) (None: 0) the last
        command. Raises ValueError when a value is not finite, `x0` violates a hard state bound,
        or `u` is outside the input limits (never clamped)."""
    def deactivate(self) -> None:
        """on_deactivate: stops controlling (the hardware keeps the last command)."""
    def cleanup(self) -> None:
        """on_cleanup (from inactive): frees the solver and buffers, keeps the parameters and
        the model; clears a poisoned controller."""
    def error(self) -> None:
        """on_error: back to unconfigured from any working state; clears a poisoned controller."""
    def shutdown(self) -> None:
        """on_shutdown: finalizes; every later call is refused."""

    def update(self, x: ArrayLike, t: float = 0.0, period: Optional[float] = None, out: Optional[FloatArray] = None) -> FloatArray:
        """One control cycle: the state `x` (nx,) in, the command (nu,) out (a new array, or
        written into `out`). The GIL is released during the solve. `t`, `period` (s):
        ros2_control's time and period (the deadline is the expected period).

        A failed solve is not an error: the fallback command is returned, flagged in the
        diagnostics (`hold`). Raises `UpdateError` (its `command` is the fallback written) for
        a non-finite state or `max_consecutive_failures` reached; `MpcError` when not active;
        ValueError/TypeError for an `x` of the wrong shape/dtype (nothing run); `PanicError`
        when poisoned."""
    def set_reference(self, r: Union[ArrayLike, MatrixLike]) -> None:
        """Publishes a reference, in force from the next update(): a setpoint (nr,) (nr = nx,
        or the output dimension with C_data) or an N-step preview (N, nr) / (N*nr,) row-major.
        Raises ValueError for another length or a non-finite value (the last good reference
        stays), `MpcError` when not configured."""
    def reference(self) -> Optional[FloatArray]:
        """The reference in force (nr or N*nr values); None before configure."""
    def set_trajectory(
        self,
        joint_names: Sequence[str],
        times: ArrayLike,
        positions: MatrixLike,
        velocities: Optional[MatrixLike] = None,
        accelerations: Optional[MatrixLike] = None,
        *,
        start_time: float = 0.0,
        path_tolerance: Optional[Mapping[str, Union[float, Sequence[float]]]] = None,
        goal_tolerance: Optional[Mapping[str, Union[float, Sequence[float]]]] = None,
        goal_time: float = 0.0,
    ) -> int:
        """Hands a joint trajectory (a FollowJointTrajectory goal, joint_trajectory_controller's
        rules) to the controller and returns its id. `joint_names`: the `joints` parameter's
        names in any order (a subset with allow_partial_joints_goal); `times` (P,): each
        point's time_from_start in seconds, strictly increasing; `positions` (P, J): a row per
        point, a column per name; `velocities`, `accelerations` (P, J) or None; the last point
        at rest. `start_time`: seconds on the clock of update's `t` (0: the next update());
        `path_tolerance` / `goal_tolerance`: {joint: position} or {joint: (position,
        velocity[, acceleration])} (0 or -1: none); `goal_time`: seconds (0: wait
        indefinitely). It replaces what is in force from its start time; the MPC sees it over
        the whole horizon from the next update().

        Raises `TrajectoryError` (code, code_name, field, point, joint) when refused (nothing
        changes), TypeError for a dtype other than float64, `MpcError` when not configured.
        Not real time: validates and copies into preallocated storage on this thread."""
    def cancel_trajectory(self) -> None:
        """Cancels the trajectory in force (and a waiting one): from the next update() the
        controller holds the positions measured then, at rest; the outcome becomes
        "cancelled". Raises `MpcError` when not configured, `TrajectoryError` when this
        configuration takes no trajectories."""
    def trajectory_feedback(self) -> Optional[Dict[str, Any]]:
        """The control cycle's latest trajectory feedback (None when not configured or
        trajectories are unavailable): `time`, `joints` (the arrays' order), `active` /
        `queued` (ids or None), `holding`, `time_from_start`, `last_outcome` (None or a dict
        `id`, `outcome` ("succeeded", "path_tolerance_violated", "goal_tolerance_violated",
        "replaced", "cancelled"), `code`, `code_name` (the FollowJointTrajectory result),
        `joint` (the joint at fault or None)), and the float64 arrays `desired_positions`,
        `desired_velocities`, `desired_accelerations`, `actual_positions`,
        `actual_velocities`, `error_positions`, `error_velocities` (desired minus actual)."""

    def diagnostics(self) -> Optional[Dict[str, float]]:
        """The last cycle's diagnostics by name (the bag's diagnostics fields: nx, nu,
        solve_time_us, iterations, solved, state[i], reference[i], tracking_error[i],
        control[i], objective, setup_time_us, cycle_time_us, native_status, primal_residual,
        dual_residual, approximate, hold, cycle_index, deadline_missed, max_slack, slack_l1,
        active_slacks, feedback_time_us, preparation_time_us; with the estimator also
        disturbance_model, estimated_state[i], disturbance[i]). None before configure."""
    def diagnostics_array(self) -> Optional[FloatArray]:
        """The last cycle's diagnostics as the raw array (the bag's message data)."""
    def diagnostics_fields(self) -> List[str]:
        """The names of the diagnostics array's entries, in order."""
    def plan(self) -> Optional[Dict[str, FloatArray]]:
        """The last solve's plan: `u` (N, nu), `x` (N, nx) = x_1 ... x_N, `slacks` (flat)."""
    def stats(self) -> Dict[str, int]:
        """Counters since activation: cycles, optimal, approximate, fallbacks, deadline_misses,
        faults, references_received, retunes_applied, retune_errors."""

class Plan:
    """One MPC cycle's plan, as `solve` returns it."""

    @property
    def u(self) -> FloatArray:
        """The planned inputs u_0 ... u_{N-1}, shape (N, nu)."""
    @property
    def x(self) -> FloatArray:
        """The states x_0 ... x_N, shape (N+1, nx) (x_0 the given state)."""
    @property
    def slacks(self) -> FloatArray:
        """The per-step slacks of the soft rows, shape (N, n_soft): the soft state indices,
        then the soft general rows."""
    @property
    def terminal_slacks(self) -> FloatArray:
        """The slacks of the soft terminal rows, shape (n_soft_terminal,)."""
    @property
    def status(self) -> str:
        """The typed solver status: "Solved", "MaxIterations", "PrimalInfeasible", ..."""
    @property
    def optimal(self) -> bool:
        """True when the status is optimal."""
    @property
    def objective(self) -> float:
        """The MPC objective: the full cost with its constants (docs/formulation.md)."""
    @property
    def iterations(self) -> int:
        """Solver iterations."""
    @property
    def solver(self) -> str:
        """The registered name of the solver that solved it."""

def solve(params: Mapping[str, ParamValue], x0: ArrayLike, reference: Optional[Union[ArrayLike, MatrixLike]] = None, u_prev: Optional[ArrayLike] = None) -> Plan:
    """Solves one cycle of the MPC that `params` describes (the controller's parameter dict with
    its model in A_data/B_data/c_data) from a cold start at `x0`, with `reference` (a setpoint
    (nr,) or an (N, nr) preview; None: hold x0) and the previous input `u_prev` (None: 0), at
    the loop rate 1/dt, with the solver built as the controller builds it. The GIL is released
    during the solve. Raises `ParameterError` naming the parameter at fault,
    ValueError/TypeError for arguments of the wrong shape or type."""

def simulate(urdf: PathLike, config: Optional[PathLike] = None, *, duration: Optional[float] = None, rate: Optional[float] = None, tip_link: Optional[str] = None, bag: Optional[PathLike] = None, report: Optional[PathLike] = None, plots: bool = True) -> Dict[str, Any]:
    """Runs mpc-sim's closed loop on the serial arm of the URDF: the nonlinear plant (RK4,
    effort limits, joint stops) behind simulated ros2_control hardware and the MPC controller,
    with the arm's defaults (mid-range start, a sine on every joint) or the scenario YAML
    `config` over them, on a simulated clock with the GIL released. `duration` (s) and `rate`
    (Hz) override the scenario's; `bag`: a folder (which must not exist) the run is written to
    as the CLI's rosbag2 bag. `report`: a folder the run is written to as `mpc-sim sim --out`
    writes one: `bag/`, `scenario.yaml`, `report.md` (mpc-report's metrics table computed from
    that bag, and the simulation's counters) and, with `plots` (default True), the dashboard and
    latency plots as PNG and SVG; refused (OSError) when it already holds a `bag/`.

    Returns a dict: `time` (cycles,), `position`, `velocity`, `effort` (cycles, dof),
    `reference` (cycles, reference length), `diagnostics` (cycles, fields) with
    `diagnostics_fields` naming its columns, `joints`, and `summary` (cycles, optimal,
    approximate, holds, deadline_misses, update_errors, saturations, stop_hits, all_finite);
    with `report`, `outputs` too: `dir`, `bag`, `report_md` (paths as str), `plots` (a list of
    paths) and `report_text` (the contents of report.md).
    Raises ValueError for a refused URDF or scenario, OSError for a file that cannot be read
    or written."""

class UrdfModel:
    """A serial chain's rigid-body dynamics from its URDF:
    `M(q) qdd + C(q, qd) qd + g(q) + D qd = tau` (D: the URDF damping), gravity (0, 0, -9.81)
    in the root frame. Vectors have one value per joint (`dof`)."""

    def __init__(self, path: PathLike, *, tip_link: Optional[str] = None, locked: Optional[Sequence[Tuple[str, float]]] = None) -> None:
        """Reads the URDF at `path`. `tip_link`: the chain from the root to that link of a tree;
        `locked`: (joint, position) pairs held fixed. Raises ValueError naming the link or joint
        when the URDF is not a supported serial chain, OSError when it cannot be read."""
    @staticmethod
    def from_string(xml: str, *, tip_link: Optional[str] = None, locked: Optional[Sequence[Tuple[str, float]]] = None) -> "UrdfModel":
        """As the constructor, from the URDF text."""
    @property
    def dof(self) -> int:
        """The number of joints."""
    @property
    def joint_names(self) -> List[str]:
        """The movable joints, in chain order (the state's order)."""
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M(q), shape (dof, dof)."""
    def gravity_torques(self, q: ArrayLike) -> FloatArray:
        """g(q): the efforts that hold the chain still at q."""
    def bias_torques(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """h = C(q, qd) qd + g(q) + D qd (inverse dynamics at qdd = 0)."""
    def coriolis_torques(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """C(q, qd) qd (no gravity, no damping)."""
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """tau = M qdd + C qd + g + D qd (RNEA)."""
    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """qdd = M^-1 (tau - C qd - g - D qd)."""
    def linearize(self, q: ArrayLike, qd: Optional[ArrayLike] = None, u: Optional[ArrayLike] = None) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """(A, B, c) with dx/dt ~ A x + B u + c at (q, qd, u) (analytic derivatives), state
        interleaved [q1, qd1, ...]: A (2 dof, 2 dof), B (2 dof, dof), c (2 dof,). qd None: at
        rest; u None: the static-hold effort g(q)."""
    def discretize(self, dt: float, q: ArrayLike, qd: Optional[ArrayLike] = None, u: Optional[ArrayLike] = None) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """The linearisation at (q, qd, u) discretised exactly (zero-order hold) at dt:
        x+ = A x + B u + c, what the controller predicts with."""
    @property
    def frame_names(self) -> List[str]:
        """The URDF links that are frames (every link, those folded into a body by fixed or
        locked joints included), in URDF order: the names the kinematics accept."""
    def frame_placement(self, frame: str, q: ArrayLike) -> Tuple[FloatArray, FloatArray]:
        """(rotation, position) of the link frame `frame` at q: its axes in world (root-link)
        coordinates, shape (3, 3), and its origin in the world, shape (3,) (Pinocchio's oMf).
        Raises ValueError naming an unknown frame (and the nearest link names), or for a q of
        the wrong length or with a non-finite value."""
    def frame_jacobian(self, frame: str, q: ArrayLike, reference: str = "local_world_aligned") -> FloatArray:
        """The geometric Jacobian of `frame` at q, shape (6, dof), rows [v; w] (the origin's
        linear velocity first, Pinocchio's order) in world axes ("local_world_aligned", the
        default) or the frame's own axes ("local"). Raises ValueError for an unknown frame or
        reference, or a bad q."""
    def frame_velocity(self, frame: str, q: ArrayLike, qd: ArrayLike, reference: str = "local_world_aligned") -> FloatArray:
        """The velocity [v; w] of `frame` at (q, qd), shape (6,), in the axes of `reference`:
        frame_jacobian(frame, q, reference) @ qd. Raises as frame_jacobian."""
    def frame_acceleration(self, frame: str, q: ArrayLike, qd: ArrayLike, qdd: Optional[ArrayLike] = None, reference: str = "local_world_aligned") -> FloatArray:
        """The classical acceleration [a; alpha] of `frame` at (q, qd, qdd), shape (6,), in the
        axes of `reference`: J qdd + dJ/dt qd (qdd None: zero). Raises as frame_jacobian."""
