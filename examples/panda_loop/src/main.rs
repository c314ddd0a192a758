//! `cargo run --release -p gendyn-example-panda-loop`: the loop of the crate's docs, timed.
use gendyn_example_panda_loop::{run, LoopSettings};

fn main() {
    let settings = LoopSettings::default();
    let start = std::time::Instant::now();
    match run(&settings) {
        Ok(s) => {
            let elapsed = start.elapsed();
            println!(
                "{} steps at {} Hz in {:.1} ms ({:.2} µs per control step + RK4 of the plant)",
                s.steps,
                settings.rate_hz,
                elapsed.as_secs_f64() * 1e3,
                elapsed.as_secs_f64() * 1e6 / s.steps as f64
            );
            println!("max ‖Φ‖ at a sample: {:.2e} m", s.max_residual);
            println!("peak |τ| / effort limit: {:.2}", s.max_torque_ratio);
            println!(
                "hand at the end: ({:.4}, {:.4}, {:.4}) m, target ({:.4}, {:.4}, {:.4}) m",
                s.hand.x, s.hand.y, s.hand.z, s.target.x, s.target.y, s.target.z
            );
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
