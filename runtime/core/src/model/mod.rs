//! The robot model: kinematic tree, inertial parameters, limits.
//!
//! A [`Model`] holds structure and `f64` parameters and is never changed by an algorithm
//! (Pinocchio's Model/Data split; per-call scratch lives in [`crate::algo::Work`]). Only
//! [`urdf`] (the description) and [`srdf`] (reference poses) know XML; both first run
//! [`xml_scan`], a linear check of the document's nesting and its end.
//!
//! Structure: body 0 is fixed to the world — the root link with every link attached to it
//! through fixed joints merged in, or, for a model loaded with a free-flyer root
//! ([`Root::FreeFlyer`]), the massless `universe`. Each moving joint `i` moves body `i + 1`,
//! into which the fixed-joint descendants of its child link are merged. Joints are
//! numbered depth-first from the root, children in document order, so a joint's parent
//! body always has a smaller index. Every link stays addressable as a [`Frame`]: a body and
//! a constant placement in it.
//!
//! Coordinates (docs/theory.md §1, Pinocchio's conventions): joint `i` owns `nq` entries of
//! the configuration from [`Joint::idx_q`] and `nv` entries of every velocity-sized vector
//! from [`Joint::idx_v`], both in joint order. Revolute, continuous and prismatic joints have
//! `nq = nv = 1`; a free-flyer has `q = [x, y, z, qx, qy, qz, qw]` (position, unit quaternion)
//! and `v = [v; ω]` in the child frame (`nq = 7, nv = 6`); a spherical joint the quaternion
//! part (`nq = 4, nv = 3`); a planar joint `q = [x, y, θ]` and `v = [vx, vy, ω]` in the child
//! frame, motion in the joint frame's x–y plane (`nq = nv = 3`).

pub mod srdf;
pub mod urdf;
pub mod xml_scan;

use crate::error::ModelError;
use crate::spatial::{Inertia, Mat3, Transform, Vec3};

/// The kind of a moving joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, bounded by position limits.
    Revolute,
    /// Rotation about the axis, unbounded: one angle (Pinocchio stores `(cos, sin)`).
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// Motion in the joint frame's x–y plane: `q = [x, y, θ]`, `v = [vx, vy, ω]` in the
    /// child frame (Pinocchio stores `(cos θ, sin θ)` for the angle).
    Planar,
    /// A ball joint: `q` a unit quaternion `[qx, qy, qz, qw]`, `v = ω` in the child frame.
    Spherical,
    /// Six degrees of freedom: `q = [x, y, z, qx, qy, qz, qw]` (child origin in the parent,
    /// unit quaternion), `v = [v; ω]` in the child frame.
    FreeFlyer,
}

impl JointKind {
    /// The URDF type name (`spherical`, which URDF lacks, names the ball joint of
    /// [`Model::set_spherical`]; a free-flyer is URDF's `floating`).
    pub fn urdf_name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Planar => "planar",
            JointKind::Spherical => "spherical",
            JointKind::FreeFlyer => "floating",
        }
    }
    /// Number of configuration entries.
    pub fn nq(self) -> usize {
        match self {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => 1,
            JointKind::Planar => 3,
            JointKind::Spherical => 4,
            JointKind::FreeFlyer => 7,
        }
    }
    /// Number of velocity entries (degrees of freedom).
    pub fn nv(self) -> usize {
        match self {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => 1,
            JointKind::Planar | JointKind::Spherical => 3,
            JointKind::FreeFlyer => 6,
        }
    }
    /// Where the joint's unit quaternion `[qx, qy, qz, qw]` starts in its configuration,
    /// if it has one.
    pub fn quaternion_offset(self) -> Option<usize> {
        match self {
            JointKind::Spherical => Some(0),
            JointKind::FreeFlyer => Some(3),
            _ => None,
        }
    }
}

/// How a model's root link is attached to the world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Root {
    /// Welded to the world (an arm on its base).
    #[default]
    Fixed,
    /// Through a free-flyer joint named `root_joint` (a legged robot, a humanoid, a
    /// free-floating body), as Pinocchio's `JointModelFreeFlyer` root.
    FreeFlyer,
}

/// The name of the free-flyer joint that [`Root::FreeFlyer`] adds.
pub const ROOT_JOINT_NAME: &str = "root_joint";

/// The name of the world body of a model with a free-flyer root.
pub const UNIVERSE_NAME: &str = "universe";

/// Position, velocity and effort limits of a joint, as given in the URDF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m); `−∞` for continuous joints.
    pub lower: f64,
    /// Upper position limit (rad or m); `+∞` for continuous joints.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s); 0 when the file gives none.
    pub velocity: f64,
    /// Effort limit (N·m or N); 0 when the file gives none.
    pub effort: f64,
}

/// A moving joint: `nq` configuration and `nv` velocity entries (see the
/// [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute, continuous, prismatic, planar, spherical or free-flyer.
    pub kind: JointKind,
    /// Index of its first configuration entry.
    pub idx_q: usize,
    /// Index of its first velocity entry.
    pub idx_v: usize,
    /// The body it is attached to (0 = root body).
    pub parent: usize,
    /// Placement of the joint frame in the parent body frame at `q = 0` (fixed joints on
    /// the way from the parent body are folded in).
    pub placement: Transform<f64>,
    /// Unit axis in the joint frame (one-coordinate joints; `[0, 0, 1]`, the plane normal,
    /// for planar joints; unused by spherical joints and free-flyers).
    pub axis: [f64; 3],
    /// The URDF child link (the link whose frame is this joint's body frame).
    pub child_link: String,
    /// Limits (for joints of several coordinates, the same for each: unbounded positions,
    /// and the URDF's velocity and effort).
    pub limits: JointLimits,
    /// Viscous damping coefficient from `<dynamics damping>` (N·m·s/rad or N·s/m).
    pub damping: f64,
    /// Coulomb friction from `<dynamics friction>` (N·m or N).
    pub friction: f64,
}

impl Joint {
    /// True for revolute and continuous joints.
    pub fn is_rotational(&self) -> bool {
        matches!(self.kind, JointKind::Revolute | JointKind::Continuous)
    }
    /// Number of configuration entries.
    pub fn nq(&self) -> usize {
        self.kind.nq()
    }
    /// Number of velocity entries.
    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
    /// Its configuration entries, `idx_q .. idx_q + nq`.
    pub fn q_range(&self) -> std::ops::Range<usize> {
        self.idx_q..self.idx_q + self.nq()
    }
    /// Its velocity entries, `idx_v .. idx_v + nv`.
    pub fn v_range(&self) -> std::ops::Range<usize> {
        self.idx_v..self.idx_v + self.nv()
    }
}

/// A rigid body: one or more links welded by fixed joints.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name of the link whose frame is the body frame.
    pub name: String,
    /// Total spatial inertia in the body frame.
    pub inertia: Inertia<f64>,
}

/// A link frame: a body and a constant placement in it.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The URDF link name.
    pub name: String,
    /// The body it belongs to (0 = root body).
    pub body: usize,
    /// Placement of the link frame in the body frame.
    pub placement: Transform<f64>,
    /// The link's own spatial inertia, in the link frame.
    pub inertia: Inertia<f64>,
}

/// A `<mimic>` relation `q[joint] = multiplier · q[leader] + offset` between two
/// one-coordinate joints. The mimic joint keeps its own coordinate (as Pinocchio does by
/// default); the relation is recorded for the constraint machinery.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    /// Index (into [`Model::joints`]) of the mimicking joint.
    pub joint: usize,
    /// Index of the joint it follows.
    pub leader: usize,
    /// Multiplier `k`.
    pub multiplier: f64,
    /// Offset.
    pub offset: f64,
}

/// The robot model. See the [module docs](self) for the structure.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// The robot name from the URDF.
    pub name: String,
    pub(crate) bodies: Vec<Body>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) mimics: Vec<Mimic>,
    pub(crate) gravity: [f64; 3],
    pub(crate) warnings: Vec<String>,
    pub(crate) root: Root,
    /// Totals, set by [`Model::index_coordinates`].
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    /// The joint owning each velocity entry.
    pub(crate) velocity_joint: Vec<usize>,
    /// Each joint's kind and offsets (`configuration::ConfigurationSpace`).
    pub(crate) spans: Vec<crate::configuration::JointSpan>,
}

/// Default gravity: `[0, 0, −9.81]` m/s² in the root frame.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

impl Model {
    /// Number of velocity entries (degrees of freedom): the length of `q̇`, `q̈`, `τ` and the
    /// side of `M`.
    #[inline]
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// Number of configuration entries: the length of `q` (`nq = nv` unless the model has
    /// free-flyer or spherical joints).
    #[inline]
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// The configuration space as joint spans (what `configuration` operates on).
    pub fn layout(&self) -> crate::configuration::Layout<'_> {
        crate::configuration::Layout {
            spans: &self.spans,
            nq: self.nq,
            nv: self.nv,
        }
    }
    /// Number of moving joints.
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }
    /// Whether every joint has one coordinate (`nq = nv = njoints`: a fixed-base tree of
    /// revolute, continuous and prismatic joints).
    pub fn is_one_coordinate_per_joint(&self) -> bool {
        self.nq == self.joints.len() && self.nv == self.joints.len()
    }
    /// The velocity entries driven by actuators, in order: every entry except those of
    /// free-flyer joints (a floating base has no motor) and of the joints named in
    /// `passive`. Errs on a name that is not a moving joint. Column `k` of the actuation
    /// matrix `B` (`Q = B τ`) is the unit vector of entry `actuated[k]`
    /// ([`Model::actuation_matrix`]).
    pub fn actuated_velocities(
        &self,
        passive: &[&str],
    ) -> Result<Vec<usize>, crate::DynamicsError> {
        for name in passive {
            if !self.joints.iter().any(|j| j.name == *name) {
                let names: Vec<&str> = self.joints.iter().map(|j| j.name.as_str()).collect();
                return Err(crate::DynamicsError::InvalidArgument {
                    name: "passive joints",
                    reason: format!("unknown joint `{name}` (joints: {})", names.join(", ")),
                });
            }
        }
        Ok(self
            .joints
            .iter()
            .filter(|j| j.kind != JointKind::FreeFlyer && !passive.contains(&j.name.as_str()))
            .flat_map(|j| j.v_range())
            .collect())
    }
    /// The actuation matrix `B` (nv × actuators, column-major) of
    /// [`Model::actuated_velocities`]: `Q = B τ`, floating-base rows zero.
    pub fn actuation_matrix(&self, passive: &[&str]) -> Result<Vec<f64>, crate::DynamicsError> {
        let actuated = self.actuated_velocities(passive)?;
        let n = self.nv;
        let mut b = vec![0.0; n * actuated.len()];
        for (k, &v) in actuated.iter().enumerate() {
            b[v + n * k] = 1.0;
        }
        Ok(b)
    }
    /// The tree of the velocity entries: entry `k`'s parent is the entry before it in a
    /// joint of several coordinates, else the last entry of the parent body's joint, `None`
    /// at the root. Parents come before their children, and `M` is zero outside the pairs
    /// of an entry and its ancestors — what lets `M` factor along the tree without fill-in
    /// (Featherstone's `LᵀDL`, [`crate::tree_factor::TreeFactor`]).
    pub fn velocity_parents(&self) -> Vec<Option<usize>> {
        let mut parents = vec![None; self.nv];
        for j in &self.joints {
            let first = match j.parent {
                0 => None,
                body => self.joints[body - 1].v_range().last(),
            };
            for (a, k) in j.v_range().enumerate() {
                parents[k] = if a == 0 { first } else { Some(k - 1) };
            }
        }
        parents
    }
    /// The joint (index into [`Model::joints`]) owning velocity entry `v`.
    pub fn velocity_joint(&self, v: usize) -> usize {
        self.velocity_joint[v]
    }
    /// The name of each configuration entry: the joint name for one-coordinate joints,
    /// `joint.x`, `joint.y`, `joint.z`, `joint.qx` … `joint.qw` for a free-flyer,
    /// `joint.qx` … `joint.qw` for a spherical joint, `joint.x`, `joint.y`, `joint.theta`
    /// for a planar joint.
    pub fn configuration_names(&self) -> Vec<String> {
        self.entry_names(|k| match k {
            JointKind::FreeFlyer => &["x", "y", "z", "qx", "qy", "qz", "qw"],
            JointKind::Spherical => &["qx", "qy", "qz", "qw"],
            JointKind::Planar => &["x", "y", "theta"],
            _ => &[],
        })
    }
    /// The name of each velocity entry: the joint name for one-coordinate joints,
    /// `joint.vx`, `joint.vy`, `joint.vz`, `joint.wx`, `joint.wy`, `joint.wz` for a
    /// free-flyer (child frame), `joint.wx` … for a spherical joint, `joint.vx`, `joint.vy`,
    /// `joint.w` for a planar joint.
    pub fn velocity_names(&self) -> Vec<String> {
        self.entry_names(|k| match k {
            JointKind::FreeFlyer => &["vx", "vy", "vz", "wx", "wy", "wz"],
            JointKind::Spherical => &["wx", "wy", "wz"],
            JointKind::Planar => &["vx", "vy", "w"],
            _ => &[],
        })
    }
    fn entry_names(&self, suffixes: impl Fn(JointKind) -> &'static [&'static str]) -> Vec<String> {
        let mut names = Vec::new();
        for j in &self.joints {
            match suffixes(j.kind) {
                [] => names.push(j.name.clone()),
                many => names.extend(many.iter().map(|s| format!("{}.{s}", j.name))),
            }
        }
        names
    }
    /// The moving joints, in joint order (`idx_q`, `idx_v` increase along it).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// The bodies; `bodies()[0]` is fixed to the world (the root link, or the `universe`
    /// of a free-flyer model), `bodies()[i + 1]` is moved by joint `i`.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Every link frame, in depth-first order.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// The `<mimic>` relations.
    pub fn mimics(&self) -> &[Mimic] {
        &self.mimics
    }
    /// Gravity in the root frame (m/s²).
    pub fn gravity(&self) -> [f64; 3] {
        self.gravity
    }
    /// Warnings raised while loading (e.g. inertia violating the triangle inequality).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    /// Joint names in coordinate order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }
    /// The name of the root link (the URDF's; with a free-flyer root it is body 1's link,
    /// body 0 being the `universe`).
    pub fn root_link(&self) -> &str {
        &self.frames[0].name
    }
    /// How the root link is attached to the world.
    pub fn root(&self) -> Root {
        self.root
    }
    /// Index (into [`Model::joints`]) of a joint by name; for one-coordinate fixed-base
    /// models also its coordinate index.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    /// Frame index of a link by name.
    pub fn frame_index(&self, link: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == link)
    }
    /// The parent body of body `b ≥ 1`.
    #[inline]
    pub fn parent_body(&self, b: usize) -> usize {
        self.joints[b - 1].parent
    }
    /// Total mass.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }
    /// Whether body `b` is `a` or a descendant of `a`.
    pub fn is_in_subtree(&self, b: usize, a: usize) -> bool {
        let mut k = b;
        loop {
            if k == a {
                return true;
            }
            if k == 0 {
                return false;
            }
            k = self.parent_body(k);
        }
    }

    /// Set gravity in the root frame (m/s²).
    pub fn set_gravity(&mut self, g: [f64; 3]) -> Result<(), ModelError> {
        if g.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::Edit {
                element: "gravity".into(),
                reason: "non-finite entry".into(),
            });
        }
        self.gravity = g;
        Ok(())
    }

    /// Replace a link's inertial parameters: mass, centre of mass and inertia about the
    /// centre of mass, both in the link frame. Checked like the URDF's `<inertial>`.
    pub fn set_link_inertial(
        &mut self,
        link: &str,
        mass: f64,
        com: [f64; 3],
        inertia_com: [[f64; 3]; 3],
    ) -> Result<(), ModelError> {
        let k = self.frame_for_edit(link)?;
        let element = format!("link \"{link}\"");
        let inertia = urdf::checked_inertia(mass, com, inertia_com)
            .map_err(|reason| ModelError::Edit { element, reason })?;
        self.frames[k].inertia = inertia;
        self.rebuild_body_inertias();
        Ok(())
    }

    /// Add a payload (point mass plus inertia about its centre of mass, `com` in the link
    /// frame) to a link, e.g. a tool at the flange.
    pub fn add_payload(
        &mut self,
        link: &str,
        mass: f64,
        com: [f64; 3],
        inertia_com: [[f64; 3]; 3],
    ) -> Result<(), ModelError> {
        let k = self.frame_for_edit(link)?;
        let element = format!("payload on link \"{link}\"");
        let payload = urdf::checked_inertia(mass, com, inertia_com)
            .map_err(|reason| ModelError::Edit { element, reason })?;
        self.frames[k].inertia = self.frames[k].inertia.add(&payload);
        self.rebuild_body_inertias();
        Ok(())
    }

    /// Scale a link's mass (and with it its inertia, keeping the centre of mass) by
    /// `factor ≥ 0`.
    pub fn scale_link_mass(&mut self, link: &str, factor: f64) -> Result<(), ModelError> {
        let k = self.frame_for_edit(link)?;
        if !(factor >= 0.0 && factor.is_finite()) {
            return Err(ModelError::Edit {
                element: format!("link \"{link}\""),
                reason: format!("mass scale factor must be finite and ≥ 0, got {factor}"),
            });
        }
        let i = &mut self.frames[k].inertia;
        i.mass *= factor;
        i.first_moment = i.first_moment.scale(factor);
        i.rot_inertia = i.rot_inertia.scale(factor);
        self.rebuild_body_inertias();
        Ok(())
    }

    /// Turn a revolute or continuous joint into a spherical (ball) joint at the same
    /// placement — for human models and passive ball joints, which URDF cannot express.
    /// Its coordinates become a unit quaternion (`nq = 4, nv = 3`); later joints' offsets
    /// move. A joint with a `<mimic>` relation cannot become spherical.
    pub fn set_spherical(&mut self, joint: &str) -> Result<(), ModelError> {
        let element = format!("joint \"{joint}\"");
        let Some(i) = self.joint_index(joint) else {
            return Err(ModelError::Edit {
                element,
                reason: format!(
                    "no such joint; joints are: {}",
                    self.joint_names().join(", ")
                ),
            });
        };
        if !self.joints[i].is_rotational() {
            return Err(ModelError::Edit {
                element,
                reason: format!(
                    "only a revolute or continuous joint can become spherical; this one is {}",
                    self.joints[i].kind.urdf_name()
                ),
            });
        }
        if self.mimics.iter().any(|m| m.joint == i || m.leader == i) {
            return Err(ModelError::Edit {
                element,
                reason: "takes part in a <mimic> relation, which needs one coordinate".into(),
            });
        }
        let j = &mut self.joints[i];
        j.kind = JointKind::Spherical;
        j.axis = [0.0, 0.0, 0.0];
        j.limits.lower = f64::NEG_INFINITY;
        j.limits.upper = f64::INFINITY;
        self.index_coordinates();
        Ok(())
    }

    /// Set each joint's `idx_q`, `idx_v` (joint order) and the totals.
    pub(crate) fn index_coordinates(&mut self) {
        let (mut iq, mut iv) = (0, 0);
        self.velocity_joint.clear();
        self.spans.clear();
        for (k, j) in self.joints.iter_mut().enumerate() {
            j.idx_q = iq;
            j.idx_v = iv;
            self.spans.push(crate::configuration::JointSpan {
                kind: j.kind,
                idx_q: iq,
                idx_v: iv,
            });
            iq += j.nq();
            iv += j.nv();
            self.velocity_joint.extend(std::iter::repeat_n(k, j.nv()));
        }
        self.nq = iq;
        self.nv = iv;
    }

    /// Set a joint's viscous damping and Coulomb friction.
    pub fn set_joint_friction(
        &mut self,
        joint: &str,
        damping: f64,
        friction: f64,
    ) -> Result<(), ModelError> {
        let Some(i) = self.joint_index(joint) else {
            return Err(ModelError::Edit {
                element: format!("joint \"{joint}\""),
                reason: "no such joint".into(),
            });
        };
        if !(damping.is_finite() && friction.is_finite() && damping >= 0.0 && friction >= 0.0) {
            return Err(ModelError::Edit {
                element: format!("joint \"{joint}\""),
                reason: "damping and friction must be finite and ≥ 0".into(),
            });
        }
        self.joints[i].damping = damping;
        self.joints[i].friction = friction;
        Ok(())
    }

    /// Replace frame `k`'s spatial inertia (in the frame, linear form) as is, with no
    /// physical-validity check — for models that are not bodies but regressor columns (a
    /// unit inertial parameter on one link, as the DCAL analysis builds them). Use
    /// [`Model::set_link_inertial`] for a real inertial. Panics if `k ≥ frames().len()`.
    pub fn set_frame_inertia_unvalidated(&mut self, k: usize, inertia: Inertia<f64>) {
        self.frames[k].inertia = inertia;
        self.rebuild_body_inertias();
    }

    fn frame_for_edit(&self, link: &str) -> Result<usize, ModelError> {
        self.frame_index(link).ok_or_else(|| ModelError::Edit {
            element: format!("link \"{link}\""),
            reason: format!("no such link; links are: {}", self.frame_names().join(", ")),
        })
    }

    /// A fingerprint of everything `M` and `h` depend on — joint kinds, parents, placements
    /// and axes, body inertias, gravity — as a 64-bit FNV-1a hash of their bits (names,
    /// limits, damping and friction are not part of it). Two models with the same
    /// fingerprint have the same `M(q)` and `h(q, q̇)`; any edit that changes them (a payload,
    /// scaled masses, another gravity) changes it. Generated robots carry the fingerprint
    /// of the model they were generated from, so a controller can tell whether a generated
    /// constraint's fused `M`, `h` belong to its robot.
    pub fn dynamics_fingerprint(&self) -> u64 {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u64| {
            for byte in x.to_le_bytes() {
                hash = (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(self.nv() as u64);
        if !self.is_one_coordinate_per_joint() {
            eat(self.nq() as u64);
        }
        self.gravity.iter().for_each(|g| eat(g.to_bits()));
        for j in &self.joints {
            eat(j.kind as u64);
            eat(j.parent as u64);
            j.placement.to_array().iter().for_each(|x| eat(x.to_bits()));
            j.axis.iter().for_each(|x| eat(x.to_bits()));
        }
        for b in &self.bodies {
            let i = &b.inertia;
            eat(i.mass.to_bits());
            i.first_moment.0.iter().for_each(|x| eat(x.to_bits()));
            i.rot_inertia
                .0
                .iter()
                .flatten()
                .for_each(|x| eat(x.to_bits()));
        }
        hash
    }

    /// Link names in frame order.
    pub fn frame_names(&self) -> Vec<&str> {
        self.frames.iter().map(|f| f.name.as_str()).collect()
    }

    pub(crate) fn rebuild_body_inertias(&mut self) {
        for b in &mut self.bodies {
            b.inertia = Inertia::zero();
        }
        for f in &self.frames {
            let i = f.placement.act_inertia(&f.inertia);
            self.bodies[f.body].inertia = self.bodies[f.body].inertia.add(&i);
        }
    }
}

/// The placement of joint `joint`'s body in its parent body at the joint's configuration
/// `q` (its `nq` entries): `placement ∘ motion(q)`, composed with the joint's structure in
/// mind (it comes from the `f64` model, so branching on it is fine for the symbolic scalar
/// too): for a rotation about a coordinate axis only two columns of the constant placement
/// rotate (12 products instead of a 3×3 product), a prismatic joint only moves the origin;
/// a quaternion becomes a rotation by the polynomial formula (no trigonometry; exact for a
/// unit quaternion). Used by every algorithm.
#[inline(always)]
pub(crate) fn joint_placement<S: crate::Scalar>(joint: &Joint, q: &[S]) -> Transform<S> {
    let p = Transform::<S>::from_f64(&joint.placement);
    match joint.kind {
        JointKind::Revolute | JointKind::Continuous => {
            let (s, c) = q[0].sin_cos();
            Transform {
                rot: rotate_about_axis(&p.rot, joint.axis, s, c),
                trans: p.trans,
            }
        }
        JointKind::Prismatic => {
            let axis = p.rot.mul_vec(Vec3::<S>::from_f64(joint.axis));
            Transform {
                rot: p.rot,
                trans: axis.scale(q[0]) + p.trans,
            }
        }
        JointKind::Planar => {
            let (s, c) = q[2].sin_cos();
            let shift = p.rot.col(0).scale(q[0]) + p.rot.col(1).scale(q[1]);
            Transform {
                rot: rotate_about_axis(&p.rot, [0.0, 0.0, 1.0], s, c),
                trans: shift + p.trans,
            }
        }
        JointKind::Spherical => Transform {
            rot: p
                .rot
                .mul_mat(&quaternion_rotation([q[0], q[1], q[2], q[3]])),
            trans: p.trans,
        },
        JointKind::FreeFlyer => {
            let r = quaternion_rotation([q[3], q[4], q[5], q[6]]);
            let t = Vec3([q[0], q[1], q[2]]);
            Transform {
                rot: p.rot.mul_mat(&r),
                trans: p.rot.mul_vec(t) + p.trans,
            }
        }
    }
}

/// `R0 · R(axis, θ)` from `sin θ`, `cos θ`: for a coordinate axis only two columns of `R0`
/// rotate in their plane (12 products), otherwise a 3×3 product.
#[inline(always)]
fn rotate_about_axis<S: crate::Scalar>(r0: &Mat3<S>, a: [f64; 3], s: S, c: S) -> Mat3<S> {
    let coordinate_axis = (0..3)
        .find(|&k| (a[k] == 1.0 || a[k] == -1.0) && a[(k + 1) % 3] == 0.0 && a[(k + 2) % 3] == 0.0);
    match coordinate_axis {
        Some(k) => {
            // R0 · R_k(±θ): column k is unchanged; columns i, j rotate in their plane.
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let s = if a[k] > 0.0 { s } else { -s };
            let (ci, cj) = (r0.col(i), r0.col(j));
            let new_i = ci.scale(c) + cj.scale(s);
            let new_j = cj.scale(c) - ci.scale(s);
            let mut rot = *r0;
            for r in 0..3 {
                rot.0[r][i] = new_i.0[r];
                rot.0[r][j] = new_j.0[r];
            }
            rot
        }
        None => r0.mul_mat(&Mat3::axis_angle(a, s, c)),
    }
}

/// The rotation of the unit quaternion `[x, y, z, w]` (Hamilton, as Eigen and Pinocchio):
/// polynomial, exact for a unit quaternion (normalise first: the checked entry points do).
#[inline]
pub fn quaternion_rotation<S: crate::Scalar>(quat: [S; 4]) -> Mat3<S> {
    let [x, y, z, w] = quat;
    let two = S::from_f64(2.0);
    let one = S::one();
    let (tx, ty, tz) = (x * two, y * two, z * two);
    let (twx, twy, twz) = (tx * w, ty * w, tz * w);
    let (txx, txy, txz) = (tx * x, ty * x, tz * x);
    let (tyy, tyz, tzz) = (ty * y, tz * y, tz * z);
    Mat3([
        [one - (tyy + tzz), txy - twz, txz + twy],
        [txy + twz, one - (txx + tzz), tyz - twx],
        [txz - twy, tyz + twx, one - (txx + tyy)],
    ])
}
