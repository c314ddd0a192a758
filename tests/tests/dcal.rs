//! The DCAL-like law (issue 9, first piece): each term against the formula of dcal.md written
//! out independently, bad gains rejected, and with an exact model the closed loop converges
//! from an offset start (`M ṙ + C r + K_v r + K_p e + k_n‖e‖² r = 0`).

use gendyn_runtime::dcal::{DcalGains, DcalLaw};
use gendyn_runtime::nalgebra::{SMatrix, SVector};
use gendyn_runtime::simulate::{simulate, ControlMode, Plant, SimOptions};
use gendyn_tests::TestRng;

type V7 = SVector<f64, 7>;

#[test]
fn each_term_is_the_formula() {
    let mut rng = TestRng::new(900);
    let robot = gendyn_robots::Panda;
    for _ in 0..20 {
        // Random SPD gains.
        let a = SMatrix::<f64, 7, 7>::from_fn(|_, _| rng.range(-1.0, 1.0));
        let kp = a * a.transpose() + SMatrix::identity() * 5.0;
        let kv = SMatrix::<f64, 7, 7>::from_diagonal(&V7::from_fn(|_, _| rng.range(1.0, 10.0)));
        let (lambda, kn, rho, eps) = (
            rng.range(0.5, 5.0),
            rng.range(0.0, 3.0),
            rng.range(0.0, 20.0),
            rng.range(0.01, 1.0),
        );
        let law = DcalLaw::new(
            &robot,
            DcalGains {
                kp,
                kv,
                lambda,
                kn,
                rho,
                eps,
            },
        )
        .unwrap();
        let v = |rng: &mut TestRng| V7::from_column_slice(&rng.vector(7, 1.0));
        let (comp, q, qd, q_des, qd_des) = (
            v(&mut rng),
            v(&mut rng),
            v(&mut rng),
            v(&mut rng),
            v(&mut rng),
        );
        let step = law.control_with_compensation(&comp, &q, &qd, &q_des, &qd_des);
        // Written out element by element.
        let e: Vec<f64> = (0..7).map(|i| q_des[i] - q[i]).collect();
        let r: Vec<f64> = (0..7).map(|i| qd_des[i] - qd[i] + lambda * e[i]).collect();
        let e2: f64 = e.iter().map(|x| x * x).sum();
        let rn: f64 = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        for i in 0..7 {
            let mut t = comp[i] + kn * e2 * r[i] + rho * rho * r[i] / (rho * rn + eps);
            for j in 0..7 {
                t += kv[(i, j)] * r[j] + kp[(i, j)] * e[j];
            }
            assert!(
                (t - step.tau[i]).abs() <= 1e-12 * (1.0 + t.abs()),
                "{i}: {t} vs {}",
                step.tau[i]
            );
            assert!((r[i] - step.r[i]).abs() < 1e-15 && (e[i] - step.e[i]).abs() < 1e-15);
        }
    }
}

#[test]
fn bad_gains_and_sizes_are_errors() {
    let robot = gendyn_robots::Panda;
    let ok = DcalGains::<7>::diagonal(100.0, 10.0, 5.0, 1.0, 5.0, 0.1);
    assert!(DcalLaw::new(&robot, ok).is_ok());
    for bad in [
        DcalGains { kp: -ok.kp, ..ok },
        DcalGains {
            kv: ok.kv * 0.0,
            ..ok
        },
        DcalGains { lambda: 0.0, ..ok },
        DcalGains { eps: 0.0, ..ok },
        DcalGains {
            rho: f64::NAN,
            ..ok
        },
        DcalGains { kn: -1.0, ..ok },
    ] {
        assert!(DcalLaw::new(&robot, bad).is_err());
    }
    let mut skew = ok;
    skew.kp[(0, 1)] = 1.0;
    assert!(DcalLaw::new(&robot, skew).is_err(), "K_p must be symmetric");
    let ur5 = gendyn_robots::Ur5;
    assert!(
        DcalLaw::new(&ur5, ok).is_err(),
        "7 gains for a 6-coordinate robot"
    );
}

/// The reference: ready pose + 0.2 sin(ωᵢ t), ωᵢ = 1 + 0.2 i rad/s.
fn reference(t: f64) -> (V7, V7, V7) {
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let w = |i: usize| 1.0 + 0.2 * i as f64;
    (
        V7::from_fn(|i, _| ready[i] + 0.2 * (w(i) * t).sin()),
        V7::from_fn(|i, _| 0.2 * w(i) * (w(i) * t).cos()),
        V7::from_fn(|i, _| -0.2 * w(i) * w(i) * (w(i) * t).sin()),
    )
}

#[test]
fn with_an_exact_model_the_error_converges() {
    let gains = DcalGains::<7>::diagonal(100.0, 10.0, 5.0, 1.0, 0.0, 0.01);
    let mut nominal = gendyn_robots::Panda;
    let law = DcalLaw::new(&nominal, gains).unwrap();
    let mut plant_robot = gendyn_robots::Panda;
    let mut plant = Plant::new(&mut plant_robot);
    plant.clamp_torque = false;
    let mut control = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        let (q_des, qd_des, qdd_des) = reference(t);
        let step = law.control(
            &mut nominal,
            &V7::from_column_slice(q),
            &V7::from_column_slice(qd),
            &q_des,
            &qd_des,
            &qdd_des,
        )?;
        tau.copy_from_slice(step.tau.as_slice());
        Ok(())
    };
    // Start 0.05 rad off on every joint, at rest.
    let (q_des0, _, _) = reference(0.0);
    let q0: Vec<f64> = q_des0.iter().map(|x| x + 0.05).collect();
    let options = SimOptions {
        dt: 1e-3,
        duration: 5.0,
        mode: ControlMode::Continuous,
        log_every: 10,
    };
    let run = simulate(&mut plant, &mut control, &q0, &[0.0; 7], &options).unwrap();
    let err = |k: usize| {
        let (q_des, _, _) = reference(run.t[k]);
        (0..7)
            .map(|i| (q_des[i] - run.q[k][i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (first, last) = (err(0), err(run.t.len() - 1));
    assert!(first > 0.1, "{first}");
    let tail = (run.t.len() * 4 / 5..run.t.len())
        .map(err)
        .fold(0.0, f64::max);
    assert!(
        tail < 1e-6 && last < 1e-6,
        "error over the last second {tail:e}, at the end {last:e}"
    );
}
