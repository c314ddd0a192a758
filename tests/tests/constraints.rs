//! Constraint sets: generated and interpreted kernels agree; both satisfy the defining
//! identities along a random smooth motion, checked by finite differences independent of
//! the derivation (`d²Φ/dt² = A q̈ − b`, `dΦ/dt = Φ̇`, `dΨ/dt = A q̈ − b`, and the
//! derivative kernels against differences of `A` and `b`); bad expressions give errors
//! naming the reason. (CasADi references: `constraint_reference.rs`.)

use gendyn_codegen::{ConstraintSet, Interpreted};
use gendyn_core::constraint::DerivativeBuffers;
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState, Model};
use gendyn_tests::{deviation, shipped_constraint_set, TestRng};

fn derive(c: &gendyn_robots::ShippedConstraint) -> (Model, ConstraintSet) {
    shipped_constraint_set(c)
}

/// A smooth motion: `q(t) = q0 + a sin(ω t + φ)` per coordinate, with exact `q̇`, `q̈`.
struct Motion {
    q0: Vec<f64>,
    a: Vec<f64>,
    w: Vec<f64>,
    phase: Vec<f64>,
}

impl Motion {
    fn new(n: usize, rng: &mut TestRng) -> Motion {
        Motion {
            q0: rng.vector(n, 1.2),
            a: rng.vector(n, 0.6),
            w: (0..n).map(|_| rng.range(0.5, 2.0)).collect(),
            phase: rng.vector(n, 3.0),
        }
    }
    fn at(&self, t: f64) -> [Vec<f64>; 3] {
        let n = self.q0.len();
        let arg = |i: usize| self.w[i] * t + self.phase[i];
        [
            (0..n)
                .map(|i| self.q0[i] + self.a[i] * arg(i).sin())
                .collect(),
            (0..n)
                .map(|i| self.a[i] * self.w[i] * arg(i).cos())
                .collect(),
            (0..n)
                .map(|i| -self.a[i] * self.w[i] * self.w[i] * arg(i).sin())
                .collect(),
        ]
    }
}

/// Everything a set is evaluated on at time `t`: the motion, fixed parameters, and a
/// reference signal `r(t) = c + d sin(t)` with exact derivatives.
struct Scenario {
    motion: Motion,
    params: Vec<f64>,
    rc: Vec<f64>,
    rd: Vec<f64>,
}

impl Scenario {
    fn new(c: &dyn Constraint, rng: &mut TestRng) -> Scenario {
        let r = c.reference_count();
        Scenario {
            motion: Motion::new(c.nv(), rng),
            params: (0..c.parameter_count())
                .map(|_| rng.range(0.2, 0.8))
                .collect(),
            rc: rng.vector(r, 0.5),
            rd: rng.vector(r, 0.3),
        }
    }
    fn eval(&self, c: &mut dyn Constraint, t: f64) -> (ConstraintBuffers, Vec<f64>) {
        let [q, qd, qdd] = self.motion.at(t);
        let r: Vec<f64> = (0..self.rc.len())
            .map(|i| self.rc[i] + self.rd[i] * t.sin())
            .collect();
        let rd: Vec<f64> = self.rd.iter().map(|d| d * t.cos()).collect();
        let rdd: Vec<f64> = self.rd.iter().map(|d| -d * t.sin()).collect();
        let state = ConstraintState::new(&q, &qd, t, &self.params).with_reference(&r, &rd, &rdd);
        let mut out = ConstraintBuffers::new(c);
        c.evaluate(&state, &mut out.terms()).unwrap();
        (out, qdd)
    }
}

fn a_times(out: &ConstraintBuffers, x: &[f64]) -> Vec<f64> {
    let m = out.b.len();
    (0..m)
        .map(|i| (0..x.len()).map(|k| out.a[i + m * k] * x[k]).sum())
        .collect()
}

#[test]
fn shipped_sets_are_classified_as_documented() {
    let expect = [
        ("circle", 3, 3, 5, 0),
        ("orientation_hold", 6, 6, 0, 3),
        ("knife_edge", 1, 0, 0, 0),
        ("four_bar", 2, 2, 2, 0),
        ("planar_contact", 3, 3, 1, 0),
        ("mimic", 1, 1, 0, 0),
    ];
    for (c, (name, m, h, p, r)) in gendyn_robots::ALL_CONSTRAINTS.iter().zip(expect) {
        assert_eq!(c.name, name);
        let (_, set) = derive(c);
        assert_eq!(
            (
                set.rows(),
                set.holonomic,
                set.parameters.len(),
                set.references.len()
            ),
            (m, h, p, r),
            "{}",
            c.name
        );
        let generated = gendyn_robots::generated_constraint(c.robot, c.name).unwrap();
        assert_eq!(generated.rows(), m);
        assert_eq!(generated.holonomic_rows(), h);
        for i in 0..p {
            assert_eq!(generated.parameter_name(i), set.parameters[i]);
        }
    }
}

#[test]
fn generated_and_interpreted_agree() {
    for c in &gendyn_robots::ALL_CONSTRAINTS {
        let (_, set) = derive(c);
        let mut interpreted = Interpreted::new(&set);
        let mut generated = gendyn_robots::generated_constraint(c.robot, c.name).unwrap();
        let mut rng = TestRng::new(11);
        for k in 0..20 {
            let s = Scenario::new(&interpreted, &mut rng);
            let t = 0.37 * k as f64;
            let (a, _) = s.eval(&mut interpreted, t);
            let (b, _) = s.eval(generated.as_mut(), t);
            for (x, y, what) in [
                (&a.a, &b.a, "A"),
                (&a.b, &b.b, "b"),
                (&a.phi, &b.phi, "phi"),
                (&a.phi_dot, &b.phi_dot, "phi_dot"),
                (&a.psi, &b.psi, "psi"),
            ] {
                assert!(
                    deviation(x, y) <= 1e-12,
                    "{} {what}: {}",
                    c.name,
                    deviation(x, y)
                );
            }
        }
    }
}

#[test]
fn finite_differences_along_a_smooth_motion() {
    let h = 1e-4;
    for c in &gendyn_robots::ALL_CONSTRAINTS {
        let (_, set) = derive(c);
        let mut con = Interpreted::new(&set);
        let hol = con.holonomic_rows();
        let mut rng = TestRng::new(5);
        for k in 0..10 {
            let s = Scenario::new(&con, &mut rng);
            let t = 0.5 + 0.3 * k as f64;
            let (now, qdd) = s.eval(&mut con, t);
            let (plus, _) = s.eval(&mut con, t + h);
            let (minus, _) = s.eval(&mut con, t - h);
            let accel: Vec<f64> = a_times(&now, &qdd)
                .iter()
                .zip(&now.b)
                .map(|(x, b)| x - b)
                .collect();
            let (mut d2phi, mut dphi) = (Vec::new(), Vec::new());
            for i in 0..hol {
                d2phi.push((plus.phi[i] - 2.0 * now.phi[i] + minus.phi[i]) / (h * h));
                dphi.push((plus.phi[i] - minus.phi[i]) / (2.0 * h));
            }
            let dpsi: Vec<f64> = (0..now.psi.len())
                .map(|i| (plus.psi[i] - minus.psi[i]) / (2.0 * h))
                .collect();
            let scale = accel.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            let err = |x: &[f64], y: &[f64]| {
                x.iter()
                    .zip(y)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                    / scale
            };
            assert!(
                err(&d2phi, &accel[..hol]) < 1e-5,
                "{}: d²Φ/dt² vs A q̈ − b: {}",
                c.name,
                err(&d2phi, &accel[..hol])
            );
            assert!(err(&dphi, &now.phi_dot) < 1e-6, "{}: dΦ/dt vs Φ̇", c.name);
            assert!(
                err(&dpsi, &accel[hol..]) < 1e-6,
                "{}: dΨ/dt vs A q̈ − b: {}",
                c.name,
                err(&dpsi, &accel[hol..])
            );
        }
    }
}

#[test]
fn derivative_kernels_match_differences_of_a_and_b() {
    let h = 1e-6;
    for c in &gendyn_robots::ALL_CONSTRAINTS {
        let (_, set) = derive(c);
        let mut con = Interpreted::new(&set);
        let (n, m) = (con.nv(), con.rows());
        let mut rng = TestRng::new(8);
        let q = rng.vector(n, 1.0);
        let qd = rng.vector(n, 1.0);
        let params: Vec<f64> = (0..con.parameter_count())
            .map(|_| rng.range(0.2, 0.8))
            .collect();
        let r = rng.vector(con.reference_count(), 0.5);
        let eval = |con: &mut Interpreted, q: &[f64], qd: &[f64]| {
            let state = ConstraintState::new(q, qd, 0.7, &params).with_reference(&r, &r, &r);
            let mut out = ConstraintBuffers::new(con);
            con.evaluate(&state, &mut out.terms()).unwrap();
            let mut d = DerivativeBuffers::new(con);
            con.derivatives(&state, &mut d.terms()).unwrap();
            (out, d)
        };
        let (_, d) = eval(&mut con, &q, &qd);
        let (mut fa, mut fbq, mut fbqd) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..n {
            let step = |x: &[f64], s: f64| {
                let mut y = x.to_vec();
                y[k] += s;
                y
            };
            let (p, _) = eval(&mut con, &step(&q, h), &qd);
            let (mm, _) = eval(&mut con, &step(&q, -h), &qd);
            fa.extend((0..m * n).map(|i| (p.a[i] - mm.a[i]) / (2.0 * h)));
            fbq.extend((0..m).map(|i| (p.b[i] - mm.b[i]) / (2.0 * h)));
            let (p, _) = eval(&mut con, &q, &step(&qd, h));
            let (mm, _) = eval(&mut con, &q, &step(&qd, -h));
            fbqd.extend((0..m).map(|i| (p.b[i] - mm.b[i]) / (2.0 * h)));
        }
        for (x, y, what) in [
            (&d.da_dq, &fa, "dA/dq"),
            (&d.db_dq, &fbq, "db/dq"),
            (&d.db_dqd, &fbqd, "db/dqd"),
        ] {
            assert!(
                deviation(x, y) < 1e-6,
                "{} {what}: {}",
                c.name,
                deviation(x, y)
            );
        }
    }
}

#[test]
fn generated_derivatives_agree_with_the_interpreter() {
    // Planar3, Panda, Testbot and UR5 are generated with constraint derivatives.
    for c in &gendyn_robots::ALL_CONSTRAINTS {
        let (_, set) = derive(c);
        let mut interpreted = Interpreted::new(&set);
        let mut generated = gendyn_robots::generated_constraint(c.robot, c.name).unwrap();
        let (n, p, r) = (set.nv, set.parameters.len(), set.references.len());
        let mut rng = TestRng::new(3);
        let (q, qd) = (rng.vector(n, 1.0), rng.vector(n, 1.0));
        let (pv, rv) = (rng.vector(p, 1.0), rng.vector(r, 1.0));
        let state = ConstraintState::new(&q, &qd, 0.3, &pv).with_reference(&rv, &rv, &rv);
        let mut a = DerivativeBuffers::new(&interpreted);
        let mut b = DerivativeBuffers::new(&interpreted);
        interpreted.derivatives(&state, &mut a.terms()).unwrap();
        generated.derivatives(&state, &mut b.terms()).unwrap();
        assert!(deviation(&a.da_dq, &b.da_dq) <= 1e-12, "{}", c.name);
        assert!(deviation(&a.db_dq, &b.db_dq) <= 1e-12, "{}", c.name);
        assert!(deviation(&a.db_dqd, &b.db_dqd) <= 1e-12, "{}", c.name);
    }
}

#[test]
fn baumgarte_stabilisation_is_off_at_zero_gains() {
    // One holonomic and one nonholonomic row, written nonholonomic first.
    let model = gendyn_robots::by_name("planar3").unwrap().model().unwrap();
    let text = r#"[dot(axis("link3", 1), velocity("tip")), position("tip").x - 1.2]"#;
    let set = ConstraintSet::from_text(&model, "mixed", text).unwrap();
    assert_eq!((set.rows(), set.holonomic), (2, 1));
    assert_eq!(set.rows[0].written_index, 1);
    let mut con = Interpreted::new(&set);
    let mut rng = TestRng::new(2);
    let s = Scenario::new(&con, &mut rng);
    let (out, _) = s.eval(&mut con, 0.4);
    let mut b = vec![0.0; out.b.len()];
    out.stabilised_b(0.0, 0.0, 0.0, &mut b);
    assert_eq!(b, out.b);
    out.stabilised_b(2.0, 3.0, 5.0, &mut b);
    let h = out.phi.len();
    for (i, bi) in b.iter().enumerate() {
        let expect = if i < h {
            out.b[i] - 4.0 * out.phi_dot[i] - 9.0 * out.phi[i]
        } else {
            out.b[i] - 5.0 * out.psi[i - h]
        };
        assert!((bi - expect).abs() < 1e-12);
    }
}

fn error_of(robot: &str, text: &str) -> String {
    let model = gendyn_robots::by_name(robot).unwrap().model().unwrap();
    match ConstraintSet::from_text(&model, "test", text) {
        Ok(_) => panic!("`{text}` was accepted"),
        Err(e) => e,
    }
}

#[test]
fn bad_expressions_are_rejected_with_the_reason() {
    let cases = [
        (
            r#"position("pand_hand").x"#,
            "unknown link `pand_hand`; did you mean `panda_hand`?",
        ),
        (
            r#"q("panda_joint9")"#,
            "unknown joint `panda_joint9`; did you mean `panda_joint1`?",
        ),
        (
            r#"q(12)"#,
            "joint index 12 out of range: the robot has 7 coordinates",
        ),
        (
            r#"sine(q(0))"#,
            "unknown function `sine`; did you mean `sin`?",
        ),
        (r#"q(0) +"#, "line 1 column"),
        (r#"qd(0) * qd(1)"#, "is not affine in the joint velocities"),
        (r#"position("panda_hand", [1, 2])"#, "expected a 3-vector"),
        (r#"axis("panda_hand")"#, "`axis` takes 2 arguments"),
        (r#"t - 1"#, "depends on neither the joint coordinates"),
        (
            r#"position("panda_hand") + 1"#,
            "cannot add a 3-vector and a scalar",
        ),
        (r#"radius * q(0)"#, "unknown name `radius`"),
        (r#"q(0);"#, "remove the trailing `;`"),
        ("", "empty constraint"),
        ("[]", "gives no rows"),
        ("[[], []]", "gives no rows"),
        ("1e400 * q(0)", "constant that is not finite"),
        ("q(0) - ln(0.0)", "constant that is not finite"),
        ("pow(q(0), 0.0 / 0.0)", "constant that is not finite"),
        ("q(0) - \"open", "line 1 column"),
        ("q(0) + (1", "cannot tokenize"),
    ];
    for (text, expect) in cases {
        let e = error_of("panda", text);
        assert!(
            e.contains(expect),
            "`{text}`: got `{e}`, expected `{expect}`"
        );
        assert!(e.starts_with("constraint `test`"), "{e}");
    }
}

#[test]
fn errors_point_at_the_line_and_column() {
    let e = error_of(
        "panda",
        "let p = position(\"panda_hand\");\n[p.x, p.y + nope]",
    );
    assert!(e.contains("line 2 column 13"), "{e}");
}

#[test]
fn interpreted_results_are_checked_for_nan() {
    let model = gendyn_robots::by_name("planar2").unwrap().model().unwrap();
    let set = ConstraintSet::from_text(&model, "root", "sqrt(q(0)) - 0.5").unwrap();
    let mut con = Interpreted::new(&set);
    let state = ConstraintState::new(&[-1.0, 0.0], &[0.0, 0.0], 0.0, &[]);
    let mut out = ConstraintBuffers::new(&con);
    let e = con.evaluate(&state, &mut out.terms()).unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
    let bad = ConstraintState {
        q: &[f64::NAN, 0.0],
        ..state
    };
    assert!(con.evaluate(&bad, &mut out.terms()).is_err());
}

/// Evaluate the rows of `text` on planar3 at `(q, q̇, t)` with parameters and references.
fn rows_on_planar3(
    text: &str,
    q: [f64; 3],
    qd: [f64; 3],
    t: f64,
    params: &[f64],
    r: &[f64],
) -> ConstraintBuffers {
    let model = gendyn_robots::by_name("planar3").unwrap().model().unwrap();
    let set = ConstraintSet::from_text(&model, "values", text).unwrap_or_else(|e| panic!("{e}"));
    let mut con = Interpreted::new(&set);
    let state = ConstraintState::new(&q, &qd, t, params).with_reference(r, r, r);
    let mut out = ConstraintBuffers::new(&con);
    con.evaluate(&state, &mut out.terms()).unwrap();
    out
}

#[test]
fn language_values_match_closed_forms() {
    // planar3: links 1.0, 0.8, 0.6 in the x–y plane, joints about z.
    let (q, qd, t): ([f64; 3], [f64; 3], f64) = ([0.4, -0.7, 1.1], [0.3, 0.5, -0.2], 0.9);
    let (a1, a12, a123) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
    let tip = [
        a1.cos() + 0.8 * a12.cos() + 0.6 * a123.cos(),
        a1.sin() + 0.8 * a12.sin() + 0.6 * a123.sin(),
    ];
    let (w1, w12, w123) = (qd[0], qd[0] + qd[1], qd[0] + qd[1] + qd[2]);
    let vtip = [
        -a1.sin() * w1 - 0.8 * a12.sin() * w12 - 0.6 * a123.sin() * w123,
        a1.cos() * w1 + 0.8 * a12.cos() * w12 + 0.6 * a123.cos() * w123,
    ];
    let holonomic = [
        (r#"position("tip").x"#, tip[0]),
        (r#"position("tip")[1]"#, tip[1]),
        (r#"position("link3", [0.6, 0, 0]).y"#, tip[1]),
        (
            r#"position("link3", [0.3, 0.1, 0]).x"#,
            a12.cos() * 0.8 + a1.cos() + 0.3 * a123.cos() - 0.1 * a123.sin(),
        ),
        (r#"rotation("tip")[0][1]"#, -a123.sin()),
        (r#"transpose(rotation("tip"))[0][1]"#, a123.sin()),
        (r#"axis("link2", 0).y"#, a12.sin()),
        (r#"(rotation("link2") * [1, 0, 0]).x"#, a12.cos()),
        (
            r#"norm(position("tip"))"#,
            (tip[0] * tip[0] + tip[1] * tip[1]).sqrt(),
        ),
        (r#"dot(position("tip"), [1, 2, 3])"#, tip[0] + 2.0 * tip[1]),
        (
            r#"cross(axis("tip", 0), axis("tip", 1)).z"#,
            1.0 + 0.0 * q[0],
        ),
        (
            r#"atan2(position("tip").y, position("tip").x)"#,
            tip[1].atan2(tip[0]),
        ),
        (
            r#"pow(q(0), 3) + tan(q(1)) + exp(q(2)) + ln(q(0)) + abs(q(1)) + sqrt(q(0))"#,
            q[0].powi(3) + q[1].tan() + q[2].exp() + q[0].ln() + q[1].abs() + q[0].sqrt(),
        ),
        (
            r#"q(0).sin() * 2 / 4 - -q("joint2")"#,
            q[0].sin() * 0.5 + q[1],
        ),
        (
            r#"({ let k = param("k"); k * q(2) + t * PI }) - reference("r", 1)"#,
            2.5 * q[2] + t * std::f64::consts::PI - 0.25,
        ),
    ];
    for (text, expect) in holonomic {
        let out = rows_on_planar3(
            text,
            q,
            qd,
            t,
            &[2.5][..usize::from(text.contains("param"))],
            &[0.75, 0.25][..if text.contains("reference") { 2 } else { 0 }],
        );
        assert_eq!(out.phi.len(), 1, "{text}");
        assert!(
            (out.phi[0] - expect).abs() < 1e-12,
            "{text}: {} vs {expect}",
            out.phi[0]
        );
    }
    let nonholonomic = [
        (r#"velocity("tip").x"#, vtip[0]),
        (r#"velocity("link3", [0.6, 0, 0]).y"#, vtip[1]),
        (r#"angular_velocity("link2").z"#, w12),
        (r#"qd("joint3") * cos(q(0))"#, qd[2] * q[0].cos()),
        (
            r#"dot(axis("link3", 1), velocity("tip"))"#,
            -a123.sin() * vtip[0] + a123.cos() * vtip[1],
        ),
    ];
    for (text, expect) in nonholonomic {
        let out = rows_on_planar3(text, q, qd, t, &[], &[]);
        assert_eq!(out.psi.len(), 1, "{text}");
        assert!(
            (out.psi[0] - expect).abs() < 1e-12,
            "{text}: {} vs {expect}",
            out.psi[0]
        );
    }
}

#[test]
fn fused_kernels_equal_the_separate_ones() {
    // Panda, planar3 and testbot sets are generated with `ConstraintWithDynamics`: M, h from
    // the fused kernel equal the robot's kernels, and the terms equal `evaluate`'s.
    for c in gendyn_robots::ALL_CONSTRAINTS
        .iter()
        .filter(|c| c.robot != "ur5")
    {
        let mut con = gendyn_robots::generated_constraint(c.robot, c.name).unwrap();
        let mut robot = (gendyn_robots::by_name(c.robot).unwrap().generated)();
        let n = con.nv();
        let mut rng = TestRng::new(31);
        let s = Scenario::new(con.as_ref(), &mut rng);
        let (sep, _) = s.eval(con.as_mut(), 0.8);
        let [q, qd, _] = s.motion.at(0.8);
        let r: Vec<f64> = (0..s.rc.len())
            .map(|i| s.rc[i] + s.rd[i] * 0.8f64.sin())
            .collect();
        let rd: Vec<f64> = s.rd.iter().map(|d| d * 0.8f64.cos()).collect();
        let rdd: Vec<f64> = s.rd.iter().map(|d| -d * 0.8f64.sin()).collect();
        let state = ConstraintState::new(&q, &qd, 0.8, &s.params).with_reference(&r, &rd, &rdd);
        let mut fused = ConstraintBuffers::new(con.as_ref());
        let (mut m, mut h) = (vec![0.0; n * n], vec![0.0; n]);
        assert!(con
            .evaluate_with_dynamics(&state, &mut fused.terms(), &mut m, &mut h)
            .unwrap());
        let (mut m0, mut h0) = (vec![0.0; n * n], vec![0.0; n]);
        robot.mass_matrix(&q, &mut m0).unwrap();
        robot.nonlinear_effects(&q, &qd, &mut h0).unwrap();
        assert!(deviation(&m, &m0) <= 1e-12, "{} M", c.name);
        assert!(deviation(&h, &h0) <= 1e-12, "{} h", c.name);
        assert!(deviation(&fused.a, &sep.a) <= 1e-12, "{} A", c.name);
        assert!(deviation(&fused.b, &sep.b) <= 1e-12, "{} b", c.name);
    }
    // Implementations without the fused kernel say so.
    let mut ur5 = gendyn_robots::generated_constraint("ur5", "planar_contact").unwrap();
    let state = ConstraintState::new(&[0.1; 6], &[0.0; 6], 0.0, &[0.3]);
    let mut out = ConstraintBuffers::new(ur5.as_ref());
    let (mut m, mut h) = (vec![0.0; 36], vec![0.0; 6]);
    assert!(!ur5
        .evaluate_with_dynamics(&state, &mut out.terms(), &mut m, &mut h)
        .unwrap());
}

#[test]
fn the_named_typed_api_is_the_trait_evaluation() {
    // PandaCircle: parameters by name, terms, derivatives and the fused kernel as structs,
    // each equal to what the slice-based `Constraint` impl writes; PandaOrientationHold:
    // reference signals.
    use gendyn_core::nalgebra::SVector;
    use gendyn_core::ReferenceSignals;
    use gendyn_core::{Dynamics, ModelDynamics};
    use gendyn_robots::generated::panda::{PandaCircleParams, PandaOrientationHold};
    use gendyn_robots::PandaCircle;
    let mut rng = TestRng::new(4242);
    let q = SVector::<f64, 7>::from_column_slice(&rng.vector(7, 1.0));
    let qd = SVector::<f64, 7>::from_column_slice(&rng.vector(7, 1.0));
    let params = PandaCircleParams {
        radius: 0.1,
        omega: 1.3,
        cx: 0.4,
        cy: -0.1,
        cz: 0.5,
    };
    assert_eq!(
        PandaCircle::PARAMETERS,
        ["radius", "omega", "cx", "cy", "cz"]
    );
    let v = params.to_vector();
    assert_eq!(v.as_slice(), &[0.1, 1.3, 0.4, -0.1, 0.5]);
    assert_eq!(PandaCircleParams::from_vector(&v), params);
    let t = 0.7;
    let none = ReferenceSignals::<0>::default();
    let terms = PandaCircle::terms(&q, &qd, t, &params, &none);
    let state = ConstraintState::new(q.as_slice(), qd.as_slice(), t, v.as_slice());
    let mut circle = PandaCircle;
    let mut out = ConstraintBuffers::new(&circle);
    circle.evaluate(&state, &mut out.terms()).unwrap();
    assert_eq!(terms.a.as_slice(), &out.a[..]);
    assert_eq!(terms.b.as_slice(), &out.b[..]);
    assert_eq!(terms.phi.as_slice(), &out.phi[..]);
    assert_eq!(terms.phi_dot.as_slice(), &out.phi_dot[..]);
    assert_eq!(terms.psi.len(), 0);
    // Φ's z row is the formula: p_z − cz.
    let mut generic = ModelDynamics::new(gendyn_robots::PANDA.model().unwrap());
    let p = generic
        .link_placement(q.as_slice(), "panda_hand_tcp")
        .unwrap();
    assert!((terms.phi[2] - (p.translation().z - 0.5)).abs() < 1e-12);
    let d = PandaCircle::derivatives(&q, &qd, t, &params, &none);
    let mut dd = DerivativeBuffers::new(&circle);
    circle.derivatives(&state, &mut dd.terms()).unwrap();
    assert_eq!(d.da_dq.as_slice(), &dd.da_dq[..]);
    assert_eq!(d.db_dq.as_slice(), &dd.db_dq[..]);
    assert_eq!(d.db_dqd.as_slice(), &dd.db_dqd[..]);
    let fused = PandaCircle::terms_with_dynamics(&q, &qd, t, &params, &none);
    assert_eq!(fused.terms, terms);
    let mut m = vec![0.0; 49];
    Dynamics::mass_matrix(&mut gendyn_robots::Panda, q.as_slice(), &mut m).unwrap();
    assert!(fused
        .mass_matrix
        .iter()
        .zip(&m)
        .all(|(a, b)| (a - b).abs() < 1e-12 * (1.0 + b.abs())));
    // Reference signals: the position rows are p − reference.
    let reference = ReferenceSignals {
        value: SVector::<f64, 3>::new(0.3, 0.1, 0.6),
        rate: SVector::<f64, 3>::new(0.0, 0.2, 0.0),
        acceleration: SVector::<f64, 3>::zeros(),
    };
    let hold = PandaOrientationHold::terms(&q, &qd, t, &Default::default(), &reference);
    for i in 0..3 {
        assert!((hold.phi[3 + i] - (p.translation()[i] - reference.value[i])).abs() < 1e-12);
    }
}

/// Run `f` on a thread with the 2 MiB stack `cargo test` gives its threads, so a test of the
/// nesting bounds fails by overflow (not by luck with a larger main-thread stack).
fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(f)
        .unwrap()
        .join()
        .unwrap()
}

#[test]
fn nesting_beyond_the_bound_is_refused_before_parsing() {
    use gendyn_codegen::constraint::language::{MAX_NESTING, MAX_TOKENS};
    let nested = |open: &str, close: &str, depth: usize| {
        format!("{}q(0){}", open.repeat(depth), close.repeat(depth))
    };
    let refused = [
        (nested("(", ")", 3000), "nested too deeply"),
        (nested("[", "]", 3000), "nested too deeply"),
        (format!("{}q(0)", "-".repeat(3000)), "nested too deeply"),
        (
            format!("{}q(0)", "-(".repeat(100)) + &")".repeat(100),
            "nested too deeply",
        ),
        (
            format!("{}(q(0) > 0)", "!".repeat(3000)),
            "nested too deeply",
        ),
        (vec!["q(0)"; 5000].join(" + "), "more than 4096 tokens"),
    ];
    for (text, expect) in refused {
        let e = on_small_stack(move || error_of("panda", &text));
        assert!(e.contains(expect), "got `{e}`, expected `{expect}`");
        assert!(e.contains("line 1 column"), "the error has a position: {e}");
    }
    // At the bounds the text still parses, evaluates and gives the expected row.
    let at_bound = [
        nested("(", ")", MAX_NESTING - 2),
        format!("{}q(0)", "-".repeat(MAX_NESTING)),
        vec!["q(0)"; (MAX_TOKENS - 1) / 5].join(" + "),
    ];
    for (k, text) in at_bound.into_iter().enumerate() {
        let rows = on_small_stack(move || {
            let model = gendyn_robots::by_name("panda").unwrap().model().unwrap();
            let set =
                ConstraintSet::from_text(&model, "deep", &text).unwrap_or_else(|e| panic!("{e}"));
            let mut con = Interpreted::new(&set);
            let q = [0.5, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0];
            let state = ConstraintState::new(&q, &[0.0; 7], 0.0, &[]);
            let mut out = ConstraintBuffers::new(&con);
            con.evaluate(&state, &mut out.terms()).unwrap();
            out.phi[0]
        });
        let expect = [0.5, 0.5, 0.5 * ((MAX_TOKENS - 1) / 5) as f64][k];
        assert!(
            (rows - expect).abs() < 1e-9,
            "case {k}: Φ = {rows}, expected {expect}"
        );
    }
}
