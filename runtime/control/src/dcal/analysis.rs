//! The bounds behind the DCAL-like law: `ρ` from an uncertainty box, the constants
//! `ζ₁…ζ₄`, the gain conditions, `λ₁, λ₂, λ₃` and the predicted bounds on `V` and the error.
//! The derivation is in the [module docs](super); each step has a test in
//! `tests/tests/dcal.rs`.

#![allow(clippy::needless_range_loop)]

use super::DcalGains;
use crate::reference::{reference_bounds, JointReference};
use gendyn_core::dynamics::{Dynamics, ModelDynamics};
use gendyn_core::error::DynamicsError;
use gendyn_core::model::Model;
use gendyn_core::random::SplitMix64;
use gendyn_core::spatial::Inertia;
use gendyn_core::JointKind;
use nalgebra::{DMatrix, SMatrix, SVector};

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

/// `ρ` for `uncertainty` along `reference` (sampled every `dt` s): the dynamics are linear in
/// the inertial parameters, `τ(θ) − τ(θ₀) = Y(q_d, q̇_d, q̈_d)(θ − θ₀)`, so the regressor
/// columns are inverse dynamics of models that carry one unit parameter and nothing else,
/// and the largest mismatch over the box is at one of its vertices.
pub fn robust_bound(
    nominal: &Model,
    uncertainty: &Uncertainty,
    reference: &dyn JointReference,
    dt: f64,
) -> Result<RobustBound, DcalError> {
    uncertainty.check(nominal)?;
    let n = nominal.nv();
    if reference.nv() != n {
        return Err(DynamicsError::Dimension {
            name: "reference coordinates",
            got: reference.nv(),
            expected: n,
        }
        .into());
    }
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
    let mut out = RobustBound {
        rho: 0.0,
        payload: 0.0,
        link_masses: 0.0,
        viscous: 0.0,
        coulomb: uncertainty
            .coulomb
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt(),
        disturbance: uncertainty.disturbance,
        at_time: 0.0,
    };
    let mut worst = -1.0;
    let steps = (reference.duration() / dt).ceil() as usize;
    for s in 0..=steps {
        let t = (s as f64 * dt).min(reference.duration());
        reference.sample(t, &mut q, &mut qd, &mut qdd)?;
        for (m, col) in payload_models.iter_mut().zip(&mut payload_cols) {
            m.inverse_dynamics(&q, &qd, &qdd, col)?;
        }
        for (m, col) in link_models.iter_mut().zip(&mut link_cols) {
            m.inverse_dynamics(&q, &qd, &qdd, col)?;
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
        let viscous = (0..n)
            .map(|i| (uncertainty.viscous[i] * qd[i]).powi(2))
            .sum::<f64>()
            .sqrt();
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
}

impl Default for BoundOptions {
    fn default() -> Self {
        BoundOptions {
            samples: 200,
            margin: 1.2,
            dt: 1e-3,
            seed: 1,
        }
    }
}

fn frobenius(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl DynamicsBounds {
    /// Sample the constants of one plant at the configurations `qs`.
    fn sample(plant: &mut ModelDynamics, qs: &[Vec<f64>]) -> Result<Self, DcalError> {
        let n = plant.nv();
        let h = 1e-6;
        let mut out = DynamicsBounds {
            m_min: f64::INFINITY,
            m_max: 0.0,
            coriolis: 0.0,
            mass_lipschitz: 0.0,
            coriolis_lipschitz: 0.0,
            gravity_lipschitz: 0.0,
        };
        let (mut m, mut mp, mut mm) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
        let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
        let mut dg = vec![0.0; n * n];
        let (mut cp, mut cm) = (vec![0.0; n * n], vec![0.0; n * n]);
        let mut unit = vec![0.0; n];
        let mut qs_pert = vec![0.0; n];
        for q in qs {
            plant.mass_matrix(q, &mut m)?;
            let eig = DMatrix::from_column_slice(n, n, &m).symmetric_eigenvalues();
            out.m_min = out.m_min.min(eig.min());
            out.m_max = out.m_max.max(eig.max());
            let (mut dm2, mut c2, mut dc2) = (0.0, 0.0, 0.0);
            for k in 0..n {
                unit.iter_mut().for_each(|x| *x = 0.0);
                unit[k] = 1.0;
                plant.coriolis_matrix(q, &unit, &mut cp)?;
                c2 += frobenius(&cp).powi(2);
            }
            for l in 0..n {
                qs_pert.copy_from_slice(q);
                qs_pert[l] = q[l] + h;
                plant.mass_matrix(&qs_pert, &mut mp)?;
                plant.gravity_torque(&qs_pert, &mut gp)?;
                qs_pert[l] = q[l] - h;
                plant.mass_matrix(&qs_pert, &mut mm)?;
                plant.gravity_torque(&qs_pert, &mut gm)?;
                dm2 += mp
                    .iter()
                    .zip(&mm)
                    .map(|(a, b)| ((a - b) / (2.0 * h)).powi(2))
                    .sum::<f64>();
                for i in 0..n {
                    dg[l * n + i] = (gp[i] - gm[i]) / (2.0 * h);
                }
                for k in 0..n {
                    unit.iter_mut().for_each(|x| *x = 0.0);
                    unit[k] = 1.0;
                    qs_pert[l] = q[l] + h;
                    plant.coriolis_matrix(&qs_pert, &unit, &mut cp)?;
                    qs_pert[l] = q[l] - h;
                    plant.coriolis_matrix(&qs_pert, &unit, &mut cm)?;
                    dc2 += cp
                        .iter()
                        .zip(&cm)
                        .map(|(a, b)| ((a - b) / (2.0 * h)).powi(2))
                        .sum::<f64>();
                }
            }
            let lg = DMatrix::from_column_slice(n, n, &dg)
                .singular_values()
                .max();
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

/// Everything the gain conditions need, for one nominal model, uncertainty and reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcalBounds {
    /// `ρ` and its parts.
    pub robust: RobustBound,
    /// The sampled constants (with the margin applied).
    pub dynamics: DynamicsBounds,
    /// `v_d = sup ‖q̇_d‖`.
    pub velocity: f64,
    /// `a_d = sup ‖q̈_d‖`.
    pub acceleration: f64,
    /// `f_v = max_i F_v,i` (`‖F_v‖₂` of the diagonal friction matrix).
    pub viscous: f64,
}

impl DcalBounds {
    /// Estimate `ρ`, the constants and the reference's bounds.
    pub fn estimate(
        nominal: &Model,
        uncertainty: &Uncertainty,
        reference: &dyn JointReference,
        options: &BoundOptions,
    ) -> Result<Self, DcalError> {
        if options.samples == 0 || !(options.margin.is_finite() && options.margin >= 1.0) {
            return Err(bad("options", "need samples ≥ 1 and a finite margin ≥ 1"));
        }
        let robust = robust_bound(nominal, uncertainty, reference, options.dt)?;
        let (velocity, acceleration) = reference_bounds(reference, options.dt)?;
        let n = nominal.nv();
        let mut rng = SplitMix64::new(options.seed);
        let mut qs: Vec<Vec<f64>> = (0..32)
            .map(|k| {
                let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                reference.sample(
                    reference.duration() * k as f64 / 31.0,
                    &mut q,
                    &mut v,
                    &mut a,
                )?;
                Ok(q)
            })
            .collect::<Result<_, DynamicsError>>()?;
        for _ in 0..options.samples {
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
            qs.push(q);
        }
        let mut dynamics: Option<DynamicsBounds> = None;
        for model in uncertainty.corner_models(nominal)? {
            let b = DynamicsBounds::sample(&mut ModelDynamics::new(model), &qs)?;
            dynamics = Some(dynamics.map_or(b, |d| d.join(b)));
        }
        let dynamics = dynamics
            .expect("at least one corner model")
            .with_margin(options.margin);
        Ok(DcalBounds {
            robust,
            dynamics,
            velocity,
            acceleration,
            viscous: uncertainty.viscous.iter().copied().fold(0.0, f64::max),
        })
    }

    /// `ζ₁…ζ₄` for the filter gain `λ`.
    pub fn zeta(&self, lambda: f64) -> Zeta {
        let d = &self.dynamics;
        let (v, a, f) = (self.velocity, self.acceleration, self.viscous);
        Zeta {
            z1: d.mass_lipschitz * a
                + lambda * lambda * d.m_max
                + d.coriolis_lipschitz * v * v
                + 2.0 * lambda * d.coriolis * v
                + d.gravity_lipschitz
                + lambda * f,
            z2: lambda * lambda * d.coriolis,
            z3: lambda * d.m_max + d.coriolis * v + f,
            z4: lambda * d.coriolis,
        }
    }
}

/// The result of the Lyapunov analysis for one set of gains (module docs, steps 4–6).
#[derive(Clone, Debug, PartialEq)]
pub struct DcalAnalysis<const N: usize> {
    /// The gains analysed.
    pub gains: DcalGains<N>,
    /// `ζ₁…ζ₄` at the gains' `λ`.
    pub zeta: Zeta,
    /// `a = λ k_p,min − ζ₂²/(2k_n)`.
    pub a: f64,
    /// `b = k_v,min − ζ₃ − ζ₄²/(2k_n)`.
    pub b: f64,
    /// `λ₁ = ½ min(m₁, k_p,min)`: `V ≥ λ₁‖x‖²`.
    pub lambda1: f64,
    /// `λ₂ = ½ max(m₂, k_p,max)`: `V ≤ λ₂‖x‖²`.
    pub lambda2: f64,
    /// `λ₃`, the smallest eigenvalue of `[[a, −ζ₁/2], [−ζ₁/2, b]]`: `V̇ ≤ −λ₃‖x‖² + ε`.
    pub lambda3: f64,
    /// `k_p,min`, the smallest eigenvalue of `K_p`.
    pub kp_min: f64,
}

fn symmetric_extremes<const N: usize>(m: &SMatrix<f64, N, N>) -> (f64, f64) {
    let e = DMatrix::from_column_slice(N, N, m.as_slice()).symmetric_eigenvalues();
    (e.min(), e.max())
}

impl<const N: usize> DcalAnalysis<N> {
    /// Check the gain conditions `ρ_gain ≥ ρ`, `a > 0`, `b > 0`, `4ab > ζ₁²` and compute
    /// `λ₁, λ₂, λ₃`. Errs naming the condition that fails.
    pub fn new(gains: &DcalGains<N>, bounds: &DcalBounds) -> Result<Self, DcalError> {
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
        let (kp_min, kp_max) = symmetric_extremes(&gains.kp);
        let (kv_min, _) = symmetric_extremes(&gains.kv);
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
            kp_min,
        })
    }

    /// The Lyapunov function `V = ½ rᵀ M(q) r + ½ eᵀ K_p e` (`M` of the plant at `q`).
    pub fn lyapunov(
        &self,
        m: &SMatrix<f64, N, N>,
        e: &SVector<f64, N>,
        r: &SVector<f64, N>,
    ) -> f64 {
        0.5 * (r.dot(&(m * r)) + e.dot(&(self.gains.kp * e)))
    }

    /// The rate `λ₃/λ₂` of the exponential part.
    pub fn rate(&self) -> f64 {
        self.lambda3 / self.lambda2
    }

    /// `V(t) ≤ V(0) e^{−(λ₃/λ₂)t} + (λ₂ε/λ₃)(1 − e^{−(λ₃/λ₂)t})`.
    pub fn v_bound(&self, t: f64, v0: f64) -> f64 {
        let decay = (-self.rate() * t).exp();
        v0 * decay + self.lambda2 * self.gains.eps / self.lambda3 * (1.0 - decay)
    }

    /// The asymptotic bound on `‖x‖ = ‖[e; r]‖`: `√(λ₂ε/(λ₁λ₃))` (it bounds `‖e‖` too).
    pub fn ultimate_state_bound(&self) -> f64 {
        (self.lambda2 * self.gains.eps / (self.lambda1 * self.lambda3)).sqrt()
    }

    /// The bound on `‖e(t)‖` from the level of `V`: `V ≥ ½ k_p,min ‖e‖²`, so
    /// `‖e(t)‖ ≤ √(2 V_bound(t) / k_p,min)` — much sharper than the bound on `‖x‖` when
    /// `M` has a small eigenvalue.
    pub fn error_bound(&self, t: f64, v0: f64) -> f64 {
        (2.0 * self.v_bound(t, v0) / self.kp_min).sqrt()
    }

    /// The asymptotic error bound `√(2λ₂ε/(λ₃ k_p,min))`.
    pub fn ultimate_error_bound(&self) -> f64 {
        (2.0 * self.lambda2 * self.gains.eps / (self.lambda3 * self.kp_min)).sqrt()
    }
}
