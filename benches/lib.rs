//! Criterion benches for gendyn (run `cargo bench -p gendyn-benches`). The generic path
//! is measured now; generated kernels and peers join with the code-generation issues.
