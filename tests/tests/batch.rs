//! The batch kernels (the same straight-line code over SIMD lanes, several states per pass)
//! against the scalar kernels, state by state: bit-identical (every lane operation is the
//! scalar body's at the same dispatch level), over batch sizes that leave every remainder
//! of 4 and 8 lanes (and a pass with an angle beyond the vector sine's range), and against
//! the generic model (so an equal wrong answer would still fail).

use gendyn_core::nalgebra::SVector;
use gendyn_core::{Dynamics, ModelDynamics};
use gendyn_robots::Panda;
use gendyn_tests::{deviation, TestRng};

type V = SVector<f64, 7>;

fn states(rng: &mut TestRng, count: usize, scale: f64) -> Vec<[f64; 7]> {
    (0..count)
        .map(|_| {
            let v = rng.vector(7, scale);
            std::array::from_fn(|i| v[i])
        })
        .collect()
}

#[test]
fn panda_batches_equal_the_scalar_kernels_bit_for_bit() {
    let mut rng = TestRng::new(41);
    let mut generic = ModelDynamics::new(gendyn_robots::PANDA.model().unwrap());
    for count in [0, 1, 3, 4, 5, 7, 8, 9, 17, 64] {
        let (mut q, qd, qdd) = (
            states(&mut rng, count, 2.0),
            states(&mut rng, count, 1.0),
            states(&mut rng, count, 2.0),
        );
        // One angle beyond the trigonometric reduction's range: its pass of lanes takes
        // the lane-by-lane fallback.
        if count >= 5 {
            q[count - 3][2] = 3.0e5;
        }
        let mut m = vec![[0.0; 49]; count];
        Panda::mass_matrix_batch(&q, &mut m);
        let mut tau = vec![[0.0; 7]; count];
        Panda::inverse_dynamics_batch(&q, &qd, &qdd, &mut tau);
        let (mut acc, mut pivots) = (vec![[0.0; 7]; count], vec![[0.0; 7]; count]);
        Panda::forward_dynamics_with_pivots_batch(&q, &qd, &qdd, &mut acc, &mut pivots);
        let (mut a, mut b, mut c) = (
            vec![[0.0; 7]; count],
            vec![[0.0; 7]; count],
            vec![[0.0; 7]; count],
        );
        Panda::path_coefficients_batch(&q, &qd, &qdd, &mut a, &mut b, &mut c);
        for i in 0..count {
            let (qi, qdi, qddi) = (V::from(q[i]), V::from(qd[i]), V::from(qdd[i]));
            let at = |what: &str| format!("batch of {count}, state {i}: {what}");
            assert_eq!(m[i], *Panda::mass_matrix(&qi).as_slice(), "{}", at("M"));
            assert_eq!(
                tau[i],
                *Panda::inverse_dynamics(&qi, &qdi, &qddi).as_slice(),
                "{}",
                at("rnea")
            );
            let (a_s, p_s) = Panda::forward_dynamics_with_pivots(&qi, &qdi, &qddi);
            assert_eq!(acc[i], *a_s.as_slice(), "{}", at("aba"));
            assert_eq!(pivots[i], *p_s.as_slice(), "{}", at("aba pivots"));
            let (a_s, b_s, c_s) = Panda::path_coefficients(&qi, &qdi, &qddi);
            for (batch, scalar) in [(&a[i], &a_s), (&b[i], &b_s), (&c[i], &c_s)] {
                assert_eq!(batch[..], *scalar.as_slice(), "{}", at("path coefficients"));
            }
            // And against the generic model (independent code).
            let mut reference = vec![0.0; 49];
            generic.mass_matrix(&q[i], &mut reference).unwrap();
            assert!(
                deviation(&m[i], &reference) < 1e-10,
                "{}",
                at("M vs generic")
            );
            let mut reference = vec![0.0; 7];
            generic
                .inverse_dynamics(&q[i], &qd[i], &qdd[i], &mut reference)
                .unwrap();
            assert!(
                deviation(&tau[i], &reference) < 1e-10,
                "{}",
                at("rnea vs generic")
            );
            generic
                .forward_dynamics(&q[i], &qd[i], &qdd[i], &mut reference)
                .unwrap();
            assert!(
                deviation(&acc[i], &reference) < 1e-9,
                "{}",
                at("aba vs generic")
            );
        }
    }
}

#[test]
#[should_panic(expected = "mass_matrix_batch: every slice needs one entry per state")]
fn a_batch_with_slices_of_different_lengths_panics_naming_the_kernel() {
    Panda::mass_matrix_batch(&[[0.0; 7]; 3], &mut [[0.0; 49]; 2]);
}

/// Each batch method of `Dynamics` at every state of a batch, against its one-state
/// method: the Panda's generated batch kernels (lanes), the generic model and a robot with
/// no batch kernels (the defaults, per state), bit for bit.
#[test]
fn the_trait_batch_methods_equal_the_one_state_methods() {
    let mut rng = TestRng::new(43);
    let robots: [(&str, Box<dyn Dynamics>); 3] = [
        ("panda generated", Box::new(Panda)),
        (
            "panda generic",
            Box::new(ModelDynamics::new(gendyn_robots::PANDA.model().unwrap())),
        ),
        (
            "ur5 generated",
            (gendyn_robots::by_name("ur5").unwrap().generated)(),
        ),
    ];
    for (name, mut d) in robots {
        let (nq, n) = (d.nq(), d.nv());
        for count in [0, 1, 9, 70] {
            let mut flat =
                |width: usize, scale: f64| rng.vector(count * width, scale).as_slice().to_vec();
            let (q, qd, qdd) = (flat(nq, 2.0), flat(n, 1.0), flat(n, 2.0));
            let zeros = |width: usize| vec![0.0; count * width];
            let mut m = zeros(n * n);
            let [mut h, mut g, mut tau, mut acc, mut a, mut b, mut c] =
                std::array::from_fn(|_| zeros(n));
            d.mass_matrix_batch(&q, &mut m).unwrap();
            d.nonlinear_effects_batch(&q, &qd, &mut h).unwrap();
            d.gravity_torque_batch(&q, &mut g).unwrap();
            d.inverse_dynamics_batch(&q, &qd, &qdd, &mut tau).unwrap();
            d.forward_dynamics_batch(&q, &qd, &qdd, &mut acc).unwrap();
            d.path_coefficients_batch(&q, &qd, &qdd, &mut a, &mut b, &mut c)
                .unwrap();
            for k in 0..count {
                let at = |w: usize| k * w..(k + 1) * w;
                let (qk, qdk, qddk) = (&q[at(nq)], &qd[at(n)], &qdd[at(n)]);
                let mut one_m = vec![0.0; n * n];
                let [mut one_h, mut one_g, mut one_tau, mut one_acc, mut one_a, mut one_b, mut one_c] =
                    std::array::from_fn(|_| vec![0.0; n]);
                d.mass_matrix(qk, &mut one_m).unwrap();
                d.nonlinear_effects(qk, qdk, &mut one_h).unwrap();
                d.gravity_torque(qk, &mut one_g).unwrap();
                d.inverse_dynamics(qk, qdk, qddk, &mut one_tau).unwrap();
                d.forward_dynamics(qk, qdk, qddk, &mut one_acc).unwrap();
                d.path_coefficients(qk, qdk, qddk, &mut one_a, &mut one_b, &mut one_c)
                    .unwrap();
                for (what, batch, one, w) in [
                    ("M", &m, &one_m, n * n),
                    ("h", &h, &one_h, n),
                    ("g", &g, &one_g, n),
                    ("tau", &tau, &one_tau, n),
                    ("qdd", &acc, &one_acc, n),
                    ("a", &a, &one_a, n),
                    ("b", &b, &one_b, n),
                    ("c", &c, &one_c, n),
                ] {
                    assert_eq!(
                        batch[at(w)],
                        one[..],
                        "{name}: {what}, state {k} of {count}"
                    );
                }
            }
        }
    }
}

/// The batch methods' errors name the argument and, for a non-finite entry, its index in
/// the whole batch slice.
#[test]
fn batch_method_errors_name_the_argument_and_the_entry() {
    let robots: [Box<dyn Dynamics>; 2] = [
        Box::new(Panda),
        Box::new(ModelDynamics::new(gendyn_robots::PANDA.model().unwrap())),
    ];
    for mut d in robots {
        let mut m = vec![0.0; 3 * 49];
        let e = d
            .mass_matrix_batch(&[0.0; 20], &mut m)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`q`") && e.contains("20"), "{e}");
        let e = d
            .mass_matrix_batch(&[0.0; 14], &mut m)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`M`"), "{e}");
        let mut q = vec![0.1; 21];
        q[16] = f64::NAN;
        let e = d.mass_matrix_batch(&q, &mut m).unwrap_err().to_string();
        assert!(e.contains("`q`") && e.contains("index 16"), "{e}");
        let mut tau = vec![0.0; 21];
        let e = d
            .inverse_dynamics_batch(&[0.0; 21], &[0.0; 21], &[0.0; 14], &mut tau)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`qdd`") && e.contains("14"), "{e}");
        // A finite input that overflows at state 2: the result's error, its index in the
        // whole batch (the generic model's lane form hands such a batch to the one-state
        // calls).
        let mut qd = vec![0.1; 21];
        qd[15] = 1e200;
        let e = d
            .inverse_dynamics_batch(&[0.1; 21], &qd, &[0.0; 21], &mut tau)
            .unwrap_err();
        assert!(
            matches!(e, gendyn_core::DynamicsError::NonFiniteResult { name: "tau", index } if (14..21).contains(&index)),
            "{e}"
        );
        let (mut a, mut b, mut c) = (vec![0.0; 21], vec![0.0; 21], vec![0.0; 21]);
        let e = d
            .path_coefficients_batch(&[0.1; 21], &qd, &[0.0; 21], &mut a, &mut b, &mut c)
            .unwrap_err();
        assert!(
            matches!(e, gendyn_core::DynamicsError::NonFiniteResult { name: "b", index } if (14..21).contains(&index)),
            "{e}"
        );
    }
}

/// The batches split across threads equal the single-threaded batches bit for bit, at
/// sizes below, at and above the split threshold (parts at multiples of 8 states).
#[test]
fn parallel_batches_equal_the_single_threaded_batches() {
    let mut rng = TestRng::new(47);
    for count in [0, 5, 256, 257, 1000, 3001] {
        let (q, qd, qdd) = (
            states(&mut rng, count, 2.0),
            states(&mut rng, count, 1.0),
            states(&mut rng, count, 2.0),
        );
        let (mut m, mut m_par) = (vec![[0.0; 49]; count], vec![[1.0; 49]; count]);
        Panda::mass_matrix_batch(&q, &mut m);
        Panda::mass_matrix_batch_parallel(&q, &mut m_par);
        assert_eq!(m, m_par, "M, batch of {count}");
        let (mut tau, mut tau_par) = (vec![[0.0; 7]; count], vec![[1.0; 7]; count]);
        Panda::inverse_dynamics_batch(&q, &qd, &qdd, &mut tau);
        Panda::inverse_dynamics_batch_parallel(&q, &qd, &qdd, &mut tau_par);
        assert_eq!(tau, tau_par, "rnea, batch of {count}");
        let [mut a, mut b, mut c, mut a_p, mut b_p, mut c_p] =
            std::array::from_fn(|k| vec![[k as f64; 7]; count]);
        Panda::path_coefficients_batch(&q, &qd, &qdd, &mut a, &mut b, &mut c);
        Panda::path_coefficients_batch_parallel(&q, &qd, &qdd, &mut a_p, &mut b_p, &mut c_p);
        assert_eq!(
            (a, b, c),
            (a_p, b_p, c_p),
            "path coefficients, batch of {count}"
        );
    }
}
