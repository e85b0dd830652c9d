//! Every description this crate cannot model is a typed error naming the link or joint.

mod common;
use common::*;
use model_urdf::{Chain, DynamicsError, RigidBodyModel, UrdfError};

const INERTIAL: &str = r#"<inertial><origin xyz="0 0 0.5"/><mass value="1"/>
  <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.01"/></inertial>"#;

fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{INERTIAL}</link>"#)
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
           <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(body: &str) -> String {
    format!(r#"<robot name="test"><link name="base"/>{body}</robot>"#)
}

fn err(text: &str) -> UrdfError {
    Chain::from_urdf_str(text).expect_err("must be rejected")
}

#[test]
fn malformed_xml() {
    let e = err(r#"<robot name="x"><link name="base"></robot>"#);
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
    assert!(e.to_string().starts_with("malformed URDF"));
    // Well-formed XML but not a number where one is needed.
    let e = err(&robot(&format!(
        r#"{}<link name="a"><inertial><mass value="heavy"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        joint("j", "revolute", "base", "a")
    )));
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
}

#[test]
fn missing_inertial_on_a_moving_link() {
    let e = err(&robot(&format!(
        r#"{}<link name="arm"/>"#,
        joint("shoulder", "revolute", "base", "arm")
    )));
    assert_eq!(
        e,
        UrdfError::MissingInertial {
            link: "arm".into(),
            joint: "shoulder".into()
        }
    );
    assert!(e.to_string().contains("`arm`") && e.to_string().contains("`shoulder`"));
    // A massless link is fine when a fixed child gives its body mass.
    let ok = robot(&format!(
        r#"{}<link name="arm"/>{}{}"#,
        joint("shoulder", "revolute", "base", "arm"),
        joint("weld", "fixed", "arm", "weight"),
        link("weight")
    ));
    assert!(Chain::from_urdf_str(&ok).is_ok());
}

#[test]
fn unsupported_joint_types() {
    for kind in ["floating", "planar"] {
        let e = err(&robot(&format!(
            "{}{}",
            joint("free", kind, "base", "a"),
            link("a")
        )));
        assert_eq!(
            e,
            UrdfError::UnsupportedJointType {
                joint: "free".into(),
                kind: kind.into()
            }
        );
        assert!(e.to_string().contains(kind));
    }
}

fn mimic(name: &str, parent: &str, child: &str, leader: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
           <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
           <mimic joint="{leader}" multiplier="2" offset="0.1"/></joint>"#
    )
}

#[test]
fn mimic_joints() {
    // A follower on the chain is a mimic body, not a degree of freedom.
    let text = robot(&format!(
        "{}{}{}{}",
        joint("leader", "revolute", "base", "a"),
        link("a"),
        mimic("follower", "a", "b", "leader"),
        link("b")
    ));
    let chain = Chain::from_urdf_str(&text).unwrap();
    assert_eq!(chain.joint_names(), ["leader"]);
    assert_eq!(chain.mimics[0].joint.name, "follower");
    assert_eq!(
        (chain.mimics[0].multiplier, chain.mimics[0].offset),
        (2.0, 0.1)
    );
    // Following an unknown joint.
    let text = robot(&format!(
        "{}{}{}{}",
        joint("leader", "revolute", "base", "a"),
        link("a"),
        mimic("follower", "a", "b", "nobody"),
        link("b")
    ));
    assert!(matches!(
        err(&text),
        UrdfError::MimicLeader { joint, leader, .. } if joint == "follower" && leader == "nobody"
    ));
    // A cycle: x follows y, y follows x.
    let text = robot(&format!(
        "{}{}{}{}{}{}",
        joint("leader", "revolute", "base", "a"),
        link("a"),
        mimic("x", "a", "b", "y"),
        link("b"),
        mimic("y", "b", "c", "x"),
        link("c")
    ));
    let e = err(&text);
    assert_eq!(
        e,
        UrdfError::MimicCycle {
            joints: vec!["x".into(), "y".into(), "x".into()]
        }
    );
    assert!(e.to_string().contains("x → y → x"), "{e}");
    // Locked instead: folded in as a fixed body, and a lock of an unknown joint is named.
    let text = robot(&format!(
        "{}{}{}{}",
        joint("leader", "revolute", "base", "a"),
        link("a"),
        mimic("follower", "a", "b", "leader"),
        link("b")
    ));
    let locked = model_urdf::ChainOptions::default().with_locked("follower", 0.3);
    let chain = Chain::from_urdf_str_with(&text, &locked).unwrap();
    assert!(chain.mimics.is_empty());
    let bad = model_urdf::ChainOptions::default().with_locked("nobody", 0.3);
    assert_eq!(
        Chain::from_urdf_str_with(&text, &bad).unwrap_err(),
        UrdfError::UnknownLockedJoint {
            joint: "nobody".into()
        }
    );
}

#[test]
fn a_joint_without_effort_limit_is_named_where_one_is_required() {
    let text = robot(&format!(
        r#"{}{}<joint name="free" type="continuous"><parent link="a"/><child link="b"/>
           <axis xyz="0 1 0"/></joint>{}"#,
        joint("j1", "revolute", "base", "a"),
        link("a"),
        link("b")
    ));
    let chain = Chain::from_urdf_str(&text).unwrap();
    let e = chain.effort_limits().unwrap_err();
    assert_eq!(
        e,
        UrdfError::NoEffortLimit {
            joint: "free".into()
        }
    );
    assert!(e.to_string().contains("`free`"));
}

#[test]
fn a_tip_link_selects_one_branch() {
    let text = robot(&format!(
        "{}{}{}{}",
        joint("left", "revolute", "base", "a"),
        link("a"),
        joint("right", "revolute", "base", "b"),
        link("b"),
    ));
    let options = model_urdf::ChainOptions::default().with_tip_link("b");
    let chain = Chain::from_urdf_str_with(&text, &options).unwrap();
    assert_eq!(chain.joint_names(), ["right"]);
    // The other branch is folded in as a fixed body of the root: not moved, not a body.
    assert_eq!(chain.tree.len(), 1);
}

#[test]
fn branch_in_the_chain() {
    let text = robot(&format!(
        "{}{}{}{}{}",
        joint("left", "revolute", "base", "a"),
        link("a"),
        joint("right", "revolute", "base", "b"),
        link("b"),
        ""
    ));
    assert_eq!(
        err(&text),
        UrdfError::Branch {
            link: "base".into(),
            first: "left".into(),
            second: "right".into()
        }
    );
    // A branch hidden behind a fixed joint is a branch of the same rigid body.
    let text = robot(&format!(
        "{}{}{}{}{}{}{}{}",
        joint("j1", "revolute", "base", "a"),
        link("a"),
        joint("weld", "fixed", "a", "plate"),
        link("plate"),
        joint("j2", "revolute", "a", "b"),
        link("b"),
        joint("j3", "revolute", "plate", "c"),
        link("c"),
    ));
    let e = err(&text);
    assert_eq!(
        e,
        UrdfError::Branch {
            link: "a".into(),
            first: "j2".into(),
            second: "j3".into()
        }
    );
    // Fixed-only side branches (sensors, tool frames) are fine: RRBot has one.
    assert!(Chain::from_urdf_str(RRBOT_URDF).is_ok());
}

#[test]
fn broken_trees() {
    // Unknown link.
    let e = err(&robot(&joint("j", "revolute", "base", "ghost")));
    assert_eq!(
        e,
        UrdfError::UnknownLink {
            joint: "j".into(),
            role: "child",
            link: "ghost".into()
        }
    );
    // A link with two parents.
    let e = err(&robot(&format!(
        "{}{}{}{}",
        link("a"),
        link("b"),
        joint("j1", "revolute", "base", "b"),
        joint("j2", "revolute", "a", "b")
    )));
    assert!(
        matches!(e, UrdfError::TwoParents { ref link, .. } if link == "b"),
        "{e:?}"
    );
    // Two roots.
    let e = err(&robot(&link("floating_around")));
    assert!(
        matches!(e, UrdfError::RootCount { ref roots } if roots.len() == 2),
        "{e:?}"
    );
    // Duplicates.
    let e = err(&robot(&format!("{}{}", link("a"), link("a"))));
    assert_eq!(e, UrdfError::DuplicateLink { link: "a".into() });
    // Nothing moves.
    let e = err(&robot(&format!(
        "{}{}",
        joint("weld", "fixed", "base", "a"),
        link("a")
    )));
    assert_eq!(
        e,
        UrdfError::NoMovingJoints {
            robot: "test".into()
        }
    );
}

#[test]
fn bad_numbers() {
    let e = err(&robot(&format!(
        r#"<joint name="j" type="revolute"><parent link="base"/><child link="a"/>
           <axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>{}"#,
        link("a")
    )));
    assert!(
        matches!(e, UrdfError::InvalidAxis { ref joint, .. } if joint == "j"),
        "{e:?}"
    );
    let e = err(&robot(&format!(
        r#"{}<link name="a"><inertial><mass value="-1"/>
           <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        joint("j", "revolute", "base", "a")
    )));
    assert!(
        matches!(e, UrdfError::InvalidInertial { ref link, .. } if link == "a"),
        "{e:?}"
    );
    let e = err(&robot(&format!(
        r#"{}<link name="a"><inertial><mass value="1"/>
           <inertia ixx="1" ixy="5" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        joint("j", "revolute", "base", "a")
    )));
    assert!(e.to_string().contains("not positive semi-definite"), "{e}");
    let e = err(&robot(&format!(
        r#"<joint name="j" type="revolute"><parent link="base"/><child link="a"/>
           <axis xyz="0 1 0"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>{}"#,
        link("a")
    )));
    assert!(
        matches!(
            e,
            UrdfError::InvalidJointValue {
                field: "limit lower",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err(&robot(&format!(
        r#"<joint name="j" type="revolute"><parent link="base"/><child link="a"/>
           <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
           <dynamics damping="-0.5"/></joint>{}"#,
        link("a")
    )));
    assert!(
        matches!(
            e,
            UrdfError::InvalidJointValue {
                field: "dynamics damping",
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn missing_file_and_unknown_joint() {
    let e = Chain::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(matches!(e, UrdfError::Io { ref path, .. } if path == "/nonexistent/robot.urdf"));
    let chain = Chain::from_urdf_str(RRBOT_URDF).unwrap();
    let e = chain.joint_index("elbow").unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint `elbow` is not a moving joint of this chain (known: [joint1, joint2])"
    );
    assert_eq!(chain.joint_index("joint2").unwrap(), 1);
}

#[test]
fn dynamics_arguments_are_checked() {
    let model = rrbot();
    let mut ws = model.workspace();
    let mut out = [0.0; 2];
    assert_eq!(
        model.gravity_torques(&mut ws, &[0.0], &mut out),
        Err(DynamicsError::Dimension {
            argument: "q",
            expected: 2,
            got: 1
        })
    );
    assert!(matches!(
        model.forward_dynamics(&mut ws, &[0.0, f64::NAN], &[0.0; 2], &[0.0; 2], &mut out),
        Err(DynamicsError::NonFinite {
            argument: "q",
            index: 1,
            ..
        })
    ));
    let other = general_chain(0.0);
    let mut wrong = other.workspace();
    assert!(matches!(
        model.gravity_torques(&mut wrong, &[0.0; 2], &mut out),
        Err(DynamicsError::Dimension {
            argument: "workspace",
            ..
        })
    ));
    assert!(RigidBodyModel::from_urdf_str("<robot").is_err());
}
