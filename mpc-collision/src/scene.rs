//! The scene: a robot's capsules, the obstacles and the self-collision pairs; per stage, the
//! closest pairs within an activation distance written into a preallocated buffer.

use crate::distance::{capsule_capsule, Contact};
use crate::error::{CollisionError, StageError};
use crate::obstacle::{Obstacle, ObstacleShape};
use crate::pairs::{select_link_pairs, PairRules};
use crate::shapes::Capsule;
use crate::urdf::RobotGeometry;
use nalgebra::{Isometry3, Vector3};

/// What a [`Proximity`] is between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairId {
    /// A link capsule and an obstacle; the contact's capsule is the link's.
    Obstacle {
        /// Index into [`RobotGeometry::capsules`].
        capsule: usize,
        /// Index into [`CollisionScene::obstacles`].
        obstacle: usize,
    },
    /// Two link capsules; the contact's capsule is `first`, its other shape `second`.
    SelfCollision {
        /// Index into [`RobotGeometry::capsules`].
        first: usize,
        /// Index into [`RobotGeometry::capsules`].
        second: usize,
    },
}

/// One pair and its signed distance, witness points, normal and gradient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// The pair.
    pub pair: PairId,
    /// The distance query's result (world frame).
    pub contact: Contact,
}

/// At most `capacity` proximities, closest first: the rows one stage contributes. Allocated
/// once; [`CollisionScene::closest_pairs`] refills it without allocating.
#[derive(Debug, Clone)]
pub struct ClosestPairs {
    entries: Vec<Proximity>,
    capacity: usize,
}

impl ClosestPairs {
    /// An empty buffer for at most `capacity` pairs (0 keeps none). Allocates, once.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            entries: Vec::with_capacity(capacity),
            capacity,
        }
    }

    /// The pairs kept, by increasing distance.
    pub fn as_slice(&self) -> &[Proximity] {
        &self.entries
    }

    /// The most pairs it keeps.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Keeps `p` if the buffer has room or `p` is closer than the farthest kept (which is
    /// then dropped). Never grows the vector beyond its reserved capacity.
    fn offer(&mut self, p: Proximity) {
        let d = p.contact.distance;
        if self.entries.len() == self.capacity {
            match self.entries.last() {
                Some(last) if d < last.contact.distance => {
                    self.entries.pop();
                }
                _ => return,
            }
        }
        let at = self.entries.partition_point(|e| e.contact.distance <= d);
        self.entries.insert(at, p);
    }
}

/// A robot's geometry, its obstacles and its self-collision pairs, with the scratch space for
/// the capsules in the world.
#[derive(Debug, Clone)]
pub struct CollisionScene {
    geometry: RobotGeometry,
    obstacles: Vec<Obstacle>,
    /// Capsule index pairs (first < second) from the selected link pairs.
    self_pairs: Vec<(usize, usize)>,
    /// The capsules in the world at the last poses.
    world: Vec<Capsule>,
}

impl CollisionScene {
    /// A scene; refuses duplicate obstacle names ([`CollisionError::DuplicateObstacle`]) and
    /// pair lists naming unknown links or links without geometry (see [`PairRules`]).
    /// Allocates (setup time); `O(o² + c² q)` for `o` obstacles, `c` capsules and `q` selected
    /// link pairs, plus [`select_link_pairs`].
    pub fn new(
        geometry: RobotGeometry,
        rules: &PairRules,
        obstacles: Vec<Obstacle>,
    ) -> Result<Self, CollisionError> {
        for (i, o) in obstacles.iter().enumerate() {
            if obstacles[..i].iter().any(|p| p.name() == o.name()) {
                return Err(CollisionError::DuplicateObstacle {
                    obstacle: o.name().to_owned(),
                });
            }
        }
        let links = select_link_pairs(&geometry, rules)?;
        let caps = geometry.capsules();
        let mut self_pairs = Vec::new();
        for (i, ci) in caps.iter().enumerate() {
            for (j, cj) in caps.iter().enumerate().skip(i + 1) {
                let key = (ci.link.min(cj.link), ci.link.max(cj.link));
                if links.contains(&key) {
                    self_pairs.push((i, j));
                }
            }
        }
        let world = caps.iter().map(|c| c.capsule).collect();
        Ok(Self {
            geometry,
            obstacles,
            self_pairs,
            world,
        })
    }

    /// The robot geometry.
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Moves obstacle `index` to a new shape and velocity (time 0 is now), keeping its name;
    /// refuses an unknown index or an out-of-range shape or velocity (then nothing changes).
    /// No allocation, so it may run in the control loop.
    pub fn set_obstacle_motion(
        &mut self,
        index: usize,
        shape: ObstacleShape,
        velocity: Vector3<f64>,
    ) -> Result<(), StageError> {
        let count = self.obstacles.len();
        let o = self
            .obstacles
            .get_mut(index)
            .ok_or(StageError::UnknownObstacle {
                obstacle: index,
                count,
            })?;
        o.set_motion(shape, velocity)
            .map_err(|field| StageError::InvalidObstacle {
                obstacle: index,
                field,
            })
    }

    /// The self-collision pairs, as capsule indexes.
    pub fn self_pairs(&self) -> &[(usize, usize)] {
        &self.self_pairs
    }

    /// The self-collision pairs by link name (one entry per capsule pair). Allocates, `O(p)`.
    pub fn self_pair_names(&self) -> Vec<(&str, &str)> {
        self.self_pairs
            .iter()
            .map(|&(i, j)| (self.capsule_link(i), self.capsule_link(j)))
            .collect()
    }

    /// The name of link `link` (document order). Panics if `link` is not a link index.
    pub fn link_name(&self, link: usize) -> &str {
        &self.geometry.link_names()[link]
    }

    /// The name of the link capsule `capsule` belongs to. Panics if `capsule` is not a capsule
    /// index.
    pub fn capsule_link(&self, capsule: usize) -> &str {
        self.link_name(self.geometry.capsules()[capsule].link)
    }

    /// The capsules in the world at the last poses handed to [`Self::set_poses`].
    pub fn world_capsules(&self) -> &[Capsule] {
        &self.world
    }

    /// Places the capsules in the world: `poses[i]` is the pose of link `i` (document order,
    /// [`RobotGeometry::link_names`]). Refuses a slice of the wrong length
    /// ([`StageError::PoseCount`]) or a non-finite pose of a link with geometry
    /// ([`StageError::NonFinitePose`]; the capsules before it are then already moved).
    /// `O(c)`, no allocation.
    pub fn set_poses(&mut self, poses: &[Isometry3<f64>]) -> Result<(), StageError> {
        let expected = self.geometry.link_names().len();
        if poses.len() != expected {
            return Err(StageError::PoseCount {
                expected,
                got: poses.len(),
            });
        }
        for (w, c) in self.world.iter_mut().zip(self.geometry.capsules()) {
            let pose = &poses[c.link];
            let t = &pose.translation.vector;
            let q = &pose.rotation.quaternion().coords;
            if !t.iter().chain(q.iter()).all(|x| x.is_finite()) {
                return Err(StageError::NonFinitePose { link: c.link });
            }
            *w = c.capsule.transformed(pose);
        }
        Ok(())
    }

    /// One stage: places the capsules at `poses`, evaluates every capsule–obstacle pair (the
    /// obstacles at time `t`) and every self-collision pair, and keeps in `out` the
    /// [`capacity`](ClosestPairs::capacity) closest with a signed distance at most
    /// `activation` (m), closest first. Refuses a non-finite `t` or `activation`
    /// ([`StageError::NonFinite`]) and poses as [`set_poses`](Self::set_poses) does, leaving
    /// `out` as it was. Cost: one distance query per pair (`o c` obstacle pairs for `o`
    /// obstacles and `c` capsules, `p` self pairs), each kept one inserted in `O(M)`:
    /// `O((o c + p) M)`, no allocation.
    pub fn closest_pairs(
        &mut self,
        poses: &[Isometry3<f64>],
        t: f64,
        activation: f64,
        out: &mut ClosestPairs,
    ) -> Result<(), StageError> {
        for (field, value) in [("time", t), ("activation distance", activation)] {
            if !value.is_finite() {
                return Err(StageError::NonFinite { field, value });
            }
        }
        self.set_poses(poses)?;
        out.entries.clear();
        for (obstacle, o) in self.obstacles.iter().enumerate() {
            let shape = o.shape_at(t);
            for (capsule, c) in self.world.iter().enumerate() {
                let contact = shape.distance_to(c);
                if contact.distance <= activation {
                    out.offer(Proximity {
                        pair: PairId::Obstacle { capsule, obstacle },
                        contact,
                    });
                }
            }
        }
        for &(first, second) in &self.self_pairs {
            let contact = capsule_capsule(&self.world[first], &self.world[second]);
            if contact.distance <= activation {
                out.offer(Proximity {
                    pair: PairId::SelfCollision { first, second },
                    contact,
                });
            }
        }
        Ok(())
    }

    /// The start check: refuses, naming the obstacle and the link, an obstacle that overlaps
    /// a link capsule (signed distance < 0) at `poses` and time 0
    /// ([`CollisionError::ObstacleContainsLink`]), and poses as [`set_poses`](Self::set_poses)
    /// does ([`CollisionError::InvalidArgument`] `link poses`, naming the link of a non-finite
    /// pose). Self-collision is not checked. `O(o c)`; only an error allocates.
    pub fn check_start(&mut self, poses: &[Isometry3<f64>]) -> Result<(), CollisionError> {
        self.set_poses(poses).map_err(|e| self.stage_error(e))?;
        for o in &self.obstacles {
            let shape = o.shape_at(0.0);
            for (i, c) in self.world.iter().enumerate() {
                let d = shape.distance_to(c).distance;
                if d < 0.0 {
                    return Err(CollisionError::ObstacleContainsLink {
                        obstacle: o.name().to_owned(),
                        link: self.capsule_link(i).to_owned(),
                        distance: d,
                    });
                }
            }
        }
        Ok(())
    }

    /// Removes the self-collision pairs whose capsules overlap at `poses` (a reference
    /// configuration, e.g. the URDF's zero): conservative capsules of links two joints apart
    /// often meet around a short link, and a pair in contact everywhere would only hold the
    /// arm still. Returns the link pairs of the capsule pairs removed (each once); the
    /// capsule pairs of those links that were apart stay. Refuses poses as
    /// [`Self::set_poses`] does, naming the link. Allocates (setup time), `O(p²)`.
    pub fn deny_overlapping_at(
        &mut self,
        poses: &[Isometry3<f64>],
    ) -> Result<Vec<(String, String)>, CollisionError> {
        self.set_poses(poses).map_err(|e| self.stage_error(e))?;
        let mut removed = Vec::new();
        let world = &self.world;
        let overlapping: Vec<(usize, usize)> = self
            .self_pairs
            .iter()
            .copied()
            .filter(|&(i, j)| capsule_capsule(&world[i], &world[j]).distance < 0.0)
            .collect();
        for &(i, j) in &overlapping {
            let names = (
                self.capsule_link(i).to_owned(),
                self.capsule_link(j).to_owned(),
            );
            if !removed.contains(&names) {
                removed.push(names);
            }
        }
        self.self_pairs.retain(|p| !overlapping.contains(p));
        Ok(removed)
    }

    /// A stage error as a setup error naming the link.
    fn stage_error(&self, e: StageError) -> CollisionError {
        match e {
            StageError::NonFinitePose { link } => CollisionError::InvalidArgument {
                field: "link poses",
                reason: format!("the pose of link `{}` is not finite", self.link_name(link)),
            },
            other => CollisionError::InvalidArgument {
                field: "link poses",
                reason: other.to_string(),
            },
        }
    }
}
