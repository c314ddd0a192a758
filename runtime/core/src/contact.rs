//! Contacts: feet (or hands) held in place as constraint rows, and the friction cones their
//! forces must stay in.
//!
//! A [`Contact`] names a link, a point on it and a kind:
//! - [`ContactKind::Point`]: the point stays where it is — 3 rows `Φ = p − p₀`, force
//!   `λ = f` (3, root-frame axes);
//! - [`ContactKind::Flat`]: a rectangular sole (the link's x–y plane at the point, normal
//!   along the link's z axis, half-lengths along x and y) that neither slides nor turns —
//!   6 rows `Φ = [p − p₀; e]`, `e = R₀ log(R₀ᵀ R)` the rotation from the anchor (root-frame
//!   axes), wrench `λ = [f; τ]` at the point (root-frame axes).
//!
//! [`ContactSet`] evaluates the rows of several contacts through the [`Constraint`] trait
//! on any model, free-flyer roots included (`q` has the model's `nq` entries): with `J` the
//! point's `LOCAL_WORLD_ALIGNED` Jacobian (rows `[v; ω]`), `A = J` (its first three rows for
//! a point), `Φ̇ = J q̇` and `b = −J̇ q̇`, so `A q̈ = b` says the point does not accelerate.
//! The forces act as `Aᵀ λ`. For the orientation rows `Φ̇ = ω` is the rate of `e` to first
//! order in `e` (exact on the constraint, `e = 0`, where a controller keeps it).
//!
//! Friction ([`FrictionCone`]) is linearised into homogeneous inequalities `G λ ≤ 0`:
//! - a point: the pyramid with `k` faces inscribed in the cone `‖f_t‖ ≤ μ f_n` about the
//!   contact normal, `dⱼ·f ≤ μ cos(π/k) n·f` with `dⱼ = cos θⱼ t₁ + sin θⱼ t₂`, `θⱼ = 2πj/k`
//!   (the normal force `n·f ≥ 0` follows from the faces: they sum to `−kμ cos(π/k) n·f`);
//! - a flat sole: the contact wrench cone of the rectangle — the wrenches at the sole's
//!   centre that four corner forces, each in the square pyramid `|f_x|, |f_y| ≤ μ̃ f_z`,
//!   `μ̃ = μ/√2` (inscribed in its cone), can produce. In the sole's frame (half-lengths `X`, `Y`) that cone is the
//!   16 inequalities of Caron, Pham and Nakamura (ICRA 2015): `|f_x|, |f_y| ≤ μ̃ f_z`, the
//!   centre of pressure in the sole, `|τ_x| ≤ Y f_z`, `|τ_y| ≤ X f_z`, and the yaw moment
//!   between `−μ̃(X+Y) f_z + |Y f_x − μ̃ τ_x| + |X f_y − μ̃ τ_y|` and
//!   `μ̃(X+Y) f_z − |Y f_x + μ̃ τ_x| − |X f_y + μ̃ τ_y|`; rotated to root-frame axes with the
//!   anchor's orientation.
//!
//! [`ContactSet::friction_margin`] is the smallest `−Gᵢλ / ‖Gᵢ‖` over every face: ≥ 0 when
//! every force is inside its cone, the distance (N, or N and N·m) to the nearest face.

use crate::algo::{self, JacobianFrame, Work};
use crate::configuration::checked_configuration;
use crate::constraint::{
    check_result, check_state, check_terms, Constraint, ConstraintDerivatives, ConstraintState,
    ConstraintTerms,
};
use crate::dynamics::check_input;
use crate::error::DynamicsError;
use crate::model::Model;
use crate::spatial::{Transform, Vec3};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// How a contact holds its link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactKind {
    /// A point that stays put (3 rows); its friction pyramid has `faces` faces about the
    /// root-frame direction `normal`.
    Point {
        /// The contact normal (root-frame axes; normalised), e.g. `[0, 0, 1]` on flat ground.
        normal: [f64; 3],
        /// Faces of the friction pyramid (≥ 3).
        faces: usize,
    },
    /// A rectangular sole in the link's x–y plane, normal along the link's z axis, that
    /// neither slides nor turns (6 rows).
    Flat {
        /// Half its length along the link's x axis (m).
        half_length: f64,
        /// Half its width along the link's y axis (m).
        half_width: f64,
    },
}

/// One contact: a point of a link, how it is held, and its friction coefficient.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The link (URDF name).
    pub link: String,
    /// The contact point (a point foot's centre, a sole's centre) in link coordinates.
    pub offset: [f64; 3],
    /// Point or flat.
    pub kind: ContactKind,
    /// Friction coefficient `μ` (> 0).
    pub friction: f64,
}

impl Contact {
    /// A point contact on flat ground (normal `+z`, a 4-face pyramid).
    pub fn point(link: &str, offset: [f64; 3], friction: f64) -> Contact {
        Contact {
            link: link.to_string(),
            offset,
            kind: ContactKind::Point {
                normal: [0.0, 0.0, 1.0],
                faces: 4,
            },
            friction,
        }
    }
    /// A flat rectangular sole centred at `offset` (link coordinates).
    pub fn flat(
        link: &str,
        offset: [f64; 3],
        half_length: f64,
        half_width: f64,
        friction: f64,
    ) -> Contact {
        Contact {
            link: link.to_string(),
            offset,
            kind: ContactKind::Flat {
                half_length,
                half_width,
            },
            friction,
        }
    }
    /// Its number of rows (and of force components): 3 or 6.
    pub fn rows(&self) -> usize {
        match self.kind {
            ContactKind::Point { .. } => 3,
            ContactKind::Flat { .. } => 6,
        }
    }

    fn check(&self) -> Result<(), DynamicsError> {
        let bad = |reason: String| {
            Err(DynamicsError::InvalidArgument {
                name: "contact",
                reason: format!("on `{}`: {reason}", self.link),
            })
        };
        if !(self.friction.is_finite() && self.friction > 0.0) {
            return bad(format!(
                "the friction coefficient μ must be finite and > 0, got {}",
                self.friction
            ));
        }
        if self.offset.iter().any(|x| !x.is_finite()) {
            return bad(format!("the offset {:?} is not finite", self.offset));
        }
        match self.kind {
            ContactKind::Point { normal, faces } => {
                let norm = Vector3::from(normal).norm();
                if !(norm.is_finite() && norm > 1e-9) {
                    return bad(format!("the normal {normal:?} has no direction"));
                }
                if faces < 3 {
                    return bad(format!(
                        "a friction pyramid needs at least 3 faces, got {faces}"
                    ));
                }
            }
            ContactKind::Flat {
                half_length,
                half_width,
            } => {
                for (what, v) in [("half_length", half_length), ("half_width", half_width)] {
                    if !(v.is_finite() && v > 0.0) {
                        return bad(format!("the sole's {what} must be finite and > 0, got {v}"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// A linearised friction cone `G λ ≤ 0`: `rows` faces over `dim` force components
/// (row-major `rows × dim`, root-frame axes).
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionCone {
    /// Force components (3 for a point, 6 for a flat sole).
    pub dim: usize,
    /// The faces, row-major.
    pub g: Vec<f64>,
}

impl FrictionCone {
    /// Number of faces.
    pub fn rows(&self) -> usize {
        self.g.len() / self.dim
    }

    /// The pyramid of a point contact (see the module docs) about `normal`.
    pub fn pyramid(normal: [f64; 3], friction: f64, faces: usize) -> FrictionCone {
        let n = Vector3::from(normal).normalize();
        // Any unit vector not along n, then t₁ ⟂ n and t₂ = n × t₁.
        let seed = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let t1 = (seed - n * n.dot(&seed)).normalize();
        let t2 = n.cross(&t1);
        let mu = friction * (std::f64::consts::PI / faces as f64).cos();
        let mut g = Vec::with_capacity(3 * faces);
        for j in 0..faces {
            let theta = 2.0 * std::f64::consts::PI * j as f64 / faces as f64;
            let d = t1 * theta.cos() + t2 * theta.sin() - n * mu;
            g.extend(d.iter());
        }
        FrictionCone { dim: 3, g }
    }

    /// The contact wrench cone of a rectangular sole (see the module docs), for wrenches
    /// `[f; τ]` at its centre in root-frame axes, the sole's axes being the columns of
    /// `rotation` (x along the length, z the normal).
    pub fn rectangle(
        rotation: &Matrix3<f64>,
        half_length: f64,
        half_width: f64,
        friction: f64,
    ) -> FrictionCone {
        let (x, y) = (half_length, half_width);
        let mu = friction * std::f64::consts::FRAC_1_SQRT_2;
        // Rows in the sole frame over [fx, fy, fz, τx, τy, τz].
        let mut local: Vec<[f64; 6]> = vec![
            [1.0, 0.0, -mu, 0.0, 0.0, 0.0],
            [-1.0, 0.0, -mu, 0.0, 0.0, 0.0],
            [0.0, 1.0, -mu, 0.0, 0.0, 0.0],
            [0.0, -1.0, -mu, 0.0, 0.0, 0.0],
            [0.0, 0.0, -y, 1.0, 0.0, 0.0],
            [0.0, 0.0, -y, -1.0, 0.0, 0.0],
            [0.0, 0.0, -x, 0.0, 1.0, 0.0],
            [0.0, 0.0, -x, 0.0, -1.0, 0.0],
        ];
        for s1 in [1.0, -1.0] {
            for s2 in [1.0, -1.0] {
                // τ_z ≥ −μ̃(X+Y) f_z + |Y f_x − μ̃ τ_x| + |X f_y − μ̃ τ_y|
                local.push([s1 * y, s2 * x, -mu * (x + y), -s1 * mu, -s2 * mu, -1.0]);
                // τ_z ≤ μ̃(X+Y) f_z − |Y f_x + μ̃ τ_x| − |X f_y + μ̃ τ_y|
                local.push([s1 * y, s2 * x, -mu * (x + y), s1 * mu, s2 * mu, 1.0]);
            }
        }
        // λ_sole = blockdiag(Rᵀ, Rᵀ) λ, so G = G_sole blockdiag(Rᵀ, Rᵀ).
        let mut g = Vec::with_capacity(6 * local.len());
        for row in &local {
            let f = rotation * Vector3::new(row[0], row[1], row[2]);
            let t = rotation * Vector3::new(row[3], row[4], row[5]);
            g.extend(f.iter().chain(t.iter()));
        }
        FrictionCone { dim: 6, g }
    }

    /// The smallest `−Gᵢλ / ‖Gᵢ‖` over the faces (≥ 0: `λ` is inside).
    pub fn margin(&self, lambda: &[f64]) -> f64 {
        self.g
            .chunks(self.dim)
            .map(|row| {
                let dot: f64 = row.iter().zip(lambda).map(|(a, b)| a * b).sum();
                let norm: f64 = row.iter().map(|a| a * a).sum::<f64>().sqrt();
                -dot / norm
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// The kinematics both contact and task rows read: a model's work buffers, evaluated once
/// per state, then the Jacobian, `J̇q̇` and placement of any point.
/// A generated kernel of several links' motion at `(q, q̇)` (the Builder's `link-motion`
/// kernel; a generated robot's `LINK_MOTION`): for each of `links`, its placement
/// (rotation row-major, then translation), its origin's 6×nv `LOCAL_WORLD_ALIGNED`
/// Jacobian (column-major) and `J̇ q̇`, [`link_motion_len`] scalars per link, one link after
/// the other. [`ContactSet::with_link_motion`] and [`FramePoseTask::with_link_motion`]
/// evaluate their rows from it instead of the generic kinematics.
///
/// [`FramePoseTask::with_link_motion`]: crate::task::FramePoseTask::with_link_motion
#[derive(Clone, Copy, Debug)]
pub struct LinkMotionKernel {
    /// The links, in output order.
    pub links: &'static [&'static str],
    /// The robot's configuration entries.
    pub nq: usize,
    /// The robot's velocity entries.
    pub nv: usize,
    /// `(q, q̇, out)`: checks `q` (length, finiteness, unit quaternions) and `q̇`, then
    /// writes every link's motion into `out` (`links.len() · link_motion_len(nv)`).
    pub evaluate: LinkMotionFn,
}

/// The signature of [`LinkMotionKernel::evaluate`]: `(q, q̇, out)`.
pub type LinkMotionFn = fn(&[f64], &[f64], &mut [f64]) -> Result<(), DynamicsError>;

/// Scalars per link in a [`LinkMotionKernel`]'s output: placement (12), Jacobian (6·nv),
/// `J̇ q̇` (6).
pub const fn link_motion_len(nv: usize) -> usize {
    18 + 6 * nv
}

/// A [`LinkMotionKernel`] attached to a [`PointKinematics`]: its output and `q̇` of the last
/// evaluation, and each model frame's link in it.
#[derive(Clone, Debug)]
struct GeneratedMotion {
    kernel: LinkMotionKernel,
    out: Vec<f64>,
    qd: Vec<f64>,
    /// `slot[frame]`: the frame's index in `kernel.links`.
    slot: Vec<Option<usize>>,
}

#[derive(Clone, Debug)]
pub(crate) struct PointKinematics {
    pub(crate) model: Model,
    work: Work<f64>,
    q_unit: Vec<f64>,
    /// The last point's 6×nv `LOCAL_WORLD_ALIGNED` Jacobian.
    pub(crate) jacobian: Vec<f64>,
    generated: Option<GeneratedMotion>,
}

/// What [`PointKinematics::point`] returns besides the Jacobian.
pub(crate) struct PointMotion {
    /// `J̇q̇` (`[a; α]`, root-frame axes).
    pub(crate) bias: [f64; 6],
    /// The point's position.
    pub(crate) position: Vector3<f64>,
    /// The link's rotation.
    pub(crate) rotation: Matrix3<f64>,
}

impl PointKinematics {
    pub(crate) fn new(model: &Model) -> Self {
        PointKinematics {
            work: Work::new(model),
            q_unit: vec![0.0; model.nq()],
            jacobian: vec![0.0; 6 * model.nv()],
            model: model.clone(),
            generated: None,
        }
    }

    /// Evaluate `frames` (model frame indices) from `kernel` from now on. Errs, naming the
    /// input, on a kernel of another robot's size, a frame the kernel does not have, or a
    /// kernel whose motion differs from this model's at a random state (generated from
    /// another model).
    pub(crate) fn attach(
        &mut self,
        kernel: LinkMotionKernel,
        frames: &[usize],
    ) -> Result<(), DynamicsError> {
        self.generated = None;
        let (nq, nv) = (self.model.nq(), self.model.nv());
        if kernel.nq != nq || kernel.nv != nv {
            return Err(DynamicsError::InvalidArgument {
                name: "link motion kernel",
                reason: format!(
                    "generated for nq = {}, nv = {}; the model has nq = {nq}, nv = {nv}",
                    kernel.nq, kernel.nv
                ),
            });
        }
        let mut slot = vec![None; self.model.frames().len()];
        for &f in frames {
            let name = &self.model.frames()[f].name;
            let Some(k) = kernel.links.iter().position(|l| l == name) else {
                return Err(DynamicsError::InvalidArgument {
                    name: "link motion kernel",
                    reason: format!(
                        "has no link `{name}` (its links: {})",
                        kernel.links.join(", ")
                    ),
                });
            };
            slot[f] = Some(k);
        }
        // The kernel must be this model's: compare it with the generic kinematics once.
        let mut rng = crate::random::SplitMix64::new(0x6c69_6e6b);
        let q = crate::configuration::random_configuration(&self.model, &mut rng);
        let qd = rng.vector(nv, 1.0);
        let generic = self.motions_of(frames, &q, &qd)?;
        self.generated = Some(GeneratedMotion {
            out: vec![0.0; kernel.links.len() * link_motion_len(nv)],
            qd: vec![0.0; nv],
            kernel,
            slot,
        });
        let ours = self.motions_of(frames, &q, &qd)?;
        let scale = generic.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        if let Some(i) = (0..generic.len()).find(|&i| (generic[i] - ours[i]).abs() > 1e-9 * scale) {
            self.generated = None;
            return Err(DynamicsError::InvalidArgument {
                name: "link motion kernel",
                reason: format!(
                    "its motion of `{}` differs from the model's (entry {}: {} against {}): \
                     generated from another model",
                    self.model.frames()[frames[i / link_motion_len(nv)]].name,
                    i % link_motion_len(nv),
                    ours[i],
                    generic[i]
                ),
            });
        }
        Ok(())
    }

    /// The frame of `link`, or an error naming it and listing the links (`what`: the input).
    pub(crate) fn frame(&self, what: &'static str, link: &str) -> Result<usize, DynamicsError> {
        self.model.frame_index(link).ok_or_else(|| {
            let links: Vec<&str> = self
                .model
                .frames()
                .iter()
                .map(|f| f.name.as_str())
                .collect();
            DynamicsError::InvalidArgument {
                name: what,
                reason: format!("unknown link `{link}` (links: {})", links.join(", ")),
            }
        })
    }

    /// Each frame's rotation (row-major), position, Jacobian and `J̇q̇` at `(q, q̇)`, one
    /// after the other (the layout of a [`LinkMotionKernel`]'s output).
    fn motions_of(
        &mut self,
        frames: &[usize],
        q: &[f64],
        qd: &[f64],
    ) -> Result<Vec<f64>, DynamicsError> {
        self.motion(q, qd)?;
        let mut out = Vec::with_capacity(frames.len() * link_motion_len(self.model.nv()));
        for &f in frames {
            let point = self.point(f, [0.0; 3])?;
            out.extend(point.rotation.transpose().iter());
            out.extend(point.position.iter());
            out.extend(&self.jacobian);
            out.extend(point.bias);
        }
        Ok(out)
    }

    /// Placements only (anchoring).
    pub(crate) fn placements(&mut self, q: &[f64]) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        algo::forward_kinematics(&self.model, &mut self.work, q)
    }

    /// Placements, velocities and bias accelerations at `(q, q̇)` (from the attached
    /// kernel, if any).
    pub(crate) fn motion(&mut self, q: &[f64], qd: &[f64]) -> Result<(), DynamicsError> {
        if let Some(g) = &mut self.generated {
            (g.kernel.evaluate)(q, qd, &mut g.out)?;
            g.qd.copy_from_slice(qd);
            return Ok(());
        }
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        algo::motion_kinematics(&self.model, &mut self.work, q, qd)
    }

    /// The centre of mass, its 3×nv Jacobian (into the first `3·nv` entries of
    /// `self.jacobian`) and `J̇_c q̇` at `(q, q̇)`.
    pub(crate) fn center_of_mass(
        &mut self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<([f64; 3], [f64; 3]), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        let n = self.model.nv();
        let com = algo::center_of_mass_jacobian(
            &self.model,
            &mut self.work,
            q,
            &mut self.jacobian[..3 * n],
        )?;
        algo::motion_kinematics(&self.model, &mut self.work, q, qd)?;
        let bias = algo::center_of_mass_classical_acceleration(&self.model, &self.work)?;
        Ok((com.0, bias.0))
    }

    /// Position and rotation of the point `offset` of `frame` (after
    /// [`PointKinematics::placements`], or a generic [`PointKinematics::motion`]).
    pub(crate) fn placement(
        &self,
        frame: usize,
        offset: [f64; 3],
    ) -> Result<(Vector3<f64>, Matrix3<f64>), DynamicsError> {
        let placement = algo::frame_placement(&self.model, &self.work, frame)?
            .compose(&Transform::from_translation(Vec3::from_f64(offset)));
        Ok((placement.translation(), placement.rotation()))
    }

    /// The point's Jacobian (into `self.jacobian`), `J̇q̇` and placement (after
    /// [`PointKinematics::motion`]).
    pub(crate) fn point(
        &mut self,
        frame: usize,
        offset: [f64; 3],
    ) -> Result<PointMotion, DynamicsError> {
        if let Some(g) = &self.generated {
            return Ok(generated_point(g, frame, offset, &mut self.jacobian));
        }
        algo::frame_jacobian(
            &self.model,
            &self.work,
            frame,
            offset,
            JacobianFrame::LocalWorldAligned,
            &mut self.jacobian,
        )?;
        let bias =
            algo::frame_classical_acceleration(&self.model, &self.work, frame, offset)?.to_array();
        let (position, rotation) = self.placement(frame, offset)?;
        Ok(PointMotion {
            bias,
            position,
            rotation,
        })
    }

    /// Write the Jacobian's row `k` into row `row` of `A` (`rows` rows, column-major) and
    /// return `J_k q̇`.
    pub(crate) fn write_row(
        &self,
        k: usize,
        a: &mut [f64],
        row: usize,
        rows: usize,
        qd: &[f64],
    ) -> f64 {
        let mut rate = 0.0;
        for (j, v) in qd.iter().enumerate() {
            let x = self.jacobian[k + 6 * j];
            a[row + rows * j] = x;
            rate += x * v;
        }
        rate
    }
}

/// The point `offset` of an attached frame from the kernel's link origin (root-frame
/// axes, `r = R·offset`): `p + r`; Jacobian columns `[v − r × ω; ω]`; `J̇q̇` `[a + α × r +
/// ω × (ω × r); α]` with `ω = J_ω q̇` (a rigid body's classical acceleration).
fn generated_point(
    g: &GeneratedMotion,
    frame: usize,
    offset: [f64; 3],
    jacobian: &mut [f64],
) -> PointMotion {
    let nv = g.kernel.nv;
    let k = g.slot[frame].expect("frames are attached before they are evaluated");
    let link = &g.out[k * link_motion_len(nv)..(k + 1) * link_motion_len(nv)];
    let rotation = Matrix3::from_row_slice(&link[..9]);
    let origin = Vector3::new(link[9], link[10], link[11]);
    jacobian.copy_from_slice(&link[12..12 + 6 * nv]);
    let mut bias = [0.0; 6];
    bias.copy_from_slice(&link[12 + 6 * nv..]);
    if offset == [0.0; 3] {
        return PointMotion {
            bias,
            position: origin,
            rotation,
        };
    }
    let r = rotation * Vector3::from(offset);
    let mut omega = Vector3::zeros();
    for (col, v) in jacobian.chunks_exact_mut(6).zip(&g.qd) {
        let w = Vector3::new(col[3], col[4], col[5]);
        omega += w * *v;
        let shift = r.cross(&w);
        for i in 0..3 {
            col[i] -= shift[i];
        }
    }
    let alpha = Vector3::new(bias[3], bias[4], bias[5]);
    let a = alpha.cross(&r) + omega.cross(&omega.cross(&r));
    for i in 0..3 {
        bias[i] += a[i];
    }
    PointMotion {
        bias,
        position: origin + r,
        rotation,
    }
}

/// The error of the derivative kernels the run-time rows do not have.
pub(crate) fn no_derivatives(robot: &'static str) -> DynamicsError {
    DynamicsError::KernelNotGenerated {
        robot,
        kernel: "constraint derivatives",
    }
}

/// One contact resolved on the model: its frame, its anchor and its cone.
#[derive(Clone, Debug)]
struct ResolvedContact {
    frame: usize,
    offset: [f64; 3],
    flat: bool,
    anchor: Vector3<f64>,
    anchor_rotation: Matrix3<f64>,
    cone: FrictionCone,
}

/// The rows of several contacts on one model (see the module docs), anchored where the
/// points are at the configuration given to [`ContactSet::new`]. Implements [`Constraint`];
/// allocates nothing per evaluation.
#[derive(Clone, Debug)]
pub struct ContactSet {
    name: String,
    kinematics: PointKinematics,
    specs: Vec<Contact>,
    contacts: Vec<ResolvedContact>,
    rows: usize,
}

impl ContactSet {
    /// Resolve `contacts` on `model` and anchor them where they are at `q` (the model's
    /// `nq` entries). Errs on an unknown link (naming it and listing the links), `μ ≤ 0`,
    /// a sole without area, a pyramid of fewer than 3 faces, no contacts, or a bad `q`.
    pub fn new(
        name: &str,
        model: &Model,
        contacts: Vec<Contact>,
        q: &[f64],
    ) -> Result<ContactSet, DynamicsError> {
        if contacts.is_empty() {
            return Err(DynamicsError::InvalidArgument {
                name: "contacts",
                reason: "a contact set needs at least one contact".into(),
            });
        }
        let kinematics = PointKinematics::new(model);
        let mut resolved = Vec::with_capacity(contacts.len());
        for c in &contacts {
            c.check()?;
            resolved.push(ResolvedContact {
                frame: kinematics.frame("contact", &c.link)?,
                offset: c.offset,
                flat: matches!(c.kind, ContactKind::Flat { .. }),
                anchor: Vector3::zeros(),
                anchor_rotation: Matrix3::identity(),
                cone: FrictionCone { dim: 3, g: vec![] },
            });
        }
        let rows = contacts.iter().map(Contact::rows).sum();
        let mut set = ContactSet {
            name: name.to_string(),
            kinematics,
            specs: contacts,
            contacts: resolved,
            rows,
        };
        set.anchor_at(q)?;
        Ok(set)
    }

    /// Evaluate the rows from a generated [`LinkMotionKernel`] of this robot (e.g.
    /// `Solo12::LINK_MOTION`) instead of the generic kinematics: the same rows, a fraction
    /// of the time. Errs if the kernel lacks one of the contacts' links or is not this
    /// model's (compared once with the generic kinematics).
    pub fn with_link_motion(mut self, kernel: LinkMotionKernel) -> Result<Self, DynamicsError> {
        let frames: Vec<usize> = self.contacts.iter().map(|c| c.frame).collect();
        self.kinematics.attach(kernel, &frames)?;
        Ok(self)
    }

    /// Move the anchors to where the contact points are at `q` (e.g. after a step).
    pub fn anchor_at(&mut self, q: &[f64]) -> Result<(), DynamicsError> {
        self.kinematics.placements(q)?;
        for (c, spec) in self.contacts.iter_mut().zip(&self.specs) {
            let (p, r) = self.kinematics.placement(c.frame, c.offset)?;
            c.anchor = p;
            c.anchor_rotation = r;
            c.cone = match spec.kind {
                ContactKind::Point { normal, faces } => {
                    FrictionCone::pyramid(normal, spec.friction, faces)
                }
                ContactKind::Flat {
                    half_length,
                    half_width,
                } => FrictionCone::rectangle(&r, half_length, half_width, spec.friction),
            };
        }
        Ok(())
    }

    /// The contacts, in row order.
    pub fn contacts(&self) -> &[Contact] {
        &self.specs
    }

    /// The rows of contact `i` (and its force components) within `A` and `λ`.
    pub fn row_range(&self, i: usize) -> std::ops::Range<usize> {
        let start: usize = self.specs[..i].iter().map(Contact::rows).sum();
        start..start + self.specs[i].rows()
    }

    /// The anchor of contact `i`: the point's position and the link's rotation at the
    /// configuration the set was anchored at.
    pub fn anchor(&self, i: usize) -> (Vector3<f64>, Matrix3<f64>) {
        (self.contacts[i].anchor, self.contacts[i].anchor_rotation)
    }

    /// The friction cone of contact `i` (root-frame axes, at its anchor).
    pub fn cone(&self, i: usize) -> &FrictionCone {
        &self.contacts[i].cone
    }

    /// Total number of cone faces.
    pub fn cone_rows(&self) -> usize {
        self.contacts.iter().map(|c| c.cone.rows()).sum()
    }

    /// The smallest friction margin over every contact's faces for the forces `λ` (all
    /// contacts, in row order): ≥ 0 when every force is inside its cone.
    pub fn friction_margin(&self, lambda: &[f64]) -> Result<f64, DynamicsError> {
        check_input("lambda", lambda, self.rows)?;
        Ok((0..self.contacts.len())
            .map(|i| self.contacts[i].cone.margin(&lambda[self.row_range(i)]))
            .fold(f64::INFINITY, f64::min))
    }

    /// Write every contact's cone faces as rows of `G` (row-major, `cone_rows() × rows()`)
    /// so that `G λ ≤ 0` is every cone at once.
    pub fn cone_matrix(&self, g: &mut [f64]) -> Result<(), DynamicsError> {
        let m = self.rows;
        crate::dynamics::check_output("G", g, self.cone_rows() * m)?;
        g.iter_mut().for_each(|x| *x = 0.0);
        let mut row = 0;
        for (i, c) in self.contacts.iter().enumerate() {
            let cols = self.row_range(i);
            for face in c.cone.g.chunks(c.cone.dim) {
                g[row * m + cols.start..row * m + cols.end].copy_from_slice(face);
                row += 1;
            }
        }
        Ok(())
    }
}

/// `log(R)` as a rotation vector, accurate near the identity (where the contact rows live:
/// `acos` of the trace loses half the digits there, the skew part does not).
pub(crate) fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let (sin, cos) = (w.norm(), 0.5 * (r.trace() - 1.0));
    let angle = sin.atan2(cos);
    if angle < 3.0 {
        // w = sin θ · axis; θ / sin θ → 1 as θ → 0.
        if sin < 1e-300 {
            w
        } else {
            w * (angle / sin)
        }
    } else {
        // Near a half turn the skew part vanishes: the symmetric part gives the axis.
        Rotation3::from_matrix_unchecked(*r).scaled_axis()
    }
}

impl Constraint for ContactSet {
    fn name(&self) -> &str {
        &self.name
    }
    fn nq(&self) -> usize {
        self.kinematics.model.nq()
    }
    fn nv(&self) -> usize {
        self.kinematics.model.nv()
    }
    fn rows(&self) -> usize {
        self.rows
    }
    fn holonomic_rows(&self) -> usize {
        self.rows
    }
    fn parameter_count(&self) -> usize {
        0
    }
    fn parameter_name(&self, _i: usize) -> &str {
        ""
    }
    fn reference_count(&self) -> usize {
        0
    }
    fn reference_name(&self, _i: usize) -> &str {
        ""
    }
    fn evaluate(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintTerms<'_>,
    ) -> Result<(), DynamicsError> {
        check_state(self, state)?;
        check_terms(self, out)?;
        self.kinematics.motion(state.q, state.qd)?;
        let mut row = 0;
        for c in &self.contacts {
            let k = if c.flat { 6 } else { 3 };
            let point = self.kinematics.point(c.frame, c.offset)?;
            let mut phi = [0.0; 6];
            phi[..3].copy_from_slice((point.position - c.anchor).as_slice());
            if c.flat {
                let relative = c.anchor_rotation.transpose() * point.rotation;
                let e = c.anchor_rotation * rotation_log(&relative);
                phi[3..].copy_from_slice(e.as_slice());
            }
            for (i, (phi_i, bias_i)) in phi.iter().zip(point.bias).enumerate().take(k) {
                out.phi_dot[row + i] =
                    self.kinematics
                        .write_row(i, out.a, row + i, self.rows, state.qd);
                out.b[row + i] = -bias_i;
                out.phi[row + i] = *phi_i;
            }
            row += k;
        }
        check_result("A", out.a)?;
        check_result("b", out.b)?;
        check_result("phi", out.phi)
    }
    fn derivatives(
        &mut self,
        _state: &ConstraintState<'_>,
        _out: &mut ConstraintDerivatives<'_>,
    ) -> Result<(), DynamicsError> {
        Err(no_derivatives("ContactSet"))
    }
}
