//! The TOPP simplex (`gendyn_planning::lp`) against the microlp crate on random LPs of the
//! stage shape of McCarthy & Bobrow's eqs. 7–11 — `[B̄, Φ̄ᵀ, −a, −b] (τ, λ, s̈, ṡ²) = c`, box bounds,
//! one-sided contact forces, free `s̈` — and on small hand-made ones: same optimum, feasible,
//! and a vertex (at least `n − m` variables at a bound).

#![allow(clippy::needless_range_loop)]

use gendyn_planning::lp::{LpSolver, LpStatus};
use gendyn_tests::TestRng;
use microlp::{ComparisonOp, OptimizationDirection, Problem};

struct Lp {
    e: Vec<f64>,
    f: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    c: Vec<f64>,
}

fn oracle(lp: &Lp) -> Option<f64> {
    let (m, n) = (lp.f.len(), lp.c.len());
    let mut p = Problem::new(OptimizationDirection::Maximize);
    let vars: Vec<_> = (0..n)
        .map(|j| p.add_var(lp.c[j], (lp.lo[j], lp.hi[j])))
        .collect();
    for i in 0..m {
        let row: Vec<_> = (0..n).map(|j| (vars[j], lp.e[i * n + j])).collect();
        p.add_constraint(&row[..], ComparisonOp::Eq, lp.f[i]);
    }
    match p.solve() {
        Ok(microlp::SolveOutcome::Solution(s)) => Some(s.objective()),
        Ok(microlp::SolveOutcome::Interrupted(_)) => panic!("microlp interrupted"),
        Err(microlp::Error::Infeasible) => None,
        Err(e) => panic!("microlp: {e}"),
    }
}

/// A stage-shaped LP: n joints, p actuators, k internal forces; variables (τ, λ, u, x).
fn stage_lp(rng: &mut TestRng, n: usize, p: usize, k: usize, objective_u: bool) -> Lp {
    let nv = p + k + 2;
    let mut e = vec![0.0; n * nv];
    for i in 0..n {
        for j in 0..p {
            e[i * nv + j] = rng.range(-1.0, 1.0) + if i == j { 2.0 } else { 0.0 };
        }
        for j in 0..k {
            e[i * nv + p + j] = rng.range(-1.0, 1.0);
        }
        e[i * nv + p + k] = -rng.range(-2.0, 2.0); // −a
        e[i * nv + p + k + 1] = -rng.range(-1.0, 1.0); // −b
    }
    let f: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect(); // c
    let mut lo = vec![0.0; nv];
    let mut hi = vec![0.0; nv];
    for j in 0..p {
        let t = rng.range(5.0, 20.0);
        (lo[j], hi[j]) = (-t, t);
    }
    for j in 0..k {
        // Contact-like: the first is one-sided, the others boxed.
        (lo[p + j], hi[p + j]) = if j == 0 {
            (0.0, f64::INFINITY)
        } else {
            (-10.0, 10.0)
        };
    }
    (lo[p + k], hi[p + k]) = (f64::NEG_INFINITY, f64::INFINITY);
    (lo[p + k + 1], hi[p + k + 1]) = (0.0, rng.range(1.0, 10.0));
    let mut c = vec![0.0; nv];
    c[if objective_u { p + k } else { p + k + 1 }] = 1.0;
    Lp { e, f, lo, hi, c }
}

#[test]
fn agrees_with_microlp_on_stage_shaped_lps() {
    let mut rng = TestRng::new(77);
    let mut solver = LpSolver::new();
    let (mut optimal, mut infeasible) = (0, 0);
    for case in 0..300 {
        let (n, p, k) = [(7, 7, 0), (6, 6, 3), (7, 5, 3), (14, 14, 6), (3, 4, 1)][case % 5];
        let mut lp = stage_lp(&mut rng, n, p, k, case % 2 == 0);
        if case % 10 == 9 {
            // Gravity far beyond the torques: mostly infeasible.
            lp.f.iter_mut().for_each(|v| *v *= 40.0);
        }
        let status = solver.maximize(&lp.e, &lp.f, &lp.lo, &lp.hi, &lp.c);
        let reference = oracle(&lp);
        match (status, reference) {
            (LpStatus::Optimal, Some(obj)) => {
                optimal += 1;
                let y = solver.solution();
                let ours: f64 = y.iter().zip(&lp.c).map(|(a, b)| a * b).sum();
                assert!(
                    (ours - obj).abs() <= 1e-7 * (1.0 + obj.abs()),
                    "case {case}: {ours} vs {obj}"
                );
                let nv = lp.c.len();
                for i in 0..n {
                    let r: f64 = (0..nv).map(|j| lp.e[i * nv + j] * y[j]).sum::<f64>() - lp.f[i];
                    assert!(r.abs() < 1e-8, "case {case}: row {i} residual {r}");
                }
                let mut at_bound = 0;
                for j in 0..nv {
                    assert!(
                        y[j] >= lp.lo[j] - 1e-9 && y[j] <= lp.hi[j] + 1e-9,
                        "case {case}: y[{j}]"
                    );
                    at_bound += usize::from(
                        (y[j] - lp.lo[j]).abs() <= 1e-9 * (1.0 + lp.lo[j].abs())
                            || (y[j] - lp.hi[j]).abs() <= 1e-9 * (1.0 + lp.hi[j].abs()),
                    );
                }
                // A vertex: nv − n non-basic variables at bounds (u is free but basic here
                // or its reduced cost vanishes; allow one for it).
                assert!(
                    at_bound + 1 >= nv - n,
                    "case {case}: only {at_bound} of {nv} at a bound"
                );
            }
            (LpStatus::Infeasible, None) => infeasible += 1,
            (s, r) => panic!("case {case}: ours {s:?}, microlp {r:?}"),
        }
    }
    assert!(
        optimal > 150 && infeasible > 10,
        "{optimal} optimal, {infeasible} infeasible"
    );
}

#[test]
fn small_cases_infeasible_unbounded_degenerate() {
    let mut s = LpSolver::new();
    // max y0 + y1, y0 + y1 = 1, y ∈ [0, 2]²: optimum 1 on an edge; a vertex is returned.
    assert_eq!(
        s.maximize(&[1.0, 1.0], &[1.0], &[0.0, 0.0], &[2.0, 2.0], &[1.0, 1.0]),
        LpStatus::Optimal
    );
    let y = s.solution();
    assert!(
        (y[0] + y[1] - 1.0).abs() < 1e-12 && (y[0] * y[1]).abs() < 1e-12,
        "{y:?}"
    );
    // y0 − y1 = 5 with y ∈ [0, 2]²: infeasible.
    assert_eq!(
        s.maximize(&[1.0, -1.0], &[5.0], &[0.0, 0.0], &[2.0, 2.0], &[1.0, 0.0]),
        LpStatus::Infeasible
    );
    // max y0 with y0 − y1 = 0, y1 free above: unbounded.
    let inf = f64::INFINITY;
    assert_eq!(
        s.maximize(&[1.0, -1.0], &[0.0], &[0.0, 0.0], &[inf, inf], &[1.0, 0.0]),
        LpStatus::Unbounded
    );
    // Free variables and a degenerate vertex: max u with τ = a u (a = 2), τ ∈ [−4, 4].
    let ninf = f64::NEG_INFINITY;
    assert_eq!(
        s.maximize(
            &[1.0, -2.0],
            &[0.0],
            &[-4.0, ninf],
            &[4.0, inf],
            &[0.0, 1.0]
        ),
        LpStatus::Optimal
    );
    assert!((s.solution()[1] - 2.0).abs() < 1e-12);
    // Bounds crossed or NaN: infeasible, not a panic.
    assert_eq!(
        s.maximize(&[1.0], &[0.0], &[1.0], &[0.0], &[1.0]),
        LpStatus::Infeasible
    );
    assert_eq!(
        s.maximize(&[1.0], &[0.0], &[f64::NAN], &[0.0], &[1.0]),
        LpStatus::Infeasible
    );
}

#[test]
fn warm_starts_give_the_same_optima() {
    // A sequence of neighbouring stage LPs (as TOPP's consecutive stages): warm and cold
    // solves and microlp agree.
    let mut rng = TestRng::new(78);
    let (mut warm, mut cold) = (LpSolver::new(), LpSolver::new());
    warm.set_warm_start(true);
    let base = stage_lp(&mut rng, 7, 7, 3, true);
    let mut compared = 0;
    for step in 0..200 {
        let mut lp = Lp {
            e: base.e.clone(),
            f: base.f.clone(),
            lo: base.lo.clone(),
            hi: base.hi.clone(),
            c: base.c.clone(),
        };
        let t = step as f64 * 0.01;
        for v in lp.e.iter_mut() {
            *v *= 1.0 + 0.05 * t.sin();
        }
        for (i, v) in lp.f.iter_mut().enumerate() {
            *v += 0.3 * (t + i as f64).cos();
        }
        let sw = warm.maximize(&lp.e, &lp.f, &lp.lo, &lp.hi, &lp.c);
        let sc = cold.maximize(&lp.e, &lp.f, &lp.lo, &lp.hi, &lp.c);
        assert_eq!(sw, sc, "step {step}");
        if sw == LpStatus::Optimal {
            let obj = |y: &[f64]| y.iter().zip(&lp.c).map(|(a, b)| a * b).sum::<f64>();
            let (ow, oc) = (obj(warm.solution()), obj(cold.solution()));
            let reference = oracle(&lp).unwrap();
            assert!(
                (ow - oc).abs() <= 1e-8 * (1.0 + oc.abs())
                    && (ow - reference).abs() <= 1e-7 * (1.0 + reference.abs()),
                "step {step}: {ow} {oc} {reference}"
            );
            compared += 1;
        }
    }
    assert!(compared > 100, "{compared}");
}
