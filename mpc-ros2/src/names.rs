//! ROS 2 names: resolving `~/reference`, relative and absolute topic names to the absolute
//! names ros2-client needs (it does not expand `~` itself).
//!
//! `~/x` is the node's private name: `<namespace>/<node>/x` (`/mpc_controller/reference` for the
//! default node). A relative name `a/b` lives in the node's namespace; an absolute `/a/b` is
//! used as is. On DDS a topic `/a/b` is `rt/a/b`.

use crate::error::NodeError;
use ros2_client::{Name, NodeName};

/// Resolves `topic` for the node whose fully qualified name is `node_fqn` into an absolute
/// [`Name`]; `Err` says what is wrong with the name.
pub fn topic_name(topic: &str, node_fqn: &str) -> Result<Name, String> {
    let namespace = match node_fqn.rsplit_once('/') {
        Some(("", _)) | None => "",
        Some((ns, _)) => ns,
    };
    let absolute = if let Some(private) = topic.strip_prefix("~/") {
        format!("{node_fqn}/{private}")
    } else if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("{namespace}/{topic}")
    };
    Name::parse(&absolute).map_err(|e| format!("`{topic}` is not a valid ROS 2 topic name: {e}"))
}

/// The node's [`NodeName`]; `Err` names the field at fault.
pub fn node_name(namespace: &str, name: &str) -> Result<NodeName, NodeError> {
    let ns = if namespace.is_empty() { "/" } else { namespace };
    NodeName::new(ns, name).map_err(|e| NodeError::Config {
        field: "node_name",
        reason: format!("namespace `{ns}`, name `{name}`: {e}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dds(topic: &str, fqn: &str) -> String {
        let n = topic_name(topic, fqn).unwrap();
        n.to_dds_name("rt", &NodeName::new("/", "x").unwrap(), "")
    }

    #[test]
    fn private_relative_and_absolute_names_resolve() {
        assert_eq!(
            dds("~/reference", "/mpc_controller"),
            "rt/mpc_controller/reference"
        );
        assert_eq!(
            dds("~/diagnostics", "/robot1/mpc"),
            "rt/robot1/mpc/diagnostics"
        );
        assert_eq!(dds("/joint_states", "/robot1/mpc"), "rt/joint_states");
        assert_eq!(dds("joint_states", "/robot1/mpc"), "rt/robot1/joint_states");
        assert_eq!(dds("joint_states", "/mpc"), "rt/joint_states");
        assert_eq!(
            dds("/effort_controller/commands", "/mpc_controller"),
            "rt/effort_controller/commands"
        );
        assert!(topic_name("bad name", "/mpc").is_err());
        assert!(topic_name("/trailing/", "/mpc").is_err());
        assert!(node_name("/", "9lives").is_err());
    }
}
