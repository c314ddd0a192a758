//! Generated and interpreted constraint kernels against the CasADi references
//! (`tests/reference/constraints.json`, written by `generate.py`): `A`, `b`, `Φ`, `Φ̇`, `Ψ`
//! to 1e-10 and `∂A/∂q`, `∂b/∂q`, `∂b/∂q̇` to 1e-9 in the norm of docs/theory.md §1.

use gendyn_codegen::Interpreted;
use gendyn_core::constraint::DerivativeBuffers;
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState};
use gendyn_tests::{deviation, permutation_by_name, rows_to_ours, shipped_constraint_set, to_ours};
use serde::Deserialize;

#[derive(Deserialize)]
struct File {
    sets: Vec<Set>,
}

#[derive(Deserialize)]
struct Set {
    robot: String,
    name: String,
    joint_names: Vec<String>,
    parameters: Vec<String>,
    references: Vec<String>,
    rows: usize,
    holonomic_rows: usize,
    states: Vec<Sample>,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct Sample {
    q: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
    params: Vec<f64>,
    reference: Vec<f64>,
    reference_d: Vec<f64>,
    reference_dd: Vec<f64>,
    A: Vec<Vec<f64>>,
    b: Vec<f64>,
    phi: Vec<f64>,
    phi_dot: Vec<f64>,
    psi: Vec<f64>,
    dA_dq: Vec<Vec<Vec<f64>>>,
    db_dq: Vec<Vec<f64>>,
    db_dqd: Vec<Vec<f64>>,
}

fn load() -> File {
    let path = format!("{}/reference/constraints.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// `dA_dq[i][j][k]` (reference joint order) as gendyn's (m·nv)×nv column-major layout.
fn tensor_to_ours(perm: &[usize], t: &[Vec<Vec<f64>>]) -> Vec<f64> {
    let (m, n) = (t.len(), perm.len());
    let mut out = vec![0.0; m * n * n];
    for (i, a) in t.iter().enumerate() {
        for (j, b) in a.iter().enumerate() {
            for (k, x) in b.iter().enumerate() {
                out[(i + m * perm[j]) + m * n * perm[k]] = *x;
            }
        }
    }
    out
}

#[test]
fn every_shipped_set_has_a_reference() {
    let file = load();
    for c in &gendyn_robots::ALL_CONSTRAINTS {
        assert!(
            file.sets
                .iter()
                .any(|s| s.robot == c.robot && s.name == c.name),
            "{}/{} has no reference",
            c.robot,
            c.name
        );
    }
}

#[test]
fn generated_and_interpreted_match_casadi() {
    let file = load();
    for set in &file.sets {
        let shipped = gendyn_robots::ALL_CONSTRAINTS
            .iter()
            .find(|c| c.robot == set.robot && c.name == set.name)
            .unwrap();
        let (model, derived) = shipped_constraint_set(shipped);
        let interpreted = Interpreted::new(&derived);
        let generated = gendyn_robots::generated_constraint(&set.robot, &set.name).unwrap();
        let perm = permutation_by_name(&model, &set.robot, &set.joint_names);
        let mut worst = [0.0f64; 2];
        for mut con in [Box::new(interpreted) as Box<dyn Constraint>, generated] {
            assert_eq!(con.rows(), set.rows, "{}", set.name);
            assert_eq!(con.holonomic_rows(), set.holonomic_rows, "{}", set.name);
            let params: Vec<&str> = (0..con.parameter_count())
                .map(|i| con.parameter_name(i))
                .collect();
            assert_eq!(params, set.parameters, "{}", set.name);
            let refs: Vec<&str> = (0..con.reference_count())
                .map(|i| con.reference_name(i))
                .collect();
            assert_eq!(refs, set.references, "{}", set.name);
            for s in &set.states {
                let (q, qd) = (to_ours(&perm, &s.q), to_ours(&perm, &s.qd));
                let state = ConstraintState::new(&q, &qd, s.t, &s.params).with_reference(
                    &s.reference,
                    &s.reference_d,
                    &s.reference_dd,
                );
                let mut out = ConstraintBuffers::new(con.as_ref());
                con.evaluate(&state, &mut out.terms()).unwrap();
                for (ours, theirs, what) in [
                    (out.a.clone(), rows_to_ours(&perm, &s.A), "A"),
                    (out.b.clone(), s.b.clone(), "b"),
                    (out.phi.clone(), s.phi.clone(), "phi"),
                    (out.phi_dot.clone(), s.phi_dot.clone(), "phi_dot"),
                    (out.psi.clone(), s.psi.clone(), "psi"),
                ] {
                    let d = deviation(&ours, &theirs);
                    worst[0] = worst[0].max(d);
                    assert!(d <= 1e-10, "{}/{} {what}: {d:e}", set.robot, set.name);
                }
                let mut der = DerivativeBuffers::new(con.as_ref());
                con.derivatives(&state, &mut der.terms()).unwrap();
                for (ours, theirs, what) in [
                    (&der.da_dq, tensor_to_ours(&perm, &s.dA_dq), "dA_dq"),
                    (&der.db_dq, rows_to_ours(&perm, &s.db_dq), "db_dq"),
                    (&der.db_dqd, rows_to_ours(&perm, &s.db_dqd), "db_dqd"),
                ] {
                    let d = deviation(ours, &theirs);
                    worst[1] = worst[1].max(d);
                    assert!(d <= 1e-9, "{}/{} {what}: {d:e}", set.robot, set.name);
                }
            }
        }
        println!(
            "{}/{}: worst deviation terms {:.1e}, derivatives {:.1e}",
            set.robot, set.name, worst[0], worst[1]
        );
    }
}
