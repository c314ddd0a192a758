//! `gendyn demo`: the main job on the built-in Panda: the dynamics along a short joint-space
//! motion (torques, inertia, energy, consistency, per-call cost generic and generated), exact
//! tracking of a circle, time-optimal motion along a spline by both TOPP algorithms, and
//! robust tracking under model error (four controllers, the DCAL bound checked).

use gendyn_core::{Dynamics, ModelDynamics};
use gendyn_robots::PANDA_READY as READY;
use std::time::Instant;

/// The demo motion at time `t`: ready pose + 0.3·sin(2π fᵢ t), fᵢ = 0.4 + 0.1·i Hz.
fn motion(t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
    for i in 0..q.len() {
        let w = 2.0 * std::f64::consts::PI * (0.4 + 0.1 * i as f64);
        q[i] = READY[i] + 0.3 * (w * t).sin();
        qd[i] = 0.3 * w * (w * t).cos();
        qdd[i] = -0.3 * w * w * (w * t).sin();
    }
}

fn median_ns(samples: &mut [f64]) -> f64 {
    samples.sort_by(|a, b| a.total_cmp(b));
    samples[samples.len() / 2]
}

/// A subcommand's arguments parsed as the CLI would parse `name extra…` (its defaults plus
/// `extra`).
fn parse_args<A: clap::Args>(name: &str, extra: &[&str]) -> Result<A, String> {
    use clap::Parser;
    #[derive(Parser)]
    struct Wrapper<A: clap::Args> {
        #[command(flatten)]
        args: A,
    }
    let mut all = vec![name];
    all.extend_from_slice(extra);
    Ok(Wrapper::<A>::try_parse_from(all)
        .map_err(|e| e.to_string())?
        .args)
}

/// Exact tracking: the Panda hand on the shipped circle for 10 s (the `gendyn track`
/// defaults), with the plot written to the temporary directory.
fn track_circle() -> Result<(), String> {
    let args: crate::track::TrackArgs = parse_args("track", &[])?;
    let report = crate::track::run_tracking(&args)?;
    let max = report.residual.iter().fold(0.0f64, |a, b| a.max(*b));
    println!(
        "\nexact tracking (`gendyn track`): hand on the shipped circle (r = 0.1 m, 5 s per turn), 10 s, continuous-time law, RK4 1 kHz, posture PD"
    );
    println!(
        "  max ‖Φ‖ = {max:.2e} m, max |τ|/effort = {:.2}, control step (generated M, h, A, b + law) median {:.0} ns",
        report.torque_limit_ratio, report.control_step_ns_median
    );
    let plot = std::env::temp_dir().join("gendyn-demo-track.svg");
    crate::track::write_plot(&plot, &report, "Panda hand on a circle")?;
    println!("  plot: {}", plot.display());
    if max > 1e-8 {
        return Err(format!("tracking check failed: max ‖Φ‖ = {max:.3e} m"));
    }
    Ok(())
}

/// Robust tracking under model error: the `gendyn compare` defaults (Panda, +2 kg unknown
/// payload, friction; PD, computed torque, tracking, DCAL) with every controller sampled at
/// 1 kHz, as a real loop runs — a period beyond what the DCAL sampled-data analysis admits,
/// so its bounds are evaluated on the run (and checked), not claimed; plot to the temporary
/// directory.
fn robust_comparison() -> Result<(), String> {
    let args: crate::compare::CompareArgs =
        parse_args("compare", &["--rate", "1000", "--unverified-rate"])?;
    let r = crate::compare::run_compare(&args)?;
    println!(
        "\nrobust tracking (`gendyn compare --rate 1000 --unverified-rate`): Panda with an unknown +{} kg payload and joint friction, {:.0} s, ω = {} rad/s for every controller, each sampled at 1 kHz (zero-order hold)",
        args.payload, r.duration, args.omega
    );
    for c in &r.runs {
        println!(
            "  {:<16} RMS ‖e‖ {:.2e}  ultimate ‖e‖ {:.2e} rad  peak |τ| {:.1} N·m",
            c.name, c.rms_error, c.ultimate_error, c.peak_torque
        );
    }
    let d = &r.dcal;
    println!(
        "  dcal: ρ = {:.2} N·m, continuous-time ultimate ‖e‖ ≤ {:.2e} rad (‖x‖ ≤ {:.1}), V(t) of the 1 kHz run under that bound: {} — evaluated, not claimed: the sampled-data analysis admits periods up to {} only",
        d.bounds.robust.rho,
        d.ultimate_error_bound,
        d.ultimate_state_bound,
        d.check.v_bound_held,
        d.max_period.map_or("none".into(), |t| format!("{:.1} µs", t * 1e6)),
    );
    let plot = std::env::temp_dir().join("gendyn-demo-compare.svg");
    crate::compare::write_plot(&plot, &r)?;
    println!("  plot: {}", plot.display());
    if !(d.check.v_bound_held && d.check.error_bound_held) {
        return Err("DCAL check failed: V(t) or ‖e(t)‖ left its predicted bound".into());
    }
    Ok(())
}

/// Time-optimal motion: the `gendyn topp` defaults (a seeded 5-waypoint spline, URDF
/// torque and velocity limits, 1000 stages) by both algorithms, with the phase-plane plot
/// written to the temporary directory.
fn topp_spline() -> Result<(), String> {
    let parse =
        |extra: &[&str]| -> Result<crate::topp::ToppArgs, String> { parse_args("topp", extra) };
    println!("\ntime-optimal motion (`gendyn topp`): Panda on a seeded 5-waypoint spline, URDF torque and velocity limits");
    let reach = crate::topp::run_topp(&parse(&[])?)?;
    // Five times the velocity limits: the torques bind, and the integration switches.
    let problem =
        std::env::temp_dir().join(format!("gendyn-demo-topp-{}.json", std::process::id()));
    let spline_file = serde_json::json!({
        "waypoints": (0..5).map(|i| {
            let (q, _) = reach.solution.path_point(i * reach.solution.stages() / 4);
            q.to_vec()
        }).collect::<Vec<_>>(),
        "velocity_limit": reach.solution.limits().velocity.upper.iter().map(|v| 5.0 * v).collect::<Vec<_>>(),
    });
    std::fs::write(&problem, spline_file.to_string()).map_err(|e| e.to_string())?;
    let fast = problem.to_string_lossy().into_owned();
    let integrate = crate::topp::run_topp(&parse(&["--problem", &fast, "--method", "integrate"])?)?;
    let fast_reach = crate::topp::run_topp(&parse(&["--problem", &fast])?)?;
    let _ = std::fs::remove_file(&problem);
    for (what, run) in [
        ("URDF limits, reach", &reach),
        ("5× velocity limits, reach", &fast_reach),
        ("5× velocity limits, integrate", &integrate),
    ] {
        println!("  {what}:");
        for line in crate::topp::summary(run) {
            println!("    {line}");
        }
    }
    let plot = std::env::temp_dir().join("gendyn-demo-topp.svg");
    crate::topp::write_plot(&plot, &integrate, "Panda, 5× velocity limits")?;
    println!("  plot: {}", plot.display());
    // Seed 002's Theorem 4 on its two-arm example: torque and internal-force bounds only.
    let dual = crate::topp::run_topp(&parse(&[
        "--robot", "dual-arm", "--limits", "torque", "--repeat", "3",
    ])?)?;
    let theorem = dual.solution.saturation_summary(1e-9);
    let (l, on_arcs) = (theorem.bound, theorem.min_on_arcs);
    println!(
        "  two Pandas holding one workpiece (`--robot dual-arm`, 14 coordinates, 6 grasp rows): \
         T = {:.4} s, solved in {:.1} ms; Theorem 4: L = {l}, fewest saturated on the arcs {}",
        dual.solution.duration,
        1e3 * dual.solve_seconds,
        on_arcs.map_or("–".into(), |c| c.to_string())
    );
    if on_arcs.is_none_or(|c| (c as i64) < l) {
        return Err("Theorem 4 check failed on the two-arm example".into());
    }
    let gap = (integrate.solution.duration - fast_reach.solution.duration).abs()
        / fast_reach.solution.duration;
    if gap > 5e-3 {
        return Err(format!(
            "TOPP check failed: the two algorithms differ by {:.2} %",
            100.0 * gap
        ));
    }
    Ok(())
}

pub fn run(duration: f64) -> Result<(), String> {
    if !(duration.is_finite() && duration > 0.0 && duration <= 600.0) {
        return Err(format!("--duration must be in (0, 600] s, got {duration}"));
    }
    let robot = gendyn_robots::PANDA;
    let model = robot.model().map_err(|e| e.to_string())?;
    println!("gendyn demo — {}", robot.about);
    println!(
        "motion: q(t) = ready pose + 0.3·sin(2π f_i t), f_i = 0.4…1.0 Hz, {duration} s sampled at 1 kHz (generic path)\n"
    );
    let steps = (duration * RATE).round() as usize + 1;
    let mut d = ModelDynamics::new(model.clone());
    let worst_roundtrip = generic_dynamics_along_the_motion(&model, &mut d, steps)?;
    let worst_gen = generated_against_generic(&mut d, steps)?;
    if worst_roundtrip > 1e-8 || worst_gen > 1e-9 {
        return Err(format!(
            "consistency check failed: ABA∘RNEA deviates by {worst_roundtrip:.3e}"
        ));
    }
    track_circle()?;
    topp_spline()?;
    robust_comparison()?;
    next_steps();
    Ok(())
}

/// The demo motion's sample rate (Hz).
const RATE: f64 = 1000.0;

/// The generic path along the motion: peak torques and velocities against the limits,
/// cond(M), kinetic energy, the hand's height range, the ABA∘RNEA round trip (returned:
/// its worst deviation) and the per-call cost.
fn generic_dynamics_along_the_motion(
    model: &gendyn_core::Model,
    d: &mut ModelDynamics,
    steps: usize,
) -> Result<f64, String> {
    let n = model.nv();
    let effort: Vec<f64> = model.joints().iter().map(|j| j.limits.effort).collect();
    let vmax: Vec<f64> = model.joints().iter().map(|j| j.limits.velocity).collect();
    let names: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    let rate = RATE;
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut tau, mut back, mut h) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut m = vec![0.0; n * n];
    let (mut peak_tau, mut peak_qd) = (vec![0.0f64; n], vec![0.0f64; n]);
    let (mut worst_roundtrip, mut max_ke, mut cond_min, mut cond_max) =
        (0.0f64, 0.0f64, f64::INFINITY, 0.0f64);
    let (mut t_crba, mut t_rnea, mut t_nle, mut t_aba) = (vec![], vec![], vec![], vec![]);
    let mut hand = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..steps {
        let t = k as f64 / rate;
        motion(t, &mut q, &mut qd, &mut qdd);
        let t0 = Instant::now();
        d.mass_matrix(&q, &mut m).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        d.inverse_dynamics(&q, &qd, &qdd, &mut tau)
            .map_err(|e| e.to_string())?;
        let t2 = Instant::now();
        d.nonlinear_effects(&q, &qd, &mut h)
            .map_err(|e| e.to_string())?;
        let t3 = Instant::now();
        d.forward_dynamics(&q, &qd, &tau, &mut back)
            .map_err(|e| e.to_string())?;
        let t4 = Instant::now();
        t_crba.push((t1 - t0).as_nanos() as f64);
        t_rnea.push((t2 - t1).as_nanos() as f64);
        t_nle.push((t3 - t2).as_nanos() as f64);
        t_aba.push((t4 - t3).as_nanos() as f64);
        for i in 0..n {
            peak_tau[i] = peak_tau[i].max(tau[i].abs());
            peak_qd[i] = peak_qd[i].max(qd[i].abs());
            worst_roundtrip = worst_roundtrip.max((back[i] - qdd[i]).abs());
        }
        let mm = gendyn_core::nalgebra::DMatrix::from_column_slice(n, n, &m);
        let eig = mm.symmetric_eigenvalues();
        let cond = eig.max() / eig.min();
        cond_min = cond_min.min(cond);
        cond_max = cond_max.max(cond);
        max_ke = max_ke.max(d.kinetic_energy(&q, &qd).map_err(|e| e.to_string())?);
        let z = d
            .link_placement(&q, "panda_hand")
            .map_err(|e| e.to_string())?
            .trans
            .0[2];
        hand = (hand.0.min(z), hand.1.max(z));
    }

    println!(
        "{:<14} {:>12} {:>10} {:>8} {:>12} {:>10}",
        "joint", "peak |τ| N·m", "effort", "ratio", "peak |q̇|", "limit"
    );
    for i in 0..n {
        println!(
            "{:<14} {:>12.3} {:>10.1} {:>7.0}% {:>12.3} {:>10.3}",
            names[i],
            peak_tau[i],
            effort[i],
            100.0 * peak_tau[i] / effort[i],
            peak_qd[i],
            vmax[i]
        );
    }
    println!();
    println!("samples                         {steps}");
    println!("cond(M) along the motion        {cond_min:.1} … {cond_max:.1}");
    println!("max kinetic energy              {max_ke:.4} J");
    println!(
        "hand height range               {:.4} … {:.4} m",
        hand.0, hand.1
    );
    println!("ABA(RNEA(q̈)) − q̈, worst         {worst_roundtrip:.2e} rad/s²");
    println!(
        "median ns per call (generic)    M {:.0}   RNEA {:.0}   h {:.0}   ABA {:.0}",
        median_ns(&mut t_crba),
        median_ns(&mut t_rnea),
        median_ns(&mut t_nle),
        median_ns(&mut t_aba)
    );
    Ok(worst_roundtrip)
}

/// The same kernels generated for the Panda at build time, same states: per-call cost and
/// the worst deviation of the generated RNEA from the generic one (returned).
fn generated_against_generic(d: &mut ModelDynamics, steps: usize) -> Result<f64, String> {
    let rate = RATE;
    let n = d.nv();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut tau, mut back, mut h) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut m = vec![0.0; n * n];
    let mut generated = gendyn_robots::Panda;
    let (mut g_crba, mut g_rnea, mut g_aba) = (vec![], vec![], vec![]);
    let mut worst_gen = 0.0f64;
    for k in 0..steps {
        let t = k as f64 / rate;
        motion(t, &mut q, &mut qd, &mut qdd);
        let t0 = Instant::now();
        generated
            .mass_matrix(&q, &mut m)
            .map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        generated
            .inverse_dynamics(&q, &qd, &qdd, &mut tau)
            .map_err(|e| e.to_string())?;
        let t2 = Instant::now();
        generated
            .forward_dynamics(&q, &qd, &tau, &mut back)
            .map_err(|e| e.to_string())?;
        let t3 = Instant::now();
        g_crba.push((t1 - t0).as_nanos() as f64);
        g_rnea.push((t2 - t1).as_nanos() as f64);
        g_aba.push((t3 - t2).as_nanos() as f64);
        d.inverse_dynamics(&q, &qd, &qdd, &mut h)
            .map_err(|e| e.to_string())?;
        for i in 0..n {
            worst_gen = worst_gen.max((tau[i] - h[i]).abs());
        }
    }
    println!(
        "median ns per call (generated)  M {:.0}   RNEA {:.0}   ABA {:.0}   (|τ_generated − τ_generic| ≤ {worst_gen:.1e})",
        median_ns(&mut g_crba),
        median_ns(&mut g_rnea),
        median_ns(&mut g_aba)
    );
    println!("  (timed with Instant around single calls: includes ~20–40 ns of clock overhead; criterion: `cargo bench -p gendyn-benches`)");
    Ok(worst_gen)
}

/// What to try next.
fn next_steps() {
    println!(
        "\nnext: `gendyn inspect panda`, `gendyn eval panda --q 0,0,0,-1.5,0,1.5,0.7 --json`,"
    );
    println!(
        "      `gendyn track --sampled --plot track.svg` (a 1 kHz loop with Baumgarte terms),"
    );
    println!("      `gendyn topp --seed 3 --method integrate --plot phase.svg` (time-optimal along a path),");
    println!("      `gendyn topp --robot ur5-plane --limits torque` (internal forces, Theorem 4),");
    println!(
        "      `gendyn compare --payload 2 --plot err.svg` (robust tracking under model error),"
    );
    println!("      `gendyn track --robot solo12 --constraint stand_sway --plot sway.svg` (a quadruped in contact),");
    println!("      `gendyn topp --robot solo12-base --plot base.svg` (its fastest base motion inside the friction cones),");
    println!("      `gendyn generate panda --links panda_hand -o panda.rs` to read the generated kernels");
}
