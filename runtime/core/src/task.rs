//! Task rows for floating-base robots: a link's pose following a reference, as a
//! [`Constraint`] (`A q̈ = b` with `Φ`, `Φ̇`), on any model (free-flyer roots included).
//!
//! [`FramePoseTask`]: the point `offset` of a link follows a position `p_d(t)` and the link
//! an orientation `R_d(t) = R_z(yaw) R_y(pitch) R_x(roll)` (URDF's roll–pitch–yaw), both
//! given as the reference signals `x, y, z, roll, pitch, yaw` (value and two time
//! derivatives at every call, e.g. from a spline). Six holonomic rows, root-frame axes:
//!
//! ```text
//! Φ = [p − p_d;  R_d log(R_dᵀ R)],   Φ̇ = J q̇ − [ṗ_d; ω_d],   A = J,   b = [p̈_d; ω̇_d] − J̇ q̇
//! ```
//!
//! with `J` the point's `LOCAL_WORLD_ALIGNED` Jacobian and `ω_d = E(rpy) rpẏ`, `ω̇_d = E ṙpÿ +
//! Ė rpẏ`, `E = [R_z R_y e_x, R_z e_y, e_z]`. As for a flat contact, the orientation rows'
//! `Φ̇` is the rate of the rotation error to first order (exact on the task, `Φ = 0`).
//! A subset of the rows (e.g. only the height and the attitude) is [`FramePoseTask::select_rows`].
//!
//! [`CenterOfMassTask`]: the centre of mass following `com_x, com_y, com_z` (three rows).

use crate::constraint::{
    check_result, check_state, check_terms, Constraint, ConstraintDerivatives, ConstraintState,
    ConstraintTerms,
};
use crate::contact::{no_derivatives, rotation_log, PointKinematics};
use crate::error::DynamicsError;
use crate::model::Model;
use nalgebra::{Matrix3, Vector3};

/// The reference components of a [`FramePoseTask`], in order.
pub const POSE_SIGNALS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// A link's pose following a reference (see the module docs).
#[derive(Clone, Debug)]
pub struct FramePoseTask {
    name: String,
    kinematics: PointKinematics,
    frame: usize,
    offset: [f64; 3],
    rows: Vec<usize>,
}

/// `R_z(yaw) R_y(pitch) R_x(roll)`.
pub fn rpy_rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw).matrix()
}

/// The angular velocity and acceleration (root-frame axes) of `R_z(yaw) R_y(pitch) R_x(roll)`
/// moving with `rpy`, `rpy_d`, `rpy_dd`.
pub fn rpy_angular_motion(
    rpy: [f64; 3],
    rpy_d: [f64; 3],
    rpy_dd: [f64; 3],
) -> (Vector3<f64>, Vector3<f64>) {
    let (p, y) = (rpy[1], rpy[2]);
    let (pd, yd) = (rpy_d[1], rpy_d[2]);
    let (sp, cp, sy, cy) = (p.sin(), p.cos(), y.sin(), y.cos());
    let e = [
        Vector3::new(cy * cp, sy * cp, -sp),
        Vector3::new(-sy, cy, 0.0),
        Vector3::z(),
    ];
    let e_dot = [
        Vector3::new(
            -sy * cp * yd - cy * sp * pd,
            cy * cp * yd - sy * sp * pd,
            -cp * pd,
        ),
        Vector3::new(-cy * yd, -sy * yd, 0.0),
        Vector3::zeros(),
    ];
    let mut w = Vector3::zeros();
    let mut wd = Vector3::zeros();
    for k in 0..3 {
        w += e[k] * rpy_d[k];
        wd += e[k] * rpy_dd[k] + e_dot[k] * rpy_d[k];
    }
    (w, wd)
}

impl FramePoseTask {
    /// The pose of the point `offset` (link coordinates) of `link`, all six rows. Errs on an
    /// unknown link (listing the links) or a non-finite offset.
    pub fn new(
        name: &str,
        model: &Model,
        link: &str,
        offset: [f64; 3],
    ) -> Result<Self, DynamicsError> {
        let kinematics = PointKinematics::new(model);
        let frame = kinematics.frame("task", link)?;
        crate::dynamics::check_input("offset", &offset, 3)?;
        Ok(FramePoseTask {
            name: name.to_string(),
            kinematics,
            frame,
            offset,
            rows: (0..6).collect(),
        })
    }

    /// Evaluate the rows from a generated [`LinkMotionKernel`] of this robot that has the
    /// task's link, instead of the generic kinematics. Errs if the kernel lacks the link or
    /// is not this model's.
    ///
    /// [`LinkMotionKernel`]: crate::contact::LinkMotionKernel
    pub fn with_link_motion(
        mut self,
        kernel: crate::contact::LinkMotionKernel,
    ) -> Result<Self, DynamicsError> {
        self.kinematics.attach(kernel, &[self.frame])?;
        Ok(self)
    }

    /// Keep only the rows `keep` (indices into `x, y, z, roll, pitch, yaw`'s rows, in
    /// order); errs on an index ≥ 6, a repeated one, or none.
    pub fn select_rows(mut self, keep: &[usize]) -> Result<Self, DynamicsError> {
        self.rows = checked_rows(keep, 6)?;
        Ok(self)
    }
}

impl Constraint for FramePoseTask {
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
        self.rows.len()
    }
    fn holonomic_rows(&self) -> usize {
        self.rows.len()
    }
    fn parameter_count(&self) -> usize {
        0
    }
    fn parameter_name(&self, _i: usize) -> &str {
        ""
    }
    fn reference_count(&self) -> usize {
        6
    }
    fn reference_name(&self, i: usize) -> &str {
        POSE_SIGNALS[i]
    }
    fn evaluate(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintTerms<'_>,
    ) -> Result<(), DynamicsError> {
        check_state(self, state)?;
        check_terms(self, out)?;
        self.kinematics.motion(state.q, state.qd)?;
        let point = self.kinematics.point(self.frame, self.offset)?;
        let (p, r, bias) = (point.position, point.rotation, point.bias);
        let (s, sd, sdd) = (state.reference, state.reference_d, state.reference_dd);
        let rd = rpy_rotation(s[3], s[4], s[5]);
        let (w_d, wd_d) = rpy_angular_motion(
            [s[3], s[4], s[5]],
            [sd[3], sd[4], sd[5]],
            [sdd[3], sdd[4], sdd[5]],
        );
        let e = rd * rotation_log(&(rd.transpose() * r));
        let phi = [p.x - s[0], p.y - s[1], p.z - s[2], e.x, e.y, e.z];
        let target_rate = [sd[0], sd[1], sd[2], w_d.x, w_d.y, w_d.z];
        let target_acc = [sdd[0], sdd[1], sdd[2], wd_d.x, wd_d.y, wd_d.z];
        let m = self.rows.len();
        for (row, &k) in self.rows.iter().enumerate() {
            let rate = self.kinematics.write_row(k, out.a, row, m, state.qd);
            out.b[row] = target_acc[k] - bias[k];
            out.phi[row] = phi[k];
            out.phi_dot[row] = rate - target_rate[k];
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
        Err(no_derivatives("FramePoseTask"))
    }
}

/// The reference components of a [`CenterOfMassTask`], in order.
pub const COM_SIGNALS: [&str; 3] = ["com_x", "com_y", "com_z"];

/// The centre of mass following a reference (`com_x, com_y, com_z`, root-frame axes): three
/// holonomic rows `Φ = c − c_d`, `Φ̇ = J_c q̇ − ċ_d`, `A = J_c`, `b = c̈_d − J̇_c q̇`, on any
/// model (free-flyer roots included); [`CenterOfMassTask::select_rows`] keeps some of them
/// (e.g. only the horizontal ones).
#[derive(Clone, Debug)]
pub struct CenterOfMassTask {
    name: String,
    kinematics: PointKinematics,
    rows: Vec<usize>,
}

impl CenterOfMassTask {
    /// All three rows; errs on a model without moving mass.
    pub fn new(name: &str, model: &Model) -> Result<Self, DynamicsError> {
        let mut kinematics = PointKinematics::new(model);
        // Fails here, not at the first evaluation, on a model without moving mass.
        let neutral = crate::configuration::neutral(model);
        kinematics.center_of_mass(&neutral, &vec![0.0; model.nv()])?;
        Ok(CenterOfMassTask {
            name: name.to_string(),
            kinematics,
            rows: vec![0, 1, 2],
        })
    }

    /// Keep only the rows `keep` (increasing indices below 3).
    pub fn select_rows(mut self, keep: &[usize]) -> Result<Self, DynamicsError> {
        self.rows = checked_rows(keep, 3)?;
        Ok(self)
    }
}

/// `keep` as increasing indices below `count`, or the error naming it.
fn checked_rows(keep: &[usize], count: usize) -> Result<Vec<usize>, DynamicsError> {
    let ordered = keep.windows(2).all(|w| w[0] < w[1]);
    if keep.is_empty() || !ordered || keep.iter().any(|&k| k >= count) {
        return Err(DynamicsError::InvalidArgument {
            name: "task rows",
            reason: format!("must be increasing indices below {count}, got {keep:?}"),
        });
    }
    Ok(keep.to_vec())
}

impl Constraint for CenterOfMassTask {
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
        self.rows.len()
    }
    fn holonomic_rows(&self) -> usize {
        self.rows.len()
    }
    fn parameter_count(&self) -> usize {
        0
    }
    fn parameter_name(&self, _i: usize) -> &str {
        ""
    }
    fn reference_count(&self) -> usize {
        3
    }
    fn reference_name(&self, i: usize) -> &str {
        COM_SIGNALS[i]
    }
    fn evaluate(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintTerms<'_>,
    ) -> Result<(), DynamicsError> {
        check_state(self, state)?;
        check_terms(self, out)?;
        let (com, bias) = self.kinematics.center_of_mass(state.q, state.qd)?;
        let (s, sd, sdd) = (state.reference, state.reference_d, state.reference_dd);
        let m = self.rows.len();
        for (row, &k) in self.rows.iter().enumerate() {
            let mut rate = 0.0;
            for (j, v) in state.qd.iter().enumerate() {
                let a = self.kinematics.jacobian[k + 3 * j];
                out.a[row + m * j] = a;
                rate += a * v;
            }
            out.b[row] = sdd[k] - bias[k];
            out.phi[row] = com[k] - s[k];
            out.phi_dot[row] = rate - sd[k];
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
        Err(no_derivatives("CenterOfMassTask"))
    }
}

/// Several constraint sets as one (e.g. a centre-of-mass task and a torso attitude): rows
/// of every holonomic part first, in member order, then every nonholonomic part; the
/// parameters and reference signals of the members concatenated in member order. Members
/// must share `nq` and `nv`. Allocates nothing per evaluation.
pub struct ConstraintStack {
    name: String,
    members: Vec<Box<dyn Constraint + Send>>,
    buffers: Vec<crate::constraint::ConstraintBuffers>,
    names_params: Vec<String>,
    names_refs: Vec<String>,
    holonomic: usize,
    rows: usize,
}

impl ConstraintStack {
    /// Stack `members`; errs on none or on members of different robots' sizes.
    pub fn new(
        name: &str,
        members: Vec<Box<dyn Constraint + Send>>,
    ) -> Result<Self, DynamicsError> {
        let Some(first) = members.first() else {
            return Err(DynamicsError::InvalidArgument {
                name: "constraint stack",
                reason: "needs at least one member".into(),
            });
        };
        let (nq, nv) = (first.nq(), first.nv());
        if let Some(m) = members.iter().find(|m| m.nq() != nq || m.nv() != nv) {
            return Err(DynamicsError::InvalidArgument {
                name: "constraint stack",
                reason: format!(
                    "member `{}` has nq = {}, nv = {}; `{}` has {nq}, {nv}",
                    m.name(),
                    m.nq(),
                    m.nv(),
                    first.name()
                ),
            });
        }
        let buffers = members
            .iter()
            .map(|m| crate::constraint::ConstraintBuffers::new(m.as_ref()))
            .collect();
        // Member-qualified names: `com.com_x`, `torso.roll`.
        let names_params = members
            .iter()
            .flat_map(|m| {
                (0..m.parameter_count())
                    .map(move |i| format!("{}.{}", m.name(), m.parameter_name(i)))
            })
            .collect();
        let names_refs = members
            .iter()
            .flat_map(|m| {
                (0..m.reference_count())
                    .map(move |i| format!("{}.{}", m.name(), m.reference_name(i)))
            })
            .collect();
        Ok(ConstraintStack {
            name: name.to_string(),
            holonomic: members.iter().map(|m| m.holonomic_rows()).sum(),
            rows: members.iter().map(|m| m.rows()).sum(),
            members,
            buffers,
            names_params,
            names_refs,
        })
    }
}

impl Constraint for ConstraintStack {
    fn name(&self) -> &str {
        &self.name
    }
    fn nq(&self) -> usize {
        self.members[0].nq()
    }
    fn nv(&self) -> usize {
        self.members[0].nv()
    }
    fn rows(&self) -> usize {
        self.rows
    }
    fn holonomic_rows(&self) -> usize {
        self.holonomic
    }
    fn parameter_count(&self) -> usize {
        self.names_params.len()
    }
    fn parameter_name(&self, i: usize) -> &str {
        &self.names_params[i]
    }
    fn reference_count(&self) -> usize {
        self.names_refs.len()
    }
    fn reference_name(&self, i: usize) -> &str {
        &self.names_refs[i]
    }
    fn evaluate(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintTerms<'_>,
    ) -> Result<(), DynamicsError> {
        check_state(self, state)?;
        check_terms(self, out)?;
        let (n, m) = (self.nv(), self.rows);
        let (mut p, mut r) = (0, 0);
        let (mut h_row, mut k_row) = (0, self.holonomic);
        for (member, buf) in self.members.iter_mut().zip(&mut self.buffers) {
            let (pc, rc) = (member.parameter_count(), member.reference_count());
            let sub = ConstraintState {
                q: state.q,
                qd: state.qd,
                t: state.t,
                params: &state.params[p..p + pc],
                reference: &state.reference[r..r + rc],
                reference_d: &state.reference_d[r..r + rc],
                reference_dd: &state.reference_dd[r..r + rc],
            };
            member.evaluate(&sub, &mut buf.terms())?;
            let (mm, hh) = (member.rows(), member.holonomic_rows());
            for i in 0..mm {
                let row = if i < hh { h_row + i } else { k_row + i - hh };
                for j in 0..n {
                    out.a[row + m * j] = buf.a[i + mm * j];
                }
                out.b[row] = buf.b[i];
            }
            out.phi[h_row..h_row + hh].copy_from_slice(&buf.phi);
            out.phi_dot[h_row..h_row + hh].copy_from_slice(&buf.phi_dot);
            let kk = mm - hh;
            let psi_at = k_row - self.holonomic;
            out.psi[psi_at..psi_at + kk].copy_from_slice(&buf.psi);
            h_row += hh;
            k_row += kk;
            p += pc;
            r += rc;
        }
        Ok(())
    }
    fn derivatives(
        &mut self,
        _state: &ConstraintState<'_>,
        _out: &mut ConstraintDerivatives<'_>,
    ) -> Result<(), DynamicsError> {
        Err(no_derivatives("ConstraintStack"))
    }
}
