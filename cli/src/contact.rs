//! `gendyn track --robot solo12 --constraint stand_sway`: a robot in contact (the library's
//! `gendyn_robots::contact_examples`), reported as residuals of the task and the contacts,
//! friction margins and torques; with `--plot`, an SVG of all three over time.

use crate::track::TrackArgs;
use gendyn_robots::contact_examples::{
    contact_scenario, run_contact_tracking, ContactRun, ContactRunOptions, CONTACT_SCENARIOS,
};
use serde_json::json;

/// Whether `robot` / `constraint` name a contact scenario (a floating-base robot).
pub fn is_contact_run(args: &TrackArgs) -> bool {
    args.robot
        .as_deref()
        .and_then(gendyn_robots::by_name)
        .is_some_and(|r| !r.is_fixed_base())
}

/// Run and print (text, or `--json`), writing `--plot`.
pub fn run(args: &TrackArgs) -> Result<(), String> {
    let robot = args.robot.as_deref().unwrap_or_default();
    let scenarios: Vec<String> = CONTACT_SCENARIOS
        .iter()
        .filter(|(r, _)| *r == robot)
        .map(|(_, n)| n.to_string())
        .collect();
    let name = match (&args.constraint, scenarios.first()) {
        (Some(name), _) => name.clone(),
        (None, Some(first)) => first.clone(),
        (None, None) => {
            return Err(format!(
                "--robot {robot}: a floating-base robot tracks in contact; no contact scenario is shipped for it (shipped: {})",
                CONTACT_SCENARIOS
                    .iter()
                    .map(|(r, n)| format!("--robot {r} --constraint {n}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        }
    };
    args.reject_for_contacts()?;
    let scenario = contact_scenario(robot, &name).map_err(|e| format!("--constraint: {e}"))?;
    let baumgarte = args.baumgarte_gains()?;
    let options = ContactRunOptions {
        duration: args.duration,
        rate: args.rate,
        sampled: args.sampled,
        baumgarte,
    };
    let r = run_contact_tracking(&scenario, &options).map_err(|e| e.to_string())?;
    if let Some(path) = &args.plot {
        write_plot(path, &r, &format!("gendyn track {robot} {name}"))?;
    }
    let peak: Vec<f64> = (0..r.actuators.len())
        .map(|j| {
            r.torques
                .iter()
                .skip(j)
                .step_by(r.actuators.len())
                .fold(0.0f64, |a, b| a.max(b.abs()))
        })
        .collect();
    if args.json {
        let j = json!({
            "robot": robot, "scenario": name,
            "max_task_residual": r.max_task_residual(),
            "max_contact_residual": r.max_contact_residual(),
            "min_friction_margin": r.min_friction_margin(),
            "max_residual": r.max_task_residual().max(r.max_contact_residual()),
            "peak_torque": peak, "torque_limit_ratio": r.torque_limit_ratio,
            "actuators": r.actuators,
            "steps": (args.duration * args.rate * if args.sampled { 10.0 } else { 1.0 }).round() as usize,
            "control_step_ns_median": r.control_step_ns_median,
        });
        println!("{}", serde_json::to_string(&j).map_err(|e| e.to_string())?);
        return Ok(());
    }
    println!(
        "{robot} {name}: {} s, {}; {} contact rows, {} task rows, {} actuators",
        args.duration,
        if args.sampled {
            format!(
                "control sampled at {} Hz (zero-order hold), Baumgarte α = β = {}",
                args.rate, baumgarte.alpha
            )
        } else {
            format!("continuous-time law, RK4 at {} Hz", args.rate)
        },
        scenario.contacts.iter().map(|c| c.rows()).sum::<usize>(),
        scenario.task().map_err(|e| e.to_string())?.rows(),
        r.actuators.len()
    );
    println!(
        "task residual max {:.3e}; contact residual max {:.3e} (m)",
        r.max_task_residual(),
        r.max_contact_residual()
    );
    println!(
        "friction margin min {:.3} N ({} every contact force inside its cone, μ = {})",
        r.min_friction_margin(),
        if r.min_friction_margin() >= 0.0 {
            "≥ 0:"
        } else {
            "< 0: NOT"
        },
        scenario.contacts[0].friction
    );
    let peaks: Vec<String> = r
        .actuators
        .iter()
        .zip(&peak)
        .map(|(j, t)| format!("{j} {t:.3}"))
        .collect();
    println!("peak |τ| (N·m): {}", peaks.join(", "));
    println!("max |τ|/effort: {:.3e}", r.torque_limit_ratio);
    println!(
        "control step (M, h, contact and task rows, law, friction LP): median {:.0} ns",
        r.control_step_ns_median
    );
    Ok(())
}

/// At most this many torques are named in the plot's legend.
const LEGEND_ENTRIES: usize = 12;

/// Task and contact residuals (log), the friction margin, and the torques, over time.
fn write_plot(path: &std::path::Path, r: &ContactRun, title: &str) -> Result<(), String> {
    use crate::plot::{palette, Axis, Panel, Series, BLUE, RED};
    let times = r.trajectory.times();
    let t_end = times.last().copied().unwrap_or(1.0).max(1e-9);
    let floor = 1e-16f64;
    let top = r
        .max_task_residual()
        .max(r.max_contact_residual())
        .max(floor * 10.0)
        * 10.0;
    let curve = |v: &[f64]| -> Vec<(f64, f64)> {
        times
            .iter()
            .zip(v)
            .map(|(t, x)| (*t, x.max(floor)))
            .collect()
    };
    let margin: Vec<(f64, f64)> = times
        .iter()
        .zip(&r.friction_margin)
        .map(|(t, m)| (*t, *m))
        .collect();
    let (m_lo, m_hi) = margin
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), (_, m)| (a.min(*m), b.max(*m)));
    let p = r.actuators.len();
    let (t_lo, t_hi) = r
        .torques
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
    let span = (t_hi - t_lo).max(1e-9);
    // Every torque is drawn; with many actuators (a humanoid) the legend names the
    // largest ones.
    let peak = |j: usize| (0..times.len()).fold(0.0f64, |a, k| a.max(r.torques[k * p + j].abs()));
    let mut by_peak: Vec<usize> = (0..p).collect();
    by_peak.sort_by(|a, b| peak(*b).total_cmp(&peak(*a)));
    let named: Vec<usize> = by_peak.into_iter().take(LEGEND_ENTRIES).collect();
    let torques = (0..p)
        .map(|j| {
            let points = (0..times.len())
                .map(|k| (times[k], r.torques[k * p + j]))
                .collect();
            let label = named.contains(&j).then(|| r.actuators[j].clone());
            Series::line(label, points, palette(j))
        })
        .collect();
    let torque_title = if p > LEGEND_ENTRIES {
        format!("actuator torques (N·m; the {LEGEND_ENTRIES} largest of {p} named)")
    } else {
        "actuator torques (N·m)".to_string()
    };
    crate::plot::write_svg(
        path,
        900,
        &[
            Panel {
                title: format!("{title}: residuals ‖Φ‖∞"),
                height: 300,
                x: (0.0, t_end),
                x_label: "t (s)",
                y: Axis::Log(floor, top),
                y_label: None,
                series: vec![
                    Series::line(Some("task (m, rad)".into()), curve(&r.task_residual), BLUE),
                    Series::line(Some("contacts (m)".into()), curve(&r.contact_residual), RED),
                ],
                legend: true,
            },
            Panel {
                title: "smallest friction margin of the contact forces (N; ≥ 0 inside every cone)"
                    .into(),
                height: 220,
                x: (0.0, t_end),
                x_label: "t (s)",
                y: Axis::Linear(
                    m_lo.min(0.0) - 0.1 * (m_hi - m_lo).max(1e-3),
                    m_hi + 0.2 * (m_hi - m_lo).max(1e-3),
                ),
                y_label: None,
                series: vec![Series::line(None, margin, BLUE)],
                legend: false,
            },
            Panel {
                title: torque_title,
                height: 420,
                x: (0.0, t_end),
                x_label: "t (s)",
                y: Axis::Linear(t_lo - 0.05 * span, t_hi + 1.6 * span),
                y_label: None,
                series: torques,
                legend: true,
            },
        ],
    )
}
