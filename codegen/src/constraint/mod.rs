//! Constraints: expression text → rows → `A(q, q̇, t) q̈ = b(q, q̇, t)` (docs/theory.md §2).
//!
//! [`ConstraintSet::new`] evaluates the expression ([`language`]) on the symbolic scalar,
//! classifies each row — holonomic `Φ(q, t)` when it has no velocity term, nonholonomic
//! `Ψ(q, q̇, t)` otherwise, which must be affine in `q̇` — and derives, by symbolic
//! differentiation on the graph:
//! - holonomic rows: `A = ∂Φ/∂q`, `Φ̇ = d Φ/dt`, `b = −dΦ̇/dt|_{q̈=0}`;
//! - nonholonomic rows: `A = ∂Ψ/∂q̇`, `b = −dΨ/dt|_{q̈=0}`;
//!
//! where `d/dt` is the forward-mode derivative along `q → q̇`, `t → 1` and each reference
//! component `r → ṙ → r̈`. Holonomic rows come first in `A` and `b`. The result is two
//! [`Kernel`]s (terms; derivatives `∂A/∂q`, `∂b/∂q`, `∂b/∂q̇`) that the emitter turns into a
//! generated type and [`Interpreted`] evaluates at run time; both implement the runtime's
//! [`Constraint`] trait.

pub mod language;

use crate::diff;
use crate::graph::{Graph, Sym, Tape};
use crate::kernels::{self, Arg, Kernel, PartShape};
use gendyn_core::constraint::{
    check_derivatives, check_state, check_terms, copy_checked, ConstraintDerivatives,
    ConstraintState, ConstraintTerms,
};
use gendyn_core::{Constraint, DynamicsError, Model, Scalar};
use proc_macro2::TokenStream;
use syn::Stmt;

/// One row of a constraint set, in `A`'s order (holonomic rows first).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Row {
    /// The expression it came from (a vector expression gives several rows).
    pub source: String,
    /// Its position among the rows as written.
    pub written_index: usize,
    /// Holonomic (`Φ`) or nonholonomic (`Ψ`).
    pub holonomic: bool,
}

/// A derived constraint set, ready for emission or interpretation.
#[derive(Debug)]
pub struct ConstraintSet {
    /// Its name.
    pub name: String,
    /// Coordinates of the robot.
    pub nv: usize,
    /// The rows, holonomic first.
    pub rows: Vec<Row>,
    /// Number of holonomic rows.
    pub holonomic: usize,
    /// Parameter names, in argument order.
    pub parameters: Vec<String>,
    /// Reference components (`"qd[0]"`), in argument order.
    pub references: Vec<String>,
    /// `(A, b, Φ, Φ̇, Ψ)` from `(q, q̇, t, params, reference, reference_d, reference_dd)`.
    pub terms: Kernel,
    /// `(∂A/∂q, ∂b/∂q, ∂b/∂q̇)` from the same arguments.
    pub derivatives: Kernel,
    /// `(M, h, A, b, Φ, Φ̇, Ψ)` in one graph: the robot's mass matrix and nonlinear effects
    /// with the constraint terms, sharing their kinematics (what a tracking step needs).
    pub terms_with_dynamics: Kernel,
}

/// What a lowering pass outputs.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Outputs {
    Terms,
    Derivatives,
    TermsWithDynamics,
}

/// Parameter and reference layout found by the discovery pass.
struct Layout {
    parameters: Vec<String>,
    /// (signal, width) in first-use order.
    signals: Vec<(String, usize)>,
}

impl Layout {
    fn references(&self) -> Vec<(String, usize)> {
        self.signals
            .iter()
            .flat_map(|(s, w)| (0..*w).map(move |i| (s.clone(), i)))
            .collect()
    }
}

fn state_args(n: usize, layout: &Layout) -> Vec<Arg> {
    let r = layout.references().len();
    vec![
        Arg::vector("q", n),
        Arg::vector("qd", n),
        Arg::scalar("t"),
        Arg::vector("params", layout.parameters.len()),
        Arg::vector("reference", r),
        Arg::vector("reference_d", r),
        Arg::vector("reference_dd", r),
    ]
}

/// What the second and third passes return from inside the graph scope.
struct Lowered {
    rows: Vec<language::RawRow>,
    holonomic: Vec<bool>,
    /// `∂Aᵢ/∂q̇` of each nonholonomic row (must vanish), by written index.
    curvature: Vec<(usize, Vec<Sym>)>,
    /// Entries of `A` per written row (for the "constrains nothing" check).
    a_rows: Vec<Vec<Sym>>,
    outputs: Vec<Sym>,
}

impl ConstraintSet {
    /// Derive a constraint set from expression tokens (the macro's path; errors carry
    /// spans).
    pub fn new(model: &Model, name: &str, tokens: TokenStream) -> syn::Result<ConstraintSet> {
        if !model.is_one_coordinate_per_joint() {
            return Err(syn::Error::new(
                proc_macro2::Span::call_site(),
                format!(
                    "robot `{}` has multi-coordinate joints (free-flyer, spherical or planar); constraint sets on them are not supported yet",
                    model.name
                ),
            ));
        }
        let stmts = language::parse(tokens)?;
        let n = model.nv();
        // Pass 1: discover parameters and reference signals (their order fixes the
        // argument layout, and graph inputs must be created in argument order).
        let (_, found) = Graph::scope(|| {
            let mut inputs = language::Inputs {
                q: kernels::inputs("q", n),
                qd: kernels::inputs("qd", n),
                t: Graph::input("t"),
                params: Vec::new(),
                references: Vec::new(),
                grow: true,
            };
            language::evaluate(model, &stmts, &mut inputs).map(|_| inputs)
        });
        let found = found?;
        let mut signals: Vec<(String, usize)> = Vec::new();
        for ((s, i), _) in &found.references {
            match signals.iter_mut().find(|(name, _)| name == s) {
                Some((_, w)) => *w = (*w).max(i + 1),
                None => signals.push((s.clone(), i + 1)),
            }
        }
        let layout = Layout {
            parameters: found.params.into_iter().map(|(p, _)| p).collect(),
            signals,
        };
        let (graph, lowered) = lower(model, &stmts, &layout, Outputs::Terms);
        let lowered = lowered?;
        check_rows(&graph, &lowered)?;
        let holonomic = lowered.holonomic.iter().filter(|h| **h).count();
        let order = row_order(&lowered.holonomic);
        let rows: Vec<Row> = order
            .iter()
            .map(|&i| Row {
                source: lowered.rows[i].source.clone(),
                written_index: i,
                holonomic: lowered.holonomic[i],
            })
            .collect();
        let m = rows.len();
        let args = state_args(n, &layout);
        let terms = Kernel {
            name: "terms_kernel".into(),
            doc: format!("Positional form of [`Self::terms`]. Constraint set `{name}`: `(A, b, Φ, Φ̇, Ψ)` with `A q̈ = b` ({m} rows, {holonomic} holonomic first; `A` is {m}×{n})."),
            args: args.clone(),
            parts: vec![
                ("A".into(), PartShape::Matrix(m, n)),
                ("b".into(), PartShape::Vector(m)),
                ("phi".into(), PartShape::Vector(holonomic)),
                ("phi_dot".into(), PartShape::Vector(holonomic)),
                ("psi".into(), PartShape::Vector(m - holonomic)),
            ],
            graph,
            outputs: lowered.outputs,
        };
        let (graph, lowered) = lower(model, &stmts, &layout, Outputs::Derivatives);
        let derivatives = Kernel {
            name: "derivatives_kernel".into(),
            doc: format!("Positional form of [`Self::derivatives`]. Constraint set `{name}`: `(∂A/∂q, ∂b/∂q, ∂b/∂q̇)`; `∂A/∂q` is ({m}·{n})×{n}, column `k` = `∂A/∂qₖ` column-major."),
            args: args.clone(),
            parts: vec![
                ("dA_dq".into(), PartShape::Matrix(m * n, n)),
                ("db_dq".into(), PartShape::Matrix(m, n)),
                ("db_dqd".into(), PartShape::Matrix(m, n)),
            ],
            graph,
            outputs: lowered.expect("second pass succeeded").outputs,
        };
        let (graph, lowered) = lower(model, &stmts, &layout, Outputs::TermsWithDynamics);
        let terms_with_dynamics = Kernel {
            name: "terms_with_dynamics_kernel".into(),
            doc: format!("Positional form of [`Self::terms_with_dynamics`]. Constraint set `{name}` with the robot's dynamics, sharing their kinematics: `(M, h, A, b, Φ, Φ̇, Ψ)` (`M` {n}×{n}, `h = C q̇ + g`, the rest as in `terms`)."),
            args,
            parts: vec![
                ("M".into(), PartShape::Matrix(n, n)),
                ("h".into(), PartShape::Vector(n)),
                ("A".into(), PartShape::Matrix(m, n)),
                ("b".into(), PartShape::Vector(m)),
                ("phi".into(), PartShape::Vector(holonomic)),
                ("phi_dot".into(), PartShape::Vector(holonomic)),
                ("psi".into(), PartShape::Vector(m - holonomic)),
            ],
            graph,
            outputs: lowered.expect("second pass succeeded").outputs,
        };
        Ok(ConstraintSet {
            name: name.to_string(),
            nv: n,
            rows,
            holonomic,
            parameters: layout.parameters.clone(),
            references: layout
                .references()
                .iter()
                .map(|(s, i)| format!("{s}[{i}]"))
                .collect(),
            terms,
            derivatives,
            terms_with_dynamics,
        })
    }

    /// Derive a constraint set from expression text (the Builder's and the CLI's path).
    /// Errors name the set and the line and column in the text.
    pub fn from_text(model: &Model, name: &str, text: &str) -> Result<ConstraintSet, String> {
        // Where the error starts (line 0: no position known) and what it says.
        let located = |start: proc_macro2::LineColumn, message: &dyn std::fmt::Display| {
            if start.line == 0 {
                format!("constraint `{name}`: {message}")
            } else {
                format!(
                    "constraint `{name}`, line {} column {}: {message}",
                    start.line,
                    start.column + 1
                )
            }
        };
        let tokens: TokenStream = text.parse().map_err(|e: proc_macro2::LexError| {
            let what = "cannot tokenize (an unclosed bracket or string, or a character Rust does not allow)";
            match e.span().start() {
                start if start.line == 0 => located(start, &format!("{what}: {e}")),
                start => located(start, &what),
            }
        })?;
        ConstraintSet::new(model, name, tokens).map_err(|e| located(e.span().start(), &e))
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows.len()
    }
}

/// Holonomic rows first, each group in written order.
fn row_order(holonomic: &[bool]) -> Vec<usize> {
    let (mut h, mut nh): (Vec<usize>, Vec<usize>) =
        (0..holonomic.len()).partition(|&i| holonomic[i]);
    h.append(&mut nh);
    h
}

fn is_zero(s: &Sym) -> bool {
    s.constant_value() == Some(0.0)
}

/// Passes 2 and 3: the graph with the terms (or their derivatives) as outputs.
fn lower(
    model: &Model,
    stmts: &[Stmt],
    layout: &Layout,
    what: Outputs,
) -> (Graph, syn::Result<Lowered>) {
    let n = model.nv();
    Graph::scope(|| {
        let q = kernels::inputs("q", n);
        let qd = kernels::inputs("qd", n);
        let t = Graph::input("t");
        let params = kernels::inputs("params", layout.parameters.len());
        let refs = layout.references();
        let r = kernels::inputs("reference", refs.len());
        let rd = kernels::inputs("reference_d", refs.len());
        let rdd = kernels::inputs("reference_dd", refs.len());
        let mut inputs = language::Inputs {
            q: q.clone(),
            qd: qd.clone(),
            t,
            params: layout.parameters.iter().cloned().zip(params).collect(),
            references: refs.into_iter().zip(r.iter().copied()).collect(),
            grow: false,
        };
        let rows = language::evaluate(model, stmts, &mut inputs)?;
        let values: Vec<Sym> = rows.iter().map(|r| r.value).collect();
        let m = values.len();
        // d/dt along the motion with q̈ = 0.
        let mut seed: Vec<(Sym, Sym)> = q.iter().copied().zip(qd.iter().copied()).collect();
        seed.push((t, Sym::one()));
        seed.extend(r.iter().copied().zip(rd.iter().copied()));
        seed.extend(rd.iter().copied().zip(rdd.iter().copied()));
        let j_qd = diff::jacobian(&values, &qd);
        let holonomic: Vec<bool> = (0..m)
            .map(|i| (0..n).all(|k| is_zero(&j_qd[i + m * k])))
            .collect();
        let j_q = diff::jacobian(&values, &q);
        let mut a_rows = Vec::with_capacity(m);
        let mut b_rows = Vec::with_capacity(m);
        let (mut phi, mut phi_dot, mut psi) = (Vec::new(), Vec::new(), Vec::new());
        let mut curvature = Vec::new();
        for i in 0..m {
            let v = values[i];
            if holonomic[i] {
                let a: Vec<Sym> = (0..n).map(|k| j_q[i + m * k]).collect();
                let d = diff::forward(&[v], &seed)[0];
                b_rows.push(-diff::forward(&[d], &seed)[0]);
                phi.push(v);
                phi_dot.push(d);
                a_rows.push(a);
            } else {
                let a: Vec<Sym> = (0..n).map(|k| j_qd[i + m * k]).collect();
                curvature.push((i, diff::jacobian(&a, &qd)));
                b_rows.push(-diff::forward(&[v], &seed)[0]);
                psi.push(v);
                a_rows.push(a);
            }
        }
        let order = row_order(&holonomic);
        let mut a = vec![Sym::zero(); m * n];
        for (r, &i) in order.iter().enumerate() {
            for k in 0..n {
                a[r + m * k] = a_rows[i][k];
            }
        }
        let b: Vec<Sym> = order.iter().map(|&i| b_rows[i]).collect();
        let outputs = if what == Outputs::Derivatives {
            let mut out = diff::jacobian(&a, &q);
            out.extend(diff::jacobian(&b, &q));
            out.extend(diff::jacobian(&b, &qd));
            out
        } else {
            let mut out = Vec::new();
            if what == Outputs::TermsWithDynamics {
                // The runtime's CRBA and RNEA on the same inputs: hash-consing shares the
                // joint transforms and trigonometry with the constraint's kinematics.
                let mut w = gendyn_core::algo::Work::new(model);
                let mut mm = vec![Sym::zero(); n * n];
                gendyn_core::algo::crba(model, &mut w, &q, &mut mm)
                    .expect("symbolic CRBA on a checked model");
                let mut h = vec![Sym::zero(); n];
                gendyn_core::algo::nonlinear_effects(model, &mut w, &q, &qd, &mut h)
                    .expect("symbolic RNEA on a checked model");
                out.extend(mm);
                out.extend(h);
            }
            out.extend(a);
            out.extend(b);
            out.extend(phi);
            out.extend(phi_dot);
            out.extend(psi);
            out
        };
        Ok(Lowered {
            rows,
            holonomic,
            curvature,
            a_rows,
            outputs,
        })
    })
}

/// Reject rows that constrain nothing and nonholonomic rows that are not affine in `q̇`.
/// Structural zeros decide quickly; a structurally non-zero curvature is evaluated at
/// random states before the row is rejected (an expression may cancel numerically).
fn check_rows(graph: &Graph, lowered: &Lowered) -> syn::Result<()> {
    let zero = |s: &Sym| graph.node(s.node()).constant() == Some(0.0);
    for (i, a) in lowered.a_rows.iter().enumerate() {
        if a.iter().all(zero) {
            let row = &lowered.rows[i];
            return Err(syn::Error::new_spanned(
                &row.tokens,
                format!(
                    "row `{}` depends on neither the joint coordinates nor their velocities, so it cannot constrain the motion",
                    row.source
                ),
            ));
        }
    }
    let inputs = graph.inputs().len();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for (i, c) in &lowered.curvature {
        if c.iter().all(zero) {
            continue;
        }
        let mut worst = 0.0f64;
        for _ in 0..4 {
            let x: Vec<f64> = (0..inputs).map(|_| uniform()).collect();
            let v = graph.evaluate(&x, c);
            worst = v.iter().fold(worst, |w, y| w.max(y.abs()));
        }
        if worst > 1e-9 || worst.is_nan() {
            let row = &lowered.rows[*i];
            return Err(syn::Error::new_spanned(
                &row.tokens,
                format!(
                    "row `{}` is not affine in the joint velocities (∂²/∂q̇² ≠ 0): a nonholonomic row must be `Ψ = a(q, t)·q̇ + c(q, t)`",
                    row.source
                ),
            ));
        }
    }
    Ok(())
}

/// The run-time interpreter of a [`ConstraintSet`]: its kernels as [`Tape`]s with buffers
/// allocated once. Implements [`Constraint`]; per call it copies inputs, runs the tape and
/// checks the results, without allocating.
#[derive(Clone, Debug)]
pub struct Interpreted {
    name: String,
    nv: usize,
    rows: usize,
    holonomic: usize,
    parameters: Vec<String>,
    references: Vec<String>,
    terms: Tape,
    derivatives: Tape,
    inputs: Vec<f64>,
    slots: Vec<f64>,
    out: Vec<f64>,
}

impl Interpreted {
    /// Flatten a derived set's kernels.
    pub fn new(set: &ConstraintSet) -> Interpreted {
        let terms = Tape::new(&set.terms.graph, &set.terms.outputs);
        let derivatives = Tape::new(&set.derivatives.graph, &set.derivatives.outputs);
        let n_in: usize = set.terms.args.iter().map(|a| a.len).sum();
        Interpreted {
            name: set.name.clone(),
            nv: set.nv,
            rows: set.rows.len(),
            holonomic: set.holonomic,
            parameters: set.parameters.clone(),
            references: set.references.clone(),
            slots: vec![0.0; terms.slots().max(derivatives.slots())],
            out: vec![0.0; terms.outputs().max(derivatives.outputs())],
            inputs: vec![0.0; n_in],
            terms,
            derivatives,
        }
    }

    fn load(&mut self, s: &ConstraintState<'_>) {
        let mut at = 0;
        for part in [
            s.q,
            s.qd,
            std::slice::from_ref(&s.t),
            s.params,
            s.reference,
            s.reference_d,
            s.reference_dd,
        ] {
            self.inputs[at..at + part.len()].copy_from_slice(part);
            at += part.len();
        }
    }
}

/// Copy consecutive chunks of `src` into `dst`, checking each is finite.
fn scatter(src: &[f64], dst: &mut [(&'static str, &mut [f64])]) -> Result<(), DynamicsError> {
    let mut at = 0;
    for (name, d) in dst.iter_mut() {
        let len = d.len();
        copy_checked(name, d, &src[at..at + len])?;
        at += len;
    }
    Ok(())
}

impl Constraint for Interpreted {
    fn name(&self) -> &str {
        &self.name
    }
    fn nv(&self) -> usize {
        self.nv
    }
    fn rows(&self) -> usize {
        self.rows
    }
    fn holonomic_rows(&self) -> usize {
        self.holonomic
    }
    fn parameter_count(&self) -> usize {
        self.parameters.len()
    }
    fn parameter_name(&self, i: usize) -> &str {
        &self.parameters[i]
    }
    fn reference_count(&self) -> usize {
        self.references.len()
    }
    fn reference_name(&self, i: usize) -> &str {
        &self.references[i]
    }
    fn evaluate(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintTerms<'_>,
    ) -> Result<(), DynamicsError> {
        check_state(self, state)?;
        check_terms(self, out)?;
        self.load(state);
        self.terms
            .evaluate(&self.inputs, &mut self.slots, &mut self.out);
        scatter(
            &self.out,
            &mut [
                ("A", &mut *out.a),
                ("b", &mut *out.b),
                ("phi", &mut *out.phi),
                ("phi_dot", &mut *out.phi_dot),
                ("psi", &mut *out.psi),
            ],
        )
    }
    fn derivatives(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintDerivatives<'_>,
    ) -> Result<(), DynamicsError> {
        check_state(self, state)?;
        check_derivatives(self, out)?;
        self.load(state);
        self.derivatives
            .evaluate(&self.inputs, &mut self.slots, &mut self.out);
        scatter(
            &self.out,
            &mut [
                ("dA_dq", &mut *out.da_dq),
                ("db_dq", &mut *out.db_dq),
                ("db_dqd", &mut *out.db_dqd),
            ],
        )
    }
}

/// The mimic relations of a model as constraint text (`q(follower) − (k·q(leader) + o)`
/// per `<mimic>` joint), or `None` if it has none.
pub fn mimic_constraint_text(model: &Model) -> Option<String> {
    let joints = model.joints();
    let rows: Vec<String> = model
        .mimics()
        .iter()
        .map(|m| {
            format!(
                "q({:?}) - ({:?} * q({:?}) + {:?})",
                joints[m.joint].name, m.multiplier, joints[m.leader].name, m.offset
            )
        })
        .collect();
    (!rows.is_empty()).then(|| format!("[{}]", rows.join(", ")))
}
