//! Generated vs generic dynamics kernels on the shipped robots, same inputs, side by side.
//! Run: `cargo bench -p gendyn-benches` (results in target/criterion).
use criterion::{criterion_group, criterion_main, Criterion};
use gendyn_runtime::{Dynamics, ModelDynamics};
use std::hint::black_box;

fn bench_path(
    c: &mut Criterion,
    robot: &gendyn_robots::ShippedRobot,
    path: &str,
    d: &mut dyn Dynamics,
) {
    let n = d.nv();
    let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.2 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.3 - 0.1 * i as f64).collect();
    let qdd: Vec<f64> = (0..n).map(|i| 0.5 - 0.05 * i as f64).collect();
    let mut out = vec![0.0; n * n];
    let mut v = vec![0.0; n];
    let mut g = c.benchmark_group(format!("{}/{path}", robot.name));
    g.bench_function("M", |b| {
        b.iter(|| d.mass_matrix(black_box(&q), &mut out).unwrap())
    });
    g.bench_function("h", |b| {
        b.iter(|| d.nonlinear_effects(black_box(&q), &qd, &mut v).unwrap())
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            d.inverse_dynamics(black_box(&q), &qd, &qdd, &mut v)
                .unwrap()
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            d.forward_dynamics(black_box(&q), &qd, &qdd, &mut v)
                .unwrap()
        })
    });
    if d.coriolis_matrix(&q, &qd, &mut out).is_ok() {
        g.bench_function("coriolis", |b| {
            b.iter(|| d.coriolis_matrix(black_box(&q), &qd, &mut out).unwrap())
        });
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    for robot in [
        gendyn_robots::PANDA,
        gendyn_robots::UR5,
        gendyn_robots::IIWA14,
    ] {
        let mut generic = ModelDynamics::new(robot.model().expect("shipped robot loads"));
        bench_path(c, &robot, "generic", &mut generic);
        let mut generated = (robot.generated)();
        bench_path(c, &robot, "generated", generated.as_mut());
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
