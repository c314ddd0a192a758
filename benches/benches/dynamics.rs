//! Generic-path dynamics kernels on the shipped robots.
use criterion::{criterion_group, criterion_main, Criterion};
use gendyn_runtime::{Dynamics, ModelDynamics};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    for robot in gendyn_robots::ALL {
        let model = robot.model().expect("shipped robot loads");
        let n = model.nv();
        let mut dynamics = ModelDynamics::new(model);
        let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.2 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.3 - 0.1 * i as f64).collect();
        let qdd: Vec<f64> = (0..n).map(|i| 0.5 - 0.05 * i as f64).collect();
        let mut out = vec![0.0; n * n];
        let mut v = vec![0.0; n];
        let mut g = c.benchmark_group(robot.name);
        g.bench_function("crba", |b| {
            b.iter(|| dynamics.mass_matrix(black_box(&q), &mut out).unwrap())
        });
        g.bench_function("rnea", |b| {
            b.iter(|| {
                dynamics
                    .inverse_dynamics(black_box(&q), &qd, &qdd, &mut v)
                    .unwrap()
            })
        });
        g.bench_function("nle", |b| {
            b.iter(|| {
                dynamics
                    .nonlinear_effects(black_box(&q), &qd, &mut v)
                    .unwrap()
            })
        });
        g.bench_function("aba", |b| {
            b.iter(|| {
                dynamics
                    .forward_dynamics(black_box(&q), &qd, &qdd, &mut v)
                    .unwrap()
            })
        });
        g.bench_function("coriolis", |b| {
            b.iter(|| {
                dynamics
                    .coriolis_matrix(black_box(&q), &qd, &mut out)
                    .unwrap()
            })
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
