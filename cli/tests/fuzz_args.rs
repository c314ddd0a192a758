//! CLI arguments, mutated: 300 seeded variations (`GENDYN_FUZZ_ARGS=N` for more) of fast invocations (values replaced by
//! garbage or extremes, arguments dropped, repeated or swapped, unknown flags). Every run must
//! end with exit status 0, 1 or 2 — never a panic or a signal — and a `--json` run that
//! succeeds must print JSON with finite numbers.

use gendyn_core::random::SplitMix64;
use std::process::Command;

const GARBAGE: [&str; 16] = [
    "",
    "-1",
    "0",
    "nan",
    "inf",
    "1e308",
    "-1e308",
    "abc",
    "1,2,3",
    ",",
    "--json",
    "🤖",
    "0x1",
    "1e-320",
    "planar3",
    "9999999999999999999999",
];

fn below(rng: &mut SplitMix64, n: usize) -> usize {
    ((rng.uniform() * n as f64) as usize).min(n - 1)
}

fn bases(out: &str) -> Vec<Vec<String>> {
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        v(&["inspect", "planar2", "--json"]),
        v(&["eval", "planar2", "--q", "0.1,0.2", "--qd", "1,2", "--json"]),
        v(&[
            "constraint",
            "planar2",
            "--expr",
            "q(0) - 0.1",
            "--q",
            "0.1,0.2",
            "--json",
        ]),
        v(&["topp", "--robot", "planar2", "--grid", "20", "--json"]),
        v(&["bench", "--robot", "planar2", "--rounds", "1", "--json"]),
        v(&["generate", "planar2", "--links", "tip", "-o", out]),
    ]
}

fn mutated(rng: &mut SplitMix64, base: &[String]) -> Vec<String> {
    let mut args = base.to_vec();
    for _ in 0..1 + below(rng, 2) {
        let k = 1 + below(rng, args.len() - 1);
        match below(rng, 5) {
            0 => args[k] = GARBAGE[below(rng, GARBAGE.len())].to_string(),
            1 => {
                args.remove(k);
                if args.len() < 2 {
                    args.push("--json".into());
                }
            }
            2 => {
                let a = args[k].clone();
                args.insert(k, a);
            }
            3 => args.insert(k, "--nope".into()),
            _ => {
                let j = 1 + below(rng, args.len() - 1);
                args.swap(j, k);
            }
        }
    }
    args
}

#[test]
fn mutated_arguments_end_in_an_answer_or_a_clear_error() {
    // Every run in its own empty directory: a mutated `-o` value is a relative path, and the
    // files it names must not land in the source tree.
    let dir = std::env::temp_dir().join(format!("gendyn-fuzz-args-{}", std::process::id()));
    let out = dir.join("generated.rs");
    let bases = bases(out.to_str().unwrap());
    let mut rng = SplitMix64::new(2026);
    let mut failures = Vec::new();
    let mut codes = [0usize; 3];
    let count: usize = std::env::var("GENDYN_FUZZ_ARGS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    for i in 0..count {
        let base = &bases[i % bases.len()];
        let args = if i < bases.len() {
            base.clone()
        } else {
            mutated(&mut rng, base)
        };
        let cwd = dir.join(format!("run{i}"));
        std::fs::create_dir_all(&cwd).expect("temporary directory");
        let run = Command::new(env!("CARGO_BIN_EXE_gendyn"))
            .args(&args)
            .current_dir(&cwd)
            .output()
            .expect("run gendyn");
        let _ = std::fs::remove_dir_all(&cwd);
        let (stdout, stderr) = (
            String::from_utf8_lossy(&run.stdout),
            String::from_utf8_lossy(&run.stderr),
        );
        let code = run.status.code();
        let bad = match code {
            None => Some("killed by a signal".to_string()),
            Some(c) if !(0..=2).contains(&c) => Some(format!("exit status {c}")),
            _ if stderr.contains("panicked") => Some("panicked".into()),
            Some(0) if args.iter().any(|a| a == "--json") && args[0] != "generate" => {
                match serde_json::from_str::<serde_json::Value>(&stdout) {
                    Err(e) => Some(format!("--json printed no JSON ({e})")),
                    Ok(_) if stdout.contains("NaN") || stdout.contains("inf") => {
                        Some("a number that is not finite".into())
                    }
                    Ok(_) => None,
                }
            }
            _ => None,
        };
        if let Some(c) = code.filter(|c| (0..=2).contains(c)) {
            codes[c as usize] += 1;
        }
        if let Some(why) = bad {
            failures.push(format!("{args:?}: {why}\n{stderr}"));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The variations reach success, runtime errors and usage errors alike.
    assert!(
        codes.iter().all(|&n| n >= 10),
        "exit statuses 0, 1, 2: {codes:?}"
    );
}
