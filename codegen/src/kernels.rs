//! Kernels: the runtime's generic algorithms run once on the symbolic scalar.
//!
//! Each kernel is built in its own [`Graph`] scope by calling the very function the
//! generic path calls (`gendyn_core::algo::*`) with `S = Sym`; there is no second
//! implementation. The result is a graph plus the output handles, in the layout the
//! emitted function returns.

use crate::diff;
use crate::graph::{Graph, Sym};
use gendyn_core::algo::{self, Work};
use gendyn_core::tree_factor::TreeFactor;
use gendyn_core::underactuated::{self, DeterminedPlan, LawStructure};
use gendyn_core::{configuration, Model, Scalar};

/// The shape of one returned value of a kernel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PartShape {
    /// `SVector<f64, n>`.
    Vector(usize),
    /// `SMatrix<f64, r, c>` (outputs column-major).
    Matrix(usize, usize),
    /// A `Transform<f64>` (outputs: rotation row-major, then translation).
    Transform,
}

impl PartShape {
    /// Number of scalars.
    pub fn len(&self) -> usize {
        match *self {
            PartShape::Vector(n) => n,
            PartShape::Matrix(r, c) => r * c,
            PartShape::Transform => 12,
        }
    }
    /// Whether it holds no scalars.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One argument of a kernel: a fixed-size vector (`&SVector<f64, len>`) or a scalar
/// (`f64`, `len` = 1).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Arg {
    /// The Rust parameter name.
    pub name: String,
    /// Number of scalars.
    pub len: usize,
    /// Passed as `f64` rather than a vector.
    pub scalar: bool,
}

impl Arg {
    /// A vector argument.
    pub fn vector(name: &str, len: usize) -> Arg {
        Arg {
            name: name.to_string(),
            len,
            scalar: false,
        }
    }
    /// A scalar argument.
    pub fn scalar(name: &str) -> Arg {
        Arg {
            name: name.to_string(),
            len: 1,
            scalar: true,
        }
    }
}

/// A kernel ready for emission.
#[derive(Debug)]
pub struct Kernel {
    /// Function name.
    pub name: String,
    /// What it computes (first doc line).
    pub doc: String,
    /// Arguments; graph inputs are created in this order.
    pub args: Vec<Arg>,
    /// Returned parts (one part: returned directly; several: a tuple).
    pub parts: Vec<(String, PartShape)>,
    /// The expression graph.
    pub graph: Graph,
    /// Output handles, parts concatenated.
    pub outputs: Vec<Sym>,
}

impl Kernel {
    /// Arithmetic operations after simplification and dead-node elimination.
    pub fn operation_count(&self) -> usize {
        self.graph.operation_count(&self.outputs)
    }
    /// Evaluate with the interpreter (for tests and the generic comparison).
    pub fn evaluate(&self, inputs: &[f64]) -> Vec<f64> {
        self.graph.evaluate(inputs, &self.outputs)
    }
}

/// `n` graph inputs named `name[i]` in the current graph.
pub fn inputs(name: &str, n: usize) -> Vec<Sym> {
    (0..n)
        .map(|i| Graph::input(format!("{name}[{i}]")))
        .collect()
}

fn build(
    name: &str,
    doc: String,
    args: &[(&str, usize)],
    parts: Vec<(String, PartShape)>,
    f: impl FnOnce(&[Vec<Sym>]) -> Vec<Sym>,
) -> Kernel {
    let (graph, outputs) = Graph::scope(|| {
        let ins: Vec<Vec<Sym>> = args.iter().map(|(a, n)| inputs(a, *n)).collect();
        f(&ins)
    });
    debug_assert_eq!(
        outputs.len(),
        parts.iter().map(|p| p.1.len()).sum::<usize>()
    );
    Kernel {
        name: name.to_string(),
        doc,
        args: args.iter().map(|(a, n)| Arg::vector(a, *n)).collect(),
        parts,
        graph,
        outputs,
    }
}

const SYMBOLIC: &str = "symbolic run of a generic algorithm failed";

/// The forward-sweep seed that moves `q` along the tangent vector `v`:
/// `qᵢ ↦ Σₖ ∂qᵢ/∂δₖ vₖ` (for one-coordinate robots `qᵢ ↦ vᵢ`).
fn tangent_seed(model: &Model, q: &[Sym], v: &[Sym]) -> Vec<(Sym, Sym)> {
    if model.is_one_coordinate_per_joint() {
        return q.iter().copied().zip(v.iter().copied()).collect();
    }
    let mut dq = vec![Sym::zero(); q.len()];
    for (k, col) in configuration::tangent_map(model, q).into_iter().enumerate() {
        for (i, t) in col {
            dq[i] += t * v[k];
        }
    }
    q.iter().copied().zip(dq).collect()
}

/// `M(q)` (CRBA).
pub fn mass_matrix(model: &Model) -> Kernel {
    let n = model.nv();
    build(
        "mass_matrix",
        "Joint-space inertia matrix `M(q)` (CRBA), symmetric.".into(),
        &[("q", model.nq())],
        vec![("M".into(), PartShape::Matrix(n, n))],
        |x| {
            let mut w = Work::new(model);
            let mut m = vec![Sym::zero(); n * n];
            algo::crba(model, &mut w, &x[0], &mut m).expect(SYMBOLIC);
            m
        },
    )
}

/// `h(q, q̇) = C q̇ + g`.
pub fn nonlinear_effects(model: &Model) -> Kernel {
    let n = model.nv();
    build(
        "nonlinear_effects",
        "Nonlinear effects `h(q, q̇) = C(q, q̇) q̇ + g(q)` (RNEA with `q̈ = 0`).".into(),
        &[("q", model.nq()), ("qd", n)],
        vec![("h".into(), PartShape::Vector(n))],
        |x| {
            let mut w = Work::new(model);
            let mut h = vec![Sym::zero(); n];
            algo::nonlinear_effects(model, &mut w, &x[0], &x[1], &mut h).expect(SYMBOLIC);
            h
        },
    )
}

/// `M(q)` and `h(q, q̇)` in one kernel: built in one graph, so the kinematics they share
/// (sines and cosines, joint transforms, body velocities) are computed once.
pub fn mass_matrix_and_nonlinear_effects(model: &Model) -> Kernel {
    let n = model.nv();
    build(
        "mass_matrix_and_nonlinear_effects",
        "`(M(q), h(q, q̇))` in one pass: the joint-space inertia matrix and the nonlinear effects, sharing their kinematics.".into(),
        &[("q", model.nq()), ("qd", n)],
        vec![("M".into(), PartShape::Matrix(n, n)), ("h".into(), PartShape::Vector(n))],
        |x| {
            let mut w = Work::new(model);
            let mut m = vec![Sym::zero(); n * n];
            algo::crba(model, &mut w, &x[0], &mut m).expect(SYMBOLIC);
            let mut h = vec![Sym::zero(); n];
            algo::nonlinear_effects(model, &mut w, &x[0], &x[1], &mut h).expect(SYMBOLIC);
            m.extend(h);
            m
        },
    )
}

/// `g(q)`.
pub fn gravity_torque(model: &Model) -> Kernel {
    let n = model.nv();
    build(
        "gravity_torque",
        "Generalized gravity `g(q)`.".into(),
        &[("q", model.nq())],
        vec![("g".into(), PartShape::Vector(n))],
        |x| {
            let mut w = Work::new(model);
            let mut g = vec![Sym::zero(); n];
            algo::gravity_torque(model, &mut w, &x[0], &mut g).expect(SYMBOLIC);
            g
        },
    )
}

/// `τ = RNEA(q, q̇, q̈)`.
pub fn inverse_dynamics(model: &Model) -> Kernel {
    let n = model.nv();
    build(
        "inverse_dynamics",
        "Inverse dynamics `τ = M(q) q̈ + h(q, q̇)` (RNEA).".into(),
        &[("q", model.nq()), ("qd", n), ("qdd", n)],
        vec![("tau".into(), PartShape::Vector(n))],
        |x| {
            let mut w = Work::new(model);
            let mut t = vec![Sym::zero(); n];
            algo::rnea(model, &mut w, &x[0], &x[1], &x[2], &mut t).expect(SYMBOLIC);
            t
        },
    )
}

/// `q̈ = ABA(q, q̇, τ)` together with the articulated pivots `Dᵢ` (for the singularity
/// check).
pub fn forward_dynamics(model: &Model) -> Kernel {
    let n = model.nv();
    build("forward_dynamics_with_pivots",
        "Forward dynamics `q̈ = M(q)⁻¹ (τ − h(q, q̇))` (ABA), and the articulated pivots `Dᵢ` (a zero pivot means `M` is singular).".into(),
        &[("q", model.nq()), ("qd", n), ("tau", n)],
        vec![("qdd".into(), PartShape::Vector(n)), ("pivots".into(), PartShape::Vector(n))], |x| {
            let mut w = Work::new(model);
            let mut a = vec![Sym::zero(); n];
            algo::aba(model, &mut w, &x[0], &x[1], &x[2], &mut a).expect(SYMBOLIC);
            a.extend_from_slice(w.aba_pivots());
            a
        })
}

/// The Christoffel-form Coriolis matrix `C(q, q̇)`.
pub fn coriolis_matrix(model: &Model) -> Kernel {
    let n = model.nv();
    build(
        "coriolis_matrix",
        "Christoffel-form Coriolis matrix `C(q, q̇)` (`C q̇ = h − g`, `Ṁ − 2C` skew).".into(),
        &[("q", model.nq()), ("qd", n)],
        vec![("C".into(), PartShape::Matrix(n, n))],
        |x| {
            let mut w = Work::new(model);
            let mut c = vec![Sym::zero(); n * n];
            algo::coriolis_matrix(model, &mut w, &x[0], &x[1], &mut c).expect(SYMBOLIC);
            c
        },
    )
}

/// Path coefficients of docs/theory.md §5 at `(γ, γ′, γ″)`: `a = M γ′`,
/// `b = M γ″ + C(γ, γ′) γ′`, `c = g(γ)`.
pub fn path_coefficients(model: &Model) -> Kernel {
    let n = model.nv();
    build("path_coefficients",
        "Path-dynamics coefficients at `(γ, γ′, γ″)`: `a = M γ′`, `b = M γ″ + C(γ, γ′) γ′`, `c = g(γ)`, so that `τ = a s̈ + b ṡ² + c`.".into(),
        &[("path", n), ("path_d", n), ("path_dd", n)],
        vec![("a".into(), PartShape::Vector(n)), ("b".into(), PartShape::Vector(n)), ("c".into(), PartShape::Vector(n))], |x| {
            let mut w = Work::new(model);
            let zero = vec![Sym::zero(); n];
            let (mut a, mut b, mut c) = (zero.clone(), zero.clone(), zero);
            algo::path_coefficients(model, &mut w, &x[0], &x[1], &x[2], &mut a, &mut b, &mut c).expect(SYMBOLIC);
            a.extend(b);
            a.extend(c);
            a
        })
}

/// Placement and WORLD Jacobian of a link frame (the runtime converts it to other frames
/// and to points on the link).
pub fn link_kinematics(model: &Model, frame: usize, fn_name: &str) -> Kernel {
    let n = model.nv();
    let link = &model.frames()[frame].name;
    build(fn_name,
        format!("Placement of link `{link}` in the root frame and its 6×{n} Jacobian in `WORLD` (rows `[v; ω]`)."),
        &[("q", model.nq())],
        vec![("placement".into(), PartShape::Transform), ("jacobian_world".into(), PartShape::Matrix(6, n))], |x| {
            let mut w = Work::new(model);
            algo::forward_kinematics(model, &mut w, &x[0]).expect(SYMBOLIC);
            let p = algo::frame_placement(model, &w, frame).expect(SYMBOLIC);
            let mut j = vec![Sym::zero(); 6 * n];
            algo::frame_jacobian(model, &w, frame, [0.0; 3], algo::JacobianFrame::World, &mut j).expect(SYMBOLIC);
            let mut out: Vec<Sym> = p.rot.0.iter().flatten().copied().collect();
            out.extend(p.trans.0);
            out.extend(j);
            out
        })
}

/// `∂τ/∂q` and `∂τ/∂q̇` of RNEA at `(q, q̇, q̈)` (Pinocchio's `computeRNEADerivatives`;
/// `∂τ/∂q̈ = M`), by the analytical recursions of [`algo::rnea_derivatives`] traced over
/// the symbols (about half the operations of forward sweeps over the symbolic RNEA on a
/// quadruped, a third on a humanoid).
pub fn inverse_dynamics_derivatives(model: &Model) -> Kernel {
    let n = model.nv();
    build("inverse_dynamics_derivatives",
        "Derivatives of inverse dynamics at `(q, q̇, q̈)`: `(∂τ/∂q, ∂τ/∂q̇)`, each nv×nv (`∂τ/∂q̈ = M`).".into(),
        &[("q", model.nq()), ("qd", n), ("qdd", n)],
        vec![("dtau_dq".into(), PartShape::Matrix(n, n)), ("dtau_dqd".into(), PartShape::Matrix(n, n))], |x| {
            let mut w = Work::new(model);
            let (mut dq, mut dv) = (vec![Sym::zero(); n * n], vec![Sym::zero(); n * n]);
            algo::rnea_derivatives(model, &mut w, &x[0], &x[1], &x[2], &mut dq, &mut dv).expect(SYMBOLIC);
            dq.extend(dv);
            dq
        })
}

/// `∂q̈/∂q`, `∂q̈/∂q̇` and `∂q̈/∂τ = M⁻¹` of forward dynamics at `(q, q̇, τ)` (Pinocchio's
/// `computeABADerivatives`). As Pinocchio does, through the implicit relation
/// `τ = RNEA(q, q̇, q̈(q, q̇, τ))`: `∂q̈/∂q = −M⁻¹ ∂RNEA/∂q`, `∂q̈/∂q̇ = −M⁻¹ ∂RNEA/∂q̇` at
/// `q̈ = M⁻¹(τ − h)`. `M` is factored along the velocity tree ([`TreeFactor`]: no fill-in,
/// each solve along a coordinate's ancestors), and the `3n` right-hand sides
/// (`−∂RNEA/∂q`, `−∂RNEA/∂q̇`, `I`) go through its solves as one block: a sixth to a fifth
/// fewer operations than `M⁻¹ = ∂ABA/∂τ` by forward sweeps of ABA and an explicit product
/// (Panda 10 695 → 8 815, Solo-12 34 157 → 27 315).
pub fn forward_dynamics_derivatives(model: &Model) -> Kernel {
    let n = model.nv();
    build("forward_dynamics_derivatives",
        "Derivatives of forward dynamics at `(q, q̇, τ)`: `(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹)`, each nv×nv.".into(),
        &[("q", model.nq()), ("qd", n), ("tau", n)],
        vec![
            ("dqdd_dq".into(), PartShape::Matrix(n, n)),
            ("dqdd_dqd".into(), PartShape::Matrix(n, n)),
            ("dqdd_dtau".into(), PartShape::Matrix(n, n)),
        ], |x| {
            let (q, qd, tau) = (&x[0], &x[1], &x[2]);
            let mut w = Work::new(model);
            // M by CRBA (the shortest path to the factor); h in the derivative recursion's
            // frame, sharing its placements, twists, inertias and momenta.
            let mut m = vec![Sym::zero(); n * n];
            algo::crba(model, &mut w, q, &mut m).expect(SYMBOLIC);
            let mut h = vec![Sym::zero(); n];
            algo::nonlinear_effects_in_fixed_frame(model, &mut w, q, qd, &mut h).expect(SYMBOLIC);
            let mut factor = TreeFactor::<Sym>::new(&model.velocity_parents())
                .expect("a model numbers parent joints first");
            for j in 0..n {
                for i in 0..n {
                    assert!(
                        factor.related(i, j) || m[i + n * j].constant_value() == Some(0.0),
                        "M({i}, {j}) is not zero outside the velocity tree"
                    );
                }
            }
            factor.factor_unchecked(&m);
            let mut qdd: Vec<Sym> = tau.iter().zip(&h).map(|(t, h)| *t - *h).collect();
            factor.solve(&mut qdd, 1);
            let mut partials = vec![Sym::zero(); 2 * n * n];
            let (dq, dv) = partials.split_at_mut(n * n);
            algo::rnea_derivatives(model, &mut w, q, qd, &qdd, dq, dv).expect(SYMBOLIC);
            // Row i of the block: [−∂τ/∂q | −∂τ/∂q̇ | e_i]ᵢ; then M⁻¹ times it.
            let c = 3 * n;
            let mut block = vec![Sym::zero(); n * c];
            for i in 0..n {
                for j in 0..2 * n {
                    block[i * c + j] = -partials[i + n * j];
                }
                block[i * c + 2 * n + i] = Sym::one();
            }
            factor.solve(&mut block, c);
            (0..c).flat_map(|j| (0..n).map(move |i| (i, j))).map(|(i, j)| block[i * c + j]).collect()
        })
}

/// The regular underactuated tracking law of one contact and task structure
/// ([`gendyn_core::underactuated::regular_law`] run symbolically): inputs `M`, `h`, `A_c`,
/// `b_c`, `A_t`, `b_t` as the numeric law takes them, output in the
/// [`RegularLaw::to_vec`](gendyn_core::underactuated::RegularLaw::to_vec) layout. The
/// structural zeros of `M` (off the velocity tree), of `A_c`, `A_t` (off the coordinates
/// moving their links) and of `B` drop out of the expressions.
pub fn underactuated_law(structure: &LawStructure, fn_name: &str, about: &str) -> Kernel {
    let (n, mc, mt) = (structure.n, structure.mc, structure.mt);
    build(fn_name,
        format!("The regular underactuated tracking law ({about}): `τ`, `λ`, `q̈`, `λ₀`, `E`, `r` and the pivots and trace of `G_c`, then of `G_t`."),
        &[("m", n * n), ("h", n), ("a_c", mc * n), ("b_c", mc), ("a_t", mt * n), ("b_t", mt)],
        vec![("law".into(), PartShape::Vector(structure.output_len()))],
        |x| {
            // M's entries off the velocity tree are never read (the factor runs along it).
            underactuated::regular_law(structure, &x[0], &x[1], &x[2], &x[3], &x[4], &x[5]).to_vec()
        })
}

/// The first stage of the underactuated law's determined form
/// (`gendyn_core::underactuated::determined_motion`: `q̈` from the contact and task rows)
/// for `structure`, `fn_name` and its doc's description `about`.
pub fn determined_motion(structure: &LawStructure, fn_name: &str, about: &str) -> Kernel {
    let (n, mc, mt) = (structure.n, structure.mc, structure.mt);
    build(fn_name,
        format!("The first stage of the underactuated law when its rows fix the motion ({about}): `q̈` from `[A_c; A_t] q̈ = [b_c; b_t]`, and the pivots and diagonal of `SᵀS`."),
        &[("a_c", mc * n), ("b_c", mc), ("a_t", mt * n), ("b_t", mt)],
        vec![("motion".into(), PartShape::Vector(underactuated::determined_motion_len(n)))],
        |x| underactuated::determined_motion(structure, &x[0], &x[1], &x[2], &x[3]).to_vec())
}

/// The second stage of the underactuated law's determined form
/// (`gendyn_core::underactuated::determined_forces`: `τ`, `λ` from `f = M q̈ + h`) for
/// `structure` and its `plan`.
pub fn determined_forces(
    structure: &LawStructure,
    plan: &DeterminedPlan,
    fn_name: &str,
    about: &str,
) -> Kernel {
    let (n, p, mc) = (structure.n, structure.p, structure.mc);
    build(fn_name,
        format!("The second stage of the underactuated law when its rows fix the motion ({about}): the least `τ` and its `λ` from `f = M q̈ + h` and `A_c`, the unactuated rows' misfit, and the pivots and traces of `G`, `H`."),
        &[("f", n), ("a_c", mc * n)],
        vec![("forces".into(), PartShape::Vector(underactuated::determined_forces_len(n, p, mc)))],
        |x| underactuated::determined_forces(structure, plan, &x[0], &x[1]).to_vec())
}

/// The directional derivative of the mass matrix, `Σₖ ∂M/∂qₖ vₖ` (= `Ṁ` for `v = q̇`), by
/// one forward sweep. (Chosen over the n matrices `∂M/∂qₖ`: it is what `Ṁ`, the
/// Christoffel identities and the DCAL analysis use, at a fraction of the cost; any single
/// `∂M/∂qₖ` is the direction `v = eₖ`.)
pub fn mass_matrix_derivative(model: &Model) -> Kernel {
    let n = model.nv();
    build("mass_matrix_derivative",
        "Directional derivative of the mass matrix `Σₖ ∂M/∂qₖ vₖ` (`Ṁ` for `v = q̇`; `∂M/∂qₖ` for `v = eₖ`), nv×nv.".into(),
        &[("q", model.nq()), ("v", n)], vec![("dM".into(), PartShape::Matrix(n, n))], |x| {
            let mut w = Work::new(model);
            let mut m = vec![Sym::zero(); n * n];
            algo::crba(model, &mut w, &x[0], &mut m).expect(SYMBOLIC);
            diff::forward(&m, &tangent_seed(model, &x[0], &x[1]))
        })
}

/// `J̇ q̇` of a link in `LOCAL_WORLD_ALIGNED` (the classical acceleration of the link origin
/// and the angular acceleration at `q̈ = 0`), by one forward sweep of `J(q) q̇` along `q̇`.
pub fn link_jacobian_dot_times_qd(model: &Model, frame: usize, fn_name: &str) -> Kernel {
    let n = model.nv();
    let link = &model.frames()[frame].name;
    build(fn_name,
        format!("`J̇(q, q̇) q̇` of link `{link}` in `LOCAL_WORLD_ALIGNED` (rows `[v; ω]`): the classical acceleration of its origin and its angular acceleration when `q̈ = 0`."),
        &[("q", model.nq()), ("qd", n)], vec![("jdot_qd".into(), PartShape::Vector(6))], |x| {
            let mut w = Work::new(model);
            algo::forward_kinematics(model, &mut w, &x[0]).expect(SYMBOLIC);
            let mut j = vec![Sym::zero(); 6 * n];
            algo::frame_jacobian(model, &w, frame, [0.0; 3], algo::JacobianFrame::LocalWorldAligned, &mut j).expect(SYMBOLIC);
            let jv: Vec<Sym> = (0..6).map(|r| (0..n).fold(Sym::zero(), |s, c| s + j[r + 6 * c] * x[1][c])).collect();
            diff::forward(&jv, &tangent_seed(model, &x[0], &x[1]))
        })
}

/// For every frame of `frames`, at `(q, q̇)`: its placement in the root frame (rotation
/// row-major, then translation), its origin's 6×nv `LOCAL_WORLD_ALIGNED` Jacobian
/// (column-major, rows `[v; ω]`) and `J̇ q̇` (the origin's classical acceleration and the
/// link's angular acceleration when `q̈ = 0`), one link after the other — what contact and
/// task rows read, from one pass of the motion kinematics shared by all the links.
pub fn link_motions(model: &Model, frames: &[usize], fn_name: &str) -> Kernel {
    let n = model.nv();
    let names: Vec<String> = frames
        .iter()
        .map(|&f| format!("`{}`", model.frames()[f].name))
        .collect();
    build(
        fn_name,
        format!(
            "Placement, `LOCAL_WORLD_ALIGNED` Jacobian (6×{n}) and `J̇ q̇` of {} at `(q, q̇)`, {} scalars per link.",
            names.join(", "),
            gendyn_core::contact::link_motion_len(n)
        ),
        &[("q", model.nq()), ("qd", n)],
        vec![(
            "motions".into(),
            PartShape::Vector(frames.len() * gendyn_core::contact::link_motion_len(n)),
        )],
        |x| {
            let mut w = Work::new(model);
            algo::motion_kinematics(model, &mut w, &x[0], &x[1]).expect(SYMBOLIC);
            let mut out = Vec::with_capacity(frames.len() * gendyn_core::contact::link_motion_len(n));
            for &f in frames {
                let p = algo::frame_placement(model, &w, f).expect(SYMBOLIC);
                out.extend(p.rot.0.iter().flatten().copied());
                out.extend(p.trans.0);
                let mut j = vec![Sym::zero(); 6 * n];
                algo::frame_jacobian(model, &w, f, [0.0; 3], algo::JacobianFrame::LocalWorldAligned, &mut j)
                    .expect(SYMBOLIC);
                out.extend(j);
                let a = algo::frame_classical_acceleration(model, &w, f, [0.0; 3]).expect(SYMBOLIC);
                out.extend(a.to_array());
            }
            out
        },
    )
}

/// The centre of mass and its 3×nv Jacobian (root frame; body 0, fixed to the world, left
/// out as in Pinocchio).
pub fn center_of_mass(model: &Model) -> Kernel {
    let n = model.nv();
    build(
        "center_of_mass",
        format!("Centre of mass in the root frame and its 3×{n} Jacobian (root-frame axes)."),
        &[("q", model.nq())],
        vec![
            ("com".into(), PartShape::Vector(3)),
            ("com_jacobian".into(), PartShape::Matrix(3, n)),
        ],
        |x| {
            let mut w = Work::new(model);
            let mut j = vec![Sym::zero(); 3 * n];
            let c = algo::center_of_mass_jacobian(model, &mut w, &x[0], &mut j).expect(SYMBOLIC);
            let mut out = c.0.to_vec();
            out.extend(j);
            out
        },
    )
}
