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
