//! `gendyn-fuzz`: run N seeded inputs over the targets and report by class.
//!
//! ```text
//! cargo run --release -p gendyn-fuzz -- --inputs 1000000 --seed 1
//! cargo run --release -p gendyn-fuzz -- --target urdf --seed 1 --only 4242
//! ```
//!
//! The inputs run in a worker process (this binary with `--worker`), which reports each
//! index before it runs it; when the worker dies (a stack overflow or an allocation failure
//! aborts the process), the supervisor records an abort at that index and starts a new
//! worker after it. Exit status 1 when any input ended in a bug class.

use gendyn_fuzz::{run_one, target_of, Class, Report, Target};
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, ExitCode, Stdio};

/// The stack of the thread that runs the inputs.
const WORKER_STACK: usize = 2 << 20;

struct Args {
    inputs: u64,
    seed: u64,
    targets: Vec<Target>,
    only: Option<u64>,
    keep: usize,
    worker: Option<(u64, u64)>,
}

const USAGE: &str = "usage: gendyn-fuzz [--inputs N] [--seed S] [--target urdf|constraint|topp]... [--only INDEX] [--keep K]";

fn parse() -> Result<Args, String> {
    let mut args = Args {
        inputs: 10_000,
        seed: 1,
        targets: Vec::new(),
        only: None,
        keep: 3,
        worker: None,
    };
    let mut it = std::env::args().skip(1);
    let number = |it: &mut dyn Iterator<Item = String>, flag: &str| -> Result<u64, String> {
        let v = it
            .next()
            .ok_or_else(|| format!("{flag} needs a value; {USAGE}"))?;
        v.parse()
            .map_err(|_| format!("{flag}: `{v}` is not a non-negative integer"))
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--inputs" => args.inputs = number(&mut it, "--inputs")?,
            "--seed" => args.seed = number(&mut it, "--seed")?,
            "--only" => args.only = Some(number(&mut it, "--only")?),
            "--keep" => args.keep = number(&mut it, "--keep")? as usize,
            "--target" => {
                let v = it
                    .next()
                    .ok_or_else(|| format!("--target needs a value; {USAGE}"))?;
                args.targets.push(
                    Target::from_name(&v).ok_or_else(|| {
                        format!("--target: `{v}` is not urdf, constraint or topp")
                    })?,
                );
            }
            "--worker" => {
                let from = number(&mut it, "--worker")?;
                let to = number(&mut it, "--worker")?;
                args.worker = Some((from, to));
            }
            "--help" | "-h" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument `{other}`; {USAGE}")),
        }
    }
    if args.targets.is_empty() {
        args.targets = Target::ALL.to_vec();
    }
    Ok(args)
}

/// The worker: run `from..to`, printing `index I` before each input and `class I CLASS`
/// after it.
fn worker(args: &Args, from: u64, to: u64) {
    let stdout = std::io::stdout();
    // Panics are caught and classified; their default message would flood stderr.
    std::panic::set_hook(Box::new(|_| {}));
    for i in from..to {
        let target = target_of(&args.targets, i);
        {
            let mut out = stdout.lock();
            let _ = writeln!(out, "index {i}");
            let _ = out.flush();
        }
        let class = run_one(target, args.seed, i).outcome.0;
        let mut out = stdout.lock();
        let _ = writeln!(out, "class {i} {}", class.name());
    }
}

/// The supervisor: workers over `0..inputs`, a new one after each abort.
fn supervise(args: &Args) -> Result<Report, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this binary: {e}"))?;
    let mut report = Report::default();
    let mut findings: Vec<(Target, Class, u64)> = Vec::new();
    let mut record = |report: &mut Report, target: Target, class: Class, index: u64| {
        *report.counts.entry((target, class)).or_default() += 1;
        let kept = findings
            .iter()
            .filter(|(t, c, _)| *t == target && *c == class)
            .count();
        if class.is_bug() && kept < args.keep {
            findings.push((target, class, index));
        }
    };
    let mut from = 0;
    while from < args.inputs {
        let mut command = Command::new(&exe);
        command
            .args(["--worker", &from.to_string(), &args.inputs.to_string()])
            .args(["--seed", &args.seed.to_string()]);
        for t in &args.targets {
            command.args(["--target", t.name()]);
        }
        let mut child = command
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("cannot start a worker: {e}"))?;
        let mut running = None;
        for line in BufReader::new(child.stdout.take().expect("piped")).lines() {
            let line = line.map_err(|e| format!("worker output: {e}"))?;
            match line.split(' ').collect::<Vec<_>>().as_slice() {
                ["index", i] => running = i.parse::<u64>().ok(),
                ["class", i, c] => {
                    if let (Ok(i), Some(c)) = (i.parse::<u64>(), Class::from_name(c)) {
                        record(&mut report, target_of(&args.targets, i), c, i);
                        running = None;
                        from = i + 1;
                    }
                }
                _ => {}
            }
        }
        let status = child.wait().map_err(|e| format!("worker: {e}"))?;
        match running {
            // The worker died on `at`: an abort; go on after it.
            Some(at) => {
                record(&mut report, target_of(&args.targets, at), Class::Abort, at);
                from = at + 1;
            }
            None if status.success() => {}
            None => return Err(format!("a worker failed before its first input ({status})")),
        }
    }
    let seed = args.seed;
    for (target, class, index) in findings {
        let (input, detail) = if class == Class::Abort {
            (
                format!(
                    "(it aborts the process: --target {} --seed {seed} --only {index})",
                    target.name()
                ),
                "the process died".to_string(),
            )
        } else {
            let case = run_one(target, seed, index);
            (case.input, case.outcome.1)
        };
        report.findings.push(gendyn_fuzz::Finding {
            target,
            class,
            index,
            input: input.chars().take(2000).collect(),
            detail,
        });
    }
    Ok(report)
}

/// Print the table and the findings (a closed pipe ends the printing, not in a panic).
fn print(report: &Report, seed: u64) {
    let mut out = std::io::stdout().lock();
    let _ = print_to(&mut out, report, seed);
}

fn print_to(out: &mut impl Write, report: &Report, seed: u64) -> std::io::Result<()> {
    writeln!(out, "gendyn-fuzz: {} inputs, seed {seed}", report.total())?;
    let header = [
        "target",
        "accepted",
        "rejected",
        "panic",
        "non-finite",
        "silent-acceptance",
        "abort",
    ];
    writeln!(
        out,
        "{:<12} {:>10} {:>10} {:>8} {:>11} {:>18} {:>7}",
        header[0], header[1], header[2], header[3], header[4], header[5], header[6]
    )?;
    let targets: std::collections::BTreeSet<Target> =
        report.counts.keys().map(|(t, _)| *t).collect();
    for t in targets {
        let n = |c: Class| report.counts.get(&(t, c)).copied().unwrap_or(0);
        writeln!(
            out,
            "{:<12} {:>10} {:>10} {:>8} {:>11} {:>18} {:>7}",
            t.name(),
            n(Class::Accepted),
            n(Class::Rejected),
            n(Class::Panic),
            n(Class::NonFinite),
            n(Class::SilentAcceptance),
            n(Class::Abort)
        )?;
    }
    for f in &report.findings {
        writeln!(out, "\n{}", f.describe(seed))?;
    }
    writeln!(
        out,
        "\n{} passed, {} failed",
        report.total() - report.bugs(),
        report.bugs()
    )
}

fn main() -> ExitCode {
    // Inputs run on a 2 MiB stack, as `cargo test` threads and many embedding threads have:
    // what overflows there is an abort here too, whatever the main thread's stack.
    std::thread::Builder::new()
        .stack_size(WORKER_STACK)
        .spawn(fuzz_main)
        .ok()
        .and_then(|t| t.join().ok())
        .unwrap_or(ExitCode::FAILURE)
}

fn fuzz_main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some((from, to)) = args.worker {
        worker(&args, from, to);
        return ExitCode::SUCCESS;
    }
    if let Some(index) = args.only {
        let target = target_of(&args.targets, index);
        let case = run_one(target, args.seed, index);
        let _ = writeln!(
            std::io::stdout().lock(),
            "{} input {index} (seed {}):\n{}\n=> {}: {}",
            target.name(),
            args.seed,
            case.input,
            case.outcome.0.name(),
            case.outcome.1
        );
        return if case.outcome.0.is_bug() {
            ExitCode::FAILURE
        } else {
            ExitCode::SUCCESS
        };
    }
    match supervise(&args) {
        Ok(report) => {
            print(&report, args.seed);
            if report.bugs() > 0 {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
