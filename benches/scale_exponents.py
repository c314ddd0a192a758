#!/usr/bin/env python3
"""The growth exponents of `cargo bench -p gendyn-benches --bench scale`: for each kernel, the
slope of log(time) over log(n) between the smallest and the largest chain (50 -> 1000 joints)
and tree (500 -> 2000 links), from criterion's estimates (mean) under target/criterion.

This machine's speed drifts (up to 2x between minutes), so run the bench a few times with
`-- --save-baseline r1`, `r2`, ... and pass the baseline names: each time is the smallest
mean over them.
  for r in r1 r2 r3; do cargo bench -p gendyn-benches --bench scale -- --save-baseline $r; done
  python3 benches/scale_exponents.py r1 r2 r3"""
import json, math, os, sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "target", "criterion")
FAMILIES = {"chain": [50, 200, 1000], "tree": [500, 2000]}
KERNELS = ["rnea", "aba", "mass_matrix", "zero fill nv²", "topp 100 stages"]


def mean_seconds(robot, kernel, baselines):
    means = []
    for b in baselines:
        with open(os.path.join(ROOT, f"scale {kernel}", robot, b, "estimates.json")) as fh:
            means.append(json.load(fh)["mean"]["point_estimate"] * 1e-9)
    return min(means)


def main():
    baselines = sys.argv[1:] or ["new"]
    for family, sizes in FAMILIES.items():
        for kernel in KERNELS:
            try:
                times = [mean_seconds(f"{family}{n}", kernel, baselines) for n in sizes]
            except FileNotFoundError as e:
                sys.exit(f"no criterion estimates ({e.filename}): run cargo bench -p gendyn-benches --bench scale")
            steps = [math.log(times[k + 1] / times[k]) / math.log(sizes[k + 1] / sizes[k])
                     for k in range(len(sizes) - 1)]
            whole = math.log(times[-1] / times[0]) / math.log(sizes[-1] / sizes[0])
            cells = ", ".join(f"{n}: {t * 1e6:.1f} us" for n, t in zip(sizes, times))
            print(f"{family:5} {kernel:16} exponent {whole:.2f} (steps {', '.join(f'{s:.2f}' for s in steps)}); {cells}")


if __name__ == "__main__":
    main()
