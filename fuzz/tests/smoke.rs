//! CI's smoke set: 10⁴ seeded inputs over every target, in-process. Any panic, non-finite
//! result or silent acceptance fails the test with its reproducer (an abort kills the test
//! binary, which fails it too).

use gendyn_fuzz::{run, Target};

#[test]
fn ten_thousand_inputs_end_in_an_answer_or_a_clear_error() {
    let report = run(&Target::ALL, 1, 0..10_000, 3, |_, _| {});
    let mut message = String::new();
    for f in &report.findings {
        message += &format!("\n{}\n", f.describe(1));
    }
    assert_eq!(report.bugs(), 0, "{message}");
    assert_eq!(report.total(), 10_000);
    // Every target both accepts and rejects a fair share (the generators reach both sides).
    for t in Target::ALL {
        for c in [gendyn_fuzz::Class::Accepted, gendyn_fuzz::Class::Rejected] {
            let n = report.counts.get(&(t, c)).copied().unwrap_or(0);
            assert!(n > 100, "{} {}: only {n} of 10 000", t.name(), c.name());
        }
    }
}
