//! Generated vs generic dynamics kernels (and the Rust peer dynibo) on Panda, UR5 and iiwa,
//! same inputs, side by side. Run: `cargo bench -p gendyn-benches` (HTML in
//! target/criterion); the table and the peer comparison are in benches/README.md.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use gendyn_core::nalgebra::{SMatrix, SVector};
use gendyn_core::{configuration, Dynamics, LawForm, ModelDynamics};
use std::hint::black_box;

const STATES: usize = 64;

fn states(n: usize, scale: f64, seed: u64) -> Vec<Vec<f64>> {
    let mut s = seed;
    (0..STATES)
        .map(|_| {
            (0..n)
                .map(|_| {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    scale * (((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0)
                })
                .collect()
        })
        .collect()
}

/// `STATES` configurations of `d`: entries in ±2 on a vector space; else the neutral
/// configuration moved along random tangent vectors (unit quaternions), so a floating base
/// is benchmarked at valid configurations.
fn configurations(d: &dyn Dynamics) -> Vec<Vec<f64>> {
    let steps = states(d.nv(), 2.0, 1);
    match d.configuration_space() {
        None => steps,
        Some(space) => {
            let q0 = configuration::neutral(&space);
            steps
                .iter()
                .map(|v| {
                    let mut q = vec![0.0; space.nq];
                    configuration::integrate(&space, &q0, v, &mut q).expect("lengths");
                    q
                })
                .collect()
        }
    }
}

/// Typed calls of a generated robot type: `$ty::mass_matrix(&SVector)` etc. (`$nq`
/// configuration entries, `$n` velocities).
macro_rules! bench_generated {
    ($c:expr, $name:literal, $ty:ty, $nq:literal, $n:literal) => {{
        let (q, qd, qdd) = (
            configurations(&<$ty>::default()),
            states($n, 1.0, 2),
            states($n, 2.0, 3),
        );
        let sv = |x: &Vec<Vec<f64>>| {
            x.iter()
                .map(|v| SVector::<f64, $n>::from_column_slice(v))
                .collect::<Vec<_>>()
        };
        let q: Vec<SVector<f64, $nq>> = q.iter().map(|v| SVector::from_column_slice(v)).collect();
        let (qd, qdd) = (sv(&qd), sv(&qdd));
        let mut g = $c.benchmark_group(concat!($name, "/generated"));
        let mut k = 0usize;
        let mut next = || {
            k = (k + 1) % STATES;
            k
        };
        g.bench_function("M", |b| {
            b.iter(|| <$ty>::mass_matrix(black_box(&q[next()])))
        });
        g.bench_function("h", |b| {
            b.iter(|| {
                let i = next();
                <$ty>::nonlinear_effects(black_box(&q[i]), &qd[i])
            })
        });
        g.bench_function("g", |b| {
            b.iter(|| <$ty>::gravity_torque(black_box(&q[next()])))
        });
        g.bench_function("rnea", |b| {
            b.iter(|| {
                let i = next();
                <$ty>::inverse_dynamics(black_box(&q[i]), &qd[i], &qdd[i])
            })
        });
        g.bench_function("aba", |b| {
            b.iter(|| {
                let i = next();
                <$ty>::forward_dynamics(black_box(&q[i]), &qd[i], &qdd[i])
            })
        });
        g.finish();
    }};
}

fn bench_generic(c: &mut Criterion, name: &str, robot: &gendyn_robots::ShippedRobot) {
    let mut d = ModelDynamics::new(robot.model().expect("shipped robot loads"));
    bench_dynamics(c, &format!("{name}/generic"), &mut d);
    // The analytical RNEA derivatives (ModelDynamics only: not a trait method).
    let n = d.nv();
    let (q, qd, qdd) = (configurations(&d), states(n, 1.0, 2), states(n, 2.0, 3));
    let (mut dq, mut dv) = (vec![0.0; n * n], vec![0.0; n * n]);
    let mut k = 0usize;
    let mut g = c.benchmark_group(format!("{name}/generic"));
    g.bench_function("rnea derivatives", |b| {
        b.iter(|| {
            k = (k + 1) % STATES;
            d.inverse_dynamics_derivatives(black_box(&q[k]), &qd[k], &qdd[k], &mut dq, &mut dv)
                .unwrap()
        })
    });
    g.finish();
}

/// A generated robot through the slice-based `Dynamics` trait (checks, copies and a
/// dynamic call included), to set beside its typed calls.
fn bench_generated_trait(c: &mut Criterion, name: &str, robot: &gendyn_robots::ShippedRobot) {
    let mut d = (robot.generated)();
    bench_dynamics(c, &format!("{name}/generated via Dynamics"), d.as_mut());
}

/// M, h, g, RNEA and ABA of any `Dynamics` through `&mut dyn Dynamics`.
fn bench_dynamics(c: &mut Criterion, group: &str, d: &mut dyn Dynamics) {
    let n = d.nv();
    let (q, qd, qdd) = (configurations(d), states(n, 1.0, 2), states(n, 2.0, 3));
    let (mut m, mut v) = (vec![0.0; n * n], vec![0.0; n]);
    let mut g = c.benchmark_group(group);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % STATES;
        k
    };
    g.bench_function("M", |b| {
        b.iter(|| d.mass_matrix(black_box(&q[next()]), &mut m).unwrap())
    });
    g.bench_function("h", |b| {
        b.iter(|| {
            let i = next();
            d.nonlinear_effects(black_box(&q[i]), &qd[i], &mut v)
                .unwrap()
        })
    });
    g.bench_function("g", |b| {
        b.iter(|| d.gravity_torque(black_box(&q[next()]), &mut v).unwrap())
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let i = next();
            d.inverse_dynamics(black_box(&q[i]), &qd[i], &qdd[i], &mut v)
                .unwrap()
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            let i = next();
            d.forward_dynamics(black_box(&q[i]), &qd[i], &qdd[i], &mut v)
                .unwrap()
        })
    });
    g.finish();
}

fn bench_dynibo(c: &mut Criterion, name: &str, robot: &gendyn_robots::ShippedRobot) {
    let path = format!(
        "{}/../robots/urdf/{}",
        env!("CARGO_MANIFEST_DIR"),
        robot.file
    );
    let Ok(mut r) = dynibo::Robot::from_urdf(&path) else {
        eprintln!("dynibo cannot load {path}; skipped");
        return;
    };
    let n = r.generalized_count();
    let (q, qd, qdd) = (states(n, 2.0, 1), states(n, 1.0, 2), states(n, 2.0, 3));
    let (mut m, mut v) = (vec![0.0; n * n], vec![0.0; n]);
    let mut g = c.benchmark_group(format!("{name}/dynibo"));
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % STATES;
        k
    };
    g.bench_function(BenchmarkId::from_parameter("M"), |b| {
        b.iter(|| r.mass_matrix(black_box(&q[next()]), &mut m).unwrap())
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let i = next();
            r.inverse_dynamics(black_box(&q[i]), &qd[i], &qdd[i], &[], &mut v)
                .unwrap()
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            let i = next();
            r.forward_dynamics(black_box(&q[i]), &qd[i], &qdd[i], &[], &mut v)
                .unwrap()
        })
    });
    g.finish();
}

/// `count` Panda states: the 64 random states of `seed` repeated, each shifted by a small
/// multiple of its index (so no two are equal).
fn batch_states(count: usize, scale: f64, seed: u64) -> Vec<[f64; 7]> {
    let step = 1.0 / count as f64;
    states(7, scale, seed)
        .iter()
        .cycle()
        .take(count)
        .enumerate()
        .map(|(k, v)| std::array::from_fn(|i| v[i] + step * k as f64))
        .collect()
}

/// 10⁴ states through the Panda's batch kernels on one thread (`_batch`) and split
/// across the machine's threads (`_batch_parallel`): criterion reports the whole batch.
fn bench_batch_parallel(c: &mut Criterion) {
    use gendyn_robots::Panda;
    const BATCH: usize = 10_000;
    let arrays = |scale: f64, seed: u64| batch_states(BATCH, scale, seed);
    let (q, qd, qdd) = (arrays(2.0, 21), arrays(1.0, 22), arrays(2.0, 23));
    let mut g = c.benchmark_group(format!(
        "panda/batch of 10000, {} threads",
        rayon::current_num_threads()
    ));
    let mut m = vec![[0.0; 49]; BATCH];
    g.bench_function("M batch", |b| {
        b.iter(|| Panda::mass_matrix_batch(black_box(&q), &mut m))
    });
    g.bench_function("M batch parallel", |b| {
        b.iter(|| Panda::mass_matrix_batch_parallel(black_box(&q), &mut m))
    });
    let mut tau = vec![[0.0; 7]; BATCH];
    g.bench_function("rnea batch", |b| {
        b.iter(|| Panda::inverse_dynamics_batch(black_box(&q), &qd, &qdd, &mut tau))
    });
    g.bench_function("rnea batch parallel", |b| {
        b.iter(|| Panda::inverse_dynamics_batch_parallel(black_box(&q), &qd, &qdd, &mut tau))
    });
    let (mut acc, mut piv) = (vec![[0.0; 7]; BATCH], vec![[0.0; 7]; BATCH]);
    g.bench_function("aba batch", |b| {
        b.iter(|| {
            Panda::forward_dynamics_with_pivots_batch(black_box(&q), &qd, &qdd, &mut acc, &mut piv)
        })
    });
    g.bench_function("aba batch parallel", |b| {
        b.iter(|| {
            Panda::forward_dynamics_with_pivots_batch_parallel(
                black_box(&q),
                &qd,
                &qdd,
                &mut acc,
                &mut piv,
            )
        })
    });
    g.finish();
}

/// The Panda's batch kernels (SIMD lanes) against the scalar kernel in a loop, over 1024
/// random states: criterion reports the time of the whole batch (divide by 1024 for the
/// per-state cost).
fn bench_batch(c: &mut Criterion) {
    use gendyn_robots::Panda;
    const BATCH: usize = 1024;
    let arrays = |scale: f64, seed: u64| batch_states(BATCH, scale, seed);
    let (q, qd, qdd) = (arrays(2.0, 11), arrays(1.0, 12), arrays(2.0, 13));
    let v = |x: &[f64; 7]| SVector::<f64, 7>::from(*x);
    let mut g = c.benchmark_group("panda/batch of 1024");
    let mut m = vec![[0.0; 49]; BATCH];
    g.bench_function("M batch", |b| {
        b.iter(|| Panda::mass_matrix_batch(black_box(&q), &mut m))
    });
    g.bench_function("M scalar loop", |b| {
        b.iter(|| {
            for (qi, mi) in black_box(&q).iter().zip(m.iter_mut()) {
                Panda::mass_matrix_into(&v(qi), mi);
            }
        })
    });
    let mut tau = vec![[0.0; 7]; BATCH];
    g.bench_function("rnea batch", |b| {
        b.iter(|| Panda::inverse_dynamics_batch(black_box(&q), &qd, &qdd, &mut tau))
    });
    g.bench_function("rnea scalar loop", |b| {
        b.iter(|| {
            for i in 0..BATCH {
                Panda::inverse_dynamics_into(
                    &v(&black_box(&q)[i]),
                    &v(&qd[i]),
                    &v(&qdd[i]),
                    &mut tau[i],
                );
            }
        })
    });
    let (mut acc, mut piv) = (vec![[0.0; 7]; BATCH], vec![[0.0; 7]; BATCH]);
    g.bench_function("aba batch", |b| {
        b.iter(|| {
            Panda::forward_dynamics_with_pivots_batch(black_box(&q), &qd, &qdd, &mut acc, &mut piv)
        })
    });
    g.bench_function("aba scalar loop", |b| {
        b.iter(|| {
            for i in 0..BATCH {
                Panda::forward_dynamics_with_pivots_into(
                    &v(&black_box(&q)[i]),
                    &v(&qd[i]),
                    &v(&qdd[i]),
                    &mut acc[i],
                    &mut piv[i],
                );
            }
        })
    });
    let (mut pa, mut pb, mut pc) = (
        vec![[0.0; 7]; BATCH],
        vec![[0.0; 7]; BATCH],
        vec![[0.0; 7]; BATCH],
    );
    g.bench_function("path coefficients batch", |b| {
        b.iter(|| {
            Panda::path_coefficients_batch(black_box(&q), &qd, &qdd, &mut pa, &mut pb, &mut pc)
        })
    });
    g.bench_function("path coefficients scalar loop", |b| {
        b.iter(|| {
            for i in 0..BATCH {
                Panda::path_coefficients_into(
                    &v(&black_box(&q)[i]),
                    &v(&qd[i]),
                    &v(&qdd[i]),
                    &mut pa[i],
                    &mut pb[i],
                    &mut pc[i],
                );
            }
        })
    });
    g.finish();
}

fn bench_fused(c: &mut Criterion) {
    use gendyn_robots::Panda;
    let (q, qd) = (states(7, 2.0, 1), states(7, 1.0, 2));
    let sv = |x: &Vec<Vec<f64>>| {
        x.iter()
            .map(|v| SVector::<f64, 7>::from_column_slice(v))
            .collect::<Vec<_>>()
    };
    let (q, qd) = (sv(&q), sv(&qd));
    let mut k = 0usize;
    c.bench_function("panda/generated/M and h, one kernel", |b| {
        b.iter(|| {
            k = (k + 1) % STATES;
            Panda::mass_matrix_and_nonlinear_effects(black_box(&q[k]), &qd[k])
        })
    });
}

/// Constraint sets: the generated type against the interpreter of the same graphs, both
/// through the `Constraint` trait (slices in, slices out), plus the typed generated call.
fn bench_constraints(c: &mut Criterion) {
    use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState};
    for shipped in &gendyn_robots::ALL_CONSTRAINTS {
        if shipped.expression.is_empty() {
            continue;
        }
        let model = gendyn_robots::by_name(shipped.robot)
            .unwrap()
            .model()
            .unwrap();
        let set =
            gendyn_codegen::ConstraintSet::from_text(&model, shipped.name, shipped.expression)
                .unwrap();
        let n = model.nv();
        let (q, qd) = (states(n, 2.0, 1), states(n, 1.0, 2));
        let p = vec![0.4; set.parameters.len()];
        let r = vec![0.1; set.references.len()];
        let interpreted: Box<dyn Constraint> = Box::new(gendyn_codegen::Interpreted::new(&set));
        let generated: Box<dyn Constraint> =
            gendyn_robots::generated_constraint(shipped.robot, shipped.name).unwrap();
        let mut g = c.benchmark_group(format!("{}/constraint {}", shipped.robot, shipped.name));
        for (label, mut con) in [("generated", generated), ("interpreted", interpreted)] {
            let mut out = ConstraintBuffers::new(con.as_ref());
            let mut k = 0usize;
            g.bench_function(BenchmarkId::new("A, b, Φ, Φ̇, Ψ", label), |b| {
                b.iter(|| {
                    k = (k + 1) % STATES;
                    let s = ConstraintState::new(black_box(&q[k]), &qd[k], 0.3, &p)
                        .with_reference(&r, &r, &r);
                    con.evaluate(&s, &mut out.terms()).unwrap()
                })
            });
        }
        g.finish();
    }
}

/// One tracking control step (M, h, A, b, Baumgarte, posture damping, the law) for Panda
/// on the shipped circle: generated kernels against the generic model + interpreter.
fn bench_tracking(c: &mut Criterion) {
    use gendyn_control::tracking::{Baumgarte, Tracker, TrackerOptions, TrackingOptions};
    use gendyn_core::nalgebra::Const;
    use gendyn_core::{Constraint, ConstraintState};
    let (q, qd) = (states(7, 2.0, 1), states(7, 1.0, 2));
    let params = [0.1, 1.5, 0.4, 0.0, 0.5];
    let model = gendyn_robots::PANDA.model().unwrap();
    let shipped = gendyn_robots::ALL_CONSTRAINTS[0];
    let set =
        gendyn_codegen::ConstraintSet::from_text(&model, shipped.name, shipped.expression).unwrap();
    type Path = (&'static str, Box<dyn Dynamics>, Box<dyn Constraint>);
    let paths: [Path; 2] = [
        (
            "generated",
            Box::new(gendyn_robots::Panda),
            Box::new(gendyn_robots::PandaCircle),
        ),
        (
            "generic + interpreted",
            Box::new(ModelDynamics::new(model)),
            Box::new(gendyn_codegen::Interpreted::new(&set)),
        ),
    ];
    let mut g = c.benchmark_group("panda/tracking step (circle)");
    {
        // The law alone on precomputed M, h, A, b (and with posture damping through τ₀).
        use gendyn_control::tracking::TrackingLaw;
        let (mut robot, mut con) = (gendyn_robots::Panda, gendyn_robots::PandaCircle);
        let s = ConstraintState::new(&q[0], &qd[0], 0.3, &params);
        let mut terms = gendyn_core::ConstraintBuffers::new(&con);
        con.evaluate(&s, &mut terms.terms()).unwrap();
        let (mut m, mut h) = (vec![0.0; 49], vec![0.0; 7]);
        robot.mass_matrix(&q[0], &mut m).unwrap();
        robot.nonlinear_effects(&q[0], &qd[0], &mut h).unwrap();
        let mut law = TrackingLaw::new(7, 3, TrackingOptions::default()).unwrap();
        let mut tau = vec![0.0; 7];
        let tau0 = vec![0.5; 7];
        g.bench_function("law only", |b| {
            b.iter(|| {
                law.control(
                    black_box(&m),
                    &h,
                    None,
                    &terms.a,
                    &terms.b,
                    None,
                    None,
                    &mut tau,
                )
                .unwrap();
                tau[0]
            })
        });
        let mut fixed = gendyn_control::tracking::TrackingLaw::<Const<7>, Const<3>>::fixed(
            TrackingOptions::default(),
        )
        .unwrap();
        g.bench_function("law only, fixed sizes", |b| {
            b.iter(|| {
                fixed
                    .control(
                        black_box(&m),
                        &h,
                        None,
                        &terms.a,
                        &terms.b,
                        None,
                        None,
                        &mut tau,
                    )
                    .unwrap();
                tau[0]
            })
        });
        g.bench_function("law only, fixed sizes, with tau0", |b| {
            b.iter(|| {
                fixed
                    .control(
                        black_box(&m),
                        &h,
                        None,
                        &terms.a,
                        &terms.b,
                        None,
                        Some(&tau0),
                        &mut tau,
                    )
                    .unwrap();
                tau[0]
            })
        });
        g.bench_function("law only, with tau0", |b| {
            b.iter(|| {
                law.control(
                    black_box(&m),
                    &h,
                    None,
                    &terms.a,
                    &terms.b,
                    None,
                    Some(&tau0),
                    &mut tau,
                )
                .unwrap();
                tau[0]
            })
        });
    }
    {
        let (mut robot, mut con) = (gendyn_robots::Panda, gendyn_robots::PandaCircle);
        let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
            &robot,
            &con,
            TrackerOptions {
                baumgarte: Baumgarte {
                    alpha: 20.0,
                    beta: 20.0,
                    gamma: 0.0,
                },
                ..TrackerOptions::default()
            },
        )
        .unwrap();
        let mut k = 0usize;
        g.bench_function("generated, fixed sizes", |b| {
            b.iter(|| {
                k = (k + 1) % STATES;
                let s = ConstraintState::new(black_box(&q[k]), &qd[k], 0.3, &params);
                tracker.control(&mut robot, &mut con, &s).unwrap()[0]
            })
        });
    }
    {
        let (mut robot, mut con) = (gendyn_robots::Panda, gendyn_robots::PandaCircle);
        let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
            &robot,
            &con,
            TrackerOptions {
                baumgarte: Baumgarte {
                    alpha: 20.0,
                    beta: 20.0,
                    gamma: 0.0,
                },
                fused_kernels: true,
                ..TrackerOptions::default()
            },
        )
        .unwrap();
        let mut k = 0usize;
        g.bench_function("generated, fixed sizes, fused M, h, A, b", |b| {
            b.iter(|| {
                k = (k + 1) % STATES;
                let s = ConstraintState::new(black_box(&q[k]), &qd[k], 0.3, &params);
                tracker.control(&mut robot, &mut con, &s).unwrap()[0]
            })
        });
    }
    for (label, mut robot, mut con) in paths {
        let mut tracker = Tracker::new(
            robot.as_ref(),
            con.as_ref(),
            TrackerOptions {
                baumgarte: Baumgarte {
                    alpha: 20.0,
                    beta: 20.0,
                    gamma: 0.0,
                },
                ..TrackerOptions::default()
            },
        )
        .unwrap();
        let mut k = 0usize;
        g.bench_function(label, |b| {
            b.iter(|| {
                k = (k + 1) % STATES;
                let s = ConstraintState::new(black_box(&q[k]), &qd[k], 0.3, &params);
                tracker.control(robot.as_mut(), con.as_mut(), &s).unwrap()[0]
            })
        });
    }
    g.finish();
}

/// TOPP on the reference problem 0 of tests/reference/topp.json (toppra's duration for it is
/// stored there): the full solve, path dynamics on the grid included.
fn bench_topp(c: &mut Criterion) {
    use gendyn_planning::path::{CubicSpline, SplineEnd};
    use gendyn_planning::topp::{solve, Bounds, Discretisation, Method, ToppLimits, ToppOptions};
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/reference/topp.json"
    ))
    .expect("tests/reference/topp.json");
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    for entry in reference["problems"].as_array().unwrap().iter().take(2) {
        let p = &entry["problem"];
        let way: Vec<Vec<f64>> = p["waypoints"]
            .as_array()
            .unwrap()
            .iter()
            .map(floats)
            .collect();
        let path =
            CubicSpline::new(&floats(&p["ss_waypoints"]), &way, SplineEnd::NotAKnot).unwrap();
        let limits = ToppLimits::new(
            7,
            Bounds::symmetric(&floats(&p["torque_limit"])),
            Bounds::symmetric(&floats(&p["velocity_limit"])),
            None,
        )
        .unwrap();
        let variant = entry["variant"].as_str().unwrap();
        let mut g = c.benchmark_group(format!("panda/topp 1000 stages ({variant} limits)"));
        let mut generated = gendyn_robots::Panda;
        let mut generic = ModelDynamics::new(gendyn_robots::PANDA.model().unwrap());
        // The path-dynamics part alone: γ, γ′, γ″ and a, b, c at the 1001 grid points.
        let mut table = vec![0.0; 6 * 7];
        g.bench_function("generated/path dynamics only", |b| {
            use gendyn_planning::path::Path;
            b.iter(|| {
                for i in 0..=1000 {
                    let (geo, abc) = table.split_at_mut(21);
                    let (q, rest) = geo.split_at_mut(7);
                    let (dq, ddq) = rest.split_at_mut(7);
                    path.eval(i as f64 / 1000.0, q, dq, ddq).unwrap();
                    let (a, rest) = abc.split_at_mut(7);
                    let (bb, cc) = rest.split_at_mut(7);
                    generated.path_coefficients(q, dq, ddq, a, bb, cc).unwrap();
                }
                table[30]
            })
        });
        for (label, method, d) in [
            (
                "reach interpolation",
                Method::Reach,
                Discretisation::Interpolation,
            ),
            (
                "reach collocation",
                Method::Reach,
                Discretisation::Collocation,
            ),
            (
                "integrate interpolation",
                Method::Integrate,
                Discretisation::Interpolation,
            ),
        ] {
            // The fixed grid, like with like against toppra (speed bars).
            let options = ToppOptions {
                method,
                discretisation: d,
                refinement: None,
                ..Default::default()
            };
            g.bench_function(format!("generated/{label}"), |b| {
                b.iter(|| {
                    solve(&mut generated, &path, &limits, &options)
                        .unwrap()
                        .duration
                })
            });
            if method == Method::Reach && d == Discretisation::Interpolation {
                // The default: refined from 1000 stages to a 0.5 % estimated error.
                let refined = ToppOptions {
                    refinement: Some(Default::default()),
                    ..options
                };
                g.bench_function(format!("generated/{label} refined"), |b| {
                    b.iter(|| {
                        solve(&mut generated, &path, &limits, &refined)
                            .unwrap()
                            .duration
                    })
                });
                g.bench_function(format!("generic/{label}"), |b| {
                    b.iter(|| {
                        solve(&mut generic, &path, &limits, &options)
                            .unwrap()
                            .duration
                    })
                });
            }
            if method == Method::Reach {
                // The general stage LP on the same problem, B = I, no forces.
                use gendyn_planning::topp::{solve_general, GeneralSystem};
                let mut run = || {
                    let mut system = GeneralSystem::fully_actuated();
                    solve_general(&mut generated, &path, &mut system, &limits, &options).unwrap()
                };
                eprintln!("general LP, {label}: {} LPs per solve", run().lp_solves);
                g.bench_function(format!("generated/general LP {label}"), |b| {
                    b.iter(|| run().duration)
                });
            }
        }
        g.finish();
    }
}

/// TOPP on McCarthy & Bobrow's two-arm example (14 coordinates, 6 grasp rows, internal forces),
/// 1000 stages, torque and force bounds only: the full solve through the stage LP.
fn bench_topp_dual_arm(c: &mut Criterion) {
    use gendyn_planning::topp::{solve_general, Discretisation, GeneralSystem, ToppOptions};
    let ex = gendyn_robots::topp_examples::topp_example("dual-arm")
        .unwrap()
        .unwrap();
    let (mut robot, path, mut con) = (ex.robot, ex.path, ex.constraint);
    let limits = ex.limits.forces_only();
    let mut g = c.benchmark_group("dual-arm/topp 1000 stages (torque + force limits)");
    g.sample_size(10);
    for (label, d) in [
        ("collocation", Discretisation::Collocation),
        ("interpolation", Discretisation::Interpolation),
    ] {
        let options = ToppOptions {
            discretisation: d,
            refinement: None,
            ..Default::default()
        };
        let mut run = || {
            let mut system = GeneralSystem::with_forces(con.as_mut(), &ex.params);
            solve_general(robot.as_mut(), &path, &mut system, &limits, &options).unwrap()
        };
        eprintln!("dual-arm {label}: {} LPs per solve", run().lp_solves);
        g.bench_function(format!("generated/reach {label}"), |b| {
            b.iter(|| run().duration)
        });
    }
    g.finish();
}

/// One DCAL-like control step on the Panda (generated RNEA for the desired compensation),
/// and the law alone on a precomputed compensation; beside the tracking step above.
fn bench_dcal(c: &mut Criterion) {
    use gendyn_control::dcal::{DcalGains, DcalLaw};
    let (q, qd) = (states(7, 2.0, 1), states(7, 1.0, 2));
    let v = |x: &[f64]| SVector::<f64, 7>::from_column_slice(x);
    let mut robot = gendyn_robots::Panda;
    let law = DcalLaw::new(
        &robot,
        DcalGains::<7>::diagonal(100.0, 10.0, 5.0, 1.0, 5.0, 0.1),
    )
    .unwrap();
    let mut g = c.benchmark_group("panda/dcal step");
    let mut k = 0;
    g.bench_function("generated compensation + law", |b| {
        b.iter(|| {
            k = (k + 1) % q.len();
            let j = (k + 1) % q.len();
            law.control(
                &mut robot,
                &v(&q[k]),
                &v(&qd[k]),
                &v(&q[j]),
                &v(&qd[j]),
                &v(&qd[k]),
            )
            .unwrap()
            .tau[0]
        })
    });
    let comp = SVector::<f64, 7>::repeat(1.0);
    g.bench_function("law alone (precomputed compensation)", |b| {
        b.iter(|| {
            k = (k + 1) % q.len();
            let j = (k + 1) % q.len();
            law.control_with_compensation(&comp, &v(&q[k]), &v(&qd[k]), &v(&q[j]), &v(&qd[j]))
                .tau[0]
        })
    });
    // Shaped gains: the nonlinear and robust terms in a full metric W (two more 7×7
    // products per step).
    let metric = SMatrix::<f64, 7, 7>::from_fn(|i, j| if i == j { 1.0 } else { 0.1 });
    let shaped = DcalLaw::new(
        &robot,
        DcalGains::<7>::shaped(10.0, &metric, 2.0, 1.0, 100.0, 5.0, 1.0).unwrap(),
    )
    .unwrap();
    g.bench_function("law alone, shaped gains (metric W)", |b| {
        b.iter(|| {
            k = (k + 1) % q.len();
            let j = (k + 1) % q.len();
            shaped
                .control_with_compensation(&comp, &v(&q[k]), &v(&qd[k]), &v(&q[j]), &v(&qd[j]))
                .tau[0]
        })
    });
    g.finish();
}

/// Panda's large generated kernels (thousands of operations: the ones emitted in chunks).
fn bench_large_kernels(c: &mut Criterion) {
    use gendyn_robots::Panda;
    let sv = |x: Vec<Vec<f64>>| {
        x.iter()
            .map(|v| SVector::<f64, 7>::from_column_slice(v))
            .collect::<Vec<_>>()
    };
    let (q, qd, u) = (
        sv(states(7, 2.0, 1)),
        sv(states(7, 1.0, 2)),
        sv(states(7, 2.0, 3)),
    );
    let mut g = c.benchmark_group("panda/generated large");
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % STATES;
        k
    };
    g.bench_function("coriolis", |b| {
        b.iter(|| {
            let i = next();
            Panda::coriolis_matrix(black_box(&q[i]), &qd[i])
        })
    });
    g.bench_function("rnea derivatives", |b| {
        b.iter(|| {
            let i = next();
            Panda::inverse_dynamics_derivatives(black_box(&q[i]), &qd[i], &u[i])
        })
    });
    g.bench_function("aba derivatives", |b| {
        b.iter(|| {
            let i = next();
            Panda::forward_dynamics_derivatives(black_box(&q[i]), &qd[i], &u[i])
        })
    });
    g.bench_function("dM/dq v", |b| {
        b.iter(|| {
            let i = next();
            Panda::mass_matrix_derivative(black_box(&q[i]), &qd[i])
        })
    });
    g.finish();
}

/// The floating-base robots: Solo-12 (nq = 19, nv = 18) and Talos (nq = 51, nv = 50),
/// generated (typed) and generic, and Solo-12's generated tangent-space derivatives — the
/// numbers set beside Pinocchio's in benches/README.md.
fn bench_floating(c: &mut Criterion) {
    use gendyn_robots::Solo12;
    bench_generated!(c, "solo12", Solo12, 19, 18);
    bench_generic(c, "solo12", &gendyn_robots::SOLO12);
    bench_generated!(c, "talos", gendyn_robots::Talos, 51, 50);
    bench_generic(c, "talos", &gendyn_robots::TALOS);
    let q: Vec<SVector<f64, 19>> = configurations(&Solo12)
        .iter()
        .map(|v| SVector::from_column_slice(v))
        .collect();
    let sv = |x: Vec<Vec<f64>>| -> Vec<SVector<f64, 18>> {
        x.iter().map(|v| SVector::from_column_slice(v)).collect()
    };
    let (qd, qdd) = (sv(states(18, 1.0, 2)), sv(states(18, 2.0, 3)));
    let mut g = c.benchmark_group("solo12/generated");
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % STATES;
        k
    };
    g.bench_function("rnea derivatives", |b| {
        b.iter(|| {
            let i = next();
            Solo12::inverse_dynamics_derivatives(black_box(&q[i]), &qd[i], &qdd[i])
        })
    });
    g.bench_function("aba derivatives", |b| {
        b.iter(|| {
            let i = next();
            Solo12::forward_dynamics_derivatives(black_box(&q[i]), &qd[i], &qdd[i])
        })
    });
    g.finish();
}

/// Solo-12 standing on four point feet with a 6-DoF base task (the `stand_sway` scenario):
/// the pieces of one underactuated control step, and the friction-margin LP apart.
fn bench_contact(c: &mut Criterion) {
    use gendyn_control::tracking::{
        ContactTracker, ContactTrackerOptions, FrictionMargin, UnderactuatedLaw,
        UnderactuatedOptions,
    };
    use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState};
    let scenario =
        gendyn_robots::contact_examples::contact_scenario("solo12", "stand_sway").unwrap();
    let model = &scenario.model;
    let n = model.nv();
    let (mut contacts, mut task) = (scenario.contact_set().unwrap(), scenario.task().unwrap());
    let q = scenario.q0.clone();
    let v = scenario.start_velocity().unwrap();
    let (r, rd, rdd) = scenario.reference(0.3);
    let state = ConstraintState::new(&q, &v, 0.3, &[]).with_reference(&r, &rd, &rdd);
    let actuation = model.actuation_matrix(&[]).unwrap();
    let p = actuation.len() / n;
    let mut robot = gendyn_robots::Solo12;
    let mut g = c.benchmark_group("solo12/contact step (stand_sway)");
    let mut tc = ConstraintBuffers::new(&contacts);
    let mut tt = ConstraintBuffers::new(task.as_ref());
    g.bench_function("contact rows (4 feet)", |b| {
        let state = ConstraintState::new(&q, &v, 0.3, &[]);
        b.iter(|| {
            contacts
                .evaluate(black_box(&state), &mut tc.terms())
                .unwrap()
        })
    });
    g.bench_function("task rows (base pose)", |b| {
        b.iter(|| task.evaluate(black_box(&state), &mut tt.terms()).unwrap())
    });
    // The law's inputs at this state, whichever of the benches above a filter ran.
    let contact_state = ConstraintState::new(&q, &v, 0.3, &[]);
    contacts.evaluate(&contact_state, &mut tc.terms()).unwrap();
    task.evaluate(&state, &mut tt.terms()).unwrap();
    let (mut m, mut h) = (vec![0.0; n * n], vec![0.0; n]);
    robot
        .mass_matrix_and_nonlinear_effects(&q, &v, &mut m, &mut h)
        .unwrap();
    let mut law = UnderactuatedLaw::new(
        n,
        p,
        12,
        6,
        UnderactuatedOptions {
            velocity_parents: Some(model.velocity_parents()),
            ..UnderactuatedOptions::default()
        },
    )
    .unwrap();
    let mut tau = vec![0.0; p];
    let kernel = scenario
        .law_kernel()
        .expect("Solo-12 ships its stand_sway law");
    let mut generated = law.clone().with_kernel(kernel).unwrap();
    // The regular form of the same structure (the scenario attaches the faster one).
    let regular = gendyn_robots::by_name("solo12")
        .unwrap()
        .underactuated_laws
        .iter()
        .find(|k| k.form() == LawForm::Regular && k.sizes == kernel.sizes)
        .expect("Solo-12 ships the regular form too");
    let mut generated_regular = law.clone().with_kernel(*regular).unwrap();
    let run = |law: &mut UnderactuatedLaw, tau: &mut [f64]| {
        law.run(
            black_box(&m),
            &h,
            &actuation,
            &tc.a,
            &tc.b,
            &tt.a,
            &tt.b,
            gendyn_control::tracking::Secondary::None,
            tau,
        )
        .unwrap()
    };
    for (label, law) in [
        ("law only", &mut law),
        ("law only (generated)", &mut generated),
        ("law only (generated, regular form)", &mut generated_regular),
    ] {
        g.bench_function(label, |b| b.iter(|| run(law, &mut tau)));
    }
    run(&mut generated, &mut tau);
    assert_eq!(generated.generated_form(), Some(kernel.form()));
    run(&mut generated_regular, &mut tau);
    assert_eq!(generated_regular.generated_form(), Some(LawForm::Regular));
    // The LP starts from the numeric law's torque and forces at this state.
    run(&mut law, &mut tau);
    let mut cone = vec![0.0; contacts.cone_rows() * 12];
    contacts.cone_matrix(&mut cone).unwrap();
    let mut margin = FrictionMargin::new(n, p, 12, &cone, 1e4).unwrap();
    let exact = tau.clone();
    g.bench_function("friction-margin LP", |b| {
        b.iter(|| {
            tau.copy_from_slice(&exact);
            margin
                .solve(&law, &actuation, &tc.a, None, black_box(&mut tau))
                .unwrap()
        })
    });
    for (label, cap, generated_law) in [
        ("step without the LP", None, false),
        ("step with the LP", Some(1e4), false),
        ("step without the LP (generated law)", None, true),
        ("step with the LP (generated law)", Some(1e4), true),
    ] {
        let options = ContactTrackerOptions {
            friction_margin_cap: cap,
            law: UnderactuatedOptions {
                velocity_parents: Some(model.velocity_parents()),
                ..UnderactuatedOptions::default()
            },
            ..ContactTrackerOptions::default()
        };
        let mut tracker =
            ContactTracker::new(&robot, actuation.clone(), &contacts, task.as_ref(), options)
                .unwrap();
        if generated_law {
            tracker = tracker.with_law_kernel(kernel).unwrap();
        }
        g.bench_function(label, |b| {
            b.iter(|| {
                tracker
                    .control(&mut robot, &mut contacts, task.as_mut(), black_box(&state))
                    .unwrap()[0]
            })
        });
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    bench_batch(c);
    bench_batch_parallel(c);
    bench_contact(c);
    bench_dcal(c);
    bench_topp_dual_arm(c);
    bench_topp(c);
    bench_tracking(c);
    bench_constraints(c);
    bench_floating(c);
    bench_generated!(c, "panda", gendyn_robots::Panda, 7, 7);
    bench_generated_trait(c, "panda", &gendyn_robots::PANDA);
    bench_fused(c);
    bench_large_kernels(c);
    bench_generic(c, "panda", &gendyn_robots::PANDA);
    bench_dynibo(c, "panda", &gendyn_robots::PANDA);
    bench_generated!(c, "ur5", gendyn_robots::Ur5, 6, 6);
    bench_generic(c, "ur5", &gendyn_robots::UR5);
    bench_generated!(c, "iiwa14", gendyn_robots::Iiwa14, 7, 7);
    bench_generic(c, "iiwa14", &gendyn_robots::IIWA14);
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
