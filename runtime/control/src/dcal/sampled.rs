//! The sampled-data bound (step 7 of the [module docs](super)): the law computed at the
//! sample times `t_k = kT` and held constant in between (zero-order hold), its difference
//! from the continuous law bounded along the motion and folded into `V̇`, giving a bound on
//! `V` and on `‖e‖` that holds for the period `T` — or the condition that fails.

use super::analysis::{comparison_bound, generalized_min_eigenvalue, DcalAnalysis, DcalError};

/// The V bound of a sampled loop for one period (module docs, step 7):
/// `V(t) ≤ V(0)e^{−c_T t} + (ε_T/c_T)(1 − e^{−c_T t})` while `V(0) ≤ level`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledBound {
    /// The sample period `T` (s).
    pub period: f64,
    /// `V̄`: the level set `V ≤ V̄` the motion stays in, whose extent `E = √(2V̄/k̄_p,min)`,
    /// `R = √(2V̄/m₁)` the nonlinear terms were bounded with.
    pub level: f64,
    /// `c_T = (1 − θ) c(Q_T)`, the decay rate of the bound.
    pub decay: f64,
    /// `ε_T`: `ε` plus what the hold adds (`V̇ ≤ −c_T V + ε_T`).
    pub epsilon: f64,
    /// `Q_T = [[a, −z_T/2], [−z_T/2, b_T]]` as `[a, b_T, z_T]`: the continuous `Q` less what
    /// the hold's increments spend.
    pub q: [f64; 3],
    /// `sup ‖r̄̇‖` over a sample interval ending at a state `(ē, r̄)` of the level set is at
    /// most `α_r‖r̄‖ + α_e‖ē‖ + α₀`: `[α_r, α_e, α₀]` (step 7, (iv)).
    pub r_rate: [f64; 3],
    /// Likewise `sup ‖ē̇‖ ≤ β_r‖r̄‖ + β_e‖ē‖ + β₀`: `[β_r, β_e, β₀]`.
    pub e_rate: [f64; 3],
    /// `V̇ ≤ −xᵀQ_T x + l_e‖ē‖ + l_r‖r̄‖ + ε + 2ρTα₀` on the level set: `[l_e, l_r]` (step 7, (v)).
    pub linear: [f64; 2],
    /// The point `x*` of the tangent line bounding the robust term's size,
    /// `‖v_R(r)‖ ≤ f(x*) + f′(x*)(‖r‖ − x*)` with `f(x) = ρ²x/(ρx + ε)`.
    pub robust_tangent: f64,
    /// `k_p,min` in joint coordinates (for the bound on `‖e‖` in radians).
    pub kp_min: f64,
    /// `λ₁` of the analysis (`V ≥ λ₁‖x̄‖²`).
    pub lambda1: f64,
}

impl SampledBound {
    /// `V(t) ≤ V(0)e^{−c_T t} + (ε_T/c_T)(1 − e^{−c_T t})`.
    pub fn v_bound(&self, t: f64, v0: f64) -> f64 {
        comparison_bound(self.decay, self.epsilon, t, v0)
    }

    /// `‖e(t)‖ ≤ √(2 V_bound(t)/k_p,min)` (joint coordinates, rad).
    pub fn error_bound(&self, t: f64, v0: f64) -> f64 {
        (2.0 * self.v_bound(t, v0) / self.kp_min).sqrt()
    }

    /// The asymptotic bound on `‖x̄‖ = ‖[ē; r̄]‖`: `√(ε_T/(c_T λ₁))`.
    pub fn ultimate_state_bound(&self) -> f64 {
        (self.epsilon / (self.decay * self.lambda1)).sqrt()
    }

    /// The asymptotic error bound `√(2ε_T/(c_T k_p,min))`.
    pub fn ultimate_error_bound(&self) -> f64 {
        (2.0 * self.epsilon / (self.decay * self.kp_min)).sqrt()
    }
}

/// Tangent points tried for the robust term's bound, as multiples of `ε/ρ` (0: the slope
/// `ρ²/ε` through the origin; large: nearly the constant `ρ`).
const TANGENTS: [f64; 9] = [0.0, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0];

/// Why a level `V̄` fails for a period.
type Failure = (&'static str, String);

impl<const N: usize> DcalAnalysis<N> {
    /// The bound for the period `period` on the level set `V ≤ level`, the robust term
    /// bounded by its tangent at `tangent` (module docs, step 7, (i)–(v)) — without checking
    /// that the level closes (`V̄ ≥ max(V(0), ε_T/c_T)`, what [`Self::sampled`] finds). Errs
    /// naming the condition that fails.
    pub fn sampled_on_level(
        &self,
        period: f64,
        level: f64,
        tangent: f64,
    ) -> Result<SampledBound, DcalError> {
        self.sampled_at_level(period, level, tangent)
            .map_err(|(condition, detail)| DcalError::GainCondition { condition, detail })
    }

    fn sampled_at_level(
        &self,
        period: f64,
        level: f64,
        tangent: f64,
    ) -> Result<SampledBound, Failure> {
        let g = &self.gains;
        let s = &self.sampling;
        let z = &self.zeta;
        let (lambda, t) = (g.lambda, period);
        let e_max = (2.0 * level / self.scaled_kp_min).sqrt();
        let r_max = (2.0 * level / s.m_min).sqrt();
        if let Some(radius) = self.tube {
            if e_max > radius {
                return Err((
                    "the level set stays in the tube",
                    format!("‖ē‖ up to {e_max:.4} > tube radius {radius}"),
                ));
            }
        }
        // (i) ‖M ṙ‖ ≤ A_r‖r‖ + A_e‖e‖ + K_r‖r_k‖ + k_p‖e_k‖ + B₀ on the level set.
        let slope = g.rho * g.rho * g.eps / (g.rho * tangent + g.eps).powi(2);
        let intercept = g.rho * g.rho * tangent / (g.rho * tangent + g.eps) - slope * tangent;
        let a_r =
            s.reference_coriolis + s.coriolis * (r_max + lambda * e_max) + z.z3 + z.z4 * e_max;
        let a_e = z.z1 + z.z2 * e_max;
        let k_r = s.kv_max + g.kn * e_max * e_max + slope;
        let b0 = s.mismatch + intercept + t * s.torque_rate;
        // (ii)–(iv) σ_r = sup ‖ṙ‖ over the sample interval, in the state at its end.
        if lambda * t >= 1.0 {
            return Err(("λT < 1", format!("λT = {:.3}", lambda * t)));
        }
        let mu = 1.0 / (1.0 - lambda * t);
        let (h, gg) = (a_r + k_r, a_e + s.kp_max);
        let d = s.m_min - h * t - gg * mu * t * t;
        if d <= 0.0 {
            return Err((
                "m₁ > T(A_r + K_r) + T²μ(A_e + k_p)",
                format!("m₁ = {:.4}, T(A_r + K_r) = {:.4}", s.m_min, h * t),
            ));
        }
        let (alpha_r, alpha_e, alpha_0) = (
            (h + gg * mu * t) / d,
            gg * (1.0 + mu * lambda * t) / d,
            b0 / d,
        );
        let (beta_r, beta_e, beta_0) = (
            mu * (1.0 + t * alpha_r),
            mu * (lambda + t * alpha_e),
            mu * t * alpha_0,
        );
        // (v) V̇ ≤ −xᵀQ_T x + lᵀx + ε + 2ρTα₀.
        let k1 = s.kv_max + g.kn * e_max * e_max;
        let k2 = s.kp_max + 2.0 * g.kn * e_max * r_max;
        let a = self.a;
        let b_t = self.b - t * (k1 * alpha_r + k2 * beta_r);
        let z_t = z.z1 + t * (k1 * alpha_e + k2 * beta_e);
        if b_t <= 0.0 || 4.0 * a * b_t <= z_t * z_t {
            return Err((
                "Q_T positive definite",
                format!("a = {a:.4e}, b_T = {b_t:.4e}, z_T = {z_t:.4e}"),
            ));
        }
        let l_e = 2.0 * g.rho * t * alpha_e;
        let l_r = t * (2.0 * g.rho * alpha_r + s.torque_rate + k1 * alpha_0 + k2 * beta_0);
        let q_min = 0.5 * (a + b_t) - (0.25 * (a - b_t) * (a - b_t) + 0.25 * z_t * z_t).sqrt();
        let c = generalized_min_eigenvalue(a, b_t, z_t, 0.5 * s.kp_max, 0.5 * s.m_max);
        // lᵀx ≤ θ λ_min(Q_T)‖x‖² + ‖l‖²/(4θ λ_min(Q_T)), θ minimising (A + B/θ)/(1 − θ).
        let big_a = g.eps + 2.0 * g.rho * t * alpha_0;
        let big_b = (l_e * l_e + l_r * l_r) / (4.0 * q_min);
        let theta = if big_b > 0.0 {
            (-big_b + (big_b * big_b + big_a * big_b).sqrt()) / big_a
        } else {
            0.0
        };
        let epsilon = if theta > 0.0 {
            big_a + big_b / theta
        } else {
            big_a
        };
        Ok(SampledBound {
            period,
            level,
            decay: (1.0 - theta) * c,
            epsilon,
            q: [a, b_t, z_t],
            r_rate: [alpha_r, alpha_e, alpha_0],
            e_rate: [beta_r, beta_e, beta_0],
            linear: [l_e, l_r],
            robust_tangent: tangent,
            kp_min: self.kp_min,
            lambda1: self.lambda1,
        })
    }

    /// The sampled-data bound for the period `period` from `V(0) = v0` (module docs, step
    /// 7): for a few tangents of the robust term, the least level `V̄ ≥ max(V(0), ε_T/c_T)`
    /// that the bound keeps the motion in; of those, the one with the smallest ultimate level
    /// `ε_T/c_T`. Errs on a period that is not finite and > 0,
    /// or naming the condition that fails (the increments outgrow `m₁`, `Q_T` loses
    /// definiteness, the level leaves the tube, no level closes).
    pub fn sampled(&self, period: f64, v0: f64) -> Result<SampledBound, DcalError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(DcalError::Gain {
                name: "period",
                reason: format!("the sample period must be finite and > 0, got {period}"),
            });
        }
        if !(v0.is_finite() && v0 >= 0.0) {
            return Err(DcalError::Gain {
                name: "V(0)",
                reason: format!("must be finite and ≥ 0, got {v0}"),
            });
        }
        let mut best: Option<SampledBound> = None;
        let mut failure: Option<Failure> = None;
        // Without a robust term (ρ = 0) every tangent is the zero line: try one.
        let tangents = if self.gains.rho > 0.0 {
            &TANGENTS[..]
        } else {
            &TANGENTS[..1]
        };
        for &x in tangents {
            let tangent = if x > 0.0 {
                x * self.gains.eps / self.gains.rho
            } else {
                0.0
            };
            match self.closed_level(period, v0, tangent) {
                Ok(bound)
                    if best.is_none_or(|b| bound.epsilon / bound.decay < b.epsilon / b.decay) =>
                {
                    best = Some(bound)
                }
                Ok(_) => {}
                Err(f) => failure = failure.or(Some(f)),
            }
        }
        best.ok_or_else(|| {
            let (condition, detail) = failure.expect("a failure when nothing closed");
            DcalError::GainCondition {
                condition,
                detail: format!("sampled at T = {period:.3e} s: {detail}"),
            }
        })
    }

    /// The least level `V̄ = max(V(0), V_∞(V̄))` for one tangent, by the increasing iteration
    /// `V̄ ← max(V(0), V_∞(V̄))` from `max(V(0), ε/c)` (`V_∞` grows with `V̄`, so it
    /// converges to the least fixed point, if there is one).
    fn closed_level(&self, period: f64, v0: f64, tangent: f64) -> Result<SampledBound, Failure> {
        let mut level = v0.max(self.gains.eps / self.decay);
        for _ in 0..400 {
            let bound = self.sampled_at_level(period, level, tangent)?;
            let needed = v0.max(bound.epsilon / bound.decay);
            if needed <= level {
                return Ok(bound);
            }
            // Step slightly past the iterate so a converging sequence ends in finitely many
            // steps at a level that holds.
            level = needed * (1.0 + 1e-6);
        }
        Err((
            "a level set closes",
            format!("V̄ still growing at {level:.4e}"),
        ))
    }

    /// The largest period the sampled-data bound holds for from `V(0) = v0` (bisection to
    /// 0.1 %; [`Self::sampled`] holds at the returned period). Errs when it fails already at
    /// 1 ns.
    pub fn largest_period(&self, v0: f64) -> Result<f64, DcalError> {
        let mut lo = 1e-9;
        self.sampled(lo, v0)?;
        let mut hi = lo;
        while hi < 1.0 && self.sampled(hi, v0).is_ok() {
            lo = hi;
            hi *= 2.0;
        }
        while hi - lo > 1e-3 * lo {
            let mid = 0.5 * (lo + hi);
            if self.sampled(mid, v0).is_ok() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(lo)
    }
}
