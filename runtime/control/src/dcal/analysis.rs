//! The bounds behind the DCAL-like law: `ρ` from an uncertainty box, the constants
//! `ζ₁…ζ₄`, the gain conditions, `λ₁, λ₂, λ₃` and the predicted bounds on `V` and the error.
//! The derivation is in the [module docs](super); each step has a test in
//! `tests/tests/dcal.rs`.

#![allow(clippy::needless_range_loop)]

use super::DcalGains;
use crate::reference::{weighted_reference_bounds, JointReference};
use gendyn_core::dynamics::{Dynamics, ModelDynamics};
use gendyn_core::error::DynamicsError;
use gendyn_core::model::Model;
use gendyn_core::random::SplitMix64;
use gendyn_core::spatial::Inertia;
use gendyn_core::JointKind;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// What went wrong in the DCAL analysis.
#[derive(Debug, thiserror::Error)]
pub enum DcalError {
    /// A dynamics call failed.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// A gain of the law is out of its range.
    #[error("DCAL gain `{name}`: {reason}")]
    Gain {
        /// The gain.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The uncertainty description is unusable.
    #[error("uncertainty `{what}`: {reason}")]
    Uncertainty {
        /// The offending field.
        what: String,
        /// Why.
        reason: String,
    },
    /// A gain condition of the analysis does not hold, so no bound is predicted.
    #[error("DCAL gain condition `{condition}` fails: {detail}")]
    GainCondition {
        /// The condition, as written in the module docs.
        condition: &'static str,
        /// The numbers.
        detail: String,
    },
}

/// An unknown payload: a point mass `m ∈ [mass_min, mass_max]` at a centre of mass inside the
/// box `[com_min, com_max]` (in the frame of `link`). The controller's model carries none.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadBox {
    /// The link it is attached to (e.g. the flange `panda_link8`).
    pub link: String,
    /// Mass range (kg), `0 ≤ mass_min ≤ mass_max`.
    pub mass: [f64; 2],
    /// Lower corner of the centre-of-mass box (m, link frame).
    pub com_min: [f64; 3],
    /// Upper corner.
    pub com_max: [f64; 3],
}

/// How the plant may differ from the nominal model the controller uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// An unknown payload, if any.
    pub payload: Option<PayloadBox>,
    /// Each link's mass (with its inertia, centre of mass kept) is the nominal one times a
    /// factor in `[1 − σ, 1 + σ]`, `0 ≤ σ < 1`.
    pub link_mass_scale: f64,
    /// Per joint, the largest viscous friction coefficient (N·m·s/rad); nominal 0.
    pub viscous: Vec<f64>,
    /// Per joint, the largest Coulomb friction (N·m); nominal 0.
    pub coulomb: Vec<f64>,
    /// Bound on the disturbance torque norm `‖T_d‖` (N·m).
    pub disturbance: f64,
}

/// `W^{−½}` of a metric `W` (the symmetric inverse square root), checking that `W` is
/// square, finite, symmetric and positive definite.
pub fn metric_inverse_sqrt(metric: &DMatrix<f64>) -> Result<DMatrix<f64>, DcalError> {
    let fail = |reason: String| {
        Err(DcalError::Gain {
            name: "metric",
            reason,
        })
    };
    let n = metric.nrows();
    if metric.ncols() != n || n == 0 {
        return fail(format!("must be square, got {}×{}", n, metric.ncols()));
    }
    if !metric.iter().all(|x| x.is_finite()) {
        return fail("has a non-finite entry".into());
    }
    if (metric - metric.transpose()).amax() > 1e-12 * metric.amax() {
        return fail("must be symmetric".into());
    }
    let eig = metric.clone().symmetric_eigen();
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if lo.is_nan() || lo <= 1e-12 * hi {
        return fail(format!(
            "must be positive definite, its eigenvalues span [{lo:.3e}, {hi:.3e}]"
        ));
    }
    let inv_sqrt = eig.eigenvalues.map(|l| 1.0 / l.sqrt());
    Ok(&eig.eigenvectors * DMatrix::from_diagonal(&inv_sqrt) * eig.eigenvectors.transpose())
}

/// [`metric_inverse_sqrt`] of a metric that must be `n × n`.
fn checked_metric(metric: &DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, DcalError> {
    if metric.nrows() != n || metric.ncols() != n {
        return Err(DcalError::Gain {
            name: "metric",
            reason: format!(
                "is {}×{} for {n} coordinates",
                metric.nrows(),
                metric.ncols()
            ),
        });
    }
    metric_inverse_sqrt(metric)
}

/// A reference must have the model's `n` coordinates.
fn check_reference_size(reference: &dyn JointReference, n: usize) -> Result<(), DcalError> {
    if reference.nv() != n {
        return Err(DynamicsError::Dimension {
            name: "reference coordinates",
            got: reference.nv(),
            expected: n,
        }
        .into());
    }
    Ok(())
}

fn bad(what: &str, reason: impl Into<String>) -> DcalError {
    DcalError::Uncertainty {
        what: what.into(),
        reason: reason.into(),
    }
}

impl Uncertainty {
    /// No uncertainty (an exact model) for a robot with `n` joints.
    pub fn none(n: usize) -> Self {
        Uncertainty {
            payload: None,
            link_mass_scale: 0.0,
            viscous: vec![0.0; n],
            coulomb: vec![0.0; n],
            disturbance: 0.0,
        }
    }

    /// Check it against `model`.
    pub fn check(&self, model: &Model) -> Result<(), DcalError> {
        let n = model.nv();
        for (what, v) in [("viscous", &self.viscous), ("coulomb", &self.coulomb)] {
            if v.len() != n {
                return Err(bad(what, format!("{} entries for {n} joints", v.len())));
            }
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(bad(what, format!("entry {i} must be finite and ≥ 0")));
            }
        }
        let s = self.link_mass_scale;
        if !(s.is_finite() && (0.0..1.0).contains(&s)) {
            return Err(bad(
                "link_mass_scale",
                format!("must be in [0, 1), got {s}"),
            ));
        }
        if !(self.disturbance.is_finite() && self.disturbance >= 0.0) {
            return Err(bad("disturbance", "must be finite and ≥ 0"));
        }
        if let Some(p) = &self.payload {
            if model.frame_index(&p.link).is_none() {
                return Err(bad(
                    "payload.link",
                    format!(
                        "no link `{}`; links are: {}",
                        p.link,
                        model.frame_names().join(", ")
                    ),
                ));
            }
            let [lo, hi] = p.mass;
            if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
                return Err(bad(
                    "payload.mass",
                    format!("need 0 ≤ min ≤ max, got [{lo}, {hi}]"),
                ));
            }
            for i in 0..3 {
                let (a, b) = (p.com_min[i], p.com_max[i]);
                if !(a.is_finite() && b.is_finite() && a <= b) {
                    return Err(bad(
                        "payload.com",
                        format!("axis {i}: need min ≤ max, got [{a}, {b}]"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Plants at the corners of the uncertainty, for the sampled constants: the lightest
    /// (links at `1 − σ`, the smallest payload at the box's lower corner) and, for each
    /// corner of the centre-of-mass box, the heaviest (links at `1 + σ`, the largest
    /// payload there). Viscous friction enters the constants separately. For the inertia
    /// extremes these corners are the right ones: more mass adds a positive semi-definite
    /// term to `M`, so `λ_min` is smallest on the lightest plant; a point mass's term
    /// `m J_c(q)ᵀ J_c(q)` is convex in its centre of mass (`J_c` is affine in it), so `λ_max`
    /// peaks at a corner of the box. The Lipschitz constants have no such order: they are
    /// sampled over these plants and carry the margin.
    pub fn corner_models(&self, nominal: &Model) -> Result<Vec<Model>, DcalError> {
        self.check(nominal)?;
        let scaled = |f: f64| -> Result<Model, DcalError> {
            let mut m = nominal.clone();
            for name in nominal.frame_names() {
                m.scale_link_mass(name, f)
                    .map_err(|e| bad("link_mass_scale", e.to_string()))?;
            }
            Ok(m)
        };
        let with_payload = |mut m: Model, p: &PayloadBox, mass: f64, com: [f64; 3]| {
            if mass > 0.0 {
                m.add_payload(&p.link, mass, com, [[0.0; 3]; 3])
                    .map_err(|e| bad("payload", e.to_string()))?;
            }
            Ok::<Model, DcalError>(m)
        };
        let s = self.link_mass_scale;
        let Some(p) = &self.payload else {
            return Ok(if s > 0.0 {
                vec![scaled(1.0 - s)?, scaled(1.0 + s)?]
            } else {
                vec![nominal.clone()]
            });
        };
        let mut out = vec![with_payload(scaled(1.0 - s)?, p, p.mass[0], p.com_min)?];
        for corner in box_corners(p.com_min, p.com_max) {
            out.push(with_payload(scaled(1.0 + s)?, p, p.mass[1], corner)?);
        }
        Ok(out)
    }
}

/// The distinct corners of a box.
fn box_corners(lo: [f64; 3], hi: [f64; 3]) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::new();
    for k in 0..8 {
        let c = [0, 1, 2].map(|i| if k >> i & 1 == 0 { lo[i] } else { hi[i] });
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// The range of `m·f` over `m ∈ [m₀, m₁]`, `f ∈ [f₀, f₁]` (bilinear: extremes at corners).
fn product_range(m: [f64; 2], f: [f64; 2]) -> [f64; 2] {
    let p = [m[0] * f[0], m[0] * f[1], m[1] * f[0], m[1] * f[1]];
    [
        p.iter().copied().fold(f64::INFINITY, f64::min),
        p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ]
}

/// The range of `x²` over `[lo, hi]`.
fn square_range(lo: f64, hi: f64) -> [f64; 2] {
    let min = if lo <= 0.0 && 0.0 <= hi {
        0.0
    } else {
        (lo * lo).min(hi * hi)
    };
    [min, (lo * lo).max(hi * hi)]
}

/// The payload's inertial parameters `θ = (m, m c, I_o)` (10 numbers: `m`, `m c_x`, `m c_y`,
/// `m c_z`, `I_xx, I_yy, I_zz, I_xy, I_xz, I_yz` about the link origin) as a box containing
/// every point mass of the [`PayloadBox`]. For a point mass `I_o = m(|c|² 1 − c cᵀ)`, so each
/// entry is `m` times a function of `c` whose range over the centre-of-mass box is exact;
/// `m · f` is bilinear, its range has its extremes at corners.
pub fn payload_parameter_box(p: &PayloadBox) -> [[f64; 2]; 10] {
    let (lo, hi) = (p.com_min, p.com_max);
    let sq = [0, 1, 2].map(|i| square_range(lo[i], hi[i]));
    let prod = |i: usize, j: usize| {
        let c = [lo[i] * lo[j], lo[i] * hi[j], hi[i] * lo[j], hi[i] * hi[j]];
        // −c_i c_j
        [
            -c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            -c.iter().copied().fold(f64::INFINITY, f64::min),
        ]
    };
    let sum = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
    [
        p.mass,
        product_range(p.mass, [lo[0], hi[0]]),
        product_range(p.mass, [lo[1], hi[1]]),
        product_range(p.mass, [lo[2], hi[2]]),
        product_range(p.mass, sum(sq[1], sq[2])),
        product_range(p.mass, sum(sq[0], sq[2])),
        product_range(p.mass, sum(sq[0], sq[1])),
        product_range(p.mass, prod(0, 1)),
        product_range(p.mass, prod(0, 2)),
        product_range(p.mass, prod(1, 2)),
    ]
}

/// The unit inertia of parameter `j` in the order of [`payload_parameter_box`].
fn unit_inertia(j: usize) -> Inertia<f64> {
    let mut i = Inertia::zero();
    match j {
        0 => i.mass = 1.0,
        1..=3 => i.first_moment.0[j - 1] = 1.0,
        4..=6 => i.rot_inertia.0[j - 4][j - 4] = 1.0,
        _ => {
            let (a, b) = [(0, 1), (0, 2), (1, 2)][j - 7];
            i.rot_inertia.0[a][b] = 1.0;
            i.rot_inertia.0[b][a] = 1.0;
        }
    }
    i
}

/// `ρ` and its parts: `ρ = max_t [payload(t) + link masses(t) + viscous(t)] + coulomb +
/// disturbance`, each a bound on one piece of the mismatch `w` (module docs, step 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustBound {
    /// The bound the robust term must cover.
    pub rho: f64,
    /// `max_t max_vertices ‖Y_p(t) θ_p‖` (the payload box's vertices).
    pub payload: f64,
    /// `max_t max_{δ ∈ [−σ, σ]^L} ‖Σ_l δ_l τ_l(t)‖` (per-link mass scaling).
    pub link_masses: f64,
    /// `max_t ‖F_v q̇_d(t)‖`.
    pub viscous: f64,
    /// `‖F_c‖` (the compensation has no Coulomb term, so the plant's whole `F_c sign(q̇)`).
    pub coulomb: f64,
    /// `‖T_d‖`.
    pub disturbance: f64,
    /// Where along the reference the first three peaked (s).
    pub at_time: f64,
}

/// Largest `‖Σ_k δ_k v_k‖` over the vertices `δ_k ∈ {lo_k, hi_k}` (exact: a convex function
/// peaks at a vertex). Dimensions with `lo = hi` are not branched on; above 16 free
/// dimensions the triangle inequality about the box's centre bounds it instead.
fn vertex_max(columns: &[Vec<f64>], ranges: &[[f64; 2]], scratch: &mut [f64]) -> f64 {
    let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
    let add = |acc: &mut [f64], c: f64, col: &[f64]| {
        for (a, v) in acc.iter_mut().zip(col) {
            *a += c * v;
        }
    };
    let (free, fixed): (Vec<usize>, Vec<usize>) =
        (0..columns.len()).partition(|&k| ranges[k][0] != ranges[k][1]);
    let mut base = vec![0.0; scratch.len()];
    for &k in &fixed {
        add(&mut base, ranges[k][0], &columns[k]);
    }
    if free.len() > 16 {
        scratch.copy_from_slice(&base);
        for &k in &free {
            add(scratch, 0.5 * (ranges[k][0] + ranges[k][1]), &columns[k]);
        }
        let spread: f64 = free
            .iter()
            .map(|&k| 0.5 * (ranges[k][1] - ranges[k][0]) * norm(&columns[k]))
            .sum();
        return norm(scratch) + spread;
    }
    let mut best = 0.0f64;
    for mask in 0u32..(1u32 << free.len()) {
        scratch.copy_from_slice(&base);
        for (bit, &k) in free.iter().enumerate() {
            add(scratch, ranges[k][(mask >> bit & 1) as usize], &columns[k]);
        }
        best = best.max(norm(scratch));
    }
    best
}

/// `ρ` for `uncertainty` along `reference` (sampled every `dt` s), as a bound on
/// `‖W^{−½} w‖` in the coordinates `q̄ = W^½ q` of `metric` (identity: joint coordinates;
/// module docs, "Shaped gains"): the dynamics are linear in the inertial parameters,
/// `τ(θ) − τ(θ₀) = Y(q_d, q̇_d, q̈_d)(θ − θ₀)`, so the regressor columns are inverse dynamics
/// of models that carry one unit parameter and nothing else, and the largest mismatch over
/// the box is at one of its vertices.
pub fn robust_bound(
    nominal: &Model,
    uncertainty: &Uncertainty,
    reference: &dyn JointReference,
    dt: f64,
    metric: &DMatrix<f64>,
) -> Result<RobustBound, DcalError> {
    uncertainty.check(nominal)?;
    let n = nominal.nv();
    let p = checked_metric(metric, n)?;
    check_reference_size(reference, n)?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(bad("dt", "the sampling step must be finite and > 0"));
    }
    let mut empty = nominal.clone();
    for k in 0..empty.frames().len() {
        empty.set_frame_inertia_unvalidated(k, Inertia::zero());
    }
    // One model per regressor column: the payload's 10 parameters, then each massive link.
    let mut payload_models = Vec::new();
    let mut payload_box = Vec::new();
    if let Some(p) = &uncertainty.payload {
        let k = nominal.frame_index(&p.link).expect("checked");
        for j in 0..10 {
            let mut m = empty.clone();
            m.set_frame_inertia_unvalidated(k, unit_inertia(j));
            payload_models.push(ModelDynamics::new(m));
        }
        payload_box = payload_parameter_box(p).to_vec();
    }
    let sigma = uncertainty.link_mass_scale;
    let mut link_models = Vec::new();
    if sigma > 0.0 {
        for (k, f) in nominal.frames().iter().enumerate() {
            if f.inertia.mass > 0.0 {
                let mut m = empty.clone();
                m.set_frame_inertia_unvalidated(k, f.inertia);
                link_models.push(ModelDynamics::new(m));
            }
        }
    }
    let link_box = vec![[-sigma, sigma]; link_models.len()];
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut payload_cols = vec![vec![0.0; n]; payload_models.len()];
    let mut link_cols = vec![vec![0.0; n]; link_models.len()];
    let mut scratch = vec![0.0; n];
    let p_columns: Vec<Vec<f64>> = (0..n)
        .map(|k| p.column(k).iter().copied().collect())
        .collect();
    let mut viscous_cols = vec![vec![0.0; n]; n];
    let viscous_box: Vec<[f64; 2]> = uncertainty.viscous.iter().map(|f| [0.0, *f]).collect();
    let mut out = RobustBound {
        rho: 0.0,
        payload: 0.0,
        link_masses: 0.0,
        viscous: 0.0,
        // max ‖P F_c σ‖ over |σ_i| ≤ 1 (convex: at a vertex), P = W^{−½}.
        coulomb: vertex_max(
            &p_columns,
            &uncertainty
                .coulomb
                .iter()
                .map(|f| [-f, *f])
                .collect::<Vec<_>>(),
            &mut vec![0.0; n],
        ),
        // ‖P T_d‖ ≤ ‖P‖₂ ‖T_d‖.
        disturbance: uncertainty.disturbance * p.singular_values().max(),
        at_time: 0.0,
    };
    let mut worst = -1.0;
    let steps = (reference.duration() / dt).ceil() as usize;
    for s in 0..=steps {
        let t = (s as f64 * dt).min(reference.duration());
        reference.sample(t, &mut q, &mut qd, &mut qdd)?;
        for (m, col) in payload_models
            .iter_mut()
            .zip(&mut payload_cols)
            .chain(link_models.iter_mut().zip(&mut link_cols))
        {
            m.inverse_dynamics(&q, &qd, &qdd, col)?;
            let scaled = &p * DVector::from_column_slice(col);
            col.copy_from_slice(scaled.as_slice());
        }
        let payload = if payload_cols.is_empty() {
            0.0
        } else {
            vertex_max(&payload_cols, &payload_box, &mut scratch)
        };
        let links = if link_cols.is_empty() {
            0.0
        } else {
            vertex_max(&link_cols, &link_box, &mut scratch)
        };
        // max ‖P F_v q̇_d‖ over the diagonal 0 ≤ F_v ≤ F_v,max (convex: at a vertex).
        for (k, col) in viscous_cols.iter_mut().enumerate() {
            col.iter_mut()
                .zip(&p_columns[k])
                .for_each(|(c, p)| *c = p * qd[k]);
        }
        let viscous = vertex_max(&viscous_cols, &viscous_box, &mut scratch);
        out.payload = out.payload.max(payload);
        out.link_masses = out.link_masses.max(links);
        out.viscous = out.viscous.max(viscous);
        if payload + links + viscous > worst {
            worst = payload + links + viscous;
            out.at_time = t;
        }
    }
    out.rho = worst + out.coulomb + out.disturbance;
    Ok(out)
}

/// Sampled constants of the rigid-body dynamics (module docs, step 3), over configurations
/// `q` (revolute joints over a full turn, prismatic ones within their limits) and over the
/// plants of [`Uncertainty::corner_models`]:
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicsBounds {
    /// `m₁ = inf λ_min(M(q))`.
    pub m_min: f64,
    /// `m₂ = sup λ_max(M(q))`.
    pub m_max: f64,
    /// `c_b`: `‖C(q, x) y‖ ≤ c_b ‖x‖ ‖y‖` (`sup (Σ_k ‖C(q, e_k)‖_F²)^½`).
    pub coriolis: f64,
    /// `L_M`: `‖M(q) − M(q′)‖ ≤ L_M ‖q − q′‖` (`sup (Σ_k ‖∂_k M‖_F²)^½`).
    pub mass_lipschitz: f64,
    /// `L_C`: `‖(C(q, x) − C(q′, x)) y‖ ≤ L_C ‖q − q′‖ ‖x‖ ‖y‖`
    /// (`sup (Σ_{k,l} ‖∂_l C(q, e_k)‖_F²)^½`).
    pub coriolis_lipschitz: f64,
    /// `L_g = sup ‖∂g/∂q‖₂`.
    pub gravity_lipschitz: f64,
    /// `L_d = sup ‖∂RNEA/∂q (q, q̇_d(t), q̈_d(t))‖₂` over the sampled `(t, q)`: the Lipschitz
    /// constant of the inverse dynamics in `q` on the reference's own velocity and
    /// acceleration (bounds `M(q)q̈_d + C(q, q̇_d)q̇_d + g(q)` minus its value at `q_d`).
    pub reference_lipschitz: f64,
    /// `c_d = sup ‖C(q, q̇_d(t))‖₂` over the sampled `(t, q)` (`C(q, x)y = C(q, y)x`, so it
    /// bounds `C(q, r) q̇_d` too).
    pub reference_coriolis: f64,
}

/// Settings of [`DcalBounds::estimate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundOptions {
    /// Random configurations per corner plant (plus 32 points on the reference).
    pub samples: usize,
    /// Factor on the sampled suprema (and divisor of `m₁`): a sampled supremum is an
    /// estimate from below.
    pub margin: f64,
    /// Sampling step along the reference for `ρ` and `sup ‖q̇_d‖, ‖q̈_d‖` (s).
    pub dt: f64,
    /// Seed of the configuration sampler.
    pub seed: u64,
    /// Sample the configurations within this distance (Euclidean, joint coordinates) of the
    /// reference instead of over full turns (`None`): the constants then hold in that tube
    /// only, and an analysis built on them checks that its own error bound keeps the motion
    /// inside ([`DcalAnalysis::check_tube`]).
    pub tube: Option<f64>,
}

impl Default for BoundOptions {
    fn default() -> Self {
        BoundOptions {
            samples: 200,
            margin: 1.2,
            dt: 1e-3,
            seed: 1,
            tube: None,
        }
    }
}

impl DynamicsBounds {
    /// Sample the constants of one plant at the configurations `qs`, in the coordinates
    /// `q̄ = W^½ q` with `p = W^{−½}`: `M̄ = PMP`, `C̄(q, x̄) = P C(q, P x̄) P`, `ḡ = P g`, and
    /// `∂/∂q̄_l` the derivative along column `l` of `P` (so the unit velocities and the
    /// finite-difference directions are `P`'s columns, each matrix is then `P · P`).
    fn sample(
        plant: &mut ModelDynamics,
        samples: &[(f64, Vec<f64>)],
        reference: &dyn JointReference,
        p: &DMatrix<f64>,
    ) -> Result<Self, DcalError> {
        let n = plant.nv();
        let h = 1e-6;
        let mut out = DynamicsBounds {
            m_min: f64::INFINITY,
            m_max: 0.0,
            coriolis: 0.0,
            mass_lipschitz: 0.0,
            coriolis_lipschitz: 0.0,
            gravity_lipschitz: 0.0,
            reference_lipschitz: 0.0,
            reference_coriolis: 0.0,
        };
        let (mut q_d, mut qd_d, mut qdd_d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut dtau_dq, mut dtau_dqd) = (vec![0.0; n * n], vec![0.0; n * n]);
        let mut buf = vec![0.0; n * n];
        let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
        let mut dg = DMatrix::<f64>::zeros(n, n);
        let congruent = |a: &DMatrix<f64>| p * a * p;
        let directions: Vec<Vec<f64>> = (0..n)
            .map(|k| p.column(k).iter().copied().collect())
            .collect();
        // M and C(q, p_k) at one configuration, as matrices.
        let mut mass = |plant: &mut ModelDynamics, q: &[f64]| -> Result<DMatrix<f64>, DcalError> {
            plant.mass_matrix(q, &mut buf)?;
            Ok(DMatrix::from_column_slice(n, n, &buf))
        };
        let coriolis =
            |plant: &mut ModelDynamics, q: &[f64], v: &[f64]| -> Result<DMatrix<f64>, DcalError> {
                let mut c = vec![0.0; n * n];
                plant.coriolis_matrix(q, v, &mut c)?;
                Ok(DMatrix::from_column_slice(n, n, &c))
            };
        for (t, q) in samples {
            reference.sample(*t, &mut q_d, &mut qd_d, &mut qdd_d)?;
            plant.inverse_dynamics_derivatives(q, &qd_d, &qdd_d, &mut dtau_dq, &mut dtau_dqd)?;
            let l_d = congruent(&DMatrix::from_column_slice(n, n, &dtau_dq))
                .singular_values()
                .max();
            out.reference_lipschitz = out.reference_lipschitz.max(l_d);
            let c_d = congruent(&coriolis(plant, q, &qd_d)?)
                .singular_values()
                .max();
            out.reference_coriolis = out.reference_coriolis.max(c_d);
            let eig = congruent(&mass(plant, q)?).symmetric_eigenvalues();
            out.m_min = out.m_min.min(eig.min());
            out.m_max = out.m_max.max(eig.max());
            let (mut dm2, mut c2, mut dc2) = (0.0, 0.0, 0.0);
            for v in &directions {
                c2 += congruent(&coriolis(plant, q, v)?).norm_squared();
            }
            for (l, dir) in directions.iter().enumerate() {
                let at = |sign: f64| -> Vec<f64> {
                    q.iter().zip(dir).map(|(q, d)| q + sign * h * d).collect()
                };
                let (qp, qm) = (at(1.0), at(-1.0));
                let dm = (mass(plant, &qp)? - mass(plant, &qm)?) / (2.0 * h);
                dm2 += congruent(&dm).norm_squared();
                plant.gravity_torque(&qp, &mut gp)?;
                plant.gravity_torque(&qm, &mut gm)?;
                for i in 0..n {
                    dg[(i, l)] = (gp[i] - gm[i]) / (2.0 * h);
                }
                for v in &directions {
                    let dc = (coriolis(plant, &qp, v)? - coriolis(plant, &qm, v)?) / (2.0 * h);
                    dc2 += congruent(&dc).norm_squared();
                }
            }
            // dg holds (∂g/∂q) P column by column; ∂ḡ/∂q̄ = P (∂g/∂q) P.
            let lg = (p * &dg).singular_values().max();
            out.coriolis = out.coriolis.max(c2.sqrt());
            out.mass_lipschitz = out.mass_lipschitz.max(dm2.sqrt());
            out.coriolis_lipschitz = out.coriolis_lipschitz.max(dc2.sqrt());
            out.gravity_lipschitz = out.gravity_lipschitz.max(lg);
        }
        Ok(out)
    }

    fn join(self, o: Self) -> Self {
        DynamicsBounds {
            m_min: self.m_min.min(o.m_min),
            m_max: self.m_max.max(o.m_max),
            coriolis: self.coriolis.max(o.coriolis),
            mass_lipschitz: self.mass_lipschitz.max(o.mass_lipschitz),
            coriolis_lipschitz: self.coriolis_lipschitz.max(o.coriolis_lipschitz),
            gravity_lipschitz: self.gravity_lipschitz.max(o.gravity_lipschitz),
            reference_lipschitz: self.reference_lipschitz.max(o.reference_lipschitz),
            reference_coriolis: self.reference_coriolis.max(o.reference_coriolis),
        }
    }

    fn with_margin(self, f: f64) -> Self {
        DynamicsBounds {
            m_min: self.m_min / f,
            m_max: self.m_max * f,
            coriolis: self.coriolis * f,
            mass_lipschitz: self.mass_lipschitz * f,
            coriolis_lipschitz: self.coriolis_lipschitz * f,
            gravity_lipschitz: self.gravity_lipschitz * f,
            reference_lipschitz: self.reference_lipschitz * f,
            reference_coriolis: self.reference_coriolis * f,
        }
    }
}

/// The constants of the mismatch bound `‖χ̃‖ ≤ ζ₁‖e‖ + ζ₂‖e‖² + ζ₃‖r‖ + ζ₄‖r‖‖e‖`
/// (module docs, step 3), for one `λ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zeta {
    /// `ζ₁ = L_M a_d + λ² m₂ + L_C v_d² + 2λ c_b v_d + L_g + λ f_v`.
    pub z1: f64,
    /// `ζ₂ = λ² c_b`.
    pub z2: f64,
    /// `ζ₃ = λ m₂ + c_b v_d + f_v`.
    pub z3: f64,
    /// `ζ₄ = λ c_b`.
    pub z4: f64,
}

impl Zeta {
    /// The bound `ζ₁‖e‖ + ζ₂‖e‖² + ζ₃‖r‖ + ζ₄‖r‖‖e‖` at error norms `e`, `r`.
    pub fn bound(&self, e: f64, r: f64) -> f64 {
        self.z1 * e + self.z2 * e * e + self.z3 * r + self.z4 * r * e
    }
}

/// Everything the gain conditions need, for one nominal model, uncertainty and reference,
/// in the coordinates `q̄ = W^½ q` of a metric `W` (identity: joint coordinates).
#[derive(Clone, Debug, PartialEq)]
pub struct DcalBounds {
    /// `ρ` and its parts (bounds on `‖W^{−½} w‖`).
    pub robust: RobustBound,
    /// The sampled constants of the dynamics in `q̄` (with the margin applied).
    pub dynamics: DynamicsBounds,
    /// `v_d = sup ‖q̇_d‖_W`.
    pub velocity: f64,
    /// `a_d = sup ‖q̈_d‖_W`.
    pub acceleration: f64,
    /// `f_v = ‖W^{−½} F_v W^{−½}‖₂` at the largest viscous friction.
    pub viscous: f64,
    /// `j_d = sup ‖W^{−½} d/dt Y_dθ₀‖`: how fast the compensation `RNEA₀(q_d, q̇_d, q̈_d)`
    /// changes along the reference (secant slopes over the sampling step, with the margin;
    /// module docs, step 7).
    pub torque_rate: f64,
    /// The metric `W`.
    pub metric: DMatrix<f64>,
    /// The tube `‖q − q_d(t)‖_W ≤ radius` the constants were sampled in (`None`: full turns).
    pub tube: Option<f64>,
}

/// The metric of the shaped gains (module docs, "Shaped gains"): the nominal inertia along
/// the motion, `W = mean M₀(q_d(t))` over 33 evenly spaced times of `reference` —
/// symmetric positive definite, and `W^{−½} M₀ W^{−½}` is near the identity along the
/// reference. Errs where the reference or `M₀` cannot be evaluated.
pub fn inertia_metric(
    nominal: &Model,
    reference: &dyn JointReference,
) -> Result<DMatrix<f64>, DcalError> {
    let n = nominal.nv();
    check_reference_size(reference, n)?;
    let mut dynamics = ModelDynamics::new(nominal.clone());
    let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut m = vec![0.0; n * n];
    let mut mean = DMatrix::<f64>::zeros(n, n);
    const SAMPLES: usize = 33;
    for k in 0..SAMPLES {
        let t = reference.duration() * k as f64 / (SAMPLES - 1) as f64;
        reference.sample(t, &mut q, &mut v, &mut a)?;
        dynamics.mass_matrix(&q, &mut m)?;
        mean += DMatrix::from_column_slice(n, n, &m) / SAMPLES as f64;
    }
    let mean = 0.5 * (&mean + mean.transpose());
    metric_inverse_sqrt(&mean)?;
    Ok(mean)
}

/// `sup ‖P (Y_dθ₀(t + dt) − Y_dθ₀(t))‖ / dt` over the reference, `Y_dθ₀ = RNEA₀(q_d, q̇_d,
/// q̈_d)` of the nominal model and `P = W^{−½}`: the rate the compensation changes at (a jump
/// of `q̈_d` shows as its size over `dt`).
fn compensation_rate(
    nominal: &Model,
    reference: &dyn JointReference,
    dt: f64,
    p: &DMatrix<f64>,
) -> Result<f64, DcalError> {
    let n = nominal.nv();
    let mut dynamics = ModelDynamics::new(nominal.clone());
    let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut tau = vec![0.0; n];
    let mut compensation = |t: f64| -> Result<DVector<f64>, DcalError> {
        reference.sample(t, &mut q, &mut v, &mut a)?;
        dynamics.inverse_dynamics(&q, &v, &a, &mut tau)?;
        Ok(p * DVector::from_column_slice(&tau))
    };
    let steps = (reference.duration() / dt).ceil().max(1.0) as usize;
    let mut previous = compensation(0.0)?;
    let mut rate = 0.0f64;
    for k in 1..=steps {
        let t = (k as f64 * dt).min(reference.duration());
        let next = compensation(t)?;
        rate = rate.max((&next - &previous).norm() / dt);
        previous = next;
    }
    Ok(rate)
}

impl DcalBounds {
    /// Estimate `ρ`, the constants and the reference's bounds in joint coordinates.
    pub fn estimate(
        nominal: &Model,
        uncertainty: &Uncertainty,
        reference: &dyn JointReference,
        options: &BoundOptions,
    ) -> Result<Self, DcalError> {
        let n = nominal.nv();
        Self::estimate_in(
            nominal,
            uncertainty,
            reference,
            options,
            &DMatrix::identity(n, n),
        )
    }

    /// Estimate `ρ`, the constants and the reference's bounds in the coordinates
    /// `q̄ = W^½ q` of `metric` (for [`DcalGains::shaped`] with the same metric).
    pub fn estimate_in(
        nominal: &Model,
        uncertainty: &Uncertainty,
        reference: &dyn JointReference,
        options: &BoundOptions,
        metric: &DMatrix<f64>,
    ) -> Result<Self, DcalError> {
        if options.samples == 0 || !(options.margin.is_finite() && options.margin >= 1.0) {
            return Err(bad("options", "need samples ≥ 1 and a finite margin ≥ 1"));
        }
        if let Some(radius) = options.tube {
            if !(radius.is_finite() && radius > 0.0) {
                return Err(bad(
                    "options.tube",
                    format!("the tube radius must be finite and > 0, got {radius}"),
                ));
            }
        }
        let n = nominal.nv();
        let p = checked_metric(metric, n)?;
        let robust = robust_bound(nominal, uncertainty, reference, options.dt, metric)?;
        let sqrt_w = p.clone().try_inverse().expect("positive definite");
        let (velocity, acceleration) =
            weighted_reference_bounds(reference, options.dt, sqrt_w.as_slice())?;
        let mut rng = SplitMix64::new(options.seed);
        // (t, q) pairs: 32 points on the reference, then `samples` random configurations
        // paired with random times (in a tube: within `radius` of the reference there).
        let mut samples: Vec<(f64, Vec<f64>)> = (0..32)
            .map(|k| {
                let t = reference.duration() * k as f64 / 31.0;
                let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                reference.sample(t, &mut q, &mut v, &mut a)?;
                Ok((t, q))
            })
            .collect::<Result<_, DynamicsError>>()?;
        for _ in 0..options.samples {
            let t = reference.duration() * rng.uniform();
            if let Some(radius) = options.tube {
                // A point of the ball ‖q − q_d(t)‖_W ≤ radius: q = q_d + W^{−½} u, ‖u‖ ≤ radius.
                let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                reference.sample(t, &mut q, &mut v, &mut a)?;
                let dir = DVector::from_vec(rng.vector(n, 1.0));
                let length = radius * rng.uniform().powf(1.0 / n as f64);
                let step = &p * dir.normalize() * length;
                q.iter_mut().zip(step.iter()).for_each(|(q, d)| *q += d);
                samples.push((t, q));
                continue;
            }
            let q = nominal
                .joints()
                .iter()
                .map(|j| {
                    let u = rng.uniform();
                    let prismatic = j.kind == JointKind::Prismatic;
                    if prismatic && j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                        j.limits.lower + u * (j.limits.upper - j.limits.lower)
                    } else if prismatic {
                        0.0
                    } else {
                        std::f64::consts::PI * (2.0 * u - 1.0)
                    }
                })
                .collect();
            samples.push((t, q));
        }
        let mut dynamics: Option<DynamicsBounds> = None;
        for model in uncertainty.corner_models(nominal)? {
            let b =
                DynamicsBounds::sample(&mut ModelDynamics::new(model), &samples, reference, &p)?;
            dynamics = Some(dynamics.map_or(b, |d| d.join(b)));
        }
        let dynamics = dynamics
            .expect("at least one corner model")
            .with_margin(options.margin);
        let torque_rate = compensation_rate(nominal, reference, options.dt, &p)? * options.margin;
        Ok(DcalBounds {
            robust,
            dynamics,
            velocity,
            acceleration,
            torque_rate,
            viscous: (&p
                * DMatrix::from_diagonal(&DVector::from_column_slice(&uncertainty.viscous))
                * &p)
                .symmetric_eigenvalues()
                .max(),
            metric: metric.clone(),
            tube: options.tube,
        })
    }

    /// The bound on `‖C̄(q, q̇_d)‖` step 3 uses: the smaller of `c_b v_d` and `c_d`.
    pub fn reference_coriolis(&self) -> f64 {
        let d = &self.dynamics;
        (d.coriolis * self.velocity).min(d.reference_coriolis)
    }

    /// `ζ₁…ζ₄` for the filter gain `λ`, each term with the smaller of its two bounds: the
    /// on-reference part `L_M a_d + L_C v_d² + L_g` or `L_d`, and `c_b v_d` or `c_d` (module
    /// docs, step 3).
    pub fn zeta(&self, lambda: f64) -> Zeta {
        let d = &self.dynamics;
        let (v, a, f) = (self.velocity, self.acceleration, self.viscous);
        let on_reference =
            (d.mass_lipschitz * a + d.coriolis_lipschitz * v * v + d.gravity_lipschitz)
                .min(d.reference_lipschitz);
        let coriolis = self.reference_coriolis();
        Zeta {
            z1: on_reference + lambda * lambda * d.m_max + 2.0 * lambda * coriolis + lambda * f,
            z2: lambda * lambda * d.coriolis,
            z3: lambda * d.m_max + coriolis + f,
            z4: lambda * d.coriolis,
        }
    }
}

/// The result of the Lyapunov analysis for one set of gains (module docs, steps 4–6), in the
/// coordinates `q̄ = W^½ q` of the gains' metric (`K̄ = W^{−½}KW^{−½}`; identity: joint
/// coordinates).
#[derive(Clone, Debug, PartialEq)]
pub struct DcalAnalysis<const N: usize> {
    /// The gains analysed.
    pub gains: DcalGains<N>,
    /// `ζ₁…ζ₄` at the gains' `λ`.
    pub zeta: Zeta,
    /// `a = λ k̄_p,min − ζ₂²/(2k_n)`.
    pub a: f64,
    /// `b = k̄_v,min − ζ₃ − ζ₄²/(2k_n)`.
    pub b: f64,
    /// `λ₁ = ½ min(m₁, k̄_p,min)`: `V ≥ λ₁‖x̄‖²`.
    pub lambda1: f64,
    /// `λ₂ = ½ max(m₂, k̄_p,max)`: `V ≤ λ₂‖x̄‖²`.
    pub lambda2: f64,
    /// `λ₃`, the smallest eigenvalue of `Q = [[a, −ζ₁/2], [−ζ₁/2, b]]`: `V̇ ≤ −λ₃‖x̄‖² + ε`.
    pub lambda3: f64,
    /// `c`, the decay rate of the bound: `V̇ ≤ −cV + ε` (step 6; `c ≥ λ₃/λ₂`).
    pub decay: f64,
    /// `k_p,min`, the smallest eigenvalue of `K_p` in joint coordinates: `‖e‖ ≤ √(2V/k_p,min)`.
    pub kp_min: f64,
    /// `k̄_p,min`, the smallest eigenvalue of `K̄_p = W^{−½}K_pW^{−½}`: `‖ē‖ ≤ √(2V/k̄_p,min)`.
    pub scaled_kp_min: f64,
    /// The tube the constants hold in (from the bounds; `None`: full turns).
    pub tube: Option<f64>,
    /// The constants the sampled-data bound needs besides these (step 7).
    pub sampling: SamplingConstants,
}

/// The constants of the sampled-data bound (module docs, step 7), in the coordinates
/// `q̄ = W^½ q` of the gains' metric, copied from the [`DcalBounds`] and the gains an
/// analysis was built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplingConstants {
    /// `m₁`, the smallest eigenvalue of `M̄`.
    pub m_min: f64,
    /// `m₂`, the largest eigenvalue of `M̄`.
    pub m_max: f64,
    /// `c_b`: `‖C̄(q, x)y‖ ≤ c_b‖x‖‖y‖`.
    pub coriolis: f64,
    /// `min(c_b v_d, c_d)`: bounds `‖C̄(q, q̇_d)‖`.
    pub reference_coriolis: f64,
    /// `ρ_w`, the bound on the mismatch `‖w̄‖` (step 2).
    pub mismatch: f64,
    /// `j_d`, the rate of the compensation ([`DcalBounds::torque_rate`]).
    pub torque_rate: f64,
    /// `k̄_v,max`, the largest eigenvalue of `K̄_v`.
    pub kv_max: f64,
    /// `k̄_p,max`, the largest eigenvalue of `K̄_p`.
    pub kp_max: f64,
}

fn symmetric_extremes<const N: usize>(m: &SMatrix<f64, N, N>) -> (f64, f64) {
    let e = DMatrix::from_column_slice(N, N, m.as_slice()).symmetric_eigenvalues();
    (e.min(), e.max())
}

/// The comparison lemma's bound for `V̇ ≤ −cV + ε`: `V(t) ≤ V(0)e^{−ct} + (ε/c)(1 − e^{−ct})`
/// (steps 6 and 7).
pub(super) fn comparison_bound(c: f64, eps: f64, t: f64, v0: f64) -> f64 {
    let fading = (-c * t).exp();
    v0 * fading + eps / c * (1.0 - fading)
}

/// The smallest `c` with `xᵀQx ≥ c·xᵀPx` for all `x`: the smallest eigenvalue of `P⁻¹Q`, for
/// `Q = [[a, −z/2], [−z/2, b]]` and `P = diag(p_e, p_r)` (both positive definite).
pub(super) fn generalized_min_eigenvalue(a: f64, b: f64, z: f64, p_e: f64, p_r: f64) -> f64 {
    // P^{-1/2} Q P^{-1/2} = [[a/p_e, −z/(2√(p_e p_r))], [·, b/p_r]].
    let (x, y, off) = (a / p_e, b / p_r, -0.5 * z / (p_e * p_r).sqrt());
    0.5 * (x + y) - (0.25 * (x - y) * (x - y) + off * off).sqrt()
}

impl<const N: usize> DcalAnalysis<N> {
    /// Check the gain conditions `ρ_gain ≥ ρ`, `a > 0`, `b > 0`, `4ab > ζ₁²` and compute
    /// `λ₁, λ₂, λ₃` and the decay rate. Errs naming the condition that fails, or when the
    /// bounds were estimated in other coordinates than the gains' scale.
    pub fn new(gains: &DcalGains<N>, bounds: &DcalBounds) -> Result<Self, DcalError> {
        let metric = DMatrix::from_column_slice(N, N, gains.metric.as_slice());
        let same_metric = bounds.metric.shape() == (N, N)
            && (&bounds.metric - &metric).amax() <= 1e-12 * metric.amax();
        if !same_metric {
            return Err(DcalError::Gain {
                name: "metric",
                reason: "the gains' metric is not the one the bounds were estimated in".into(),
            });
        }
        let zeta = bounds.zeta(gains.lambda);
        let fail = |condition: &'static str, detail: String| {
            Err(DcalError::GainCondition { condition, detail })
        };
        if gains.rho < bounds.robust.rho {
            return fail(
                "rho ≥ ρ",
                format!("rho = {:.4} < ρ = {:.4}", gains.rho, bounds.robust.rho),
            );
        }
        if gains.kn <= 0.0 {
            return fail(
                "k_n > 0",
                "the ‖e‖²r term must dominate the ζ₂ and ζ₄ terms".into(),
            );
        }
        let p = SMatrix::<f64, N, N>::from_column_slice(metric_inverse_sqrt(&metric)?.as_slice());
        let (kp_min, kp_max) = symmetric_extremes(&(p * gains.kp * p));
        let (kv_min, kv_max) = symmetric_extremes(&(p * gains.kv * p));
        let a = gains.lambda * kp_min - zeta.z2 * zeta.z2 / (2.0 * gains.kn);
        let b = kv_min - zeta.z3 - zeta.z4 * zeta.z4 / (2.0 * gains.kn);
        if a <= 0.0 {
            return fail(
                "λ k_p,min > ζ₂²/(2k_n)",
                format!(
                    "λ k_p,min = {:.4}, ζ₂²/(2k_n) = {:.4}",
                    gains.lambda * kp_min,
                    zeta.z2 * zeta.z2 / (2.0 * gains.kn)
                ),
            );
        }
        if b <= 0.0 {
            return fail(
                "k_v,min > ζ₃ + ζ₄²/(2k_n)",
                format!(
                    "k_v,min = {kv_min:.4}, ζ₃ + ζ₄²/(2k_n) = {:.4}",
                    zeta.z3 + zeta.z4 * zeta.z4 / (2.0 * gains.kn)
                ),
            );
        }
        if 4.0 * a * b <= zeta.z1 * zeta.z1 {
            return fail(
                "4ab > ζ₁²",
                format!("4ab = {:.4e}, ζ₁² = {:.4e}", 4.0 * a * b, zeta.z1 * zeta.z1),
            );
        }
        let lambda3 = 0.5 * (a + b) - (0.25 * (a - b) * (a - b) + 0.25 * zeta.z1 * zeta.z1).sqrt();
        let d = &bounds.dynamics;
        Ok(DcalAnalysis {
            gains: *gains,
            zeta,
            a,
            b,
            lambda1: 0.5 * d.m_min.min(kp_min),
            lambda2: 0.5 * d.m_max.max(kp_max),
            lambda3,
            decay: generalized_min_eigenvalue(a, b, zeta.z1, 0.5 * kp_max, 0.5 * d.m_max),
            kp_min: symmetric_extremes(&gains.kp).0,
            scaled_kp_min: kp_min,
            tube: bounds.tube,
            sampling: SamplingConstants {
                m_min: d.m_min,
                m_max: d.m_max,
                coriolis: d.coriolis,
                reference_coriolis: bounds.reference_coriolis(),
                mismatch: bounds.robust.rho,
                torque_rate: bounds.torque_rate,
                kv_max,
                kp_max,
            },
        })
    }

    /// The largest `‖ē(t)‖ = ‖q_d − q‖_W` the bound allows from `V(0) = v0`:
    /// `√(2 max(V(0), ε/c) / k̄_p,min)` (the V bound lies between its start and its limit).
    pub fn largest_error(&self, v0: f64) -> f64 {
        (2.0 * v0.max(self.gains.eps / self.decay) / self.scaled_kp_min).sqrt()
    }

    /// With constants sampled in a tube `‖q − q_d(t)‖_W ≤ R`: check that the bound keeps the
    /// motion from `V(0) = v0` inside it ([`Self::largest_error`] `≤ R`), so the constants
    /// hold wherever the motion can go and the argument closes (while the state is in the
    /// tube, `V` obeys the bound, which keeps it in the tube). Full turns need no check.
    pub fn check_tube(&self, v0: f64) -> Result<(), DcalError> {
        let largest = self.largest_error(v0);
        match self.tube {
            Some(radius) if largest.is_nan() || largest > radius => Err(DcalError::GainCondition {
                condition: "the error bound stays in the tube",
                detail: format!(
                    "from V(0) = {v0:.4e} the bound allows ‖q_d − q‖_W up to {:.4}, beyond the tube radius {radius} the constants were sampled in",
                    largest
                ),
            }),
            _ => Ok(()),
        }
    }

    /// The Lyapunov function `V = ½ rᵀ M(q) r + ½ eᵀ K_p e` (`M` of the plant at `q`; the same
    /// in every scaled coordinates).
    pub fn lyapunov(
        &self,
        m: &SMatrix<f64, N, N>,
        e: &SVector<f64, N>,
        r: &SVector<f64, N>,
    ) -> f64 {
        0.5 * (r.dot(&(m * r)) + e.dot(&(self.gains.kp * e)))
    }

    /// The decay rate `c` of the bound (step 6).
    pub fn rate(&self) -> f64 {
        self.decay
    }

    /// `V(t) ≤ V(0) e^{−ct} + (ε/c)(1 − e^{−ct})`.
    pub fn v_bound(&self, t: f64, v0: f64) -> f64 {
        comparison_bound(self.decay, self.gains.eps, t, v0)
    }

    /// The asymptotic bound on `‖x̄‖ = ‖[ē; r̄]‖`: `√(ε/(c λ₁))` (it bounds `‖ē‖` too).
    pub fn ultimate_state_bound(&self) -> f64 {
        (self.gains.eps / (self.decay * self.lambda1)).sqrt()
    }

    /// The bound on `‖e(t)‖` (joint coordinates) from the level of `V`: `V ≥ ½ k_p,min ‖e‖²`,
    /// so `‖e(t)‖ ≤ √(2 V_bound(t) / k_p,min)` — much sharper than the bound on `‖x̄‖` when
    /// `M` has a small eigenvalue.
    pub fn error_bound(&self, t: f64, v0: f64) -> f64 {
        (2.0 * self.v_bound(t, v0) / self.kp_min).sqrt()
    }

    /// The asymptotic error bound `√(2ε/(c k_p,min))`.
    pub fn ultimate_error_bound(&self) -> f64 {
        (2.0 * self.gains.eps / (self.decay * self.kp_min)).sqrt()
    }
}
