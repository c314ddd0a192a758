//! The `gendyn` binary end to end: exit codes, messages, JSON shape.

use std::process::Command;

fn gendyn(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gendyn"))
        .args(args)
        .output()
        .expect("run gendyn");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Run `gendyn`, expect success, parse its standard output as JSON.
fn gendyn_json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = gendyn(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"))
}

fn urdf_path(name: &str) -> String {
    format!("{}/../robots/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn demo_runs_and_summarises() {
    let (code, out, err) = gendyn(&["demo", "--duration", "0.5"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("panda_joint7") && out.contains("median ns per call"),
        "{out}"
    );
}

#[test]
fn inspect_lists_joints_in_coordinate_order() {
    let (code, out, err) = gendyn(&["inspect", &urdf_path("testbot.urdf")]);
    assert_eq!(code, 0, "{err}");
    let order: Vec<usize> = ["slide", "zeta_aux", "shoulder", "wrist", "finger"]
        .iter()
        .map(|j| {
            out.find(&format!(" {j} "))
                .unwrap_or_else(|| panic!("{j} missing:\n{out}"))
        })
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{out}");
    assert!(out.contains("finger = 0.01 · zeta_aux + 0.02"), "{out}");
    let (code, out, _) = gendyn(&["inspect", "panda", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["nv"], 7);
}

#[test]
fn eval_json_has_the_documented_keys() {
    let v = gendyn_json(&[
        "eval",
        &urdf_path("planar2.urdf"),
        "--q",
        "-0.3,0.2",
        "--qd",
        "1,2",
        "--json",
    ]);
    assert_eq!(v["joint_names"], serde_json::json!(["joint1", "joint2"]));
    assert_eq!(v["M"].as_array().unwrap().len(), 2);
    assert_eq!(v["M"][0].as_array().unwrap().len(), 2);
    // q̈ defaults to zero, so τ = h.
    assert_eq!(v["tau"], v["h"]);
    assert_eq!(v["g"].as_array().unwrap().len(), 2);
}

#[test]
fn eval_rejects_wrong_length_and_bad_numbers() {
    let (code, _, err) = gendyn(&["eval", "panda", "--q", "0,0,0"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--q has 3 values, but the robot has 7 coordinates (panda_joint1"),
        "{err}"
    );
    let (code, _, err) = gendyn(&[
        "eval",
        "panda",
        "--q",
        "0,0,0,0,0,0,0",
        "--qd",
        "0,0,x,0,0,0,0",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("--qd: `x` is not a finite number"), "{err}");
    let (code, _, err) = gendyn(&["eval", "panda", "--q", "0,0,0,0,0,0,nan"]);
    assert_eq!(code, 1);
    assert!(err.contains("`nan` is not a finite number"), "{err}");
}

#[test]
fn bad_files_exit_non_zero_with_the_file_named() {
    let (code, _, err) = gendyn(&["inspect", "/nonexistent/x.urdf"]);
    assert_eq!(code, 1);
    assert!(err.contains("/nonexistent/x.urdf: cannot read"), "{err}");
    let dir = std::env::temp_dir().join(format!("gendyn-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("zero_axis.urdf");
    std::fs::write(
        &f,
        r#"<robot name="r"><link name="a"/><link name="b"/>
           <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/>
           <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
    )
    .unwrap();
    let (code, _, err) = gendyn(&["eval", f.to_str().unwrap(), "--q", "0"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("zero_axis.urdf: joint \"j\": <axis> is the zero vector"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn generate_writes_exactly_what_the_builder_writes() {
    let dir = std::env::temp_dir().join(format!("gendyn-cli-gen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("planar2.rs");
    let urdf = urdf_path("planar2.urdf");
    let (code, stdout, err) = gendyn(&[
        "generate",
        &urdf,
        "--links",
        "tip",
        "--kernels",
        "all",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("mass_matrix") && stdout.contains("ops"),
        "{stdout}"
    );
    let expected = gendyn_codegen::Robot::from_urdf(&urdf)
        .unwrap()
        .links(["tip"])
        .all_kernels()
        .generate()
        .unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), expected.source);
    let (code, _, err) = gendyn(&[
        "generate",
        &urdf,
        "--links",
        "tpi",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("unknown link `tpi`; did you mean `tip`?"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_json_has_the_documented_shape() {
    let v = gendyn_json(&["bench", "--robot", "planar2", "--rounds", "3", "--json"]);
    assert_eq!(v["robot"], "planar2");
    for k in [
        "M",
        "h",
        "rnea",
        "aba",
        "rnea_derivatives",
        "aba_derivatives",
        "mass_matrix_derivative",
        "path_coefficients",
        "M_batch",
        "h_batch",
        "g_batch",
        "rnea_batch",
        "aba_batch",
        "path_coefficients_batch",
    ] {
        let g = v["kernels"][k]["generated_ns"]
            .as_f64()
            .unwrap_or_else(|| panic!("{k}: {v}"));
        let c = v["kernels"][k]["generic_ns"].as_f64().unwrap();
        assert!(g > 0.0 && c > 0.0, "{k}: {g} {c}");
    }
    // Any URDF: generic only, generated is null.
    let v = gendyn_json(&[
        "bench",
        "--urdf",
        &urdf_path("testbot.urdf"),
        "--rounds",
        "2",
        "--json",
    ]);
    assert!(
        v["kernels"]["M"]["generated_ns"].is_null()
            && v["kernels"]["M"]["generic_ns"].as_f64().is_some()
    );
    let (code, _, err) = gendyn(&["bench", "--robot", "nope"]);
    assert_eq!(code, 1);
    assert!(err.contains("unknown robot `nope`"), "{err}");
}

#[test]
fn constraint_evaluates_text_and_shipped_sets() {
    let (code, out, err) = gendyn(&[
        "constraint",
        "planar2",
        "--expr",
        r#"[position("tip").x - param("x0"), dot(axis("tip", 2), velocity("tip"))]"#,
        "--q",
        "0.3,-0.5",
        "--qd",
        "1,0",
        "--param",
        "x0=1.0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["holonomic_rows"], 1);
    assert_eq!(v["A"].as_array().unwrap().len(), 2);
    assert_eq!(v["parameters"][0], "x0");
    // Φ = x_tip − 1 with x_tip = cos 0.3 + 0.8 cos(−0.2) (the arm moves in the x–z plane).
    let phi = v["phi"][0].as_f64().unwrap();
    assert!((phi - (0.3f64.cos() + 0.8 * (-0.2f64).cos() - 1.0)).abs() < 1e-12);
    let (code, out, err) = gendyn(&[
        "constraint",
        "panda",
        "--set",
        "circle",
        "--q",
        "0,-0.78,0,-2.36,0,1.57,0.78",
        "--param",
        "radius=0.1,omega=1,cx=0.4,cy=0,cz=0.5",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("3 rows (3 holonomic)"), "{out}");
}

#[test]
fn constraint_errors_name_the_reason() {
    let q = ["--q", "0,0,0,0,0,0,0"];
    for (args, expect) in [
        (
            vec!["--expr", r#"position("pand_hand").x"#],
            "did you mean `panda_hand`?",
        ),
        (vec!["--expr", "qd(0) * qd(0)"], "not affine"),
        (
            vec!["--expr", r#"position("panda_hand").x - param("r")"#],
            "`r` is not given",
        ),
        (vec!["--set", "nope"], "no shipped set `nope`"),
    ] {
        let mut all = vec!["constraint", "panda"];
        all.extend(q);
        all.extend(args);
        let (code, _, err) = gendyn(&all);
        assert_ne!(code, 0);
        assert!(err.contains(expect), "{err}");
    }
}

#[test]
fn generate_emits_constraint_types_and_rejects_bad_ones() {
    let out = std::env::temp_dir().join(format!("gendyn-cli-constraint-{}.rs", std::process::id()));
    let out_s = out.to_string_lossy().into_owned();
    let (code, stdout, err) = gendyn(&[
        "generate",
        "planar2",
        "-o",
        &out_s,
        "--constraint",
        r#"reach=position("tip").x - param("x0")"#,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("Planar2Reach::terms"), "{stdout}");
    let source = std::fs::read_to_string(&out).unwrap();
    assert!(source.contains("pub struct Planar2Reach;"));
    let _ = std::fs::remove_file(&out);
    let (code, _, err) = gendyn(&[
        "generate",
        "planar2",
        "-o",
        &out_s,
        "--constraint",
        r#"reach=position("tpi").x"#,
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("unknown link `tpi`; did you mean `tip`?"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written on error");
}

#[test]
fn track_json_has_the_documented_keys_and_meets_the_targets() {
    let v = gendyn_json(&["track", "--json"]);
    for key in [
        "max_residual",
        "rms_residual",
        "peak_torque",
        "torque_limit_ratio",
        "steps",
        "control_step_ns_median",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert!(v["max_residual"].as_f64().unwrap() <= 1e-8, "{v}");
    assert!(v["torque_limit_ratio"].as_f64().unwrap() <= 1.0, "{v}");
    assert_eq!(v["steps"], 10000);
    assert_eq!(v["peak_torque"].as_array().unwrap().len(), 7);
    // Sampled at 1 kHz with the default Baumgarte gains.
    let v = gendyn_json(&["track", "--sampled", "--json"]);
    assert!(v["max_residual"].as_f64().unwrap() <= 1e-4, "{v}");
}

#[test]
fn track_writes_csv_and_plot_and_runs_the_knife_edge() {
    let dir = std::env::temp_dir();
    let (csv, svg) = (
        dir.join(format!("gendyn-track-{}.csv", std::process::id())),
        dir.join(format!("gendyn-track-{}.svg", std::process::id())),
    );
    let (code, out, err) = gendyn(&[
        "track",
        "--robot",
        "planar3",
        "--constraint",
        "knife_edge",
        "--duration",
        "2",
        "--rest",
        "0.2,0.1,0.1",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("residual"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("t,q_joint1,q_joint2,q_joint3,tau_joint1"),
        "{}",
        &text[..60]
    );
    assert_eq!(text.lines().count(), 2002);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let _ = (std::fs::remove_file(&csv), std::fs::remove_file(&svg));
}

#[test]
fn track_rejects_bad_input_with_the_reason() {
    for (args, expect) in [
        (vec!["--robot", "pandaa"], "no shipped robot `pandaa`"),
        (
            vec!["--constraint", "orientation_hold"],
            "uses reference signals",
        ),
        (vec!["--constraint", "nope"], "no shipped set `nope`"),
        (
            vec![
                "--robot",
                "planar3",
                "--expr",
                r#"position("tip").x - param("x0")"#,
            ],
            "`x0` is not given",
        ),
        (vec!["--baumgarte", "1"], "two non-negative gains"),
        (vec!["--duration", "0"], "--duration"),
    ] {
        let mut all = vec!["track"];
        all.extend(args);
        let (code, _, err) = gendyn(&all);
        assert_ne!(code, 0, "{all:?}");
        assert!(err.contains(expect), "{all:?}: {err}");
    }
}

#[test]
fn track_passive_four_bar_balances_energy_and_work() {
    // §5.3: the shipped four-bar with joint friction as the non-ideal force, no actuation.
    let v = gendyn_json(&[
        "track",
        "--robot",
        "planar3",
        "--constraint",
        "four_bar",
        "--q0",
        "0.9,-1.4,-1.1",
        "--qd0",
        "2,0,0",
        "--passive",
        "--friction",
        "0.05",
        "--duration",
        "3",
        "--json",
    ]);
    let (de, work) = (
        v["energy_change"].as_f64().unwrap(),
        v["friction_work"].as_f64().unwrap(),
    );
    assert!(work < -1e-3, "{v}");
    assert!(
        (de - work).abs() < 1e-6 * de.abs(),
        "ΔE {de} vs work {work}"
    );
    assert!(v["max_residual"].as_f64().unwrap() < 1e-9, "{v}");
}

fn topp_reference_problem(k: usize) -> (serde_json::Value, f64) {
    let text = std::fs::read_to_string(format!(
        "{}/../tests/reference/topp.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let e = &v["problems"][k];
    (
        e["problem"].clone(),
        e["duration_collocation"].as_f64().unwrap(),
    )
}

#[test]
fn topp_json_has_the_documented_keys() {
    let v = gendyn_json(&["topp", "--json", "--repeat", "3"]);
    for key in [
        "duration",
        "solve_seconds",
        "grid",
        "initial_grid",
        "fixed_grid",
        "refinement_rounds",
        "estimated_error",
        "converged",
        "method",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {v}");
    }
    // Refined from 1000 stages until the estimated error is within the 0.5 % default.
    assert_eq!(v["initial_grid"], 1000);
    assert!(v["grid"].as_u64().unwrap() >= 1000, "{v}");
    assert_eq!(v["converged"], true);
    assert!(v["estimated_error"].as_f64().unwrap() <= 0.005, "{v}");
    let fixed = gendyn_json(&["topp", "--json", "--repeat", "1", "--fixed-grid"]);
    assert_eq!(fixed["grid"], 1000);
    assert_eq!(fixed["fixed_grid"], true);
    assert!(fixed["estimated_error"].is_null(), "{fixed}");
    let rel = (fixed["duration"].as_f64().unwrap() - v["duration"].as_f64().unwrap()).abs()
        / v["duration"].as_f64().unwrap();
    assert!(rel < 0.01, "fixed and refined grids: {fixed} {v}");
    assert_eq!(v["method"], "reach");
    assert!(v["duration"].as_f64().unwrap() > 0.1);
    assert!(v["max_torque_ratio"].as_f64().unwrap() <= 1.0 + 1e-6);
    assert!(v["max_velocity_ratio"].as_f64().unwrap() <= 1.0 + 1e-6);
    assert_eq!(v["L"], 1);
    assert!(v.get("saturated_min").is_some());
    // Theorem 4's setting on the free UR5: torque bounds only, at least L = 1 saturated on
    // the bang-bang arcs; the general LP gives the same duration.
    let mut durations = Vec::new();
    for extra in [None, Some("--lp")] {
        let mut args = vec![
            "topp", "--robot", "ur5", "--limits", "torque", "--json", "--repeat", "1",
        ];
        args.extend(extra);
        let v = gendyn_json(&args);
        assert_eq!(v["L"], 1);
        assert!(v["saturated_min"].as_i64().unwrap() >= 1, "{v}");
        durations.push(v["duration"].as_f64().unwrap());
    }
    assert!(
        (durations[0] - durations[1]).abs() <= 1e-9 * durations[0],
        "{durations:?}"
    );
    // The UR5 in planar contact with a table: m = 3 internal forces, L = 4.
    let v = gendyn_json(&[
        "topp",
        "--robot",
        "ur5-plane",
        "--limits",
        "torque",
        "--json",
        "--repeat",
        "1",
        "--grid",
        "300",
    ]);
    assert_eq!(v["L"], 4);
    assert!(v["saturated_min"].as_i64().unwrap() >= 4, "{v}");
    // Two arms holding one workpiece: m = 6, L = 7.
    let v = gendyn_json(&[
        "topp",
        "--robot",
        "dual-arm",
        "--limits",
        "torque",
        "--json",
        "--repeat",
        "1",
        "--grid",
        "100",
        "--discretisation",
        "collocation",
    ]);
    assert_eq!(v["L"], 7);
    assert!(v["saturated_min"].as_i64().unwrap() >= 7, "{v}");
    let (code, _, err) = gendyn(&["topp", "--robot", "ur5-plane", "--seed", "1"]);
    assert_ne!(code, 0);
    assert!(err.contains("built-in path"), "{err}");
}

#[test]
fn topp_moves_a_quadrupeds_base_over_its_feet_inside_the_friction_cones() {
    // n = 18, p = 12 motors, m = 12 foot forces: L = 7, cone faces counted.
    let v = gendyn_json(&[
        "topp",
        "--robot",
        "solo12-base",
        "--json",
        "--repeat",
        "1",
        "--grid",
        "300",
    ]);
    assert_eq!(v["L"], 7);
    assert!(v["saturated_min"].as_i64().unwrap() >= 7, "{v}");
    let violation = v["max_cone_violation"].as_f64().unwrap();
    assert!((0.0..=1e-6).contains(&violation), "{v}");
    let duration = v["duration"].as_f64().unwrap();
    assert!(duration > 0.1 && duration < 1.0, "{v}");
    // A text run prints the cone line and writes a plot.
    let plot = std::env::temp_dir().join("gendyn_solo12_base_topp.svg");
    let (code, out, err) = gendyn(&[
        "topp",
        "--robot",
        "solo12-base",
        "--repeat",
        "1",
        "--grid",
        "200",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("active cone faces") && out.contains("friction cones"),
        "{out}"
    );
    assert!(std::fs::metadata(&plot).unwrap().len() > 1000);
}

#[test]
fn topp_solves_a_problem_file_like_toppra_and_writes_plot_and_csv() {
    let dir = std::env::temp_dir();
    let id = std::process::id();
    let (problem, toppra) = topp_reference_problem(1);
    let file = dir.join(format!("gendyn-topp-{id}.json"));
    std::fs::write(&file, problem.to_string()).unwrap();
    let (plot, csv) = (
        dir.join(format!("gendyn-topp-{id}.svg")),
        dir.join(format!("gendyn-topp-{id}.csv")),
    );
    let f = file.to_str().unwrap();
    let mut durations = Vec::new();
    for method in ["reach", "integrate"] {
        let v = gendyn_json(&[
            "topp",
            "--problem",
            f,
            "--method",
            method,
            "--json",
            "--repeat",
            "1",
            "--discretisation",
            "collocation",
        ]);
        durations.push(v["duration"].as_f64().unwrap());
    }
    assert!(
        (durations[0] - toppra).abs() < 1e-2 * toppra,
        "{durations:?} vs toppra {toppra}"
    );
    assert!(
        (durations[1] - durations[0]).abs() < 5e-3 * durations[0],
        "{durations:?}"
    );
    let (code, out, err) = gendyn(&[
        "topp",
        "--problem",
        f,
        "--method",
        "integrate",
        "--plot",
        plot.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--rate",
        "100",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("duration") && out.contains("switching points"),
        "{out}"
    );
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("<svg") && svg.contains("maximum velocity curve"));
    let table = std::fs::read_to_string(&csv).unwrap();
    let mut lines = table.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t,s,sd,sdd,q_panda_joint1") && header.contains("tau_panda_joint7"));
    let rows = lines.count() as f64;
    // 100 Hz from t = 0 plus the end sample (interpolation, so ≈ the collocation duration).
    assert!((rows - durations[1] * 100.0).abs() <= 3.0, "{rows} rows");
    for p in [&file, &plot, &csv] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn topp_rejects_bad_input_with_the_reason() {
    let dir = std::env::temp_dir();
    let id = std::process::id();
    let write = |name: &str, text: &str| {
        let p = dir.join(format!("gendyn-topp-bad-{name}-{id}.json"));
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let short = write("short", r#"{"waypoints": [[0, 0], [1, 1]]}"#);
    let weak = write(
        "weak",
        r#"{"waypoints": [[0, 0.3, 0, -1.5, 0, 1.8, 0.7], [0.5, 0.6, 0, -1.2, 0, 1.8, 0.7]],
            "torque_limit": [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]}"#,
    );
    let typo = write(
        "typo",
        r#"{"waypoints": [[0,0,0,0,0,0,0],[1,1,1,1,1,1,1]], "torque_limits": [1]}"#,
    );
    let array = write("array", r#"[[[0,0,0,0,0,0,0],[1,1,1,1,1,1,1]]]"#);
    for (args, expect) in [
        (
            vec!["--problem", array.as_str()],
            "the top level must be an object",
        ),
        (vec!["--grid", "-1"], "--grid"),
        (vec!["--problem", short.as_str()], "7 coordinates"),
        (vec!["--problem", weak.as_str()], "infeasible at s = "),
        (vec!["--problem", typo.as_str()], "unknown field"),
        (vec!["--problem", "/nonexistent/p.json"], "cannot read"),
        (vec!["--method", "fastest"], "--method"),
        (vec!["--grid", "0"], "--grid"),
        (vec!["--robot", "r2d2"], "no shipped robot"),
    ] {
        let mut all = vec!["topp"];
        all.extend(args.iter().copied());
        let (code, _, err) = gendyn(&all);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
    // Waypoints at 10 rad: timed, with a warning naming the joint on stderr and in the JSON.
    let far = write(
        "far",
        r#"{"waypoints": [[0, 0.3, 0, -1.5, 0, 1.8, 0.7], [10, 0.3, 0, -1.5, 0, 1.8, 0.7]]}"#,
    );
    let (code, out, err) = gendyn(&["topp", "--problem", far.as_str(), "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: the path leaves joint `panda_joint1`'s position limits"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(1), "{out}");
    for p in [short, weak, typo, array, far] {
        let _ = std::fs::remove_file(p);
    }
}

fn compare_json(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["compare", "--json"];
    all.extend_from_slice(args);
    gendyn_json(&all)
}

#[test]
fn compare_dcal_stays_under_its_bounds_and_epsilon_shrinks_the_error() {
    // Step 6 of the DCAL derivation (runtime/control/src/dcal/mod.rs), for the shaped gains
    // (the default, in the inertia metric) and the isotropic ones: with the +2 kg payload,
    // heavier links and friction, over 10 s from a 0.05 rad offset, V(t) stays under
    // V(0)e^{−ct} + (ε/c)(1 − e^{−ct}) at every step, ‖e‖ under √(2V_bound/k_p,min), the
    // ultimate error (last half) inside both asymptotic bounds; halving ε shrinks it.
    for gains in ["shaped", "isotropic"] {
        let full = compare_json(&["--gains", gains]);
        let half = compare_json(&["--gains", gains, "--epsilon", "0.5"]);
        for (j, eps) in [(&full, 1.0), (&half, 0.5)] {
            let d = &j["dcal"];
            assert_eq!(d["gains"], gains);
            assert_eq!(d["epsilon"].as_f64().unwrap(), eps);
            assert_eq!(d["v_bound_held"], true, "{gains}: {d}");
            assert_eq!(d["error_bound_held"], true, "{gains}: {d}");
            assert_eq!(j["rate"], serde_json::Value::Null);
            let ult = d["ultimate_error"].as_f64().unwrap();
            let bound = d["predicted_error_bound"].as_f64().unwrap();
            assert!(ult < bound, "{gains}: {d}");
            let entered = d["entered_bound_at"].as_f64().expect("entered the bound");
            assert!((0.0..0.5 * 10.0).contains(&entered), "{gains}: {d}");
            if gains == "isotropic" {
                // The 0.13 rad start is outside the isotropic bound: the error enters it and
                // stays, well before the last half. (The shaped bound on ‖e‖ in radians is
                // loose: V weighs the light wrist's error by its small inertia.)
                assert!(
                    bound < d["predicted_bound"].as_f64().unwrap() && entered > 0.0,
                    "{d}"
                );
            } else {
                assert!(d["tube"].as_f64().unwrap() > 0.0, "{d}");
            }
            for key in ["pd", "computed_torque", "tracking", "dcal"] {
                assert_eq!(j[key]["diverged_at"], serde_json::Value::Null, "{key}");
                for field in ["rms_error", "max_error", "ultimate_error", "peak_torque"] {
                    let v = j[key][field].as_f64().unwrap_or(f64::NAN);
                    assert!(v.is_finite() && v >= 0.0, "{key}.{field} = {v}");
                }
            }
        }
        let (u1, u2) = (
            full["dcal"]["ultimate_error"].as_f64().unwrap(),
            half["dcal"]["ultimate_error"].as_f64().unwrap(),
        );
        assert!(u2 < 0.9 * u1, "{gains}: ε = 0.5: {u2}, ε = 1: {u1}");
        // The trade-off: under the unknown payload the robust law beats computed torque at
        // the same nominal bandwidth; the tracking law on joint rows is computed torque (A = I).
        let ct = full["computed_torque"]["ultimate_error"].as_f64().unwrap();
        assert!(u1 < ct, "{gains}: dcal {u1} vs computed torque {ct}");
        let tr = full["tracking"]["ultimate_error"].as_f64().unwrap();
        assert!(
            (tr - ct).abs() < 1e-6 * ct,
            "tracking {tr} vs computed torque {ct}"
        );
    }
}

#[test]
fn compare_sampled_at_1khz_shaped_gains_hold_and_isotropic_ones_diverge() {
    // Every controller behind a zero-order hold at 1 kHz, the plant integrated finely: the
    // shaped DCAL gains stay stable with an ultimate error within 2× the continuous one; the
    // isotropic gains (the wrist driven at the shoulder's gains, K_v T/m ≫ 2) diverge within
    // milliseconds, reported per controller, exit 0. 1 kHz is beyond the period the
    // sampled-data analysis admits (`--unverified-rate`: the bounds evaluated, not claimed).
    let continuous = compare_json(&["--duration", "5"]);
    let sampled = compare_json(&["--duration", "5", "--rate", "1000", "--unverified-rate"]);
    assert_eq!(sampled["rate"].as_f64(), Some(1000.0));
    assert_eq!(sampled["dcal"]["analysis_applies"], false);
    assert_eq!(sampled["dcal"]["sampled"], serde_json::Value::Null);
    assert!(sampled["dcal"]["max_period"].as_f64().unwrap() < 1e-3);
    for key in ["pd", "computed_torque", "tracking", "dcal"] {
        assert_eq!(
            sampled[key]["diverged_at"],
            serde_json::Value::Null,
            "{key}"
        );
        // A sampled run has at least one step per sample.
        assert!(sampled[key]["steps"].as_u64().unwrap() >= 5000, "{key}");
    }
    let (c, s) = (
        continuous["dcal"]["ultimate_error"].as_f64().unwrap(),
        sampled["dcal"]["ultimate_error"].as_f64().unwrap(),
    );
    assert!(s <= 2.0 * c, "1 kHz {s} vs continuous {c}");
    // One sample of computation delay (the torque of t_k applied at t_{k+1}): the shaped
    // loop stays bounded (measured; no bound is claimed for it).
    let late = compare_json(&[
        "--duration",
        "2.5",
        "--rate",
        "1000",
        "--unverified-rate",
        "--delay",
        "1",
    ]);
    assert_eq!(late["delay_samples"].as_u64(), Some(1));
    assert_eq!(late["dcal"]["diverged_at"], serde_json::Value::Null);
    // (The largest error is the 0.13 rad start; the last half shows whether it settled.)
    let settled = late["dcal"]["ultimate_error"].as_f64().unwrap();
    assert!(settled < 0.1, "one-sample delay: ultimate ‖e‖ {settled}");
    let isotropic = compare_json(&[
        "--duration",
        "5",
        "--rate",
        "1000",
        "--unverified-rate",
        "--gains",
        "isotropic",
    ]);
    for key in ["pd", "dcal"] {
        let t = isotropic[key]["diverged_at"].as_f64().expect("diverged");
        assert!(t < 0.1, "{key}: {t}");
    }
    assert_eq!(
        isotropic["computed_torque"]["diverged_at"],
        serde_json::Value::Null
    );
    let (code, out, _) = gendyn(&[
        "compare",
        "--duration",
        "1",
        "--rate",
        "1000",
        "--unverified-rate",
        "--gains",
        "isotropic",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("diverged at t = ") && out.contains("not claimed"),
        "{out}"
    );
}

#[test]
fn compare_sampled_within_the_largest_period_stays_under_the_sampled_bound() {
    // Step 7 on the closed loop: at a rate the sampled-data analysis admits, V(t) of the
    // sampled DCAL run stays under the sampled bound and ‖e‖ enters its ultimate bound; at
    // twice the largest period the rate is refused unless `--unverified-rate`, and then the
    // run is reported (here: stable, as the analysis is conservative).
    let continuous = compare_json(&["--duration", "1.25"]);
    let t_max = continuous["dcal"]["max_period"].as_f64().unwrap();
    assert!(t_max > 1e-6 && t_max < 1e-3, "T_max = {t_max}");
    let rate = (1.0 / t_max).ceil() * 1.001;
    let rate_text = format!("{rate}");
    let j = compare_json(&["--duration", "1.25", "--rate", &rate_text]);
    let d = &j["dcal"];
    assert_eq!(d["analysis_applies"], true, "{d}");
    assert!(d["sampled"]["period"].as_f64().unwrap() <= t_max);
    assert_eq!(d["v_bound_held"], true, "{d}");
    assert_eq!(d["error_bound_held"], true, "{d}");
    assert!(d["entered_bound_at"].as_f64().is_some(), "{d}");
    let sampled_bound = d["sampled"]["ultimate_error_bound"].as_f64().unwrap();
    assert!(
        sampled_bound
            >= continuous["dcal"]["predicted_error_bound"]
                .as_f64()
                .unwrap()
    );
    assert!(d["ultimate_error"].as_f64().unwrap() <= sampled_bound);
    let half = format!("{}", 0.5 * rate);
    let (code, _, err) = gendyn(&["compare", "--duration", "1.25", "--rate", &half]);
    assert_ne!(code, 0);
    assert!(
        err.contains("admits periods up to") && err.contains("--unverified-rate"),
        "{err}"
    );
    let twice = compare_json(&["--duration", "1.25", "--rate", &half, "--unverified-rate"]);
    assert_eq!(twice["dcal"]["analysis_applies"], false);
    assert_eq!(twice["dcal"]["diverged_at"], serde_json::Value::Null);
}

#[test]
fn compare_with_an_exact_model_tracks_exactly() {
    // No model error, start on the reference: the Moore–Penrose law (and computed torque)
    // track to ≤ 1e-8, the DCAL-like law stays inside its (ρ = 0) bound.
    let j = compare_json(&["--exact", "--offset", "0", "--duration", "5"]);
    for key in ["tracking", "computed_torque"] {
        let e = j[key]["max_error"].as_f64().unwrap();
        assert!(e <= 1e-8, "{key}: {e}");
    }
    let d = &j["dcal"];
    assert_eq!(d["rho"].as_f64().unwrap(), 0.0);
    // Without a robust term the sampled-data bound still admits a (finite) period.
    let t_max = d["max_period"].as_f64().unwrap();
    assert!(t_max > 1e-6 && t_max < 1.0, "T_max = {t_max}");
    assert!(d["max_error"].as_f64().unwrap() <= d["predicted_error_bound"].as_f64().unwrap());
    assert_eq!(d["v_bound_held"], true);
}

#[test]
fn compare_follows_a_time_optimal_reference() {
    // The TOPP motion along a spline through the same waypoints (half the URDF limits): at
    // ω = 5 the reference is too fast for the analysis (the error says which condition
    // fails); at ω = 10 the bounds hold.
    let (code, _, err) = gendyn(&[
        "compare",
        "--reference",
        "topp",
        "--duration",
        "5",
        "--omega",
        "5",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("4ab > ζ₁²") && err.contains("--omega"),
        "{err}"
    );
    let j = compare_json(&["--reference", "topp", "--duration", "5"]);
    let d = &j["dcal"];
    assert_eq!(d["v_bound_held"], true, "{d}");
    assert_eq!(d["error_bound_held"], true, "{d}");
    assert!(d["ultimate_error"].as_f64().unwrap() < d["predicted_error_bound"].as_f64().unwrap());
}

#[test]
fn compare_rejects_bad_options() {
    for args in [
        &["compare", "--payload", "-1"][..],
        &["compare", "--epsilon", "0"],
        &["compare", "--duration", "nan"],
        &["compare", "--omega", "1"],
        &["compare", "--reference", "spline"],
        &["compare", "--rate", "0"],
        &["compare", "--rate", "nan"],
        &["compare", "--rate", "-1000"],
        &["compare", "--rate", "1e7"],
        &["compare", "--gains", "diagonal"],
        &["compare", "--delay", "1"],
        &[
            "compare",
            "--rate",
            "1000",
            "--unverified-rate",
            "--delay",
            "11",
        ],
        &["compare", "--unverified-rate"],
        // A period beyond what the sampled-data analysis admits.
        &["compare", "--duration", "1.25", "--rate", "1000"],
    ] {
        let (code, _, err) = gendyn(args);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains("--"), "{args:?}: {err}");
    }
}

#[test]
fn compare_runs_on_other_shipped_robots() {
    // The same comparison on robots of 2, 5 and 6 coordinates: the bounds hold, the
    // tracking law on joint rows is computed torque, and an unknown robot is an error.
    for robot in ["planar2", "testbot", "ur5"] {
        let j = compare_json(&["--robot", robot, "--duration", "2.5"]);
        let d = &j["dcal"];
        assert_eq!(d["v_bound_held"], true, "{robot}: {d}");
        assert_eq!(d["error_bound_held"], true, "{robot}: {d}");
        let ct = j["computed_torque"]["ultimate_error"].as_f64().unwrap();
        let tr = j["tracking"]["ultimate_error"].as_f64().unwrap();
        assert!(
            (tr - ct).abs() < 1e-6 * ct,
            "{robot}: tracking {tr} vs computed torque {ct}"
        );
    }
    let (code, _, err) = gendyn(&["compare", "--robot", "atlas"]);
    assert_ne!(code, 0);
    assert!(err.contains("no shipped robot `atlas`"), "{err}");
}

#[test]
fn compare_with_saturation_clips_reports_the_time_and_claims_no_bound() {
    // The default gains command more than the wrist's 12 N·m: clipped in the plant, the
    // time is reported, and the analysis is marked as not applying.
    let clipped = compare_json(&["--saturate", "--duration", "2.5"]);
    assert_eq!(clipped["dcal"]["analysis_applies"], false);
    let free = compare_json(&["--duration", "2.5"]);
    assert_eq!(free["dcal"]["analysis_applies"], true);
    for key in ["pd", "computed_torque", "tracking", "dcal"] {
        let s = clipped[key]["saturated_seconds"].as_f64().unwrap();
        assert!((0.0..=2.5).contains(&s), "{key}: {s}");
    }
    assert!(clipped["dcal"]["saturated_seconds"].as_f64().unwrap() > 0.0);
    // Without clipping the commanded torque is what the plant gets; with it the runs differ.
    assert!(free["dcal"]["saturated_seconds"].as_f64().unwrap() > 0.0);
    assert_ne!(
        clipped["dcal"]["rms_error"].as_f64(),
        free["dcal"]["rms_error"].as_f64()
    );
    let (code, out, _) = gendyn(&["compare", "--saturate", "--duration", "2.5"]);
    assert_eq!(code, 0);
    assert!(out.contains("not claimed"), "{out}");
}

#[test]
fn floating_base_inspect_eval_and_generate() {
    let solo = urdf_path("solo12.urdf");
    let v = gendyn_json(&["inspect", &solo, "--floating-base", "--json"]);
    assert_eq!((v["nq"].as_u64(), v["nv"].as_u64()), (Some(19), Some(18)));
    assert_eq!(v["root"], "free-flyer");
    let root = &v["joints"][0];
    assert_eq!(root["name"], "root_joint");
    assert_eq!(
        (root["nq"].as_u64(), root["nv"].as_u64()),
        (Some(7), Some(6))
    );
    assert_eq!(v["joints"][1]["idx_q"].as_u64(), Some(7));
    assert_eq!(v["joints"][1]["idx_v"].as_u64(), Some(6));
    // Without the flag the same file is a fixed-base tree of 12 joints.
    let v = gendyn_json(&["inspect", &solo, "--json"]);
    assert_eq!((v["nq"].as_u64(), v["nv"].as_u64()), (Some(12), Some(12)));

    let q = "0,0,0.3,0,0,0,1,0,0.8,-1.6,0,0.8,-1.6,0,-0.8,1.6,0,-0.8,1.6";
    let v = gendyn_json(&["eval", &solo, "--floating-base", "--q", q, "--json"]);
    assert_eq!(v["M"].as_array().unwrap().len(), 18);
    assert_eq!(v["h"].as_array().unwrap().len(), 18);
    assert_eq!(v["velocity_names"][3], "root_joint.wx");
    // The base's linear block of M is the total mass (2.5 kg) times the identity.
    assert!((v["M"][0][0].as_f64().unwrap() - 2.5).abs() < 1e-4);
    let (code, _, err) = gendyn(&["eval", &solo, "--floating-base", "--q", "0,0,0.3"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--q has 3 values, but the robot has 19") && err.contains("root_joint.qw"),
        "{err}"
    );
    let bad = q.replacen(",1,", ",1.5,", 1);
    let (code, _, err) = gendyn(&["eval", &solo, "--floating-base", "--q", &bad]);
    assert_eq!(code, 1);
    assert!(
        err.contains("root_joint") && err.contains("norm 1.5"),
        "{err}"
    );
    let (code, _, err) = gendyn(&["eval", &solo, "--floating-base", "--q", q, "--qd", "1,2"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--qd has 2 values, but the robot has 18"),
        "{err}"
    );

    let out = std::env::temp_dir().join("gendyn-cli-test-solo.rs");
    let out = out.to_string_lossy().into_owned();
    let (code, stdout, err) = gendyn(&["generate", &solo, "--floating-base", "-o", &out]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("mass_matrix"), "{stdout}");
    let source = std::fs::read_to_string(&out).unwrap();
    assert!(source.contains("nq = 19, nv = 18") && source.contains("QUATERNIONS"));
    // Constraint sets and the path kernel are refused for multi-coordinate robots, naming why.
    let (code, _, err) = gendyn(&[
        "generate",
        &solo,
        "--floating-base",
        "--kernels",
        "path",
        "-o",
        &out,
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("path kernel") && err.contains("root_joint (floating)"),
        "{err}"
    );
    let (code, _, err) = gendyn(&[
        "generate",
        &solo,
        "--floating-base",
        "--constraint",
        "c = q[7]",
        "-o",
        &out,
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("multi-coordinate"), "{err}");
    let _ = std::fs::remove_file(&out);
}

/// The text elements of an SVG the CLI wrote.
fn svg_texts(path: &std::path::Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap();
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

#[test]
fn every_plot_reads_well_short_tick_labels_legends_and_no_hidden_curves() {
    let dir = std::env::temp_dir();
    let id = std::process::id();
    let path = |name: &str| dir.join(format!("gendyn-plot-{name}-{id}.svg"));
    let (track, compare, topp) = (path("track"), path("compare"), path("topp"));
    for (args, file) in [
        (vec!["track", "--plot"], &track),
        (
            vec![
                "compare",
                "--duration",
                "3",
                "--gains",
                "isotropic",
                "--plot",
            ],
            &compare,
        ),
        (vec!["topp", "--plot"], &topp),
    ] {
        let mut args = args.clone();
        args.push(file.to_str().unwrap());
        let (code, _, err) = gendyn(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
    }
    for file in [&track, &compare, &topp] {
        let texts = svg_texts(file);
        assert!(!texts.is_empty(), "{}", file.display());
        for t in &texts {
            // A number printed with its rounding noise (`1.0000000000000002e-10`) or a
            // negative zero tick.
            let long_number = t
                .split(|c: char| !(c.is_ascii_digit() || c == '.'))
                .any(|w| w.chars().filter(|c| c.is_ascii_digit()).count() > 6);
            assert!(!long_number, "{}: label {t:?}", file.display());
            assert_ne!(t, "-0.0", "{}", file.display());
        }
    }
    // The torque panels name the joints; coinciding runs say so; a bound far above the
    // errors is given in the title, not drawn.
    assert!(svg_texts(&track).iter().any(|t| t == "panda_joint1"));
    assert!(svg_texts(&topp).iter().any(|t| t == "panda_joint7"));
    // Reachability reports no switching points: the legend promises none.
    assert!(!svg_texts(&topp).iter().any(|t| t == "switching points"));
    let texts = svg_texts(&compare);
    assert!(
        texts.iter().any(|t| t.contains("coincides with")),
        "{texts:?}"
    );
    assert!(
        texts.iter().any(|t| t.contains("(off the plot)")),
        "{texts:?}"
    );
    for f in [track, compare, topp] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn solo12_stands_and_sways_in_contact() {
    // Continuous: exact to rounding; sampled at 1 kHz with Baumgarte: within 1e-4.
    let v = gendyn_json(&[
        "track",
        "--robot",
        "solo12",
        "--constraint",
        "stand_sway",
        "--duration",
        "3",
        "--json",
    ]);
    let (task, feet, margin) = (
        v["max_task_residual"].as_f64().unwrap(),
        v["max_contact_residual"].as_f64().unwrap(),
        v["min_friction_margin"].as_f64().unwrap(),
    );
    assert!(task <= 1e-8 && feet <= 1e-8 && margin > 0.0, "{v}");
    assert!(v["torque_limit_ratio"].as_f64().unwrap() < 1.0);
    assert_eq!(v["actuators"].as_array().unwrap().len(), 12);
    let v = gendyn_json(&[
        "track",
        "--robot",
        "solo12",
        "--sampled",
        "--duration",
        "3",
        "--json",
    ]);
    assert!(v["max_task_residual"].as_f64().unwrap() <= 1e-4, "{v}");
    assert!(v["max_contact_residual"].as_f64().unwrap() <= 1e-4, "{v}");
    assert!(v["min_friction_margin"].as_f64().unwrap() > 0.0, "{v}");
    // The plot names the joints and its labels are short.
    let path = std::env::temp_dir().join(format!("gendyn-solo-{}.svg", std::process::id()));
    let (code, _, err) = gendyn(&[
        "track",
        "--robot",
        "solo12",
        "--duration",
        "1",
        "--plot",
        path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let texts = svg_texts(&path);
    assert!(texts.iter().any(|t| t == "FL_KFE"), "{texts:?}");
    assert!(texts.iter().all(|t| !t.contains("0000000")), "{texts:?}");
    let _ = std::fs::remove_file(path);
    // Bad input: unknown scenario, options it does not take, another robot's scenario.
    for (args, needle) in [
        (
            vec!["track", "--robot", "solo12", "--constraint", "moonwalk"],
            "moonwalk",
        ),
        (vec!["track", "--robot", "solo12", "--q0", "0"], "--q0"),
        (
            vec![
                "track",
                "--robot",
                "solo12",
                "--constraint",
                "double_support_com",
            ],
            "talos double_support_com",
        ),
    ] {
        let (code, _, err) = gendyn(&args);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn numbers_that_would_size_memory_are_bounded() {
    let (code, _, err) = gendyn(&["bench", "--robot", "planar2", "--rounds", "1000000000"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--rounds") && err.contains("1..=100000"),
        "{err}"
    );
    let (code, _, err) = gendyn(&["bench", "--robot", "planar2", "--rounds", "0"]);
    assert!(code == 2 && err.contains("--rounds"), "{err}");
    let (code, _, err) = gendyn(&[
        "constraint",
        "planar2",
        "--expr",
        "q(0) - reference(\"s\", 1000000000)",
        "--q",
        "0.1,0.2",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("reference component 1000000000 out of range"),
        "{err}"
    );
}

#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_gendyn"))
        .args(["topp", "--csv", "/dev/stdout", "--rate", "100000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run gendyn");
    let mut head = [0u8; 100];
    child.stdout.take().unwrap().read_exact(&mut head).unwrap();
    // The reader is gone: the next write gets SIGPIPE.
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        out.status.signal(),
        Some(libc_sigpipe()),
        "{:?}: {err}",
        out.status
    );
}

/// SIGPIPE's number on Linux and the BSDs.
#[cfg(unix)]
fn libc_sigpipe() -> i32 {
    13
}

/// planar2.urdf with the first empty element starting with `element` after `after` replaced by
/// `replacement`, written to a temporary file named by `tag`.
fn planar2_variant(tag: &str, after: &str, element: &str, replacement: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(urdf_path("planar2.urdf")).unwrap();
    let start = text.find(after).unwrap();
    let at = start + text[start..].find(element).unwrap();
    let end = at + text[at..].find("/>").unwrap() + 2;
    let file = std::env::temp_dir().join(format!("gendyn-{tag}-{}.urdf", std::process::id()));
    std::fs::write(
        &file,
        format!("{}{replacement}{}", &text[..at], &text[end..]),
    )
    .unwrap();
    file
}

#[test]
fn every_command_that_loads_a_urdf_prints_its_warnings() {
    // Reverse joint2's limits: the loader warns (lower > upper).
    let file = planar2_variant(
        "warn",
        "name=\"joint2\"",
        "<limit",
        "<limit lower=\"1\" upper=\"-1\" effort=\"10\" velocity=\"1\"/>",
    );
    let f = file.to_str().unwrap();
    for args in [
        vec!["eval", f, "--q", "0.1,0.2"],
        vec!["constraint", f, "--expr", "q(0) - 0.1", "--q", "0.1,0.2"],
        vec!["inspect", f],
    ] {
        let (code, _, err) = gendyn(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(
            err.contains(&format!(
                "warning: {f}: joint \"joint2\": lower limit 1 > upper limit -1"
            )),
            "{args:?}: {err}"
        );
    }
    let _ = std::fs::remove_file(file);
}

#[test]
fn repair_inertia_is_a_global_option() {
    let file = planar2_variant(
        "indefinite",
        "",
        "<inertia ",
        "<inertia ixx=\"0.01\" ixy=\"0.05\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/>",
    );
    let f = file.to_str().unwrap();
    let (code, _, err) = gendyn(&["eval", f, "--q", "0.1,0.2"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("not positive semi-definite") && err.contains("--repair-inertia"),
        "{err}"
    );
    for args in [
        vec!["--repair-inertia", "eval", f, "--q", "0.1,0.2"],
        vec!["eval", f, "--q", "0.1,0.2", "--repair-inertia"],
    ] {
        let (code, _, err) = gendyn(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(
            err.contains("repaired to the nearest positive semi-definite tensor"),
            "{err}"
        );
    }
    let _ = std::fs::remove_file(file);
}

#[test]
fn a_robot_without_joints_evaluates_and_q_defaults_to_neutral() {
    let file = std::env::temp_dir().join(format!("gendyn-one-link-{}.urdf", std::process::id()));
    std::fs::write(
        &file,
        r#"<robot name="one"><link name="base"><inertial><mass value="2"/>
<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#,
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let v = gendyn_json(&["eval", f, "--json"]);
    assert_eq!(v["nv"], 0);
    let v = gendyn_json(&["eval", f, "--q", "", "--json"]);
    assert_eq!(v["nv"], 0);
    // With a free-flyer root the neutral configuration is the identity: h = m g upwards.
    let v = gendyn_json(&["eval", f, "--floating-base", "--json"]);
    assert_eq!(v["nv"], 6);
    assert!(
        (v["h"][2].as_f64().unwrap() - 2.0 * 9.81).abs() < 1e-12,
        "{v}"
    );
    let _ = std::fs::remove_file(file);
}
