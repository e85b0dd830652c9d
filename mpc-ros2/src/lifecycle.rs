//! The ROS 2 managed-node interface (`lifecycle_msgs`) of the standalone node, mapped onto the
//! controller's lifecycle.
//!
//! The node serves `~/get_state`, `~/change_state`, `~/get_available_states`,
//! `~/get_available_transitions` and `~/get_transition_graph`, and publishes
//! `~/transition_event`, as an rclcpp `LifecycleNode` does, so `ros2 lifecycle set
//! /mpc_controller deactivate` (or rclpy's `ChangeState` client) works. Primary states:
//!
//! | ROS state | node ([`NodeStatus`]) | controller |
//! |---|---|---|
//! | `active` (3) | waiting for joint states, active, stale, activation failed | active once a fresh joint state arrives |
//! | `inactive` (2) | [`NodeStatus::Inactive`]: nothing published | inactive (configured) |
//! | `unconfigured` (1) | [`NodeStatus::Unconfigured`]: nothing published; every parameter settable | unconfigured |
//! | `finalized` (4) | [`NodeStatus::Finalized`] (the binary then exits) | finalized |
//!
//! The node starts `active` (configured, and activating on the first joint state), so
//! a user can `deactivate`, `cleanup`, set a structural parameter such as
//! `prediction_horizon`, `configure` and `activate` again without restarting the process. The
//! joints (and so nx, nu) are fixed when the process starts: a configure with other joints is
//! refused with the reason and the node stays unconfigured.
//!
//! Each change publishes two `TransitionEvent`s, as rcl does: start state → transition state
//! (e.g. `active` → `deactivating`, transition `deactivate`), then transition state → goal
//! (`deactivating` → `inactive`, transition `transition_success`), or back to the start state
//! with `transition_failure` when the controller refused.
//!
//! The types below mirror the `lifecycle_msgs` `.msg`/`.srv` files field by field (CDR order).

use crate::rt::{LoopTransition, NodeStatus};
use serde::{Deserialize, Serialize};

/// `lifecycle_msgs/msg/State`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    /// State id (`PRIMARY_STATE_*`, `TRANSITION_STATE_*`).
    pub id: u8,
    /// Its label, e.g. `active`.
    pub label: String,
}

/// `lifecycle_msgs/msg/Transition`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Transition {
    /// Transition id (`TRANSITION_*`).
    pub id: u8,
    /// Its label, e.g. `deactivate`.
    pub label: String,
}

/// `lifecycle_msgs/msg/TransitionDescription`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionDescription {
    /// The transition.
    pub transition: Transition,
    /// Where it starts.
    pub start_state: State,
    /// Where it ends.
    pub goal_state: State,
}

/// `lifecycle_msgs/msg/TransitionEvent`, published on `~/transition_event`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// Nanoseconds since the epoch.
    pub timestamp: u64,
    /// The transition taken.
    pub transition: Transition,
    /// The state left.
    pub start_state: State,
    /// The state reached.
    pub goal_state: State,
}

/// An empty request (`GetState`, `GetAvailableStates`, `GetAvailableTransitions`,
/// `GetTransitionGraph`): the ROS IDL gives an empty structure one `uint8` member, and that
/// byte is what goes on the wire.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// Always 0 (`structure_needs_at_least_one_member`).
    pub structure_needs_at_least_one_member: u8,
}

/// `lifecycle_msgs/srv/GetState` response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetStateResponse {
    /// The primary state now.
    pub current_state: State,
}

/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    /// The transition asked for: by id, or by label when the id is 0.
    pub transition: Transition,
}

/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    /// Whether the transition was taken.
    pub success: bool,
}

/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    /// Every state of the state machine.
    pub available_states: Vec<State>,
}

/// `lifecycle_msgs/srv/GetAvailableTransitions` (and `GetTransitionGraph`) response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    /// The transitions (from the current state, or all of them for the graph).
    pub available_transitions: Vec<TransitionDescription>,
}

macro_rules! impl_message {
    ($($t:ty),*) => { $(impl ros2_client::Message for $t {})* };
}
impl_message!(
    State,
    Transition,
    TransitionDescription,
    TransitionEvent,
    EmptyRequest,
    GetStateResponse,
    ChangeStateRequest,
    ChangeStateResponse,
    GetAvailableStatesResponse,
    GetAvailableTransitionsResponse
);

/// Primary and transition state ids (`lifecycle_msgs/msg/State`).
pub mod state {
    /// `PRIMARY_STATE_UNKNOWN`.
    pub const UNKNOWN: u8 = 0;
    /// `PRIMARY_STATE_UNCONFIGURED`.
    pub const UNCONFIGURED: u8 = 1;
    /// `PRIMARY_STATE_INACTIVE`.
    pub const INACTIVE: u8 = 2;
    /// `PRIMARY_STATE_ACTIVE`.
    pub const ACTIVE: u8 = 3;
    /// `PRIMARY_STATE_FINALIZED`.
    pub const FINALIZED: u8 = 4;
    /// `TRANSITION_STATE_CONFIGURING`.
    pub const CONFIGURING: u8 = 10;
    /// `TRANSITION_STATE_CLEANINGUP`.
    pub const CLEANINGUP: u8 = 11;
    /// `TRANSITION_STATE_SHUTTINGDOWN`.
    pub const SHUTTINGDOWN: u8 = 12;
    /// `TRANSITION_STATE_ACTIVATING`.
    pub const ACTIVATING: u8 = 13;
    /// `TRANSITION_STATE_DEACTIVATING`.
    pub const DEACTIVATING: u8 = 14;
    /// `TRANSITION_STATE_ERRORPROCESSING`.
    pub const ERRORPROCESSING: u8 = 15;
}

/// Transition ids (`lifecycle_msgs/msg/Transition`).
pub mod transition {
    /// `TRANSITION_CONFIGURE`.
    pub const CONFIGURE: u8 = 1;
    /// `TRANSITION_CLEANUP`.
    pub const CLEANUP: u8 = 2;
    /// `TRANSITION_ACTIVATE`.
    pub const ACTIVATE: u8 = 3;
    /// `TRANSITION_DEACTIVATE`.
    pub const DEACTIVATE: u8 = 4;
    /// `TRANSITION_UNCONFIGURED_SHUTDOWN`.
    pub const UNCONFIGURED_SHUTDOWN: u8 = 5;
    /// `TRANSITION_INACTIVE_SHUTDOWN`.
    pub const INACTIVE_SHUTDOWN: u8 = 6;
    /// `TRANSITION_ACTIVE_SHUTDOWN`.
    pub const ACTIVE_SHUTDOWN: u8 = 7;
}

fn state_label(id: u8) -> &'static str {
    match id {
        state::UNCONFIGURED => "unconfigured",
        state::INACTIVE => "inactive",
        state::ACTIVE => "active",
        state::FINALIZED => "finalized",
        state::CONFIGURING => "configuring",
        state::CLEANINGUP => "cleaningup",
        state::SHUTTINGDOWN => "shuttingdown",
        state::ACTIVATING => "activating",
        state::DEACTIVATING => "deactivating",
        state::ERRORPROCESSING => "errorprocessing",
        _ => "unknown",
    }
}

/// The `State` message of a state id.
pub fn state_msg(id: u8) -> State {
    State {
        id,
        label: state_label(id).into(),
    }
}

/// The primary state the node is in.
pub fn primary_state(status: NodeStatus) -> u8 {
    match status {
        NodeStatus::WaitingForJointStates
        | NodeStatus::Active
        | NodeStatus::Stale
        | NodeStatus::ActivationFailed => state::ACTIVE,
        NodeStatus::Inactive => state::INACTIVE,
        NodeStatus::Unconfigured => state::UNCONFIGURED,
        NodeStatus::Finalized | NodeStatus::Stopped => state::FINALIZED,
    }
}

/// One edge of the state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    /// Transition id.
    pub id: u8,
    /// Transition label.
    pub label: &'static str,
    /// Primary state it starts from.
    pub start: u8,
    /// The transition state it passes through.
    pub via: u8,
    /// Primary state it reaches on success.
    pub goal: u8,
    /// Transition id of the success step (`TRANSITION_ON_*_SUCCESS`); failure is this + 1.
    pub success: u8,
    /// What the control loop does.
    pub action: LoopTransition,
}

/// The primary transitions of ROS 2's managed-node state machine.
pub const EDGES: [Edge; 7] = [
    Edge {
        id: transition::CONFIGURE,
        label: "configure",
        start: state::UNCONFIGURED,
        via: state::CONFIGURING,
        goal: state::INACTIVE,
        success: 10,
        action: LoopTransition::Configure,
    },
    Edge {
        id: transition::CLEANUP,
        label: "cleanup",
        start: state::INACTIVE,
        via: state::CLEANINGUP,
        goal: state::UNCONFIGURED,
        success: 20,
        action: LoopTransition::Cleanup,
    },
    Edge {
        id: transition::ACTIVATE,
        label: "activate",
        start: state::INACTIVE,
        via: state::ACTIVATING,
        goal: state::ACTIVE,
        success: 30,
        action: LoopTransition::Activate,
    },
    Edge {
        id: transition::DEACTIVATE,
        label: "deactivate",
        start: state::ACTIVE,
        via: state::DEACTIVATING,
        goal: state::INACTIVE,
        success: 40,
        action: LoopTransition::Deactivate,
    },
    Edge {
        id: transition::UNCONFIGURED_SHUTDOWN,
        label: "shutdown",
        start: state::UNCONFIGURED,
        via: state::SHUTTINGDOWN,
        goal: state::FINALIZED,
        success: 50,
        action: LoopTransition::Shutdown,
    },
    Edge {
        id: transition::INACTIVE_SHUTDOWN,
        label: "shutdown",
        start: state::INACTIVE,
        via: state::SHUTTINGDOWN,
        goal: state::FINALIZED,
        success: 50,
        action: LoopTransition::Shutdown,
    },
    Edge {
        id: transition::ACTIVE_SHUTDOWN,
        label: "shutdown",
        start: state::ACTIVE,
        via: state::SHUTTINGDOWN,
        goal: state::FINALIZED,
        success: 50,
        action: LoopTransition::Shutdown,
    },
];

/// The edge a `ChangeState` request asks for from state `current` (by id, or by label when
/// the id is 0, as rclcpp); `Err` says why none applies, listing the transitions available.
/// `O(edges)`.
pub fn resolve(current: u8, t: &Transition) -> Result<Edge, String> {
    let found = EDGES.iter().find(|e| {
        e.start == current
            && if t.id == 0 {
                e.label == t.label
            } else {
                e.id == t.id
            }
    });
    found.copied().ok_or_else(|| {
        let asked = if t.id == 0 {
            format!("`{}`", t.label)
        } else {
            format!("id {} (`{}`)", t.id, t.label)
        };
        let possible: Vec<&str> = EDGES
            .iter()
            .filter(|e| e.start == current)
            .map(|e| e.label)
            .collect();
        format!(
            "transition {asked} is not available from `{}` (available: {})",
            state_label(current),
            if possible.is_empty() {
                "none".to_string()
            } else {
                possible.join(", ")
            }
        )
    })
}

/// The `TransitionDescription` of an edge.
pub fn describe(e: &Edge) -> TransitionDescription {
    TransitionDescription {
        transition: Transition {
            id: e.id,
            label: e.label.into(),
        },
        start_state: state_msg(e.start),
        goal_state: state_msg(e.goal),
    }
}

/// `get_available_transitions`: the edges leaving `current`.
pub fn available_transitions(current: u8) -> GetAvailableTransitionsResponse {
    GetAvailableTransitionsResponse {
        available_transitions: EDGES
            .iter()
            .filter(|e| e.start == current)
            .map(describe)
            .collect(),
    }
}

/// `get_transition_graph`: every edge.
pub fn transition_graph() -> GetAvailableTransitionsResponse {
    GetAvailableTransitionsResponse {
        available_transitions: EDGES.iter().map(describe).collect(),
    }
}

/// `get_available_states`: every primary and transition state.
pub fn available_states() -> GetAvailableStatesResponse {
    use state::*;
    GetAvailableStatesResponse {
        available_states: [
            UNKNOWN,
            UNCONFIGURED,
            INACTIVE,
            ACTIVE,
            FINALIZED,
            CONFIGURING,
            CLEANINGUP,
            SHUTTINGDOWN,
            ACTIVATING,
            DEACTIVATING,
            ERRORPROCESSING,
        ]
        .into_iter()
        .map(state_msg)
        .collect(),
    }
}

/// The two events of a transition: into the transition state, then out of it (to the goal on
/// success, back to the start on failure).
pub fn events(e: &Edge, ok: bool, timestamp: u64) -> [TransitionEvent; 2] {
    let (result_id, result_label, end) = if ok {
        (e.success, "transition_success", e.goal)
    } else {
        (e.success + 1, "transition_failure", e.start)
    };
    [
        TransitionEvent {
            timestamp,
            transition: Transition {
                id: e.id,
                label: e.label.into(),
            },
            start_state: state_msg(e.start),
            goal_state: state_msg(e.via),
        },
        TransitionEvent {
            timestamp,
            transition: Transition {
                id: result_id,
                label: result_label.into(),
            },
            start_state: state_msg(e.via),
            goal_state: state_msg(end),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transitions_resolve_by_id_or_label_from_the_right_state_only() {
        let by_id = Transition {
            id: transition::DEACTIVATE,
            label: String::new(),
        };
        assert_eq!(
            resolve(state::ACTIVE, &by_id).unwrap().goal,
            state::INACTIVE
        );
        let err = resolve(state::INACTIVE, &by_id).unwrap_err();
        assert!(err.contains("not available from `inactive`"), "{err}");
        assert!(err.contains("cleanup, activate, shutdown"), "{err}");
        let by_label = Transition {
            id: 0,
            label: "shutdown".into(),
        };
        assert_eq!(
            resolve(state::INACTIVE, &by_label).unwrap().id,
            transition::INACTIVE_SHUTDOWN
        );
        assert!(resolve(state::FINALIZED, &by_label)
            .unwrap_err()
            .contains("available: none"));
        assert_eq!(
            available_transitions(state::UNCONFIGURED)
                .available_transitions
                .len(),
            2
        );
        assert_eq!(transition_graph().available_transitions.len(), 7);
        assert_eq!(available_states().available_states.len(), 11);
    }

    #[test]
    fn a_transition_is_two_events_and_a_failure_returns_to_the_start() {
        let e = resolve(
            state::UNCONFIGURED,
            &Transition {
                id: transition::CONFIGURE,
                label: "configure".into(),
            },
        )
        .unwrap();
        let [a, b] = events(&e, true, 7);
        assert_eq!((a.start_state.id, a.goal_state.id), (1, 10));
        assert_eq!((b.transition.id, b.goal_state.id), (10, state::INACTIVE));
        let [_, f] = events(&e, false, 7);
        assert_eq!(
            (f.transition.id, f.goal_state.id),
            (11, state::UNCONFIGURED)
        );
        assert_eq!(f.transition.label, "transition_failure");
    }

    #[test]
    fn an_empty_request_is_the_one_byte_ros_puts_on_the_wire() {
        use rustdds::no_key::{DeserializerAdapter, SerializerAdapter};
        use rustdds::{CDRDeserializerAdapter, CDRSerializerAdapter, RepresentationIdentifier};
        let bytes =
            <CDRSerializerAdapter<EmptyRequest> as SerializerAdapter<EmptyRequest>>::to_bytes(
                &EmptyRequest::default(),
            )
            .unwrap();
        assert_eq!(&bytes[..], &[0]);
        let back = <CDRDeserializerAdapter<ChangeStateRequest> as DeserializerAdapter<
            ChangeStateRequest,
        >>::from_bytes(
            &[
                4, 0, 0, 0, 11, 0, 0, 0, b'd', b'e', b'a', b'c', b't', b'i', b'v', b'a', b't',
                b'e', 0,
            ],
            RepresentationIdentifier::CDR_LE,
        )
        .unwrap();
        assert_eq!(back.transition.id, 4);
        assert_eq!(back.transition.label, "deactivate");
    }
}
