//! Which link pairs are checked for self-collision.
//!
//! The rule: every pair of links with geometry whose tree path crosses at least
//! [`min_joints_apart`](PairRules::min_joints_apart) moving joints (default 2). That leaves
//! out links on the same rigid body (0 moving joints: joined by fixed joints, their distance
//! never changes) and adjacent links (1: parent and child, whose capsules meet at the joint
//! by construction). Then the [`allow`](PairRules::allow) list adds pairs back whatever the
//! rule says, and the [`deny`](PairRules::deny) list removes pairs (e.g. those an SRDF marks
//! as never colliding).
//! [`CollisionScene::deny_overlapping_at`](crate::CollisionScene::deny_overlapping_at) also
//! removes the pairs whose conservative capsules overlap at a reference configuration.

use crate::error::CollisionError;
use crate::urdf::RobotGeometry;

/// The self-collision pair rules (described in the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PairRules {
    /// Pairs with fewer moving joints between them are left out (0 keeps every pair).
    pub min_joints_apart: usize,
    /// Link pairs checked whatever `min_joints_apart` says.
    pub allow: Vec<(String, String)>,
    /// Link pairs never checked (wins over `allow`).
    pub deny: Vec<(String, String)>,
}

impl Default for PairRules {
    fn default() -> Self {
        Self {
            min_joints_apart: 2,
            allow: Vec::new(),
            deny: Vec::new(),
        }
    }
}

impl PairRules {
    /// Adds a pair to [`allow`](Self::allow).
    pub fn with_allowed(mut self, a: impl Into<String>, b: impl Into<String>) -> Self {
        self.allow.push((a.into(), b.into()));
        self
    }

    /// Adds a pair to [`deny`](Self::deny).
    pub fn with_denied(mut self, a: impl Into<String>, b: impl Into<String>) -> Self {
        self.deny.push((a.into(), b.into()));
        self
    }
}

/// The link pairs `(i, j)`, `i < j`, the rules select. Refuses a listed link that the URDF
/// lacks ([`CollisionError::UnknownLink`]) or that has no geometry
/// ([`CollisionError::NoGeometry`]), naming it and the list. Allocates (setup time);
/// `O(l c + g² (d² + a))` for `l` links, `c` capsules, `g` links with geometry, `d` the
/// tree's depth and `a` listed pairs.
pub fn select_link_pairs(
    geometry: &RobotGeometry,
    rules: &PairRules,
) -> Result<Vec<(usize, usize)>, CollisionError> {
    let resolve = |list: &[(String, String)], context: &'static str| {
        list.iter()
            .map(|(a, b)| {
                let index = |name: &str| {
                    let i = geometry
                        .link_index(name)
                        .map_err(|_| CollisionError::UnknownLink {
                            link: name.to_owned(),
                            context,
                        })?;
                    geometry
                        .capsules_of(name)
                        .map_err(|_| CollisionError::NoGeometry {
                            link: name.to_owned(),
                            context,
                        })?;
                    Ok::<usize, CollisionError>(i)
                };
                let (i, j) = (index(a)?, index(b)?);
                Ok((i.min(j), i.max(j)))
            })
            .collect::<Result<Vec<_>, CollisionError>>()
    };
    let allow = resolve(&rules.allow, "pair allow-list")?;
    let deny = resolve(&rules.deny, "pair deny-list")?;
    let with_geometry: Vec<usize> = (0..geometry.link_names().len())
        .filter(|&i| geometry.capsules().iter().any(|c| c.link == i))
        .collect();
    let mut pairs = Vec::new();
    for (n, &i) in with_geometry.iter().enumerate() {
        for &j in &with_geometry[n + 1..] {
            let by_rule = geometry.joints_between(i, j) >= rules.min_joints_apart;
            if (by_rule || allow.contains(&(i, j))) && !deny.contains(&(i, j)) && i != j {
                pairs.push((i, j));
            }
        }
    }
    Ok(pairs)
}
