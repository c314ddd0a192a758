//! How the generic path grows with the robot: RNEA, ABA (O(n) per call), the mass matrix
//! (O(n²) entries; O(n·depth) work by CRBA) and a 100-stage fixed-grid TOPP (O(n) per point)
//! on synthetic serial chains of 50, 200 and 1000 revolute joints and random trees of 500 and
//! 2000 links, built in memory as URDF text. One state per kernel, evaluated repeatedly.
//! Beside them, `zero fill nv²`: writing the nv² zeros of an output the mass matrix's size,
//! no algorithm at all — the floor of any O(n²) output on this machine (on a 2000-link tree
//! the 32 MB matrix leaves the cache, so that floor grows faster than n² between the sizes).
//!
//! `cargo bench -p gendyn-benches --bench scale`; then
//! `python3 benches/scale_exponents.py` prints the measured exponents (slope of log time
//! over log n between the smallest and the largest of each family).

use criterion::{criterion_group, criterion_main, Criterion};
use gendyn_core::random::SplitMix64;
use gendyn_core::{Dynamics, Model, ModelDynamics};
use gendyn_planning::path::{CubicSpline, SplineEnd};
use gendyn_planning::topp::{solve, Bounds, ToppLimits, ToppOptions};
use std::hint::black_box;

/// A URDF of `n` revolute joints: link `k` hangs from `parent(k)` (a chain: `k − 1`).
fn synthetic_urdf(name: &str, n: usize, parent: impl Fn(usize) -> usize) -> String {
    let mut s = format!("<robot name=\"{name}\">\n<link name=\"l0\"/>\n");
    for k in 1..=n {
        let axis = ["1 0 0", "0 1 0", "0 0 1"][k % 3];
        s.push_str(&format!(
            "<link name=\"l{k}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"1\"/>\
             <inertia ixx=\"0.01\" iyy=\"0.012\" izz=\"0.008\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>\
             </inertial></link>\n<joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{}\"/>\
             <child link=\"l{k}\"/><origin xyz=\"0 0.01 0.1\" rpy=\"0.1 0 0\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"1e7\" velocity=\"10\"/></joint>\n",
            parent(k)
        ));
    }
    s.push_str("</robot>\n");
    s
}

fn robots() -> Vec<(String, Model)> {
    let mut out = Vec::new();
    for n in [50, 200, 1000] {
        let name = format!("chain{n}");
        let text = synthetic_urdf(&name, n, |k| k - 1);
        out.push((name.clone(), Model::from_urdf_str(&text, &name).unwrap()));
    }
    for n in [500, 2000] {
        // Random recursive tree: each link's parent drawn among the links before it.
        let mut rng = SplitMix64::new(n as u64);
        let parents: Vec<usize> = (0..=n)
            .map(|k| {
                if k == 0 {
                    0
                } else {
                    (rng.uniform() * k as f64) as usize
                }
            })
            .collect();
        let name = format!("tree{n}");
        let text = synthetic_urdf(&name, n, |k| parents[k]);
        out.push((name.clone(), Model::from_urdf_str(&text, &name).unwrap()));
    }
    out
}

/// A robot with its state, path and limits, ready to bench.
struct Case {
    name: String,
    robot: ModelDynamics,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    path: CubicSpline,
    limits: ToppLimits,
}

fn cases() -> Vec<Case> {
    robots()
        .into_iter()
        .map(|(name, model)| {
            let n = model.nv();
            let mut rng = SplitMix64::new(1);
            let (q, qd, qdd) = (rng.vector(n, 1.0), rng.vector(n, 1.0), rng.vector(n, 1.0));
            let waypoints: Vec<Vec<f64>> = (0..5).map(|_| rng.vector(n, 0.5)).collect();
            let path = CubicSpline::new(
                &[0.0, 0.25, 0.5, 0.75, 1.0],
                &waypoints,
                SplineEnd::NotAKnot,
            )
            .unwrap();
            let limits = ToppLimits::new(
                n,
                Bounds::symmetric(&vec![1e7; n]),
                Bounds::symmetric(&vec![10.0; n]),
                None,
            )
            .unwrap();
            Case {
                name,
                robot: ModelDynamics::new(model),
                q,
                qd,
                qdd,
                path,
                limits,
            }
        })
        .collect()
}

/// One group per kernel with every robot in it, so that the sizes a growth exponent compares
/// are measured seconds apart (this machine's speed drifts between minutes).
fn bench(c: &mut Criterion) {
    let mut cases = cases();
    let options = ToppOptions {
        stages: 100,
        refinement: None,
        ..Default::default()
    };
    for kernel in [
        "rnea",
        "aba",
        "mass_matrix",
        "zero fill nv²",
        "topp 100 stages",
    ] {
        let mut g = c.benchmark_group(format!("scale {kernel}"));
        g.sample_size(10);
        for case in &mut cases {
            let n = case.q.len();
            let (mut out, mut m) = (vec![0.0; n], vec![0.0; n * n]);
            let Case {
                robot,
                q,
                qd,
                qdd,
                path,
                limits,
                ..
            } = case;
            g.bench_function(case.name.as_str(), |b| match kernel {
                "rnea" => b.iter(|| {
                    robot
                        .inverse_dynamics(black_box(q), qd, qdd, &mut out)
                        .unwrap()
                }),
                "aba" => b.iter(|| {
                    robot
                        .forward_dynamics(black_box(q), qd, qdd, &mut out)
                        .unwrap()
                }),
                "mass_matrix" => b.iter(|| robot.mass_matrix(black_box(q), &mut m).unwrap()),
                "zero fill nv²" => b.iter(|| black_box(&mut m).fill(0.0)),
                _ => b.iter(|| solve(robot, path, limits, &options).unwrap().duration),
            });
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
