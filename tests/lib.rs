//! Shared helpers for gendyn's cross-crate integration tests: reading the reference JSON
//! written by `tests/reference/generate.py` and mapping its joints (Pinocchio order) to
//! gendyn's coordinate order by name.

use gendyn_core::Model;
use serde::Deserialize;
use std::collections::HashMap;

/// Placement of a link in the root frame.
#[derive(Deserialize, Debug)]
pub struct Placement {
    /// Rotation, row-major.
    pub rotation: [[f64; 3]; 3],
    /// Translation.
    pub translation: [f64; 3],
}

impl Placement {
    /// Rotation row-major, then translation (`Transform::to_array`'s layout).
    pub fn to_array(&self) -> [f64; 12] {
        let (r, t) = (&self.rotation, &self.translation);
        [
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2], t[0],
            t[1], t[2],
        ]
    }
}

/// One reference state (Pinocchio joint order).
#[derive(Deserialize, Debug)]
pub struct State {
    /// Coordinates (continuous joints as one angle).
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
    /// Torques used as ABA input.
    pub tau_in: Vec<f64>,
    /// Mass matrix, row-major.
    #[serde(rename = "M")]
    pub m: Vec<Vec<f64>>,
    /// `h(q, q̇)`.
    pub h: Vec<f64>,
    /// `g(q)`.
    pub g: Vec<f64>,
    /// `RNEA(q, q̇, q̈)`.
    pub tau: Vec<f64>,
    /// `ABA(q, q̇, tau_in)`.
    pub aba: Vec<f64>,
    /// Link placements by link name.
    pub placements: HashMap<String, Placement>,
    /// Jacobians by link name, then by reference frame name (6 × nv, row-major).
    pub jacobians: HashMap<String, HashMap<String, Vec<Vec<f64>>>>,
    /// `J̇ q̇` (LOCAL_WORLD_ALIGNED, `q̈ = 0`) by link name.
    pub jdot_qd: HashMap<String, Vec<f64>>,
    /// `∂τ/∂q` at `(q, q̇, q̈)`, row-major.
    pub dtau_dq: Vec<Vec<f64>>,
    /// `∂τ/∂q̇` at `(q, q̇, q̈)`.
    pub dtau_dqd: Vec<Vec<f64>>,
    /// `∂q̈/∂q` at `(q, q̇, tau_in)`.
    pub daba_dq: Vec<Vec<f64>>,
    /// `∂q̈/∂q̇` at `(q, q̇, tau_in)`.
    pub daba_dqd: Vec<Vec<f64>>,
    /// `∂q̈/∂τ = M⁻¹`.
    pub daba_dtau: Vec<Vec<f64>>,
    /// `Σₖ ∂M/∂qₖ q̇ₖ`.
    #[serde(rename = "dM_v")]
    pub dm_v: Vec<Vec<f64>>,
}

/// A reference 6×nv Jacobian (row-major, Pinocchio column order) as column-major in
/// gendyn's column order.
pub fn jacobian_to_ours(perm: &[usize], rows: &[Vec<f64>]) -> Vec<f64> {
    assert_eq!(rows.len(), 6);
    rows_to_ours(perm, rows)
}

/// A reference m×nv matrix (row-major, Pinocchio column order) as column-major in gendyn's
/// column order.
pub fn rows_to_ours(perm: &[usize], rows: &[Vec<f64>]) -> Vec<f64> {
    let m = rows.len();
    let mut out = vec![0.0; m * perm.len()];
    for (r, row) in rows.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            out[r + m * perm[c]] = *x;
        }
    }
    out
}

/// A reference matrix (row-major, Pinocchio joint order) as column-major in gendyn's order.
pub fn matrix_to_ours(perm: &[usize], rows: &[Vec<f64>]) -> Vec<f64> {
    let n = perm.len();
    let mut out = vec![0.0; n * n];
    for (a, row) in rows.iter().enumerate() {
        for (b, x) in row.iter().enumerate() {
            out[perm[a] + n * perm[b]] = *x;
        }
    }
    out
}

/// A robot's reference file.
#[derive(Deserialize, Debug)]
pub struct Reference {
    /// Robot name.
    pub robot: String,
    /// Joint names in the file's order.
    pub joint_names: Vec<String>,
    /// Gravity used.
    pub gravity: [f64; 3],
    /// Link names with placements and Jacobians.
    pub links: Vec<String>,
    /// The states.
    pub states: Vec<State>,
}

/// Read `tests/reference/<robot>.json`.
pub fn load_reference(robot: &str) -> Reference {
    let path = format!("{}/reference/{robot}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// `perm[k]` = gendyn coordinate index of the reference's joint `k` (by name).
pub fn joint_permutation(model: &Model, reference: &Reference) -> Vec<usize> {
    permutation_by_name(model, &reference.robot, &reference.joint_names)
}

/// `perm[k]` = gendyn coordinate index of joint `names[k]`.
pub fn permutation_by_name(model: &Model, robot: &str, names: &[String]) -> Vec<usize> {
    assert_eq!(model.nv(), names.len(), "{robot}: joint count");
    names
        .iter()
        .map(|n| {
            model
                .joint_index(n)
                .unwrap_or_else(|| panic!("{robot}: joint {n} missing"))
        })
        .collect()
}

/// Reorder a reference joint vector into gendyn's order.
pub fn to_ours(perm: &[usize], x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; x.len()];
    for (k, &i) in perm.iter().enumerate() {
        out[i] = x[k];
    }
    out
}

/// The agreement norm of docs/theory.md §1: `‖x − ref‖∞ / max(1, ‖ref‖∞)`.
pub fn deviation(x: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(x.len(), reference.len());
    let diff = x
        .iter()
        .zip(reference)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    let scale = reference.iter().fold(1.0f64, |a, q| a.max(q.abs()));
    diff / scale
}

/// The tests' deterministic pseudo-random generator (the runtime's SplitMix64), so no test
/// depends on an RNG crate's version.
pub type TestRng = gendyn_core::random::SplitMix64;

/// The model and the derived set of a shipped constraint (the mimic set's text comes
/// from the URDF, as the robots' build script makes it).
pub fn shipped_constraint_set(
    c: &gendyn_robots::ShippedConstraint,
) -> (Model, gendyn_codegen::ConstraintSet) {
    let robot = gendyn_robots::by_name(c.robot).expect("shipped robot");
    let model = robot.model().expect("shipped URDF loads");
    let text = if c.expression.is_empty() {
        gendyn_codegen::constraint::mimic_constraint_text(&model).expect("mimic joints")
    } else {
        c.expression.to_string()
    };
    let set = gendyn_codegen::ConstraintSet::from_text(&model, c.name, &text)
        .unwrap_or_else(|e| panic!("{}/{}: {e}", c.robot, c.name));
    (model, set)
}

/// One state of a floating-base reference (`tests/reference/floating/*.json`): vectors in
/// Pinocchio's joint order, `q` in gendyn's per-joint layout, matrices row-major.
#[derive(Deserialize, Debug)]
pub struct FloatingState {
    /// Configuration (gendyn's layout per joint).
    pub q: Vec<f64>,
    /// Velocity.
    pub qd: Vec<f64>,
    /// Acceleration.
    pub qdd: Vec<f64>,
    /// Torques used as ABA input.
    pub tau_in: Vec<f64>,
    /// Mass matrix.
    #[serde(rename = "M")]
    pub m: Vec<Vec<f64>>,
    /// `h(q, v)`.
    pub h: Vec<f64>,
    /// `g(q)`.
    pub g: Vec<f64>,
    /// `RNEA(q, v, a)`.
    pub tau: Vec<f64>,
    /// `ABA(q, v, tau_in)`.
    pub aba: Vec<f64>,
    /// Pinocchio's Coriolis matrix.
    #[serde(rename = "C")]
    pub c: Vec<Vec<f64>>,
    /// `∂τ/∂q` (tangent space).
    pub dtau_dq: Vec<Vec<f64>>,
    /// `∂τ/∂v`.
    pub dtau_dqd: Vec<Vec<f64>>,
    /// `∂ABA/∂q` (tangent space).
    pub daba_dq: Vec<Vec<f64>>,
    /// `∂ABA/∂v`.
    pub daba_dqd: Vec<Vec<f64>>,
    /// Kinetic energy.
    pub kinetic: f64,
    /// Potential energy.
    pub potential: f64,
    /// Centre of mass (world).
    pub com: [f64; 3],
    /// Its Jacobian, 3 × nv.
    pub com_jacobian: Vec<Vec<f64>>,
    /// Centroidal momentum matrix `A_G`, 6 × nv (`[linear; angular]`, at the COM).
    pub centroidal_matrix: Vec<Vec<f64>>,
    /// Centroidal momentum `h_G = A_G v`.
    pub centroidal_momentum: Vec<f64>,
    /// The tangent step of the Lie-group checks.
    pub step: Vec<f64>,
    /// `integrate(q, step)` (gendyn's layout).
    pub integrated: Vec<f64>,
    /// `∂integrate/∂q` at `(q, step)`.
    pub integrate_dq: Vec<Vec<f64>>,
    /// `∂integrate/∂v` at `(q, step)`.
    pub integrate_dv: Vec<Vec<f64>>,
    /// Link placements by link name.
    pub placements: HashMap<String, Placement>,
    /// Jacobians by link name, then reference frame name (6 × nv).
    pub jacobians: HashMap<String, HashMap<String, Vec<Vec<f64>>>>,
}

/// A joint of a floating-base reference.
#[derive(Deserialize, Debug)]
pub struct FloatingJoint {
    /// Joint name.
    pub name: String,
    /// `free-flyer`, `spherical`, `planar`, `revolute`, `continuous` or `prismatic`.
    pub kind: String,
    /// gendyn's configuration entries.
    pub nq: usize,
    /// Velocity entries.
    pub nv: usize,
}

/// A floating-base reference file.
#[derive(Deserialize, Debug)]
pub struct FloatingReference {
    /// Name.
    pub robot: String,
    /// URDF path from the repository root.
    pub urdf: String,
    /// `fixed` or `free-flyer`.
    pub root: String,
    /// Joints made spherical (`Model::set_spherical`).
    pub spherical: Vec<String>,
    /// Totals.
    pub nq: usize,
    /// Totals.
    pub nv: usize,
    /// Joints in the file's order.
    pub joints: Vec<FloatingJoint>,
    /// Gravity.
    pub gravity: [f64; 3],
    /// Links with placements and Jacobians.
    pub links: Vec<String>,
    /// SRDF poses (gendyn's layout, the file's joint order).
    pub poses: HashMap<String, Vec<f64>>,
    /// States.
    pub states: Vec<FloatingState>,
}

impl FloatingReference {
    /// Read `tests/reference/floating/<name>.json`.
    pub fn load(name: &str) -> FloatingReference {
        let path = format!(
            "{}/reference/floating/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    /// The model the file was made from: its URDF with the given root, joints made
    /// spherical.
    pub fn model(&self) -> Model {
        let root = match self.root.as_str() {
            "free-flyer" => gendyn_core::Root::FreeFlyer,
            _ => gendyn_core::Root::Fixed,
        };
        let path = format!("{}/../{}", env!("CARGO_MANIFEST_DIR"), self.urdf);
        let mut model = Model::from_urdf_file_with_root(&path, root).expect("reference URDF loads");
        for j in &self.spherical {
            model.set_spherical(j).expect("joint can be spherical");
        }
        model
    }

    /// `(q, v)` permutations: entry `k` of the file's `q` (resp. velocity vectors) is entry
    /// `perm[k]` of gendyn's.
    pub fn permutations(&self, model: &Model) -> (Vec<usize>, Vec<usize>) {
        let (mut pq, mut pv) = (Vec::new(), Vec::new());
        for j in &self.joints {
            let i = model
                .joint_index(&j.name)
                .unwrap_or_else(|| panic!("{}: joint {} missing", self.robot, j.name));
            let ours = &model.joints()[i];
            assert_eq!(
                (ours.nq(), ours.nv()),
                (j.nq, j.nv),
                "{}: joint {}",
                self.robot,
                j.name
            );
            pq.extend(ours.q_range());
            pv.extend(ours.v_range());
        }
        (pq, pv)
    }
}

/// Solo-12 (free-flyer root) standing on its four point feet at `q` moving at `v`: the
/// dynamics, the actuation matrix, the contact rows (anchored at `q`) and a task on the
/// base's six velocity coordinates (`A_t = [I₆ 0]`), everything column-major. Shared by the
/// contact tests.
pub struct SoloStance {
    /// `nv` (18) and the actuators (12).
    pub n: usize,
    /// Actuators.
    pub p: usize,
    /// `M(q)`.
    pub m: Vec<f64>,
    /// `h(q, v)`.
    pub h: Vec<f64>,
    /// `B`, n×p.
    pub b: Vec<f64>,
    /// The four feet (12 rows).
    pub stance: gendyn_core::ContactSet,
    /// Their `A_c` (12×n) and `b_c` at `(q, v)`.
    pub a_c: Vec<f64>,
    /// `b_c`.
    pub b_c: Vec<f64>,
    /// `A_t` (6×n).
    pub a_t: Vec<f64>,
}

pub use gendyn_robots::contact_examples::SOLO12_FEET;

impl SoloStance {
    /// The stance at `(q, v)` with friction `μ` on flat ground.
    pub fn new(q: &[f64], v: &[f64], friction: f64) -> SoloStance {
        use gendyn_core::{
            Constraint, ConstraintBuffers, ConstraintState, Contact, ContactSet, Dynamics,
        };
        let model = gendyn_robots::by_name("solo12").unwrap().model().unwrap();
        let n = model.nv();
        let b = model.actuation_matrix(&[]).unwrap();
        let p = b.len() / n;
        let contacts = SOLO12_FEET
            .iter()
            .map(|f| Contact::point(f, [0.0; 3], friction))
            .collect();
        let mut stance = ContactSet::new("stance", &model, contacts, q).unwrap();
        let mut terms = ConstraintBuffers::new(&stance);
        stance
            .evaluate(&ConstraintState::new(q, v, 0.0, &[]), &mut terms.terms())
            .unwrap();
        let mut dynamics = gendyn_core::ModelDynamics::new(model);
        let (mut m, mut h) = (vec![0.0; n * n], vec![0.0; n]);
        dynamics.mass_matrix(q, &mut m).unwrap();
        dynamics.nonlinear_effects(q, v, &mut h).unwrap();
        let mut a_t = vec![0.0; 6 * n];
        for i in 0..6 {
            a_t[i + 6 * i] = 1.0;
        }
        SoloStance {
            n,
            p,
            m,
            h,
            b,
            stance,
            a_c: terms.a,
            b_c: terms.b,
            a_t,
        }
    }
}

/// A time-optimal problem as the TOPP reference files store it (`topp.json`,
/// `topp_sweep.json`; the format `gendyn topp --problem` reads): waypoints at knots, not-a-knot
/// spline, symmetric velocity and torque limits.
#[derive(Deserialize)]
pub struct ToppProblem {
    /// Waypoints, one per knot, in the robot's coordinate order.
    pub waypoints: Vec<Vec<f64>>,
    /// The knots.
    pub ss_waypoints: Vec<f64>,
    /// Velocity limit per joint.
    pub velocity_limit: Vec<f64>,
    /// Torque limit per joint.
    pub torque_limit: Vec<f64>,
}

impl ToppProblem {
    /// The not-a-knot spline through the waypoints (scipy's and toppra's).
    pub fn spline(&self) -> gendyn_planning::path::CubicSpline {
        use gendyn_planning::path::{CubicSpline, SplineEnd};
        CubicSpline::new(&self.ss_waypoints, &self.waypoints, SplineEnd::NotAKnot).unwrap()
    }

    /// The limits, symmetric.
    pub fn limits(&self) -> gendyn_planning::topp::ToppLimits {
        use gendyn_planning::topp::{Bounds, ToppLimits};
        ToppLimits::new(
            self.torque_limit.len(),
            Bounds::symmetric(&self.torque_limit),
            Bounds::symmetric(&self.velocity_limit),
            None,
        )
        .unwrap()
    }
}

/// The derivatives a [`gendyn_core::Dynamics`] implementation gives through the trait at one
/// state, as expected (our coordinate order, column-major): `∂τ/∂q`, `∂τ/∂q̇` at
/// `(q, q̇, q̈)`; `∂q̈/∂q`, `∂q̈/∂q̇`, `M⁻¹` at `(q, q̇, τ)`; `Σ ∂M/∂qₖ q̇ₖ` at `(q, q̇)`.
pub struct TraitDerivatives<'a> {
    /// `(q, q̇, q̈, τ)`.
    pub state: [&'a [f64]; 4],
    /// `∂τ/∂q`, `∂τ/∂q̇`, `∂q̈/∂q`, `∂q̈/∂q̇`, `M⁻¹`, `Σ ∂M/∂qₖ q̇ₖ`.
    pub expect: [&'a [f64]; 6],
}

impl TraitDerivatives<'_> {
    /// The largest deviation of each of the trait's three derivative methods on `robot`
    /// from the expected values, in the order of `expect`; panics if a method errs.
    pub fn deviations(&self, robot: &mut dyn gendyn_core::Dynamics) -> [f64; 6] {
        let n = robot.nv();
        let [q, qd, qdd, tau] = self.state;
        let mut out = [(); 6].map(|()| vec![0.0; n * n]);
        let [a, b, c, d, e, f] = &mut out;
        robot
            .inverse_dynamics_derivatives(q, qd, qdd, a, b)
            .unwrap();
        robot
            .forward_dynamics_derivatives(q, qd, tau, c, d, e)
            .unwrap();
        robot.mass_matrix_derivative(q, qd, f).unwrap();
        let mut worst = [0.0; 6];
        for (w, (ours, theirs)) in worst.iter_mut().zip(out.iter().zip(self.expect)) {
            *w = deviation(ours, theirs);
        }
        worst
    }
}
