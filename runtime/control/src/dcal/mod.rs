//! The DCAL-like robust tracking law (docs/theory.md §6; *On the Global Uniform Ultimate
//! Boundedness of a DCAL-Like Robot Controller*):
//! PD on the tracking error plus the nominal dynamics evaluated on the **desired**
//! trajectory, a nonlinear term growing with the error, and a smooth robust term,
//!
//! ```text
//! e = q_d − q,  ė = q̇_d − q̇,  r = ė + λ e,
//! τ = Y_d θ₀ + K_v r + K_p e + k_n ‖e‖_W² W r + ρ² W r / (ρ ‖r‖_W + ε),
//! Y_d θ₀ = M₀(q_d) q̈_d + C₀(q_d, q̇_d) q̇_d + g₀(q_d)  (= RNEA₀(q_d, q̇_d, q̈_d)),
//! ```
//!
//! `‖x‖_W = √(xᵀWx)` for a constant metric `W` (SPD; [`DcalGains::metric`]). With `W = I`
//! it is the paper's law; in general it is the paper's law written in the coordinates
//! `q̄ = W^½ q` (see "Shaped gains").
//!
//! `Y_d θ₀` depends on the reference only, so it can be precomputed along it
//! ([`DcalLaw::control_with_compensation`]) or evaluated on line through any [`Dynamics`]
//! ([`DcalLaw::control`]). The nominal model carries no friction (docs/theory.md §1), so the
//! compensation has none. Fixed size (`N` coordinates), allocation-free per step.
//!
//! # Why the error is ultimately bounded, and by how much
//!
//! The derivation behind [`analysis`] and [`sampled`]; every step is checked numerically by
//! the test named after it, in `tests/tests/dcal.rs` (steps 1–5 and 7, on random plants of
//! the box) and `cli/tests/cli.rs` (steps 6 and 7, the closed loop of `gendyn compare`).
//!
//! **Plant.** `M(q) q̈ + C(q, q̇) q̇ + g(q) + F_v q̇ + F_c sign(q̇) + T_d = τ`, with `C` in
//! Christoffel form (so `Ṁ − 2C` is skew), parameters `θ` in a box around the nominal `θ₀`
//! ([`Uncertainty`]: a payload box, per-link mass scale `1 ± σ`, friction `0 ≤ F_v, F_c`
//! up to bounds, `‖T_d‖ ≤ d`).
//!
//! **Step 1 — error dynamics.** From `q̇ = q̇_d + λe − r` and `q̈ = q̈_d + λė − ṙ`,
//!
//! ```text
//! M ṙ = −C r − K_v r − K_p e − k_n‖e‖² r + χ̃ + w − v_R,
//! χ̃ = M(q)(q̈_d + λė) + C(q, q̇)(q̇_d + λe) + g(q) + F_v(q̇ − q̇_d) − RNEA_θ(q_d, q̇_d, q̈_d),
//! w  = RNEA_θ(q_d, q̇_d, q̈_d) − RNEA_θ₀(q_d, q̇_d, q̈_d) + F_v q̇_d + F_c sign(q̇) + T_d.
//! ```
//! `χ̃` vanishes on the reference and is Lipschitz; `w` depends on the reference only, up to
//! the bounded Coulomb and disturbance terms. (test `step_1_error_dynamics`)
//!
//! **Step 2 — ρ.** `RNEA_θ − RNEA_θ₀ = Y(q_d, q̇_d, q̈_d)(θ − θ₀)` is linear in the
//! parameters, so `‖·‖` is convex in them and peaks at a vertex of the box. A payload
//! (point mass `m` in a COM box) is bilinear in `(m, c)`; [`analysis::payload_parameter_box`]
//! puts it in a box of `θ = (m, mc, I_o)`. With the triangle inequality between the pieces,
//! `‖w‖ ≤ ρ = max_t[max_vertices ‖Y_p Δθ_p‖ + max_δ ‖Σ_l δ_l τ_l‖ + ‖F_v q̇_d‖] + ‖F_c‖ + d`
//! ([`analysis::robust_bound`]). The compensation has no Coulomb term, so the whole
//! `F_c sign(q̇)` (norm ≤ `‖F_c‖`) is covered; a law compensating a nominal Coulomb
//! `F_c sign(q̇_d)` would need `2‖F_c‖` instead (the jump of the nominal friction's sign).
//! (test `step_2_rho_covers_the_mismatch`)
//!
//! **Step 3 — ζ.** With `m₂ ≥ ‖M‖`, `‖C(q, x)y‖ ≤ c_b‖x‖‖y‖`, and Lipschitz constants
//! `L_M, L_C, L_g` of `M`, `C` and `g` in `q` (mean value theorem along `q_d → q`;
//! [`analysis::DynamicsBounds`], sampled over the corner plants and multiplied by a margin),
//! expanding `χ̃` term by term with `ė = r − λe`:
//!
//! ```text
//! [M(q) − M(q_d)] q̈_d + λ M(q) r − λ² M(q) e          ≤ (L_M a_d + λ² m₂)‖e‖ + λ m₂ ‖r‖
//! [C(q, q̇_d) − C(q_d, q̇_d)] q̇_d                      ≤ L_C v_d² ‖e‖
//! λ C(q, q̇_d) e + λ C(q, e) q̇_d + λ² C(q, e) e         ≤ 2λ c_b v_d ‖e‖ + λ² c_b ‖e‖²
//! −C(q, r)(q̇_d + λe)                                  ≤ c_b v_d ‖r‖ + λ c_b ‖r‖‖e‖
//! g(q) − g(q_d) + F_v(λe − r)                          ≤ (L_g + λ f_v)‖e‖ + f_v ‖r‖
//! ```
//! so `‖χ̃‖ ≤ ζ₁‖e‖ + ζ₂‖e‖² + ζ₃‖r‖ + ζ₄‖r‖‖e‖` with the [`analysis::Zeta`] of
//! [`analysis::DcalBounds::zeta`] (`v_d, a_d = sup ‖q̇_d‖, ‖q̈_d‖`). Two of these bounds have
//! sharper forms on the reference's own velocity and acceleration, and each ζ takes the
//! smaller: the first two rows and `g(q) − g(q_d)` together are
//! `RNEA(q, q̇_d, q̈_d) − RNEA(q_d, q̇_d, q̈_d) ≤ L_d‖e‖` with
//! `L_d = sup ‖∂RNEA/∂q (q, q̇_d(t), q̈_d(t))‖` (replacing `L_M a_d + L_C v_d² + L_g`), and
//! since `C(q, x)y = C(q, y)x` (Christoffel symbols are symmetric) every `C(q, ·)q̇_d` and
//! `C(q, q̇_d)·` is bounded by `c_d = sup ‖C(q, q̇_d(t))‖` (replacing `c_b v_d`); both are
//! sampled at configurations paired with their reference time.
//! (tests `step_3_zeta_bounds_chi`, `step_3_the_reference_constants_bound_in_each_metric`)
//!
//! **Step 4 — V̇.** `V = ½ rᵀM r + ½ eᵀK_p e`. By skew symmetry and `K_p = K_pᵀ` the
//! cross terms cancel:
//! `V̇ = −rᵀK_v r − λ eᵀK_p e − k_n‖e‖²‖r‖² + rᵀχ̃ + rᵀw − rᵀv_R`.
//! The robust term: `rᵀw − ρ²‖r‖²/(ρ‖r‖ + ε) ≤ ρ‖r‖ε/(ρ‖r‖ + ε) ≤ ε`. Young's inequality,
//! `ζ₂‖e‖²‖r‖ ≤ ‖e‖²(k_n‖r‖²/2 + ζ₂²/(2k_n))` and `ζ₄‖r‖²‖e‖ ≤ ‖r‖²(k_n‖e‖²/2 + ζ₄²/(2k_n))`,
//! spends exactly the `k_n` term, leaving
//! `V̇ ≤ −a‖e‖² − b‖r‖² + ζ₁‖e‖‖r‖ + ε`, `a = λk_p,min − ζ₂²/(2k_n)`,
//! `b = k_v,min − ζ₃ − ζ₄²/(2k_n)`. (test `step_4_v_dot`)
//!
//! **Step 5 — gain conditions.** `a > 0`, `b > 0`, `4ab > ζ₁²` (the 2×2 form
//! `Q = [[a, −ζ₁/2], [−ζ₁/2, b]]` positive definite), `k_n > 0`, the law's `ρ` ≥ step 2's.
//! Then `V̇ ≤ −λ₃‖x‖² + ε` with `λ₃ = λ_min(Q)` and `x = [‖e‖, ‖r‖]`
//! ([`analysis::DcalAnalysis::new`] errs naming the first condition that fails).
//! (test `step_5_gain_conditions`)
//!
//! **Step 6 — bounds.** `λ₁‖x‖² ≤ V ≤ λ₂‖x‖²` with `λ₁ = ½min(m₁, k_p,min)`,
//! `λ₂ = ½max(m₂, k_p,max)`. Sharper than `V̇ ≤ −(λ₃/λ₂)V + ε`: with `x = [‖e‖, ‖r‖]`,
//! `V ≤ xᵀPx`, `P = ½diag(k_p,max, m₂)`, and `V̇ ≤ −xᵀQx + ε ≤ −c·xᵀPx + ε ≤ −cV + ε` for
//! `c = λ_min(P^{−½}QP^{−½}) ≥ λ₃/λ₂` ([`analysis::DcalAnalysis::decay`]), so
//! `V(t) ≤ V(0)e^{−ct} + (ε/c)(1 − e^{−ct})` (comparison lemma), giving `‖x‖ → √(ε/(cλ₁))`
//! and, sharper since `m₁` is small, `‖e‖ ≤ √(2V/k_p,min) → √(2ε/(c·k_p,min))` (`k_p,min` of
//! `K_p` in joint coordinates, so the bound is in radians). Both shrink with `ε` and with the
//! gains. (test `step_5_gain_conditions` for `c`;
//! `compare_dcal_stays_under_its_bounds_and_epsilon_shrinks_the_error` for the run)
//!
//! # Shaped gains
//!
//! Isotropic gains (`K_v = k_v I`) must satisfy `k_v > ζ₃` on every joint, the light wrist
//! included: on the Panda `K_v/m` of the wrist is then ~10⁴ /s, and a controller sampled at
//! period `T` needs `K_v T/m < 2` — at 1 kHz that loop diverges within milliseconds
//! (measured: `gendyn compare --gains isotropic --rate 1000 --unverified-rate`). The remedy
//! is to run the whole law and analysis in coordinates where the inertia is balanced. Any constant invertible
//! `S` gives coordinates `q̄ = S q` in which the plant is again a rigid-body plant,
//! `M̄ = S^{−ᵀ}MS^{−1}`, `C̄(q, x̄) = S^{−ᵀ}C(q, S^{−1}x̄)S^{−1}`, `ḡ = S^{−ᵀ}g`, `τ̄ = S^{−ᵀ}τ`
//! (kinetic energy and power are invariant), with `Ṁ̄ − 2C̄` still skew and the dynamics
//! still linear in the parameters — so steps 1–6 hold verbatim in `q̄`, every norm and
//! constant taken there. We take `S = W^½` for the metric `W = mean_t M₀(q_d(t))`
//! ([`analysis::inertia_metric`]): the nominal inertia along the motion, so `M̄ ≈ I` near the
//! reference, and every direction of motion — not every joint, since the Panda's inertia
//! couples joints 1 and 3, 2 and 4 strongly — gets a gain for its own inertia. (A diagonal
//! `S = diag(√M₀,ii)` was tried first: it leaves the scaled `M̄` with eigenvalues spread
//! over ~10³, as badly conditioned as before.) The isotropic recipe in `q̄`,
//! [`DcalGains::shaped`], maps back to `K_v = 2ω m̄₂ W`, `K_p = (ω² − 2λω) m̄₂ W` and the law at
//! the top of this page (`‖ē‖ = ‖e‖_W`, `τ = W^½ τ̄`); [`DcalAnalysis`] takes `K̄ = W^{−½}KW^{−½}`;
//! [`analysis::DcalBounds::estimate_in`] samples every constant in `q̄` (`ρ` bounds
//! `‖W^{−½}w‖`; the V function itself is the same in every coordinates).
//!
//! Over full turns of every joint the scaled constants are poor (the wrist passes its
//! singular posture, where `M̄` is nearly singular). Sampled instead in a *tube*
//! `‖q − q_d(t)‖_W ≤ R` around the reference ([`analysis::BoundOptions::tube`]), they hold
//! only there, and the argument closes when the bound itself keeps the motion inside:
//! `V(t) ≤ max(V(0), ε/c)` and `‖ē‖ ≤ √(2V/k̄_p,min)`, so
//! `√(2 max(V(0), ε/c)/k̄_p,min) ≤ R` ([`analysis::DcalAnalysis::check_tube`]) — while the state
//! is in the tube the constants hold and `V` obeys its bound, which keeps the state in the
//! tube. (tests `step_1…` to `step_5…` run on both the isotropic and the shaped setup)
//!
//! **Step 7 — a sampled loop.** A real controller computes the law at `t_k = kT` and holds
//! it (zero-order hold): `τ(t) = Y_dθ₀(t_k) + u(x_k)` on `[t_k, t_k + T)`, `u` the feedback
//! part, `x_k` the state at `t_k` ([`sampled`]). In step 1 this replaces `−u(t)` by `−u(x_k)`
//! and adds `Y_dθ₀(t) − Y_dθ₀(t_k)`. On a level set `V ≤ V̄` (so `‖ē‖ ≤ E = √(2V̄/k̄_p,min)`,
//! `‖r̄‖ ≤ R = √(2V̄/m₁)`, used only to bound the nonlinear factors), in `q̄`, for `t` in the
//! interval and `σ_r, σ_e` the largest `‖ṙ‖, ‖ė‖` on `[t_k, t]`:
//!
//! ```text
//! (i)   ‖Mṙ‖ ≤ A_r‖r(s)‖ + A_e‖e(s)‖ + K_r‖r_k‖ + k_p‖e_k‖ + B₀,
//!       A_r = c_d + c_b(R + λE) + ζ₃ + ζ₄E,  A_e = ζ₁ + ζ₂E,  K_r = k_v + k_nE² + f′(x*),
//!       B₀ = ρ_w + f(x*) − x*f′(x*) + T j_d
//! (ii)  ‖r(s)‖, ‖r_k‖ ≤ ‖r‖ + Tσ_r;  ‖e(s)‖, ‖e_k‖ ≤ ‖e‖ + Tσ_e
//! (iii) σ_e ≤ μ(‖r‖ + λ‖e‖ + Tσ_r),  μ = 1/(1 − λT)
//! (iv)  σ_r ≤ α_r‖r‖ + α_e‖e‖ + α₀ with D = m₁ − T(A_r + K_r) − T²μ(A_e + k_p) > 0,
//!       α_r = (A_r + K_r + Tμ(A_e + k_p))/D,  α_e = (A_e + k_p)(1 + μλT)/D,  α₀ = B₀/D;
//!       σ_e ≤ β_r‖r‖ + β_e‖e‖ + β₀ = μ[(1 + Tα_r)‖r‖ + (λ + Tα_e)‖e‖ + Tα₀]
//! ```
//! (`‖Cr‖ ≤ ‖C(q, q̇_d)r‖ + ‖C(q, ė)r‖`; `ζ` from step 3; `‖w‖ ≤ ρ_w`; the held feedback
//! `‖u(x_k)‖ ≤ (k_v + k_nE²)‖r_k‖ + k_p‖e_k‖ + ‖v_R(r_k)‖`, the robust term's size bounded by
//! a tangent of the concave `f(x) = ρ²x/(ρx + ε)` at some `x* ≥ 0`; `j_d` bounds the rate of
//! `Y_dθ₀`, [`analysis::DcalBounds::torque_rate`]; `k_v, k_p` the largest eigenvalues of
//! `K̄_v, K̄_p`.) Then step 4 with the held torque gains three terms: the robust term now uses
//! `r_k`, and `rᵀw − rᵀv_R(r_k) ≤ ε + 2ρ‖r − r_k‖` (since `rᵀw ≤ ρ‖r_k‖ + ρ‖r − r_k‖` and
//! `‖v_R‖ ≤ ρ`); the linear feedback moved by at most
//! `(k_v + k_nE²)‖r − r_k‖ + (k_p + 2k_nER)‖e − e_k‖`; the compensation by `Tj_d`. With
//! `‖r − r_k‖ ≤ Tσ_r`, `‖e − e_k‖ ≤ Tσ_e` and (iv):
//!
//! ```text
//! (v)   V̇ ≤ −xᵀQ_T x + l_e‖e‖ + l_r‖r‖ + ε + 2ρTα₀,
//!       Q_T = [[a, −z_T/2], [−z_T/2, b_T]],  b_T = b − T(k₁α_r + k₂β_r),  z_T = ζ₁ + T(k₁α_e + k₂β_e),
//!       l_e = 2ρTα_e,  l_r = T(2ρα_r + j_d + k₁α₀ + k₂β₀),  k₁ = k_v + k_nE²,  k₂ = k_p + 2k_nER
//! (vi)  lᵀx ≤ θλ_min(Q_T)‖x‖² + ‖l‖²/(4θλ_min(Q_T)), so V̇ ≤ −c_T V + ε_T with
//!       c_T = (1 − θ)c(Q_T), ε_T = ε + 2ρTα₀ + ‖l‖²/(4θλ_min(Q_T)), θ minimising ε_T/c_T
//! ```
//! and `V(t) ≤ V(0)e^{−c_T t} + (ε_T/c_T)(1 − e^{−c_T t})`, provided the motion stays in the
//! level set: `V̄ ≥ max(V(0), ε_T/c_T)` — the least such `V̄` is found by iterating (`ε_T/c_T`
//! grows with `V̄`), over a few tangents `x*` — and, with a tube, `E ≤ R_tube`. Every
//! condition is a requirement on `T`: [`DcalAnalysis::sampled`] errs naming the first that
//! fails, [`DcalAnalysis::largest_period`] is the largest `T` for which all hold. At `T → 0`
//! it is step 6 again. The bound assumes the torque is not saturated and is applied at `t_k`
//! (no computation delay); `gendyn compare --rate` measures what a one-sample delay does.
//!
//! This is an emulation bound, and on the comparison's Panda it is far from the loop's real
//! limit: with the +2 kg payload box the scaled inertia spans `m̄₁ = 0.11` to `m̄₂ = 12` in
//! the tube, so the smallest stiffness the continuous conditions accept, over the lightest
//! inertia, is already ~600 /s; the robust term's slope `ρ²/ε` and the level set's `R` add
//! to `A_r + K_r`. It admits `T ≤ 15 µs` there, while the loop is stable and within 1.34× of
//! its continuous error at 1 kHz (measured, `gendyn compare --rate 1000 --unverified-rate`).
//! (tests `step_7_…`)
//!
//! The sampled constants are estimates (a sampled supremum is a lower bound of the true
//! one; the margin of [`analysis::BoundOptions`] covers the gap seen in the tests).
//!
//! [`Uncertainty`]: analysis::Uncertainty

pub mod analysis;
pub mod check;
pub mod sampled;

pub use check::BoundCheck;
pub use sampled::SampledBound;

pub use analysis::{
    inertia_metric, BoundOptions, DcalAnalysis, DcalBounds, DcalError, DynamicsBounds, PayloadBox,
    RobustBound, SamplingConstants, Uncertainty, Zeta,
};

use crate::reference::JointReference;
use gendyn_core::constraint::check_result;
use gendyn_core::dynamics::Dynamics;
use gendyn_core::error::DynamicsError;
use nalgebra::{SMatrix, SVector};

/// Gains of [`DcalLaw`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcalGains<const N: usize> {
    /// `K_p`, symmetric positive definite.
    pub kp: SMatrix<f64, N, N>,
    /// `K_v`, symmetric positive definite.
    pub kv: SMatrix<f64, N, N>,
    /// `λ > 0` of the filtered error `r = ė + λ e` (scalar: the analysis needs `K_p λ` SPD).
    pub lambda: f64,
    /// `k_n ≥ 0`, the gain of `‖e‖² r`.
    pub kn: f64,
    /// `ρ ≥ 0`, the bound on the mismatch the robust term covers.
    pub rho: f64,
    /// `ε > 0`, the boundary layer of the robust term.
    pub eps: f64,
    /// The metric `W` (symmetric positive definite) the law's nonlinear and robust terms, and
    /// the analysis, measure errors in: `‖e‖_W = √(eᵀWe)`, the Euclidean norm in the
    /// coordinates `q̄ = W^½ q` (identity: joint coordinates). See "Shaped gains" in the
    /// module docs; `ρ` then bounds `‖W^{−½} w‖`.
    pub metric: SMatrix<f64, N, N>,
}

impl<const N: usize> DcalGains<N> {
    /// Isotropic gains whose nominal linear part is critically damped at `omega` (rad/s)
    /// for the inertia `inertia` (kg·m², e.g. the largest eigenvalue of `M`, so every mode
    /// is at least that fast): the loop `inertia·ë + K_v ė + (K_p + λK_v) e = 0` with
    /// `K_v = 2ω·inertia`, `K_p + λK_v = ω²·inertia`. Needs `0 < λ < ω/2` (so `K_p > 0`).
    pub fn critically_damped(
        omega: f64,
        inertia: f64,
        lambda: f64,
        kn: f64,
        rho: f64,
        eps: f64,
    ) -> Result<Self, DcalError> {
        Self::shaped(omega, &SMatrix::identity(), inertia, lambda, kn, rho, eps)
    }

    /// Gains shaped by the inertia (module docs, "Shaped gains"): [`Self::critically_damped`]
    /// in the coordinates `q̄ = W^½ q` — `K_v = 2ω·inertia·W`, `K_p = (ω² − 2λω)·inertia·W` —
    /// with `inertia` the largest eigenvalue of `W^{−½} M W^{−½}` (e.g.
    /// [`DynamicsBounds::m_max`] of bounds estimated in that metric). With `W` the nominal
    /// inertia along the motion ([`analysis::inertia_metric`]) every direction of motion
    /// gets the bandwidth `ω` for its own inertia, so the light wrist is not driven at the
    /// gains the heavy shoulder needs.
    pub fn shaped(
        omega: f64,
        metric: &SMatrix<f64, N, N>,
        inertia: f64,
        lambda: f64,
        kn: f64,
        rho: f64,
        eps: f64,
    ) -> Result<Self, DcalError> {
        for (name, v) in [("omega", omega), ("inertia", inertia)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad_gain(name, format!("must be finite and > 0, got {v}")));
            }
        }
        check_metric(metric)?;
        if !(lambda > 0.0 && lambda < 0.5 * omega) {
            return Err(bad_gain(
                "lambda",
                format!(
                    "must be in (0, ω/2) = (0, {}) so that K_p > 0, got {lambda}",
                    0.5 * omega
                ),
            ));
        }
        let kv = 2.0 * omega * inertia;
        let kp = omega * omega * inertia - lambda * kv;
        Ok(DcalGains {
            kp: metric * kp,
            kv: metric * kv,
            lambda,
            kn,
            rho,
            eps,
            metric: *metric,
        })
    }

    /// Diagonal gains in joint coordinates: `K_p = kp I`, `K_v = kv I`, `W = I`.
    pub fn diagonal(kp: f64, kv: f64, lambda: f64, kn: f64, rho: f64, eps: f64) -> Self {
        DcalGains {
            kp: SMatrix::identity() * kp,
            kv: SMatrix::identity() * kv,
            lambda,
            kn,
            rho,
            eps,
            metric: SMatrix::identity(),
        }
    }
}

fn check_metric<const N: usize>(metric: &SMatrix<f64, N, N>) -> Result<(), DcalError> {
    analysis::metric_inverse_sqrt(&nalgebra::DMatrix::from_column_slice(
        N,
        N,
        metric.as_slice(),
    ))
    .map(|_| ())
}

/// The parts of one control step, for analysis and plots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcalStep<const N: usize> {
    /// `e = q_d − q`.
    pub e: SVector<f64, N>,
    /// `r = ė + λ e`.
    pub r: SVector<f64, N>,
    /// The commanded torque.
    pub tau: SVector<f64, N>,
}

/// The desired compensation `Y_d θ₀ = RNEA₀(q_d, q̇_d, q̈_d)` of `nominal` along `reference`
/// at `t_k = k·dt`, `k = 0 … ⌈T/dt⌉` (the last at `T`): the stored table a sampled loop
/// indexes by its step count, for [`DcalLaw::control_with_compensation`].
pub fn compensation_table<const N: usize>(
    nominal: &mut dyn Dynamics,
    reference: &dyn JointReference,
    dt: f64,
) -> Result<Vec<SVector<f64, N>>, DynamicsError> {
    for (name, got) in [
        ("robot coordinates", nominal.nv()),
        ("reference coordinates", reference.nv()),
    ] {
        if got != N {
            return Err(DynamicsError::Dimension {
                name,
                got,
                expected: N,
            });
        }
    }
    if !(dt.is_finite() && dt > 0.0 && reference.duration() / dt <= 1e8) {
        return Err(DynamicsError::InvalidArgument {
            name: "dt",
            reason: format!(
                "must be finite and > 0 with at most 1e8 samples over the reference, got {dt}"
            ),
        });
    }
    let steps = (reference.duration() / dt).ceil() as usize;
    let (mut q, mut qd, mut qdd) = (
        SVector::<f64, N>::zeros(),
        SVector::<f64, N>::zeros(),
        SVector::<f64, N>::zeros(),
    );
    (0..=steps)
        .map(|k| {
            let t = (k as f64 * dt).min(reference.duration());
            reference.sample(t, q.as_mut_slice(), qd.as_mut_slice(), qdd.as_mut_slice())?;
            let mut tau = SVector::<f64, N>::zeros();
            nominal.inverse_dynamics(
                q.as_slice(),
                qd.as_slice(),
                qdd.as_slice(),
                tau.as_mut_slice(),
            )?;
            Ok(tau)
        })
        .collect()
}

/// The DCAL-like law for a robot with `N` coordinates.
#[derive(Clone, Debug)]
pub struct DcalLaw<const N: usize> {
    gains: DcalGains<N>,
    /// `W = I` (joint coordinates): the law skips the two products with `W`.
    identity_metric: bool,
}

fn bad_gain(name: &'static str, reason: String) -> DcalError {
    DcalError::Gain { name, reason }
}

fn is_spd<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    (m - m.transpose()).amax() <= 1e-12 * m.amax().max(1.0) && m.cholesky().is_some()
}

impl<const N: usize> DcalLaw<N> {
    /// Check the gains (`K_p`, `K_v` SPD, `λ > 0`, `k_n, ρ ≥ 0`, `ε > 0`, all finite) and the
    /// robot's size.
    pub fn new(robot: &dyn Dynamics, gains: DcalGains<N>) -> Result<Self, DcalError> {
        if robot.nv() != N {
            return Err(DynamicsError::Dimension {
                name: "robot coordinates (DcalLaw<N>)",
                got: robot.nv(),
                expected: N,
            }
            .into());
        }
        for (name, m) in [("K_p", &gains.kp), ("K_v", &gains.kv)] {
            if !m.iter().all(|x| x.is_finite()) || !is_spd(m) {
                return Err(bad_gain(
                    name,
                    "must be finite, symmetric and positive definite".into(),
                ));
            }
        }
        check_metric(&gains.metric)?;
        let scalars = [
            ("lambda", gains.lambda, gains.lambda > 0.0, "> 0"),
            ("k_n", gains.kn, gains.kn >= 0.0, "≥ 0"),
            ("rho", gains.rho, gains.rho >= 0.0, "≥ 0"),
            ("epsilon", gains.eps, gains.eps > 0.0, "> 0"),
        ];
        for (name, v, ok, need) in scalars {
            if !(ok && v.is_finite()) {
                return Err(bad_gain(
                    name,
                    format!("must be finite and {need}, got {v}"),
                ));
            }
        }
        let identity_metric = gains.metric == SMatrix::<f64, N, N>::identity();
        Ok(DcalLaw {
            gains,
            identity_metric,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &DcalGains<N> {
        &self.gains
    }

    /// One step with the compensation `Y_d θ₀` given (precomputed along the reference).
    #[allow(clippy::too_many_arguments)]
    pub fn control_with_compensation(
        &self,
        compensation: &SVector<f64, N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        q_des: &SVector<f64, N>,
        qd_des: &SVector<f64, N>,
    ) -> DcalStep<N> {
        let g = &self.gains;
        let e = q_des - q;
        let r = (qd_des - qd) + e * g.lambda;
        // ‖ē‖², ‖r̄‖ and W r: the nonlinear and robust terms in the coordinates q̄ = W^½ q,
        // mapped back to joint torques (τ = W^½ τ̄).
        let (w_r, e_w2) = if self.identity_metric {
            (r, e.norm_squared())
        } else {
            (g.metric * r, e.dot(&(g.metric * e)))
        };
        let r_w = r.dot(&w_r).max(0.0).sqrt();
        let robust = if g.rho > 0.0 {
            w_r * (g.rho * g.rho / (g.rho * r_w + g.eps))
        } else {
            SVector::zeros()
        };
        let tau = compensation + g.kv * r + g.kp * e + w_r * (g.kn * e_w2) + robust;
        DcalStep { e, r, tau }
    }

    /// One step with `Y_d θ₀ = RNEA(q_d, q̇_d, q̈_d)` of `nominal` (generated or generic).
    pub fn control(
        &self,
        nominal: &mut dyn Dynamics,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        q_des: &SVector<f64, N>,
        qd_des: &SVector<f64, N>,
        qdd_des: &SVector<f64, N>,
    ) -> Result<DcalStep<N>, DynamicsError> {
        let mut comp = SVector::<f64, N>::zeros();
        nominal.inverse_dynamics(
            q_des.as_slice(),
            qd_des.as_slice(),
            qdd_des.as_slice(),
            comp.as_mut_slice(),
        )?;
        let step = self.control_with_compensation(&comp, q, qd, q_des, qd_des);
        check_result("DCAL torque", step.tau.as_slice())?;
        Ok(step)
    }
}
