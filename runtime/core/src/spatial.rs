//! Small spatial-algebra types, generic over the [`Scalar`].
//!
//! Written for clarity and so that the symbolic instantiation sees every zero: there is no
//! SIMD or nalgebra here (nalgebra stays at the public API and in numeric code).
//!
//! Conventions (Pinocchio's): 6-vectors are ordered `[linear; angular]`; a [`Transform`]
//! `a_m_b` is the placement of frame `b` in frame `a` (`p_a = R p_b + t`); its `act_*`
//! methods map quantities expressed in `b` to `a`, `inv_act_*` map `a` to `b`. Motion
//! vectors are taken at the frame origin.

use crate::scalar::Scalar;
use core::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3<S>(pub [S; 3]);

/// A 3×3 matrix, row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3<S>(pub [[S; 3]; 3]);

/// A rigid transform (placement) `a_m_b`: rotation `rot` and translation `trans` of frame
/// `b` expressed in frame `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<S> {
    /// Rotation matrix of `b` in `a` (columns are `b`'s axes in `a`).
    pub rot: Mat3<S>,
    /// Origin of `b` in `a`.
    pub trans: Vec3<S>,
}

/// A spatial motion vector (twist or spatial acceleration) `[v; ω]` at the frame origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<S> {
    /// Linear part `v` (velocity of the point at the frame origin).
    pub lin: Vec3<S>,
    /// Angular part `ω`.
    pub ang: Vec3<S>,
}

/// A spatial force vector (wrench) `[f; n]`, moment `n` about the frame origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force<S> {
    /// Force `f`.
    pub lin: Vec3<S>,
    /// Moment `n` about the frame origin.
    pub ang: Vec3<S>,
}

/// Rigid-body spatial inertia in a frame, in the linear form `(m, h = m·c, I_o)`, where `c`
/// is the centre of mass and `I_o` the rotational inertia about the frame origin.
///
/// This form adds and transforms without division, so massless bodies (real URDFs have
/// them) need no special case, and it is linear in the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia<S> {
    /// Mass `m`.
    pub mass: S,
    /// First mass moment `h = m·c`.
    pub first_moment: Vec3<S>,
    /// Rotational inertia about the frame origin, `I_o = I_c − m [c]ₓ²` (symmetric).
    pub rot_inertia: Mat3<S>,
}

/// A general 6×6 matrix acting on motions and producing forces (articulated-body inertias,
/// Coriolis factors), row-major, rows/columns ordered `[linear; angular]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat6<S>(pub [[S; 6]; 6]);

// ---------------------------------------------------------------- Vec3

impl<S: Scalar> Vec3<S> {
    /// The vector `(x, y, z)`.
    #[inline(always)]
    pub fn new(x: S, y: S, z: S) -> Self {
        Vec3([x, y, z])
    }
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Vec3([S::zero(); 3])
    }
    /// Lift a numeric vector.
    #[inline(always)]
    pub fn from_f64(v: [f64; 3]) -> Self {
        Vec3([S::from_f64(v[0]), S::from_f64(v[1]), S::from_f64(v[2])])
    }
    /// `self · s`.
    #[inline(always)]
    pub fn scale(self, s: S) -> Self {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// Dot product.
    #[inline(always)]
    pub fn dot(self, o: Self) -> S {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// Cross product `self × o`.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        let [a0, a1, a2] = self.0;
        let [b0, b1, b2] = o.0;
        Vec3([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    }
}

impl<S: Scalar> Add for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl<S: Scalar> Sub for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl<S: Scalar> Neg for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl<S: Scalar> AddAssign for Vec3<S> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

// ---------------------------------------------------------------- Mat3

impl<S: Scalar> Mat3<S> {
    /// The identity.
    #[inline(always)]
    pub fn identity() -> Self {
        let (o, z) = (S::one(), S::zero());
        Mat3([[o, z, z], [z, o, z], [z, z, o]])
    }
    /// The zero matrix.
    #[inline(always)]
    pub fn zero() -> Self {
        Mat3([[S::zero(); 3]; 3])
    }
    /// Lift a numeric matrix (row-major).
    #[inline(always)]
    pub fn from_f64(m: [[f64; 3]; 3]) -> Self {
        let row = |r: [f64; 3]| [S::from_f64(r[0]), S::from_f64(r[1]), S::from_f64(r[2])];
        Mat3([row(m[0]), row(m[1]), row(m[2])])
    }
    /// The cross-product matrix `[v]ₓ` (`[v]ₓ w = v × w`).
    #[inline(always)]
    pub fn skew(v: Vec3<S>) -> Self {
        let [x, y, z] = v.0;
        let o = S::zero();
        Mat3([[o, -z, y], [z, o, -x], [-y, x, o]])
    }
    /// Row `i`.
    #[inline(always)]
    pub fn row(&self, i: usize) -> Vec3<S> {
        Vec3(self.0[i])
    }
    /// Column `j`.
    #[inline(always)]
    pub fn col(&self, j: usize) -> Vec3<S> {
        Vec3([self.0[0][j], self.0[1][j], self.0[2][j]])
    }
    /// Transpose.
    #[inline(always)]
    pub fn transpose(&self) -> Self {
        let m = &self.0;
        Mat3([
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ])
    }
    /// `self · v`.
    #[inline(always)]
    pub fn mul_vec(&self, v: Vec3<S>) -> Vec3<S> {
        Vec3([self.row(0).dot(v), self.row(1).dot(v), self.row(2).dot(v)])
    }
    /// `selfᵀ · v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: Vec3<S>) -> Vec3<S> {
        Vec3([self.col(0).dot(v), self.col(1).dot(v), self.col(2).dot(v)])
    }
    /// `self · o`.
    #[inline(always)]
    pub fn mul_mat(&self, o: &Self) -> Self {
        let c = [o.col(0), o.col(1), o.col(2)];
        Mat3(core::array::from_fn(|i| {
            let r = self.row(i);
            [r.dot(c[0]), r.dot(c[1]), r.dot(c[2])]
        }))
    }
    /// `self · oᵀ`.
    #[inline(always)]
    pub fn mul_tr(&self, o: &Self) -> Self {
        Mat3(core::array::from_fn(|i| {
            let r = self.row(i);
            [r.dot(o.row(0)), r.dot(o.row(1)), r.dot(o.row(2))]
        }))
    }
    /// `selfᵀ · o`.
    #[inline(always)]
    pub fn tr_mul(&self, o: &Self) -> Self {
        Mat3(core::array::from_fn(|i| {
            let c = self.col(i);
            [c.dot(o.col(0)), c.dot(o.col(1)), c.dot(o.col(2))]
        }))
    }
    /// `R · self · Rᵀ` for a symmetric `self`: computes the upper triangle and mirrors it,
    /// so each distinct entry is one expression.
    #[inline(always)]
    pub fn congruence_sym(&self, r: &Mat3<S>) -> Self {
        let rs = r.mul_mat(self);
        let mut out = Mat3::zero();
        for i in 0..3 {
            for j in i..3 {
                let v = rs.row(i).dot(r.row(j));
                out.0[i][j] = v;
                out.0[j][i] = v;
            }
        }
        out
    }
    /// `self · s`.
    #[inline(always)]
    pub fn scale(&self, s: S) -> Self {
        let row = |r: [S; 3]| [r[0] * s, r[1] * s, r[2] * s];
        Mat3([row(self.0[0]), row(self.0[1]), row(self.0[2])])
    }
    /// Outer product `a bᵀ`.
    #[inline(always)]
    pub fn outer(a: Vec3<S>, b: Vec3<S>) -> Self {
        Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| a.0[i] * b.0[j])
        }))
    }
    /// `self + s·I`.
    #[inline(always)]
    pub fn add_diag(&self, s: S) -> Self {
        let mut m = *self;
        for i in 0..3 {
            m.0[i][i] += s;
        }
        m
    }
    /// Rotation by `angle` (given by its sine and cosine) about a constant unit `axis`
    /// (Rodrigues: `cos·I + (1 − cos)·a aᵀ + sin·[a]ₓ`).
    #[inline(always)]
    pub fn axis_angle(axis: [f64; 3], sin: S, cos: S) -> Self {
        let a = Vec3::<S>::from_f64(axis);
        let one_minus_cos = S::one() - cos;
        Mat3::outer(a, a)
            .scale(one_minus_cos)
            .add_diag(cos)
            .add(&Mat3::skew(a).scale(sin))
    }
    /// Entry-wise sum.
    #[inline(always)]
    #[allow(clippy::should_implement_trait)]
    pub fn add(&self, o: &Self) -> Self {
        Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| self.0[i][j] + o.0[i][j])
        }))
    }
    /// Entry-wise difference.
    #[inline(always)]
    #[allow(clippy::should_implement_trait)]
    pub fn sub(&self, o: &Self) -> Self {
        Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| self.0[i][j] - o.0[i][j])
        }))
    }
}

// ---------------------------------------------------------------- Transform

impl<S: Scalar> Transform<S> {
    /// The identity placement.
    #[inline(always)]
    pub fn identity() -> Self {
        Transform {
            rot: Mat3::identity(),
            trans: Vec3::zero(),
        }
    }
    /// Lift a numeric transform.
    #[inline(always)]
    pub fn from_f64(t: &Transform<f64>) -> Self {
        Transform {
            rot: Mat3::from_f64(t.rot.0),
            trans: Vec3::from_f64(t.trans.0),
        }
    }
    /// A pure translation.
    #[inline(always)]
    pub fn from_translation(t: Vec3<S>) -> Self {
        Transform {
            rot: Mat3::identity(),
            trans: t,
        }
    }
    /// `self ∘ o`: with `self = a_m_b` and `o = b_m_c`, returns `a_m_c`.
    #[inline(always)]
    pub fn compose(&self, o: &Self) -> Self {
        Transform {
            rot: self.rot.mul_mat(&o.rot),
            trans: self.rot.mul_vec(o.trans) + self.trans,
        }
    }
    /// The inverse placement `b_m_a`.
    #[inline(always)]
    pub fn inverse(&self) -> Self {
        let rt = self.rot.transpose();
        Transform {
            rot: rt,
            trans: -rt.mul_vec(self.trans),
        }
    }
    /// A point given in `b`, expressed in `a`.
    #[inline(always)]
    pub fn act_point(&self, p: Vec3<S>) -> Vec3<S> {
        self.rot.mul_vec(p) + self.trans
    }
    /// A motion given in `b`, expressed in `a`.
    #[inline(always)]
    pub fn act_motion(&self, m: &Motion<S>) -> Motion<S> {
        let ang = self.rot.mul_vec(m.ang);
        Motion {
            lin: self.rot.mul_vec(m.lin) + self.trans.cross(ang),
            ang,
        }
    }
    /// A motion given in `a`, expressed in `b`.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion<S>) -> Motion<S> {
        Motion {
            lin: self.rot.tr_mul_vec(m.lin - self.trans.cross(m.ang)),
            ang: self.rot.tr_mul_vec(m.ang),
        }
    }
    /// A force given in `b`, expressed in `a`.
    #[inline(always)]
    pub fn act_force(&self, f: &Force<S>) -> Force<S> {
        let lin = self.rot.mul_vec(f.lin);
        Force {
            lin,
            ang: self.rot.mul_vec(f.ang) + self.trans.cross(lin),
        }
    }
    /// A force given in `a`, expressed in `b`.
    #[inline(always)]
    pub fn inv_act_force(&self, f: &Force<S>) -> Force<S> {
        Force {
            lin: self.rot.tr_mul_vec(f.lin),
            ang: self.rot.tr_mul_vec(f.ang - self.trans.cross(f.lin)),
        }
    }
    /// A rigid-body inertia given in `b`, expressed in `a`.
    #[inline(always)]
    pub fn act_inertia(&self, i: &Inertia<S>) -> Inertia<S> {
        let t = self.trans;
        let rh = self.rot.mul_vec(i.first_moment);
        // I_o' = R I_o Rᵀ − ([Rh]ₓ[t]ₓ + [t]ₓ[Rh]ₓ) − m [t]ₓ²,
        // with [a]ₓ[b]ₓ = b aᵀ − (a·b) I.
        let cross_terms = Mat3::outer(t, rh)
            .add(&Mat3::outer(rh, t))
            .add_diag(-(rh.dot(t) + rh.dot(t)));
        let tt = Mat3::outer(t, t).add_diag(-t.dot(t)).scale(i.mass);
        Inertia {
            mass: i.mass,
            first_moment: rh + t.scale(i.mass),
            rot_inertia: i
                .rot_inertia
                .congruence_sym(&self.rot)
                .sub(&cross_terms)
                .sub(&tt),
        }
    }
    /// A 6×6 motion-to-force matrix given in `b`, expressed in `a` (`X* I X⁻¹`).
    pub fn act_mat6(&self, m: &Mat6<S>) -> Mat6<S> {
        let (a, b, c) = m.blocks();
        let r = &self.rot;
        let ar = r.mul_mat(&a).mul_tr(r);
        let br = r.mul_mat(&b).mul_tr(r);
        let bt_r = r.mul_mat(&m.block(1, 0)).mul_tr(r);
        let cr = r.mul_mat(&c).mul_tr(r);
        let t = Mat3::skew(self.trans);
        let a2 = ar;
        let b2 = br.sub(&ar.mul_mat(&t));
        let bt2 = bt_r.add(&t.mul_mat(&ar));
        let c2 = cr
            .sub(&bt_r.mul_mat(&t))
            .add(&t.mul_mat(&br))
            .sub(&t.mul_mat(&ar).mul_mat(&t));
        Mat6::from_blocks(&a2, &b2, &bt2, &c2)
    }
}

impl Transform<f64> {
    /// The translation (position of the frame's origin) as an nalgebra vector.
    pub fn translation(&self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::from(self.trans.0)
    }
    /// The rotation (columns: the frame's axes) as an nalgebra matrix.
    pub fn rotation(&self) -> nalgebra::Matrix3<f64> {
        let r = &self.rot.0;
        nalgebra::Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        )
    }
    /// The URDF origin `xyz`, `rpy`: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        let rot = Mat3([
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]);
        Transform {
            rot,
            trans: Vec3(xyz),
        }
    }
    /// Replace entries within `tol` of 0 or ±1 by exactly 0 or ±1 (e.g. `cos(π/2) =
    /// 6.1e-17`), so the code generator sees the structural zeros of real URDFs.
    pub fn snapped(&self, tol: f64) -> Self {
        let snap = |x: f64| {
            for c in [0.0, 1.0, -1.0] {
                if (x - c).abs() <= tol {
                    return c;
                }
            }
            x
        };
        Transform {
            rot: Mat3(self.rot.0.map(|r| r.map(snap))),
            trans: Vec3(self.trans.0.map(snap)),
        }
    }
    /// The 12 numbers: rotation row-major, then translation (the layout generated
    /// kinematics kernels and the reference data use).
    pub fn to_array(&self) -> [f64; 12] {
        let (r, t) = (&self.rot.0, &self.trans.0);
        [
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2], t[0],
            t[1], t[2],
        ]
    }
    /// The inverse of [`Transform::to_array`].
    pub fn from_array(x: [f64; 12]) -> Self {
        Transform {
            rot: Mat3([[x[0], x[1], x[2]], [x[3], x[4], x[5]], [x[6], x[7], x[8]]]),
            trans: Vec3([x[9], x[10], x[11]]),
        }
    }
    /// As a nalgebra isometry-like homogeneous 4×4 matrix.
    pub fn to_homogeneous(&self) -> nalgebra::Matrix4<f64> {
        let mut h = nalgebra::Matrix4::identity();
        for i in 0..3 {
            for j in 0..3 {
                h[(i, j)] = self.rot.0[i][j];
            }
            h[(i, 3)] = self.trans.0[i];
        }
        h
    }
}

// ---------------------------------------------------------------- Motion / Force

impl<S: Scalar> Motion<S> {
    /// The zero motion.
    #[inline(always)]
    pub fn zero() -> Self {
        Motion {
            lin: Vec3::zero(),
            ang: Vec3::zero(),
        }
    }
    /// `self · s`.
    #[inline(always)]
    pub fn scale(&self, s: S) -> Self {
        Motion {
            lin: self.lin.scale(s),
            ang: self.ang.scale(s),
        }
    }
    /// Motion cross product `self × m` (derivative of `m` in a frame moving with `self`).
    #[inline(always)]
    pub fn cross_motion(&self, m: &Motion<S>) -> Motion<S> {
        Motion {
            lin: self.ang.cross(m.lin) + self.lin.cross(m.ang),
            ang: self.ang.cross(m.ang),
        }
    }
    /// Force cross product `self ×* f`.
    #[inline(always)]
    pub fn cross_force(&self, f: &Force<S>) -> Force<S> {
        Force {
            lin: self.ang.cross(f.lin),
            ang: self.ang.cross(f.ang) + self.lin.cross(f.lin),
        }
    }
    /// Power pairing `self · f = v·f + ω·n`.
    #[inline(always)]
    pub fn dot(&self, f: &Force<S>) -> S {
        self.lin.dot(f.lin) + self.ang.dot(f.ang)
    }
    /// Entries `[v; ω]`.
    #[inline(always)]
    pub fn to_array(&self) -> [S; 6] {
        let (l, a) = (self.lin.0, self.ang.0);
        [l[0], l[1], l[2], a[0], a[1], a[2]]
    }
}

impl<S: Scalar> Add for Motion<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}
impl<S: Scalar> Sub for Motion<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Motion {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}

impl<S: Scalar> Force<S> {
    /// The zero force.
    #[inline(always)]
    pub fn zero() -> Self {
        Force {
            lin: Vec3::zero(),
            ang: Vec3::zero(),
        }
    }
    /// `self · s`.
    #[inline(always)]
    pub fn scale(&self, s: S) -> Self {
        Force {
            lin: self.lin.scale(s),
            ang: self.ang.scale(s),
        }
    }
    /// Entries `[f; n]`.
    #[inline(always)]
    pub fn to_array(&self) -> [S; 6] {
        let (l, a) = (self.lin.0, self.ang.0);
        [l[0], l[1], l[2], a[0], a[1], a[2]]
    }
    /// From entries `[f; n]`.
    #[inline(always)]
    pub fn from_array(x: [S; 6]) -> Self {
        Force {
            lin: Vec3([x[0], x[1], x[2]]),
            ang: Vec3([x[3], x[4], x[5]]),
        }
    }
}

impl<S: Scalar> Add for Force<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Force {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}
impl<S: Scalar> Sub for Force<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Force {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}
impl<S: Scalar> AddAssign for Force<S> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

// ---------------------------------------------------------------- Inertia

impl<S: Scalar> Inertia<S> {
    /// The zero inertia (a massless body).
    #[inline(always)]
    pub fn zero() -> Self {
        Inertia {
            mass: S::zero(),
            first_moment: Vec3::zero(),
            rot_inertia: Mat3::zero(),
        }
    }
    /// Lift a numeric inertia.
    #[inline(always)]
    pub fn from_f64(i: &Inertia<f64>) -> Self {
        Inertia {
            mass: S::from_f64(i.mass),
            first_moment: Vec3::from_f64(i.first_moment.0),
            rot_inertia: Mat3::from_f64(i.rot_inertia.0),
        }
    }
    /// From mass `m`, centre of mass `c` and rotational inertia `i_c` about the centre of mass.
    pub fn from_mass_com(m: S, c: Vec3<S>, i_c: &Mat3<S>) -> Self {
        // I_o = I_c + m (|c|² I − c cᵀ)
        let parallel = Mat3::outer(c, c).scale(-m).add_diag(m * c.dot(c));
        Inertia {
            mass: m,
            first_moment: c.scale(m),
            rot_inertia: i_c.add(&parallel),
        }
    }
    /// Spatial momentum `I · v`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion<S>) -> Force<S> {
        let h = self.first_moment;
        Force {
            lin: v.lin.scale(self.mass) - h.cross(v.ang),
            ang: self.rot_inertia.mul_vec(v.ang) + h.cross(v.lin),
        }
    }
    /// Sum of two inertias in the same frame.
    #[inline(always)]
    #[allow(clippy::should_implement_trait)]
    pub fn add(&self, o: &Self) -> Self {
        Inertia {
            mass: self.mass + o.mass,
            first_moment: self.first_moment + o.first_moment,
            rot_inertia: self.rot_inertia.add(&o.rot_inertia),
        }
    }
    /// The rate of change `İ = v×* I − I v×` of this inertia (given in a fixed frame) for a
    /// body moving with twist `v` (same frame). It has the inertia form with zero mass:
    /// `ḣ = m v_lin + ω × h`, `İ_o = [ω]ₓ I_o − I_o [ω]ₓ + 2 (h·v_lin) 1 − v_lin hᵀ − h v_linᵀ`
    /// (the second moment of mass points moving at `v_lin + ω × r`).
    #[inline(always)]
    pub fn rate(&self, v: &Motion<S>) -> Inertia<S> {
        let (w, u, h) = (v.ang, v.lin, self.first_moment);
        // [ω]ₓ I_o − I_o [ω]ₓ = K + Kᵀ with K = [ω]ₓ I_o (I_o symmetric), column by column
        // as ω × (column of I_o) (no products with the zeros of [ω]ₓ).
        let k = Mat3(core::array::from_fn(|j| w.cross(self.rot_inertia.col(j)).0)).transpose();
        let rot = k
            .add(&k.transpose())
            .sub(&Mat3::outer(u, h).add(&Mat3::outer(h, u)))
            .add_diag(h.dot(u) + h.dot(u));
        Inertia {
            mass: S::zero(),
            first_moment: u.scale(self.mass) + w.cross(h),
            rot_inertia: rot,
        }
    }
    /// As a 6×6 matrix `[[m I, −[h]ₓ], [[h]ₓ, I_o]]`.
    pub fn to_mat6(&self) -> Mat6<S> {
        let hx = Mat3::skew(self.first_moment);
        let mi = Mat3::<S>::identity().scale(self.mass);
        Mat6::from_blocks(&mi, &hx.scale(-S::one()), &hx, &self.rot_inertia)
    }
}

impl Inertia<f64> {
    /// Centre of mass (the origin for a massless body).
    pub fn com(&self) -> Vec3<f64> {
        if self.mass > 0.0 {
            self.first_moment.scale(1.0 / self.mass)
        } else {
            Vec3::zero()
        }
    }
    /// Rotational inertia about the centre of mass.
    pub fn rot_inertia_com(&self) -> Mat3<f64> {
        let c = self.com();
        let m = self.mass;
        self.rot_inertia
            .sub(&Mat3::outer(c, c).scale(-m).add_diag(m * c.dot(c)))
    }
}

// ---------------------------------------------------------------- Mat6

impl<S: Scalar> Mat6<S> {
    /// The zero matrix.
    #[inline(always)]
    pub fn zero() -> Self {
        Mat6([[S::zero(); 6]; 6])
    }
    /// Assemble from 3×3 blocks `[[a, b], [c, d]]`.
    pub fn from_blocks(a: &Mat3<S>, b: &Mat3<S>, c: &Mat3<S>, d: &Mat3<S>) -> Self {
        let mut m = Mat6::zero();
        for i in 0..3 {
            for j in 0..3 {
                m.0[i][j] = a.0[i][j];
                m.0[i][j + 3] = b.0[i][j];
                m.0[i + 3][j] = c.0[i][j];
                m.0[i + 3][j + 3] = d.0[i][j];
            }
        }
        m
    }
    /// Block `(bi, bj)` with `bi, bj ∈ {0, 1}`.
    pub fn block(&self, bi: usize, bj: usize) -> Mat3<S> {
        Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| self.0[3 * bi + i][3 * bj + j])
        }))
    }
    /// The blocks `(A, B, C)` of a symmetric `[[A, B], [Bᵀ, C]]`.
    pub fn blocks(&self) -> (Mat3<S>, Mat3<S>, Mat3<S>) {
        (self.block(0, 0), self.block(0, 1), self.block(1, 1))
    }
    /// `self · v`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion<S>) -> Force<S> {
        let x = v.to_array();
        Force::from_array(core::array::from_fn(|i| {
            let r = &self.0[i];
            r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + r[3] * x[3] + r[4] * x[4] + r[5] * x[5]
        }))
    }
    /// `self · o`.
    pub fn mul_mat(&self, o: &Self) -> Self {
        Mat6(core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                let mut s = self.0[i][0] * o.0[0][j];
                for k in 1..6 {
                    s += self.0[i][k] * o.0[k][j];
                }
                s
            })
        }))
    }
    /// `self − s · u uᵀ` (a rank-one downdate, as in the articulated-body algorithm).
    pub fn sub_outer(&self, u: &Force<S>, s: S) -> Self {
        let u = u.to_array();
        Mat6(core::array::from_fn(|i| {
            let ui = u[i] * s;
            core::array::from_fn(|j| self.0[i][j] - ui * u[j])
        }))
    }
    /// The matrix of `v ×` (motion cross product).
    pub fn motion_cross(v: &Motion<S>) -> Self {
        let w = Mat3::skew(v.ang);
        Mat6::from_blocks(&w, &Mat3::skew(v.lin), &Mat3::zero(), &w)
    }
    /// The matrix of `v ×*` (force cross product), `−(v ×)ᵀ`.
    pub fn force_cross(v: &Motion<S>) -> Self {
        let w = Mat3::skew(v.ang);
        Mat6::from_blocks(&w, &Mat3::zero(), &Mat3::skew(v.lin), &w)
    }
    /// The matrix of `u ↦ u ×* f` for a fixed force `f`.
    pub fn force_cross_bar(f: &Force<S>) -> Self {
        let fx = Mat3::skew(f.lin).scale(-S::one());
        Mat6::from_blocks(&Mat3::zero(), &fx, &fx, &Mat3::skew(f.ang).scale(-S::one()))
    }
    /// Entry-wise sum.
    #[allow(clippy::should_implement_trait)]
    pub fn add(&self, o: &Self) -> Self {
        Mat6(core::array::from_fn(|i| {
            core::array::from_fn(|j| self.0[i][j] + o.0[i][j])
        }))
    }
    /// Entry-wise difference.
    #[allow(clippy::should_implement_trait)]
    pub fn sub(&self, o: &Self) -> Self {
        Mat6(core::array::from_fn(|i| {
            core::array::from_fn(|j| self.0[i][j] - o.0[i][j])
        }))
    }
    /// `self · s`.
    pub fn scale(&self, s: S) -> Self {
        Mat6(self.0.map(|r| r.map(|x| x * s)))
    }
}

impl<S: Scalar> Mul<S> for Motion<S> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: S) -> Self {
        self.scale(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transform_accessors_are_nalgebra_types() {
        let x = Transform::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -0.5, 0.6]);
        assert_eq!(x.translation(), nalgebra::Vector3::new(0.1, -0.2, 0.3));
        let r = x.rotation();
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(r[(i, j)], x.rot.0[i][j]);
            }
        }
        // A point maps the same way through both.
        let p = Vec3([0.7, 0.8, -0.9]);
        let via = r * nalgebra::Vector3::from(p.0) + x.translation();
        let direct = x.act_point(p);
        assert!((via - nalgebra::Vector3::from(direct.0)).norm() < 1e-15);
    }

    #[test]
    fn inertia_rate_is_the_commutator_with_the_twist() {
        let i = Inertia::from_mass_com(
            2.5,
            Vec3([0.1, -0.3, 0.7]),
            &Mat3([[0.4, 0.05, -0.02], [0.05, 0.3, 0.01], [-0.02, 0.01, 0.2]]),
        );
        let v = Motion {
            lin: Vec3([0.3, -1.2, 0.8]),
            ang: Vec3([-0.7, 0.4, 1.1]),
        };
        let m = i.to_mat6();
        let expect = Mat6::force_cross(&v)
            .mul_mat(&m)
            .sub(&m.mul_mat(&Mat6::motion_cross(&v)));
        let got = i.rate(&v).to_mat6();
        for r in 0..6 {
            for c in 0..6 {
                assert!(
                    (got.0[r][c] - expect.0[r][c]).abs() < 1e-13,
                    "{r},{c}: {got:?} vs {expect:?}"
                );
            }
        }
    }
}
