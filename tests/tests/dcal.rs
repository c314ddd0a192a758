//! The DCAL-like law: each term against the formula of docs/theory.md §6 written
//! out independently, bad gains rejected, and with an exact model the closed loop converges
//! from an offset start (`M ṙ + C r + K_v r + K_p e + k_n‖e‖² r = 0`); and each step of the
//! derivation in `gendyn_control::dcal`'s docs (`step_1_…` to `step_5_…`; step 6, the
//! simulated `V(t)` under its bound and the ε-dependence, is `compare_*` in `cli/tests`),
//! on the Panda with the plants of the uncertainty box of `gendyn_robots::robust_example`.

use gendyn_control::dcal::analysis::payload_parameter_box;
use gendyn_control::dcal::{
    inertia_metric, BoundOptions, DcalAnalysis, DcalBounds, DcalError, DcalGains, DcalLaw,
    Uncertainty,
};
use gendyn_control::reference::{JointReference, QuinticSegments};
use gendyn_control::simulate::{simulate, ControlMode, Plant, SimOptions};
use gendyn_core::nalgebra::{DMatrix, SMatrix, SVector};
use gendyn_core::{Dynamics, JointTrajectory, Model, ModelDynamics};
use gendyn_robots::robust_example::{RobustExample, PANDA_FLANGE};
use gendyn_tests::TestRng;
use std::sync::OnceLock;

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
        // A random metric W (SPD) for the nonlinear and robust terms.
        let b = SMatrix::<f64, 7, 7>::from_fn(|_, _| rng.range(-1.0, 1.0));
        let metric = b * b.transpose() + SMatrix::identity() * 0.1;
        let law = DcalLaw::new(
            &robot,
            DcalGains {
                kp,
                kv,
                lambda,
                kn,
                rho,
                eps,
                metric,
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
        // ‖e‖²_W = eᵀWe, ‖r‖_W, and (W r)_i.
        let quad = |x: &[f64], y: &[f64]| -> f64 {
            (0..7)
                .map(|i| (0..7).map(|j| x[i] * metric[(i, j)] * y[j]).sum::<f64>())
                .sum()
        };
        let e2 = quad(&e, &e);
        let rn = quad(&r, &r).sqrt();
        for i in 0..7 {
            let wr: f64 = (0..7).map(|j| metric[(i, j)] * r[j]).sum();
            let mut t = comp[i] + kn * e2 * wr + rho * rho * wr / (rho * rn + eps);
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
        DcalGains {
            metric: -ok.metric,
            ..ok
        },
    ] {
        let err = DcalLaw::new(&robot, bad).unwrap_err().to_string();
        assert!(
            err.starts_with("DCAL gain `") && err.contains("must be"),
            "{err}"
        );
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
    let ready = gendyn_robots::PANDA_READY;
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
        let (q_des, _, _) = reference(run.times()[k]);
        (0..7)
            .map(|i| (q_des[i] - run.motion.q(k)[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (first, last) = (err(0), err(run.len() - 1));
    assert!(first > 0.1, "{first}");
    let tail = (run.len() * 4 / 5..run.len()).map(err).fold(0.0, f64::max);
    assert!(
        tail < 1e-6 && last < 1e-6,
        "error over the last second {tail:e}, at the end {last:e}"
    );
}

type M7 = SMatrix<f64, 7, 7>;

struct Setup {
    name: &'static str,
    nominal: Model,
    reference: QuinticSegments,
    uncertainty: Uncertainty,
    bounds: DcalBounds,
    gains: DcalGains<7>,
    /// The metric `W` of the analysis, `W^½` and `P = W^{−½}` (identity when isotropic).
    metric: M7,
    sqrt_w: M7,
    p: M7,
    /// The tube the constants hold in (`None`: full turns).
    tube: Option<f64>,
}

impl Setup {
    /// A joint-space vector (error, velocity) in the analysis' coordinates: `W^½ x`.
    fn bar(&self, x: &V7) -> V7 {
        self.sqrt_w * x
    }
    /// A force in the analysis' coordinates: `W^{−½} f`.
    fn force(&self, f: &V7) -> V7 {
        self.p * f
    }
    /// `(q_d, q̇_d, q̈_d)` of the reference at `t`.
    fn desired(&self, t: f64) -> (V7, V7, V7) {
        let (mut q_d, mut qd_d, mut qdd_d) = (V7::zeros(), V7::zeros(), V7::zeros());
        self.reference
            .sample(
                t,
                q_d.as_mut_slice(),
                qd_d.as_mut_slice(),
                qdd_d.as_mut_slice(),
            )
            .unwrap();
        (q_d, qd_d, qdd_d)
    }
}

/// The comparison's setups on a 10 s reference with the +2 kg payload box: isotropic gains
/// in joint coordinates (ω = 10, λ = 1, k_n = 10, ε = 1, constants over full turns) and
/// shaped gains in the inertia metric (ω = 10, λ = 1, k_n = 100, ε = 1, constants in the
/// tube ‖q − q_d‖_W ≤ 0.3).
fn setups() -> &'static [Setup; 2] {
    static SETUPS: OnceLock<[Setup; 2]> = OnceLock::new();
    SETUPS.get_or_init(|| {
        let example = RobustExample::panda();
        let reference = example.reference(10.0);
        let uncertainty = example.uncertainty(2.0);
        let nominal = example.nominal;
        let make = |name, metric: DMatrix<f64>, tube: Option<f64>, kn: f64| {
            let options = BoundOptions {
                tube,
                ..Default::default()
            };
            let bounds =
                DcalBounds::estimate_in(&nominal, &uncertainty, &reference, &options, &metric)
                    .unwrap();
            let metric = M7::from_column_slice(metric.as_slice());
            let gains = DcalGains::shaped(
                10.0,
                &metric,
                bounds.dynamics.m_max,
                1.0,
                kn,
                bounds.robust.rho,
                1.0,
            )
            .unwrap();
            let eig = metric.symmetric_eigen();
            let sqrt_w = eig.eigenvectors
                * M7::from_diagonal(&eig.eigenvalues.map(f64::sqrt))
                * eig.eigenvectors.transpose();
            Setup {
                name,
                nominal: nominal.clone(),
                reference: reference.clone(),
                uncertainty: uncertainty.clone(),
                bounds,
                gains,
                metric,
                p: sqrt_w.try_inverse().unwrap(),
                sqrt_w,
                tube,
            }
        };
        let w = inertia_metric(&nominal, &reference).unwrap();
        [
            make("isotropic", DMatrix::identity(7, 7), None, 10.0),
            make("shaped", w, Some(0.3), 100.0),
        ]
    })
}

/// The isotropic setup.
fn setup() -> &'static Setup {
    &setups()[0]
}

/// A plant drawn from inside the uncertainty box: payload mass and centre of mass, each
/// link's mass scale, viscous and Coulomb friction per joint.
struct RandomPlant {
    dynamics: ModelDynamics,
    viscous: V7,
    coulomb: V7,
}

fn random_plant(rng: &mut TestRng, s: &Setup) -> RandomPlant {
    let mut m = s.nominal.clone();
    let sigma = s.uncertainty.link_mass_scale;
    for link in s.nominal.frame_names() {
        m.scale_link_mass(link, rng.range(1.0 - sigma, 1.0 + sigma))
            .unwrap();
    }
    let p = s.uncertainty.payload.as_ref().unwrap();
    let com = [0, 1, 2].map(|i| rng.range(p.com_min[i], p.com_max[i]));
    m.add_payload(&p.link, rng.range(p.mass[0], p.mass[1]), com, [[0.0; 3]; 3])
        .unwrap();
    RandomPlant {
        dynamics: ModelDynamics::new(m),
        viscous: V7::from_fn(|i, _| rng.range(0.0, s.uncertainty.viscous[i])),
        coulomb: V7::from_fn(|i, _| rng.range(0.0, s.uncertainty.coulomb[i])),
    }
}

fn sign(x: &V7) -> V7 {
    x.map(|v| {
        if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        }
    })
}

/// Everything at one closed-loop state of the DCAL law on a random plant.
struct LoopState {
    e: V7,
    r: V7,
    /// `ṙ` from the plant's forward dynamics under the law's torque.
    r_dot: V7,
    m: M7,
    c: M7,
    /// `χ̃` and `w` by their definitions (step 1).
    chi: V7,
    w: V7,
    v_robust: V7,
    q: V7,
    qd: V7,
}

fn rnea(d: &mut dyn Dynamics, q: &V7, qd: &V7, qdd: &V7) -> V7 {
    let mut out = V7::zeros();
    d.inverse_dynamics(
        q.as_slice(),
        qd.as_slice(),
        qdd.as_slice(),
        out.as_mut_slice(),
    )
    .unwrap();
    out
}

fn loop_state(rng: &mut TestRng, s: &Setup, plant: &mut RandomPlant, e_size: f64) -> LoopState {
    let g = &s.gains;
    let t = rng.range(0.0, s.reference.duration());
    let (q_d, qd_d, qdd_d) = s.desired(t);
    // ‖ē‖ = ‖W^½ e‖ up to `e_size` (and inside the tube the constants hold in), ‖r̄‖ ≤ 2.
    let dir = |rng: &mut TestRng| V7::from_column_slice(&rng.vector(7, 1.0)).normalize();
    let e_size = e_size.min(s.tube.unwrap_or(f64::INFINITY));
    let e = s.p * dir(rng) * rng.range(0.0, e_size);
    let r = s.p * dir(rng) * rng.range(0.0, 2.0);
    let q = q_d - e;
    let qd = qd_d + e * g.lambda - r;
    let d = &mut plant.dynamics;
    let (mut m, mut c) = (M7::zeros(), M7::zeros());
    d.mass_matrix(q.as_slice(), m.as_mut_slice()).unwrap();
    d.coriolis_matrix(q.as_slice(), qd.as_slice(), c.as_mut_slice())
        .unwrap();
    let mut gq = V7::zeros();
    d.gravity_torque(q.as_slice(), gq.as_mut_slice()).unwrap();
    let e_dot = qd_d - qd;
    let fv = M7::from_diagonal(&plant.viscous);
    let plant_on_reference = rnea(d, &q_d, &qd_d, &qdd_d);
    let chi = m * (qdd_d + e_dot * g.lambda) + c * (qd_d + e * g.lambda) + gq + fv * (qd - qd_d)
        - plant_on_reference;
    let mut nominal = ModelDynamics::new(s.nominal.clone());
    let nominal_on_reference = rnea(&mut nominal, &q_d, &qd_d, &qdd_d);
    let friction = fv * qd + plant.coulomb.component_mul(&sign(&qd));
    let w = plant_on_reference - nominal_on_reference
        + fv * qd_d
        + plant.coulomb.component_mul(&sign(&qd));
    // The law (generated nominal Panda), then the plant.
    let law = DcalLaw::new(&gendyn_robots::Panda, *g).unwrap();
    let step = law
        .control(&mut gendyn_robots::Panda, &q, &qd, &q_d, &qd_d, &qdd_d)
        .unwrap();
    let mut qdd = V7::zeros();
    d.forward_dynamics(
        q.as_slice(),
        qd.as_slice(),
        (step.tau - friction).as_slice(),
        qdd.as_mut_slice(),
    )
    .unwrap();
    let v_robust = s.metric * r * (g.rho * g.rho / (g.rho * s.bar(&r).norm() + g.eps));
    LoopState {
        e,
        r,
        r_dot: qdd_d - qdd + e_dot * g.lambda,
        m,
        c,
        chi,
        w,
        v_robust,
        q,
        qd,
    }
}

#[test]
fn step_1_error_dynamics() {
    // M ṙ = −C r − K_v r − K_p e − k_n‖e‖² r + χ̃ + w − v_R, on random plants and states.
    // (The nonlinear term in the metric: k_n‖e‖²_W W r.)
    for s in setups() {
        let g = &s.gains;
        let mut rng = TestRng::new(901);
        for _ in 0..30 {
            let mut plant = random_plant(&mut rng, s);
            let x = loop_state(&mut rng, s, &mut plant, 0.5);
            let lhs = x.m * x.r_dot;
            let rhs = -x.c * x.r
                - g.kv * x.r
                - g.kp * x.e
                - s.metric * x.r * (g.kn * s.bar(&x.e).norm_squared())
                + x.chi
                + x.w
                - x.v_robust;
            let scale = (g.kv * x.r).norm() + (g.kp * x.e).norm() + x.chi.norm() + 1.0;
            assert!(
                (lhs - rhs).norm() < 1e-9 * scale,
                "{}: {lhs} vs {rhs}",
                s.name
            );
        }
    }
}

#[test]
fn step_2_rho_covers_the_mismatch() {
    // ‖W^{−½} w‖ ≤ ρ in each setup's metric.
    for s in setups() {
        let rho = s.bounds.robust.rho;
        let mut rng = TestRng::new(902);
        let mut largest = 0.0f64;
        for _ in 0..30 {
            let mut plant = random_plant(&mut rng, s);
            for _ in 0..10 {
                let x = loop_state(&mut rng, s, &mut plant, 0.5);
                let w = s.force(&x.w).norm();
                largest = largest.max(w);
                assert!(w <= rho, "{}: ‖w‖ = {w} > ρ = {rho}", s.name);
            }
        }
        // Not vacuous: the random plants reach a good part of it.
        assert!(
            largest > 0.3 * rho,
            "{}: largest ‖w‖ {largest} of ρ = {rho}",
            s.name
        );
    }
    let s = setup();
    let mut rng = TestRng::new(912);
    // The θ box contains every point mass of the payload box (I_o = m(|c|²1 − ccᵀ)).
    let p = s.uncertainty.payload.as_ref().unwrap();
    let b = payload_parameter_box(p);
    for _ in 0..1000 {
        let m = rng.range(p.mass[0], p.mass[1]);
        let c = [0, 1, 2].map(|i| rng.range(p.com_min[i], p.com_max[i]));
        let c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        let theta = [
            m,
            m * c[0],
            m * c[1],
            m * c[2],
            m * (c2 - c[0] * c[0]),
            m * (c2 - c[1] * c[1]),
            m * (c2 - c[2] * c[2]),
            -m * c[0] * c[1],
            -m * c[0] * c[2],
            -m * c[1] * c[2],
        ];
        for j in 0..10 {
            assert!(
                b[j][0] - 1e-15 <= theta[j] && theta[j] <= b[j][1] + 1e-15,
                "{j}"
            );
        }
    }
    // The payload's regressor columns reproduce a real payload's torque: the nominal model
    // plus a point mass, against the bound for a box holding just that mass.
    let mut exact = Uncertainty::none(7);
    exact.payload = Some(gendyn_control::dcal::PayloadBox {
        link: PANDA_FLANGE.into(),
        mass: [1.5, 1.5],
        com_min: [0.01, -0.02, 0.03],
        com_max: [0.01, -0.02, 0.03],
    });
    let one = gendyn_control::dcal::analysis::robust_bound(
        &s.nominal,
        &exact,
        &s.reference,
        0.01,
        &DMatrix::identity(7, 7),
    )
    .unwrap();
    let mut heavy = s.nominal.clone();
    heavy
        .add_payload(PANDA_FLANGE, 1.5, [0.01, -0.02, 0.03], [[0.0; 3]; 3])
        .unwrap();
    let (mut hd, mut nd) = (
        ModelDynamics::new(heavy),
        ModelDynamics::new(s.nominal.clone()),
    );
    let mut direct = 0.0f64;
    for k in 0..=1000 {
        let t = (k as f64 * 0.01).min(s.reference.duration());
        let (mut q, mut v, mut a) = (V7::zeros(), V7::zeros(), V7::zeros());
        s.reference
            .sample(t, q.as_mut_slice(), v.as_mut_slice(), a.as_mut_slice())
            .unwrap();
        direct = direct.max((rnea(&mut hd, &q, &v, &a) - rnea(&mut nd, &q, &v, &a)).norm());
    }
    assert!(
        (one.payload - direct).abs() < 1e-9 * direct,
        "{} vs {direct}",
        one.payload
    );
}

#[test]
fn step_3_zeta_bounds_chi() {
    for s in setups() {
        let zeta = s.bounds.zeta(s.gains.lambda);
        let mut rng = TestRng::new(903);
        let mut tightest = 0.0f64;
        for _ in 0..40 {
            let mut plant = random_plant(&mut rng, s);
            for e_size in [1e-3, 0.1, 1.0, 2.0] {
                let x = loop_state(&mut rng, s, &mut plant, e_size);
                let bound = zeta.bound(s.bar(&x.e).norm(), s.bar(&x.r).norm());
                let chi = s.force(&x.chi).norm();
                tightest = tightest.max(chi / bound);
                assert!(chi <= bound, "{}: ‖χ̃‖ = {chi} > {bound}", s.name);
            }
        }
        assert!(
            tightest > 0.05,
            "{}: the bound is {:.0}× loose at best",
            s.name,
            1.0 / tightest
        );
    }
}

#[test]
fn step_4_v_dot() {
    // V̇ = rᵀMṙ + ½rᵀṀr + eᵀK_p ė ≤ −a‖ē‖² − b‖r̄‖² + ζ₁‖ē‖‖r̄‖ + ε ≤ −λ₃‖x̄‖² + ε, and
    // ≤ −cV + ε.
    for s in setups() {
        let g = &s.gains;
        let an = DcalAnalysis::new(g, &s.bounds).unwrap();
        let mut rng = TestRng::new(904);
        for _ in 0..40 {
            let mut plant = random_plant(&mut rng, s);
            let x = loop_state(&mut rng, s, &mut plant, 0.5);
            let h = 1e-6;
            let (mut mp, mut mm) = (M7::zeros(), M7::zeros());
            let d = &mut plant.dynamics;
            d.mass_matrix((x.q + x.qd * h).as_slice(), mp.as_mut_slice())
                .unwrap();
            d.mass_matrix((x.q - x.qd * h).as_slice(), mm.as_mut_slice())
                .unwrap();
            let m_dot = (mp - mm) / (2.0 * h);
            // Ṁ − 2C is skew (the Christoffel form the analysis relies on).
            let skew = m_dot - x.c * 2.0;
            assert!((skew + skew.transpose()).amax() < 1e-6 * (1.0 + m_dot.amax()));
            let e_dot = x.r - x.e * g.lambda;
            let v_dot = x.r.dot(&(x.m * x.r_dot))
                + 0.5 * x.r.dot(&(m_dot * x.r))
                + x.e.dot(&(g.kp * e_dot));
            let (en, rn) = (s.bar(&x.e).norm(), s.bar(&x.r).norm());
            let quadratic = -an.a * en * en - an.b * rn * rn + an.zeta.z1 * en * rn + g.eps;
            assert!(
                v_dot <= quadratic + 1e-6 * quadratic.abs(),
                "{}: V̇ = {v_dot} > {quadratic}",
                s.name
            );
            let rate = -an.lambda3 * (en * en + rn * rn) + g.eps;
            assert!(
                quadratic <= rate + 1e-9 * rate.abs(),
                "{quadratic} > {rate}"
            );
            let v = an.lyapunov(&x.m, &x.e, &x.r);
            let decay = -an.decay * v + g.eps;
            assert!(
                quadratic <= decay + 1e-9 * decay.abs(),
                "{}: {quadratic} > −cV + ε = {decay}",
                s.name
            );
        }
    }
}

#[test]
fn step_5_gain_conditions() {
    for s in setups() {
        step_5_in(s);
    }
}

fn step_5_in(s: &Setup) {
    let g = s.gains;
    let an = DcalAnalysis::new(&g, &s.bounds).unwrap();
    // λ₃ is the smallest eigenvalue of Q; λ₁ ≤ V/‖x̄‖² ≤ λ₂.
    let q = SMatrix::<f64, 2, 2>::new(an.a, -0.5 * an.zeta.z1, -0.5 * an.zeta.z1, an.b);
    let eig = q.symmetric_eigenvalues();
    assert!(
        (eig.min() - an.lambda3).abs() < 1e-9 * an.lambda3,
        "{eig} vs {}",
        an.lambda3
    );
    assert!(an.lambda3 > 0.0 && an.lambda1 > 0.0 && an.lambda2 >= an.lambda1);
    // The decay rate c: xᵀQx ≥ c·xᵀPx on the unit circle, with equality somewhere
    // (P = ½ diag(k̄_p,max, m₂)), and at least λ₃/λ₂.
    let kp_bar = s.p * g.kp * s.p;
    let p_e = 0.5 * kp_bar.symmetric_eigenvalues().max();
    let p_r = 0.5 * s.bounds.dynamics.m_max;
    let mut tightest = f64::INFINITY;
    for k in 0..=20000 {
        let th = std::f64::consts::FRAC_PI_2 * k as f64 / 20000.0;
        let (x, y) = (th.cos(), th.sin());
        let ratio =
            (an.a * x * x + an.b * y * y - an.zeta.z1 * x * y) / (p_e * x * x + p_r * y * y);
        tightest = tightest.min(ratio);
    }
    assert!(
        an.decay <= tightest * (1.0 + 1e-9) && an.decay > tightest * (1.0 - 1e-6),
        "{}: c = {} vs min of the ratio {tightest}",
        s.name,
        an.decay
    );
    assert!(an.decay >= an.lambda3 / an.lambda2 * (1.0 - 1e-12));
    // Each condition fails on its own, naming itself.
    let fails = |gains: DcalGains<7>, condition: &str| match DcalAnalysis::new(&gains, &s.bounds) {
        Err(DcalError::GainCondition { condition: c, .. }) => {
            assert!(c.contains(condition), "{c} vs {condition}")
        }
        other => panic!("{}: expected `{condition}` to fail, got {other:?}", s.name),
    };
    fails(
        DcalGains {
            rho: 0.5 * g.rho,
            ..g
        },
        "rho",
    );
    fails(DcalGains { kn: 0.0, ..g }, "k_n > 0");
    fails(
        DcalGains {
            kv: g.kv * 0.1,
            ..g
        },
        "k_v,min",
    );
    fails(
        DcalGains {
            kp: g.kp * 0.005,
            ..g
        },
        "λ k_p,min",
    );
    // a, b > 0 but the coupling ζ₁ too strong: shrink K_p until 4ab ≤ ζ₁² first.
    let zeta = s.bounds.zeta(g.lambda);
    let needed = zeta.z1 * zeta.z1 / (4.0 * an.b);
    let kp = (needed + zeta.z2 * zeta.z2 / (2.0 * g.kn)) / g.lambda * 0.99;
    fails(
        DcalGains {
            kp: s.metric * kp,
            ..g
        },
        "4ab",
    );
    // Bounds estimated in another metric are refused.
    let other = DcalGains {
        metric: s.metric * 2.0,
        ..g
    };
    assert!(matches!(
        DcalAnalysis::new(&other, &s.bounds),
        Err(DcalError::Gain { name: "metric", .. })
    ));
    // Bigger gains or smaller ε shrink the predicted ultimate error.
    let stiffer = DcalAnalysis::new(
        &DcalGains {
            kv: g.kv * 2.0,
            kp: g.kp * 2.0,
            ..g
        },
        &s.bounds,
    )
    .unwrap();
    let finer = DcalAnalysis::new(
        &DcalGains {
            eps: 0.5 * g.eps,
            ..g
        },
        &s.bounds,
    )
    .unwrap();
    assert!(stiffer.ultimate_error_bound() < an.ultimate_error_bound());
    assert!(
        (finer.ultimate_error_bound() / an.ultimate_error_bound() - 0.5f64.sqrt()).abs() < 1e-12
    );
    // The V bound: V(0) at t = 0, the ultimate level ε/c as t → ∞.
    let v0 = 3.0;
    assert_eq!(an.v_bound(0.0, v0), v0);
    let limit = g.eps / an.decay;
    assert!((an.v_bound(1e6, v0) - limit).abs() < 1e-12 * limit);
    assert!((an.error_bound(1e6, v0) - an.ultimate_error_bound()).abs() < 1e-9);
}

#[test]
fn an_empty_uncertainty_needs_no_robust_term_and_bad_boxes_are_errors() {
    let s = setup();
    let none = DcalBounds::estimate(
        &s.nominal,
        &Uncertainty::none(7),
        &s.reference,
        &BoundOptions {
            samples: 20,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(none.robust.rho, 0.0);
    let mut bad = s.uncertainty.clone();
    bad.viscous.pop();
    assert!(matches!(
        DcalBounds::estimate(&s.nominal, &bad, &s.reference, &BoundOptions::default()),
        Err(DcalError::Uncertainty { .. })
    ));
    let mut bad = s.uncertainty.clone();
    bad.payload.as_mut().unwrap().link = "panda_link99".into();
    let err = DcalBounds::estimate(&s.nominal, &bad, &s.reference, &BoundOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("panda_link99") && err.contains("panda_link8"),
        "{err}"
    );
    let mut bad = s.uncertainty.clone();
    bad.payload.as_mut().unwrap().mass = [2.0, 1.0];
    assert!(
        DcalBounds::estimate(&s.nominal, &bad, &s.reference, &BoundOptions::default()).is_err()
    );
    let mut bad = s.uncertainty.clone();
    bad.link_mass_scale = 1.5;
    assert!(
        DcalBounds::estimate(&s.nominal, &bad, &s.reference, &BoundOptions::default()).is_err()
    );
    assert!(
        DcalGains::<7>::critically_damped(10.0, 1.0, 6.0, 1.0, 1.0, 1.0).is_err(),
        "λ ≥ ω/2"
    );
}

#[test]
fn the_plant_of_the_comparison_is_inside_the_box() {
    // The plant: +3 % links (σ = 5 %), payload 2 kg at (0, 0, 0.05) (box x, y ± 5 cm,
    // z 0…10 cm), friction 0.1 / 0.3 (bounds 0.2 / 0.5).
    let s = setup();
    let plant = RobustExample::panda().plant(2.0).unwrap();
    let extra = plant.total_mass() - s.nominal.total_mass();
    assert!(
        (extra - (2.0 + 0.03 * s.nominal.total_mass())).abs() < 1e-9,
        "{extra}"
    );
    for (j, u) in plant.joints().iter().zip(&s.uncertainty.viscous) {
        assert!(j.damping <= *u);
    }
    for (j, u) in plant.joints().iter().zip(&s.uncertainty.coulomb) {
        assert!(j.friction <= *u);
    }
}

#[test]
fn step_3_each_sampled_constant_bounds_and_nearly_attains() {
    // On random plants of the box and random pairs q, q′: the Lipschitz and norm bounds hold,
    // and the largest observed ratio is not far below the constant (not vacuous).
    let s = setup();
    let d = s.bounds.dynamics;
    let mut rng = TestRng::new(905);
    let (mut g_ratio, mut m_ratio, mut c_ratio, mut eig_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut eig_min = f64::INFINITY;
    let spectral = |a: &M7| a.singular_values().max();
    for _ in 0..20 {
        let mut plant = random_plant(&mut rng, s);
        let p = &mut plant.dynamics;
        for _ in 0..20 {
            let q = V7::from_column_slice(&rng.vector(7, std::f64::consts::PI));
            let step =
                V7::from_column_slice(&rng.vector(7, 1.0)).normalize() * rng.range(1e-3, 0.3);
            let q2 = q + step;
            let (mut m1, mut m2, mut c) = (M7::zeros(), M7::zeros(), M7::zeros());
            p.mass_matrix(q.as_slice(), m1.as_mut_slice()).unwrap();
            p.mass_matrix(q2.as_slice(), m2.as_mut_slice()).unwrap();
            let eig = m1.symmetric_eigenvalues();
            eig_max = eig_max.max(eig.max());
            eig_min = eig_min.min(eig.min());
            let dm = spectral(&(m2 - m1)) / step.norm();
            assert!(dm <= d.mass_lipschitz, "L_M: {dm} > {}", d.mass_lipschitz);
            let (mut g1, mut g2) = (V7::zeros(), V7::zeros());
            p.gravity_torque(q.as_slice(), g1.as_mut_slice()).unwrap();
            p.gravity_torque(q2.as_slice(), g2.as_mut_slice()).unwrap();
            let dg = (g2 - g1).norm() / step.norm();
            assert!(
                dg <= d.gravity_lipschitz,
                "L_g: {dg} > {}",
                d.gravity_lipschitz
            );
            let x = V7::from_column_slice(&rng.vector(7, 1.0));
            let y = V7::from_column_slice(&rng.vector(7, 1.0));
            p.coriolis_matrix(q.as_slice(), x.as_slice(), c.as_mut_slice())
                .unwrap();
            let cb = (c * y).norm() / (x.norm() * y.norm());
            assert!(cb <= d.coriolis, "c_b: {cb} > {}", d.coriolis);
            g_ratio = g_ratio.max(dg / d.gravity_lipschitz);
            m_ratio = m_ratio.max(dm / d.mass_lipschitz);
            c_ratio = c_ratio.max(cb / d.coriolis);
        }
    }
    assert!(
        eig_min >= d.m_min && eig_max <= d.m_max,
        "{eig_min} {eig_max} vs {d:?}"
    );
    assert!(
        eig_max > d.m_max / 3.0,
        "m₂ = {} far above {eig_max}",
        d.m_max
    );
    // (L_M and c_b bound every direction through Frobenius norms of ∂M/∂q, C(q, e_k): a
    // few times above what random directions reach; L_g is a spectral norm, but the 400
    // random pairs here rarely meet the worst configuration of the 1200 sampled ones.)
    for (name, ratio, at_least) in [
        ("L_g", g_ratio, 0.4),
        ("L_M", m_ratio, 0.2),
        ("c_b", c_ratio, 0.1),
    ] {
        assert!(ratio > at_least, "{name}: best observed ratio {ratio}");
    }
}

#[test]
fn step_2_coulomb_alone_is_covered_exactly() {
    // Only Coulomb friction uncertain: ρ = ‖F_c‖, attained by the plant at the bound whenever
    // every joint moves.
    let s = setup();
    let mut u = Uncertainty::none(7);
    u.coulomb = (0..7).map(|i| 0.1 + 0.05 * i as f64).collect();
    let b = gendyn_control::dcal::analysis::robust_bound(
        &s.nominal,
        &u,
        &s.reference,
        0.01,
        &DMatrix::identity(7, 7),
    )
    .unwrap();
    let norm = u.coulomb.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((b.rho - norm).abs() < 1e-15 && b.payload == 0.0 && b.viscous == 0.0);
    let mut rng = TestRng::new(906);
    let mut plant = RandomPlant {
        dynamics: ModelDynamics::new(s.nominal.clone()),
        viscous: V7::zeros(),
        coulomb: V7::from_column_slice(&u.coulomb),
    };
    let x = loop_state(&mut rng, s, &mut plant, 0.5);
    assert!(x.qd.iter().all(|v| *v != 0.0));
    assert!(
        (x.w.norm() - b.rho).abs() < 1e-9,
        "{} vs {}",
        x.w.norm(),
        b.rho
    );
}

#[test]
fn the_stored_compensation_is_the_on_line_one() {
    let s = setup();
    let dt = 0.01;
    let table =
        gendyn_control::dcal::compensation_table::<7>(&mut gendyn_robots::Panda, &s.reference, dt)
            .unwrap();
    assert_eq!(
        table.len(),
        (s.reference.duration() / dt).ceil() as usize + 1
    );
    let law = DcalLaw::new(&gendyn_robots::Panda, s.gains).unwrap();
    let mut generic = ModelDynamics::new(s.nominal.clone());
    let mut rng = TestRng::new(907);
    for k in [0, 1, 333, table.len() - 1] {
        let t = (k as f64 * dt).min(s.reference.duration());
        let (mut qd_, mut v, mut a) = (V7::zeros(), V7::zeros(), V7::zeros());
        s.reference
            .sample(t, qd_.as_mut_slice(), v.as_mut_slice(), a.as_mut_slice())
            .unwrap();
        let q = qd_ + V7::from_column_slice(&rng.vector(7, 0.1));
        let qdot = V7::from_column_slice(&rng.vector(7, 0.5));
        let stored = law.control_with_compensation(&table[k], &q, &qdot, &qd_, &v);
        let online = law.control(&mut generic, &q, &qdot, &qd_, &v, &a).unwrap();
        assert!((stored.tau - online.tau).norm() < 1e-9 * (1.0 + online.tau.norm()));
    }
    assert!(gendyn_control::dcal::compensation_table::<7>(
        &mut gendyn_robots::Panda,
        &s.reference,
        0.0
    )
    .is_err());
    assert!(gendyn_control::dcal::compensation_table::<6>(
        &mut gendyn_robots::Ur5,
        &s.reference,
        dt
    )
    .is_err());
}

#[test]
fn the_panda_reference_visits_the_ready_pose_plus_the_offsets() {
    // Written out: the first two waypoints after the ready pose, unclipped by the limits.
    let (times, waypoints) = RobustExample::panda().waypoints(10.0);
    assert_eq!(times.len(), 9);
    assert_eq!(times[8], 10.0);
    let ready = gendyn_robots::PANDA_READY;
    let first = [0.4, 0.3, -0.4, 0.3, 0.5, -0.3, 0.6];
    let second = [0.0, 0.5, 0.3, 0.5, -0.4, 0.3, -0.6];
    for i in 0..7 {
        assert_eq!(waypoints[0][i], ready[i]);
        assert!((waypoints[1][i] - (ready[i] + first[i])).abs() < 1e-15);
        assert!((waypoints[2][i] - (ready[i] + second[i])).abs() < 1e-15);
        assert_eq!(waypoints[8][i], ready[i]);
    }
}

#[test]
fn every_shipped_robot_has_a_comparison_setup_inside_its_limits_and_box() {
    for robot in gendyn_robots::ALL.iter().filter(|r| r.is_fixed_base()) {
        let example = RobustExample::new(robot).unwrap();
        let n = example.nominal.nv();
        assert_eq!(example.nv(), n, "{}", robot.name);
        let (_, waypoints) = example.waypoints(5.0);
        for w in &waypoints {
            assert_eq!(w.len(), n);
            for (x, j) in w.iter().zip(example.nominal.joints()) {
                assert!(
                    !(j.limits.lower.is_finite() && j.limits.upper.is_finite())
                        || (j.limits.lower..=j.limits.upper).contains(x),
                    "{}: {} = {x} outside its limits",
                    robot.name,
                    j.name
                );
            }
        }
        let plant = example.plant(1.0).unwrap();
        assert!((plant.total_mass() - 1.0 - 1.03 * example.nominal.total_mass()).abs() < 1e-9);
        example
            .uncertainty(1.0)
            .check(&example.nominal)
            .unwrap_or_else(|e| panic!("{}: {e}", robot.name));
    }
}

#[test]
fn a_run_is_checked_against_the_bounds_with_the_plants_inertia() {
    let s = setup();
    let analysis = DcalAnalysis::new(&s.gains, &s.bounds).unwrap();
    let mut plant = ModelDynamics::new(s.nominal.clone());
    // A logged "run": the reference with an error 0.01·(1 + t) rad on every joint, so the
    // error grows while the bound decays — the bounds must fail, and V must be the formula.
    let times: Vec<f64> = (0..=50).map(|k| 0.2 * k as f64).collect();
    let (mut run, mut exact) = (JointTrajectory::new(7), JointTrajectory::new(7));
    for &t in &times {
        let (mut q, mut qd, mut qdd) = (V7::zeros(), V7::zeros(), V7::zeros());
        s.reference
            .sample(t, q.as_mut_slice(), qd.as_mut_slice(), qdd.as_mut_slice())
            .unwrap();
        let offset = 0.01 * (1.0 + t);
        let (q_off, qd_off) = (q.add_scalar(-offset), qd.add_scalar(-0.01));
        run.push(t, q_off.as_slice(), qd_off.as_slice(), qdd.as_slice())
            .unwrap();
        exact
            .push(t, q.as_slice(), qd.as_slice(), qdd.as_slice())
            .unwrap();
    }
    let check = analysis.check_run(&mut plant, &s.reference, &run).unwrap();
    // V at t = 2 s written out: e = 0.03, ė = 0.01 on every joint, r = ė + λe.
    let k = 10;
    let e = V7::repeat(0.01 * (1.0 + run.times()[k]));
    let r = V7::repeat(0.01) + e * s.gains.lambda;
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    plant.mass_matrix(run.q(k), m.as_mut_slice()).unwrap();
    let v = 0.5 * (r.transpose() * m * r)[0] + 0.5 * (e.transpose() * s.gains.kp * e)[0];
    assert!((check.v[k] - v).abs() < 1e-12 * v, "{} vs {v}", check.v[k]);
    assert!((check.error[k] - e.norm()).abs() < 1e-12);
    assert!(!check.v_bound_held && !check.error_bound_held);
    // The error is 0.11·√7 ≈ 0.29 rad at the end, far outside the ultimate bound.
    assert!(check.error[50] > analysis.ultimate_error_bound());
    assert_eq!(check.entered_at, None);
    // The same run on the reference exactly: V = 0 under every bound, inside from t = 0.
    let run = exact;
    let check = analysis.check_run(&mut plant, &s.reference, &run).unwrap();
    assert!(check.v_bound_held && check.error_bound_held, "{check:?}");
    assert_eq!(check.entered_at, Some(0.0));
    assert_eq!(check.v_ratio, 0.0);
    // Wrong sizes and empty runs are errors, not panics.
    let mut ur5 = gendyn_robots::Ur5;
    assert!(analysis.check_run(&mut ur5, &s.reference, &run).is_err());
    let empty = JointTrajectory::new(7);
    assert!(analysis
        .check_run(&mut plant, &s.reference, &empty)
        .is_err());
}

#[test]
fn step_3_the_reference_constants_bound_in_each_metric() {
    // L_d and c_d (and m₁, m₂) in each setup's metric, on random plants of the box at random
    // times: q and q′ over full turns (isotropic) or inside the tube (shaped).
    for s in setups() {
        let d = s.bounds.dynamics;
        let mut rng = TestRng::new(913);
        let (mut l_ratio, mut c_ratio) = (0.0f64, 0.0f64);
        let (mut eig_min, mut eig_max) = (f64::INFINITY, 0.0f64);
        let dir = |rng: &mut TestRng| V7::from_column_slice(&rng.vector(7, 1.0)).normalize();
        for _ in 0..20 {
            let mut plant = random_plant(&mut rng, s);
            let p = &mut plant.dynamics;
            for _ in 0..20 {
                let t = rng.range(0.0, s.reference.duration());
                let (mut q_d, mut v, mut a) = (V7::zeros(), V7::zeros(), V7::zeros());
                s.reference
                    .sample(t, q_d.as_mut_slice(), v.as_mut_slice(), a.as_mut_slice())
                    .unwrap();
                let (q, q2) = match s.tube {
                    None => {
                        let q = V7::from_column_slice(&rng.vector(7, std::f64::consts::PI));
                        (q, q + dir(&mut rng) * rng.range(1e-3, 0.3))
                    }
                    Some(radius) => {
                        let mut inside = || q_d + s.p * dir(&mut rng) * rng.range(0.0, radius);
                        (inside(), inside())
                    }
                };
                let step = s.bar(&(q2 - q)).norm();
                let l = s
                    .force(&(rnea(p, &q2, &v, &a) - rnea(p, &q, &v, &a)))
                    .norm()
                    / step;
                assert!(
                    l <= d.reference_lipschitz,
                    "{}: L_d: {l} > {}",
                    s.name,
                    d.reference_lipschitz
                );
                let mut c = M7::zeros();
                p.coriolis_matrix(q.as_slice(), v.as_slice(), c.as_mut_slice())
                    .unwrap();
                let y = V7::from_column_slice(&rng.vector(7, 1.0));
                let cd = s.force(&(c * s.p * y)).norm() / y.norm();
                assert!(
                    cd <= d.reference_coriolis,
                    "{}: c_d: {cd} > {}",
                    s.name,
                    d.reference_coriolis
                );
                let mut m = M7::zeros();
                p.mass_matrix(q.as_slice(), m.as_mut_slice()).unwrap();
                let eig = (s.p * m * s.p).symmetric_eigenvalues();
                eig_min = eig_min.min(eig.min());
                eig_max = eig_max.max(eig.max());
                l_ratio = l_ratio.max(l / d.reference_lipschitz);
                c_ratio = c_ratio.max(cd / d.reference_coriolis);
            }
        }
        assert!(
            eig_min >= d.m_min && eig_max <= d.m_max,
            "{}: {eig_min} {eig_max} vs {d:?}",
            s.name
        );
        // Not vacuous: random pairs reach a good part of each constant.
        assert!(
            l_ratio > 0.3 && c_ratio > 0.1,
            "{}: L_d {l_ratio}, c_d {c_ratio}",
            s.name
        );
    }
}

/// The state `(ē, r̄)` of the DCAL loop on `plant` against the reference at `t`, from the
/// joint state `(q, q̇)`, and `ṙ` under the torque `tau` (plant friction included).
fn held_rates(
    s: &Setup,
    plant: &mut RandomPlant,
    t: f64,
    q: &V7,
    qd: &V7,
    tau: &V7,
) -> (V7, V7, V7, V7) {
    let g = &s.gains;
    let (q_d, qd_d, qdd_d) = s.desired(t);
    let friction = M7::from_diagonal(&plant.viscous) * qd + plant.coulomb.component_mul(&sign(qd));
    let mut qdd = V7::zeros();
    plant
        .dynamics
        .forward_dynamics(
            q.as_slice(),
            qd.as_slice(),
            (tau - friction).as_slice(),
            qdd.as_mut_slice(),
        )
        .unwrap();
    let e = q_d - q;
    let e_dot = qd_d - qd;
    let r = e_dot + e * g.lambda;
    (e, r, qdd_d - qdd + e_dot * g.lambda, qdd)
}

#[test]
fn step_7_a_held_torque_moves_the_state_within_the_rate_bounds() {
    // From random states x_k of a level set, on random plants of the box, the law's torque
    // held over one period (the plant integrated by RK4 in 40 steps): at every point t of
    // the interval, sup_{s ≤ t} ‖r̄̇(s)‖ ≤ α_r‖r̄(t)‖ + α_e‖ē(t)‖ + α₀ and the same for ‖ē̇‖
    // ((iv)), and V̇(t) under the held torque ≤ −xᵀQ_T x + lᵀx + ε + 2ρTα₀ ((v)).
    for s in setups() {
        let g = &s.gains;
        let an = DcalAnalysis::new(g, &s.bounds).unwrap();
        // A level set inside the tube (isotropic: ‖ē‖ ≤ 0.3), the longest period on it
        // (halving from 1 ms) whose increments are bounded.
        let e_max = 0.5 * s.tube.unwrap_or(0.6);
        let level = 0.5 * an.scaled_kp_min * e_max * e_max;
        let mut period = 1e-3;
        let bound = loop {
            match an.sampled_on_level(period, level, 0.0) {
                Ok(b) => break b,
                Err(_) => period *= 0.5,
            }
        };
        assert!(period > 1e-7, "{}: no period on the level", s.name);
        let [a, b_t, z_t] = bound.q;
        let [alpha_r, alpha_e, alpha_0] = bound.r_rate;
        let [beta_r, beta_e, beta_0] = bound.e_rate;
        let [l_e, l_r] = bound.linear;
        let law = DcalLaw::new(&gendyn_robots::Panda, *g).unwrap();
        let mut rng = TestRng::new(907);
        let mut checked = 0;
        let mut largest_use = 0.0f64;
        while checked < 12 {
            let mut plant = random_plant(&mut rng, s);
            let x = loop_state(&mut rng, s, &mut plant, e_max);
            let t0 = rng.range(0.0, s.reference.duration() - period);
            // The state at t_k: the loop state's errors placed on the reference at t0.
            let (q_d, qd_d, qdd_d) = s.desired(t0);
            let (mut q, mut qd) = (q_d - x.e, qd_d + x.e * g.lambda - x.r);
            let mut m = M7::zeros();
            plant
                .dynamics
                .mass_matrix(q.as_slice(), m.as_mut_slice())
                .unwrap();
            if an.lyapunov(&m, &x.e, &x.r) > level {
                continue;
            }
            checked += 1;
            let tau = law
                .control(&mut gendyn_robots::Panda, &q, &qd, &q_d, &qd_d, &qdd_d)
                .unwrap()
                .tau;
            let steps = 40;
            let h = period / steps as f64;
            let (mut sup_r, mut sup_e) = (0.0f64, 0.0f64);
            for k in 0..=steps {
                let t = t0 + k as f64 * h;
                let (e, r, r_dot, _) = held_rates(s, &mut plant, t, &q, &qd, &tau);
                sup_r = sup_r.max(s.bar(&r_dot).norm());
                sup_e = sup_e.max(s.bar(&(r - e * g.lambda)).norm());
                let (en, rn) = (s.bar(&e).norm(), s.bar(&r).norm());
                let r_bound = alpha_r * rn + alpha_e * en + alpha_0;
                let e_bound = beta_r * rn + beta_e * en + beta_0;
                assert!(
                    sup_r <= r_bound,
                    "{}: sup ‖r̄̇‖ = {sup_r} > {r_bound}",
                    s.name
                );
                assert!(
                    sup_e <= e_bound,
                    "{}: sup ‖ē̇‖ = {sup_e} > {e_bound}",
                    s.name
                );
                largest_use = largest_use.max(sup_r / r_bound);
                // V̇ under the held torque: rᵀMṙ + ½rᵀṀr + eᵀK_p ė.
                let (mut mp, mut mm) = (M7::zeros(), M7::zeros());
                let d = &mut plant.dynamics;
                d.mass_matrix((q + qd * 1e-6).as_slice(), mp.as_mut_slice())
                    .unwrap();
                d.mass_matrix((q - qd * 1e-6).as_slice(), mm.as_mut_slice())
                    .unwrap();
                d.mass_matrix(q.as_slice(), m.as_mut_slice()).unwrap();
                let m_dot = (mp - mm) / 2e-6;
                let v_dot = r.dot(&(m * r_dot))
                    + 0.5 * r.dot(&(m_dot * r))
                    + e.dot(&(g.kp * (r - e * g.lambda)));
                let bound_v = -a * en * en - b_t * rn * rn
                    + z_t * en * rn
                    + l_e * en
                    + l_r * rn
                    + g.eps
                    + 2.0 * g.rho * period * alpha_0;
                assert!(
                    v_dot <= bound_v + 1e-6 * bound_v.abs(),
                    "{}: V̇ = {v_dot} > {bound_v} at s = {}",
                    s.name,
                    k as f64 * h
                );
                if k < steps {
                    // One RK4 step of the plant under the held torque: stage `(q̇, q̈)` at
                    // `t + dt` from the state moved by `dt` along the previous stage.
                    let mut stage = |dt: f64, (dq, dqd): (V7, V7)| {
                        let (qs, qds) = (q + dq * dt, qd + dqd * dt);
                        (qds, held_rates(s, &mut plant, t + dt, &qs, &qds, &tau).3)
                    };
                    let k1 = stage(0.0, (V7::zeros(), V7::zeros()));
                    let k2 = stage(0.5 * h, k1);
                    let k3 = stage(0.5 * h, k2);
                    let k4 = stage(h, k3);
                    q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (h / 6.0);
                    qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (h / 6.0);
                }
            }
        }
        // Not vacuous: the rate bound is used by a fair fraction somewhere.
        assert!(largest_use > 5e-3, "{}: {largest_use}", s.name);
    }
}

#[test]
fn step_7_the_sampled_bound_tends_to_the_continuous_one_and_has_a_largest_period() {
    for s in setups() {
        let g = &s.gains;
        let an = DcalAnalysis::new(g, &s.bounds).unwrap();
        // V(0) of a 0.05 rad offset on every joint, at rest on the reference.
        let e0 = V7::repeat(0.05);
        let v0 = 0.5 * e0.dot(&(g.kp * e0));
        // T → 0: step 6's bound.
        let tiny = an.sampled(1e-12, v0).unwrap();
        assert!(
            (tiny.decay / an.decay - 1.0).abs() < 1e-6,
            "{}: c_T = {} vs c = {}",
            s.name,
            tiny.decay,
            an.decay
        );
        assert!((tiny.epsilon / g.eps - 1.0).abs() < 1e-6);
        // The largest period: the bound holds there, not at twice it; its ultimate level
        // grows with T and is never below the continuous one.
        let t_max = an.largest_period(v0).unwrap();
        assert!(t_max > 1e-7 && t_max < 1e-2, "{}: T_max = {t_max}", s.name);
        assert!(an.sampled(2.0 * t_max, v0).is_err());
        let mut last = g.eps / an.decay;
        for k in 1..=10 {
            let b = an.sampled(t_max * k as f64 / 10.0, v0).unwrap();
            let ultimate = b.epsilon / b.decay;
            assert!(
                ultimate >= last * (1.0 - 1e-9),
                "{}: {ultimate} < {last}",
                s.name
            );
            assert!(b.level >= v0.max(ultimate) * (1.0 - 1e-9));
            assert!((b.v_bound(0.0, v0) - v0).abs() < 1e-12 * v0);
            last = ultimate;
        }
        // Bad periods are errors naming the period.
        for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                an.sampled(bad, v0),
                Err(DcalError::Gain { name: "period", .. })
            ));
        }
        // A failure names its condition.
        match an.sampled(1e-2, v0) {
            Err(DcalError::GainCondition { condition, detail }) => {
                assert!(
                    !condition.is_empty() && detail.contains("T = 1.000e-2"),
                    "{detail}"
                )
            }
            other => panic!("{}: expected a failed condition, got {other:?}", s.name),
        }
    }
}
