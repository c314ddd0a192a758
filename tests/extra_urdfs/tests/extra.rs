//! Generated vs generic on every URDF in `$GENDYN_EXTRA_URDFS` (see the crate docs).

use gendyn_core::{Dynamics, Model, ModelDynamics};

fn deviation(x: &[f64], r: &[f64]) -> f64 {
    let d = x
        .iter()
        .zip(r)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    d / r.iter().fold(1.0f64, |a, q| a.max(q.abs()))
}

#[test]
fn generated_matches_generic_on_extra_urdfs() {
    if gendyn_extra_urdfs::EXTRA.is_empty() {
        println!("GENDYN_EXTRA_URDFS not set (or no *.urdf there): nothing to check");
        return;
    }
    let mut failures = Vec::new();
    for extra in gendyn_extra_urdfs::EXTRA {
        let (stem, path) = (extra.stem, extra.path);
        let ctor = match extra.generated {
            Ok(c) => c,
            Err(why) => {
                println!("{stem}: skipped: {why}");
                continue;
            }
        };
        let model = Model::from_urdf_file_with_root(path, gendyn_extra_urdfs::ROOT)
            .expect("loaded at build time");
        let n = model.nv();
        let model_is_vector_space = model.is_one_coordinate_per_joint();
        let mut generic = ModelDynamics::new(model);
        let mut gen = ctor();
        let mut rng = gendyn_core::random::SplitMix64::new(42);
        let mut worst = 0.0f64;
        for _ in 0..20 {
            let q = if model_is_vector_space {
                rng.vector(n, 2.0)
            } else {
                gendyn_core::configuration::random_configuration(generic.model(), &mut rng)
            };
            let (qd, qdd) = (rng.vector(n, 1.0), rng.vector(n, 2.0));
            let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
            gen.mass_matrix(&q, &mut a).unwrap();
            generic.mass_matrix(&q, &mut b).unwrap();
            worst = worst.max(deviation(&a, &b));
            let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
            gen.nonlinear_effects(&q, &qd, &mut x).unwrap();
            generic.nonlinear_effects(&q, &qd, &mut y).unwrap();
            worst = worst.max(deviation(&x, &y));
            gen.gravity_torque(&q, &mut x).unwrap();
            generic.gravity_torque(&q, &mut y).unwrap();
            worst = worst.max(deviation(&x, &y));
            gen.inverse_dynamics(&q, &qd, &qdd, &mut x).unwrap();
            generic.inverse_dynamics(&q, &qd, &qdd, &mut y).unwrap();
            worst = worst.max(deviation(&x, &y));
            match (
                gen.forward_dynamics(&q, &qd, &qdd, &mut x),
                generic.forward_dynamics(&q, &qd, &qdd, &mut y),
            ) {
                (Ok(()), Ok(())) => worst = worst.max(deviation(&x, &y)),
                (Err(e1), Err(e2)) => assert_eq!(e1, e2, "{stem}: different ABA errors"),
                (r1, r2) => {
                    failures.push(format!("{stem}: ABA generated {r1:?} vs generic {r2:?}"))
                }
            }
        }
        let verdict = if worst <= 1e-10 { "ok" } else { "FAIL" };
        println!(
            "{stem}: worst error {worst:.1e} over M, h, g, RNEA, ABA ({n} coordinates) {verdict}"
        );
        if worst > 1e-10 {
            failures.push(format!("{stem}: worst error {worst:.1e}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
