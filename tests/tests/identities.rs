//! Identities the generic algorithms must satisfy, independent of any stored reference:
//! M symmetric positive-definite, ABA∘RNEA = identity, C q̇ = h − g, Ṁ − 2C skew and C the
//! Christoffel one (against finite differences of M), g = ∂V/∂q, T = ½ q̇ᵀ M q̇, the
//! Jacobian against finite differences of the placement, energy balance dE/dt = q̇ᵀτ along
//! a simulated motion, closed forms for the planar arm, and payload edits.

use gendyn_core::nalgebra::{DMatrix, DVector};
use gendyn_core::{Dynamics, JacobianFrame, Model, ModelDynamics};
use gendyn_tests::TestRng;

/// The fixed-base robots (whose coordinates are a vector space: the finite differences
/// below step `q` by adding; the floating-base identities are in tests/tests/floating_base.rs
/// and tests/tests/simulation.rs).
fn robots() -> Vec<(&'static str, Model)> {
    gendyn_robots::ALL
        .iter()
        .filter(|r| r.is_fixed_base())
        .map(|r| (r.name, r.model().unwrap()))
        .collect()
}

fn random_state(rng: &mut TestRng, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (rng.vector(n, 2.0), rng.vector(n, 1.5), rng.vector(n, 3.0))
}

fn mat(n: usize, col_major: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(n, n, col_major)
}

fn inf_norm(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = TestRng::new(1);
    for (name, model) in robots() {
        let n = model.nv();
        let mut d = ModelDynamics::new(model);
        for _ in 0..50 {
            let (q, _, _) = random_state(&mut rng, n);
            let m = d.mass_matrix_owned(&q).unwrap();
            assert!(
                inf_norm(&(&m - m.transpose())) == 0.0,
                "{name}: M not symmetric"
            );
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(
                eig.min() > 1e-9 * eig.max(),
                "{name}: M not positive definite: {eig}"
            );
        }
    }
}

#[test]
fn aba_inverts_rnea() {
    let mut rng = TestRng::new(2);
    for (name, model) in robots() {
        let n = model.nv();
        let mut d = ModelDynamics::new(model);
        for _ in 0..50 {
            let (q, qd, qdd) = random_state(&mut rng, n);
            let mut tau = vec![0.0; n];
            let mut back = vec![0.0; n];
            d.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap();
            d.forward_dynamics(&q, &qd, &tau, &mut back).unwrap();
            let err = back
                .iter()
                .zip(&qdd)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            assert!(err < 1e-9, "{name}: ABA(RNEA(qdd)) - qdd = {err:.3e}");
            // and RNEA = M qdd + h
            let m = d.mass_matrix_owned(&q).unwrap();
            let mut h = vec![0.0; n];
            d.nonlinear_effects(&q, &qd, &mut h).unwrap();
            let lhs = &m * DVector::from_column_slice(&qdd) + DVector::from_column_slice(&h);
            let err = (lhs - DVector::from_column_slice(&tau)).amax();
            assert!(
                err < 1e-10 * (1.0 + DVector::from_column_slice(&tau).amax()),
                "{name}: M qdd + h != RNEA: {err:.3e}"
            );
        }
    }
}

/// ∂M/∂qₖ by central differences.
fn dm_dq(d: &mut ModelDynamics, q: &[f64], k: usize, eps: f64) -> DMatrix<f64> {
    let mut qp = q.to_vec();
    let mut qm = q.to_vec();
    qp[k] += eps;
    qm[k] -= eps;
    (d.mass_matrix_owned(&qp).unwrap() - d.mass_matrix_owned(&qm).unwrap()) / (2.0 * eps)
}

#[test]
fn coriolis_is_christoffel_and_mdot_minus_2c_is_skew() {
    let mut rng = TestRng::new(3);
    for (name, model) in robots() {
        let n = model.nv();
        let mut d = ModelDynamics::new(model);
        for _ in 0..10 {
            let (q, qd, _) = random_state(&mut rng, n);
            let mut c = vec![0.0; n * n];
            d.coriolis_matrix(&q, &qd, &mut c).unwrap();
            let c = mat(n, &c);
            // C q̇ = h − g exactly.
            let (mut h, mut g) = (vec![0.0; n], vec![0.0; n]);
            d.nonlinear_effects(&q, &qd, &mut h).unwrap();
            d.gravity_torque(&q, &mut g).unwrap();
            let hg = DVector::from_column_slice(&h) - DVector::from_column_slice(&g);
            let err = (&c * DVector::from_column_slice(&qd) - &hg).amax();
            assert!(
                err < 1e-10 * (1.0 + hg.amax()),
                "{name}: C qd != h - g: {err:.3e}"
            );
            // Christoffel symbols from finite differences of M.
            let eps = 1e-6;
            let dm: Vec<DMatrix<f64>> = (0..n).map(|k| dm_dq(&mut d, &q, k, eps)).collect();
            let mut c_fd = DMatrix::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        c_fd[(i, j)] +=
                            0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k];
                    }
                }
            }
            let scale = 1.0 + inf_norm(&c);
            let err = inf_norm(&(&c - &c_fd));
            assert!(
                err < 1e-7 * scale,
                "{name}: C is not the Christoffel matrix: {err:.3e}\n{c}\n{c_fd}"
            );
            // Ṁ − 2C skew, Ṁ = Σ ∂M/∂qₖ q̇ₖ.
            let mdot = dm
                .iter()
                .zip(&qd)
                .fold(DMatrix::zeros(n, n), |a, (m, v)| a + m * *v);
            let s = &mdot - &c * 2.0;
            let err = inf_norm(&(&s + s.transpose()));
            assert!(err < 1e-7 * scale, "{name}: Mdot - 2C not skew: {err:.3e}");
        }
    }
}

#[test]
fn gravity_is_gradient_of_potential_and_kinetic_energy_is_quadratic_form() {
    let mut rng = TestRng::new(4);
    for (name, model) in robots() {
        let n = model.nv();
        let mut d = ModelDynamics::new(model);
        for _ in 0..10 {
            let (q, qd, _) = random_state(&mut rng, n);
            let mut g = vec![0.0; n];
            d.gravity_torque(&q, &mut g).unwrap();
            for k in 0..n {
                let eps = 1e-6;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[k] += eps;
                qm[k] -= eps;
                let dv = (d.potential_energy(&qp).unwrap() - d.potential_energy(&qm).unwrap())
                    / (2.0 * eps);
                assert!(
                    (dv - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
                    "{name}: g[{k}] {} vs dV/dq {dv}",
                    g[k]
                );
            }
            let m = d.mass_matrix_owned(&q).unwrap();
            let v = DVector::from_column_slice(&qd);
            let t = 0.5 * v.dot(&(&m * &v));
            let t2 = d.kinetic_energy(&q, &qd).unwrap();
            assert!(
                (t - t2).abs() < 1e-12 * (1.0 + t),
                "{name}: T {t2} vs 0.5 qd'Mqd {t}"
            );
        }
    }
}

#[test]
fn jacobians_match_finite_differences_of_placements() {
    let mut rng = TestRng::new(5);
    for (name, model) in robots() {
        let n = model.nv();
        let links: Vec<String> = model.frames().iter().map(|f| f.name.clone()).collect();
        let mut d = ModelDynamics::new(model);
        let offset = [0.05, -0.02, 0.1];
        for _ in 0..5 {
            let (q, _, _) = random_state(&mut rng, n);
            for link in &links {
                let mut jac = vec![0.0; 6 * n];
                d.link_jacobian(&q, link, offset, JacobianFrame::LocalWorldAligned, &mut jac)
                    .unwrap();
                let p0 = d.link_placement(&q, link).unwrap();
                for k in 0..n {
                    let eps = 1e-6;
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    qp[k] += eps;
                    qm[k] -= eps;
                    let pp = d.link_placement(&qp, link).unwrap();
                    let pm = d.link_placement(&qm, link).unwrap();
                    let point = |p: &gendyn_core::spatial::Transform<f64>| {
                        p.act_point(gendyn_core::spatial::Vec3(offset)).0
                    };
                    let (a, b) = (point(&pp), point(&pm));
                    for r in 0..3 {
                        let fd = (a[r] - b[r]) / (2.0 * eps);
                        assert!(
                            (fd - jac[r + 6 * k]).abs() < 1e-7,
                            "{name} {link}: J[{r},{k}] {} vs fd {fd}",
                            jac[r + 6 * k]
                        );
                    }
                    // angular: vee(dR/dq Rᵀ)
                    let dr = DMatrix::from_fn(3, 3, |i, j| {
                        (pp.rot.0[i][j] - pm.rot.0[i][j]) / (2.0 * eps)
                    });
                    let r0 = DMatrix::from_fn(3, 3, |i, j| p0.rot.0[i][j]);
                    let w = dr * r0.transpose();
                    let omega = [w[(2, 1)], w[(0, 2)], w[(1, 0)]];
                    for r in 0..3 {
                        assert!(
                            (omega[r] - jac[3 + r + 6 * k]).abs() < 1e-7,
                            "{name} {link}: angular J[{r},{k}]"
                        );
                    }
                }
            }
        }
    }
}

/// RK4 on (q, q̇, W) with q̈ = ABA(q, q̇, τ(t)) and Ẇ = q̇ᵀτ: E(t) − E(0) must equal W(t).
#[test]
fn energy_balance_along_a_simulated_motion() {
    for (name, model) in robots() {
        let n = model.nv();
        let mut d = ModelDynamics::new(model);
        let torque = |t: f64, i: usize| 2.0 * (1.3 * t + i as f64).sin();
        let mut rng = TestRng::new(6);
        let mut x: Vec<f64> = rng
            .vector(n, 0.5)
            .into_iter()
            .chain(rng.vector(n, 0.5))
            .chain([0.0])
            .collect();
        let deriv = |t: f64, x: &[f64], d: &mut ModelDynamics| -> Vec<f64> {
            let (q, qd) = (&x[..n], &x[n..2 * n]);
            let tau: Vec<f64> = (0..n).map(|i| torque(t, i)).collect();
            let mut qdd = vec![0.0; n];
            d.forward_dynamics(q, qd, &tau, &mut qdd).unwrap();
            let power: f64 = qd.iter().zip(&tau).map(|(a, b)| a * b).sum();
            qd.iter().copied().chain(qdd).chain([power]).collect()
        };
        let energy = |x: &[f64], d: &mut ModelDynamics| {
            d.kinetic_energy(&x[..n], &x[n..2 * n]).unwrap() + d.potential_energy(&x[..n]).unwrap()
        };
        let e0 = energy(&x, &mut d);
        let h = 1e-4;
        let mut t = 0.0;
        let mut scale = 1.0f64;
        for _ in 0..5000 {
            let k1 = deriv(t, &x, &mut d);
            let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, k)| a + 0.5 * h * k).collect();
            let k2 = deriv(t + 0.5 * h, &x2, &mut d);
            let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, k)| a + 0.5 * h * k).collect();
            let k3 = deriv(t + 0.5 * h, &x3, &mut d);
            let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, k)| a + h * k).collect();
            let k4 = deriv(t + h, &x4, &mut d);
            for i in 0..x.len() {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
            scale = scale.max(d.kinetic_energy(&x[..n], &x[n..2 * n]).unwrap());
        }
        let balance = energy(&x, &mut d) - e0 - x[2 * n];
        assert!(
            balance.abs() < 1e-8 * scale,
            "{name}: E(t) - E(0) - W(t) = {balance:.3e} (scale {scale:.3e})"
        );
    }
}

#[test]
fn planar_two_link_closed_form() {
    // Rods in the x–z plane, joints about +y, gravity −z: the textbook 2-link arm with
    // angles measured about +y (θ positive turns +x towards −z).
    let model = gendyn_robots::PLANAR2.model().unwrap();
    let mut d = ModelDynamics::new(model);
    let (m1, l1, lc1, i1) = (1.0, 1.0, 0.5, 1.0 / 12.0);
    let (m2, lc2, i2) = (0.5, 0.4, 0.5 * 0.64 / 12.0);
    let g0 = 9.81;
    let mut rng = TestRng::new(7);
    for _ in 0..20 {
        let q = rng.vector(2, 3.0);
        let qd = rng.vector(2, 2.0);
        let c2 = q[1].cos();
        let m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let m22 = i2 + m2 * lc2 * lc2;
        let m = d.mass_matrix_owned(&q).unwrap();
        for (ours, exact) in [
            (m[(0, 0)], m11),
            (m[(0, 1)], m12),
            (m[(1, 0)], m12),
            (m[(1, 1)], m22),
        ] {
            assert!((ours - exact).abs() < 1e-12, "M {ours} vs {exact}");
        }
        // Height of the centre of mass: z = −l sin θ (rotation about +y).
        let s2 = q[1].sin();
        let hc = -m2 * l1 * lc2 * s2;
        let (c1, c12) = (q[0].cos(), (q[0] + q[1]).cos());
        let h1 = hc * (2.0 * qd[0] * qd[1] + qd[1] * qd[1])
            - (m1 * lc1 + m2 * l1) * g0 * c1
            - m2 * lc2 * g0 * c12;
        let h2 = -hc * qd[0] * qd[0] - m2 * lc2 * g0 * c12;
        let mut h = vec![0.0; 2];
        d.nonlinear_effects(&q, &qd, &mut h).unwrap();
        assert!(
            (h[0] - h1).abs() < 1e-12 && (h[1] - h2).abs() < 1e-12,
            "h {h:?} vs [{h1}, {h2}]"
        );
    }
}

#[test]
fn payload_changes_gravity_as_a_point_mass_at_the_flange() {
    let model = gendyn_robots::PANDA.model().unwrap();
    let n = model.nv();
    let mut plain = ModelDynamics::new(model.clone());
    let mut loaded = model;
    let com = [0.0, 0.02, 0.05];
    let mass = 2.0;
    loaded
        .add_payload("panda_link8", mass, com, [[0.0; 3]; 3])
        .unwrap();
    assert!((loaded.total_mass() - plain.model().total_mass() - mass).abs() < 1e-12);
    let mut loaded = ModelDynamics::new(loaded);
    let mut rng = TestRng::new(8);
    for _ in 0..10 {
        let q = rng.vector(n, 2.0);
        let (mut g0, mut g1) = (vec![0.0; n], vec![0.0; n]);
        plain.gravity_torque(&q, &mut g0).unwrap();
        loaded.gravity_torque(&q, &mut g1).unwrap();
        let mut jac = vec![0.0; 6 * n];
        plain
            .link_jacobian(
                &q,
                "panda_link8",
                com,
                JacobianFrame::LocalWorldAligned,
                &mut jac,
            )
            .unwrap();
        // Δg = −J_vᵀ m g⃗ = J_vᵀ (0, 0, m·9.81)
        for k in 0..n {
            let expected = jac[2 + 6 * k] * mass * 9.81;
            assert!(
                (g1[k] - g0[k] - expected).abs() < 1e-12,
                "joint {k}: {} vs {expected}",
                g1[k] - g0[k]
            );
        }
    }
    // Scaling a link's mass by 0 removes it; scaling by 1 changes nothing.
    let mut m = gendyn_robots::PANDA.model().unwrap();
    let before = m.total_mass();
    let link7 = m.frames()[m.frame_index("panda_link7").unwrap()]
        .inertia
        .mass;
    m.scale_link_mass("panda_link7", 0.0).unwrap();
    assert!((before - m.total_mass() - link7).abs() < 1e-12);
    assert!(m.scale_link_mass("nope", 1.0).is_err());
    assert!(m.scale_link_mass("panda_link7", f64::NAN).is_err());
    assert!(m
        .add_payload("panda_link8", -1.0, com, [[0.0; 3]; 3])
        .is_err());
}
