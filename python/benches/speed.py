"""Speed from Python, gendyn beside its peers in one run (benches/README.md, "From Python").

    python python/benches/speed.py            # needs gendyn installed; pin, toppra optional

Per-call cost of ``model.rnea`` (generated Panda) and ``pinocchio.rnea``, ``mass_matrix``
and ``pinocchio.crba``; ``rnea_batch`` throughput for N = 10⁴ against a Python loop over
``pinocchio.rnea`` (five batches back to back per timing, and apart from that one call after
idling, which also wakes the worker threads); ``gendyn.topp.solve`` against toppra on the toppra reference problem at
1000 stages (same grid and discretisation: collocation). Each figure is the best of
``--repeat`` rounds, the peers interleaved with gendyn in every round so machine drift
hits both alike; ratios are of the bests.
"""

import argparse
import json
import sys
import time
import timeit
from pathlib import Path

import numpy as np

import gendyn

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python" / "examples"))
import toppra_switch  # noqa: E402  (the README's two solves, timed as written there)


def best(f, number, repeat):
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = parser.parse_args()
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
    try:
        import toppra as ta
    except ImportError:
        ta = None

    panda = gendyn.robots.panda()
    rng = np.random.default_rng(0)
    q, v, a = (rng.uniform(-1, 1, 7) for _ in range(3))
    out = np.empty(7)
    results = {}
    calls = {
        "gendyn.rnea": lambda: panda.rnea(q, v, a),
        "gendyn.rnea(out=)": lambda: panda.rnea(q, v, a, out=out),
        "gendyn.mass_matrix": lambda: panda.mass_matrix(q),
    }
    if pin is not None:
        model = pin.buildModelFromUrdf(str(REPO / "robots" / "urdf" / "panda.urdf"))
        data = model.createData()
        calls["pinocchio.rnea"] = lambda: pin.rnea(model, data, q, v, a)
        calls["pinocchio.crba"] = lambda: pin.crba(model, data, q)
    for _ in range(args.repeat):
        for name, f in calls.items():
            t = best(f, 20000, 1)
            results[name] = min(results.get(name, t), t)

    n = 10_000
    Q, V, A = (rng.uniform(-1, 1, (n, 7)) for _ in range(3))
    batch = {"gendyn.rnea_batch": lambda: panda.rnea_batch(Q, V, A)}
    if pin is not None:
        def loop():
            for i in range(n):
                pin.rnea(model, data, Q[i], V[i], A[i])

        batch["python loop over pinocchio.rnea"] = loop
    # Throughput: five calls back to back per timing (a sampling or learning pipeline calls
    # batches one after another); a lone call after idling also pays for waking the
    # worker threads, reported apart.
    for _ in range(args.repeat):
        for name, f in batch.items():
            t = best(f, 5 if "gendyn" in name else 1, 1) / n
            results[name] = min(results.get(name, t), t)
        time.sleep(0.05)
        t = best(batch["gendyn.rnea_batch"], 1, 1) / n
        results["gendyn.rnea_batch, one call after 50 ms idle"] = min(
            results.get("gendyn.rnea_batch, one call after 50 ms idle", t), t
        )

    problem = toppra_switch.reference_problem()
    durations = {}

    def ours():
        durations["gendyn.topp.solve"] = toppra_switch.solve_with_gendyn(*problem, panda=panda).duration

    topp = {"gendyn.topp.solve": ours}
    if ta is not None and pin is not None:

        def theirs():
            durations["toppra"] = toppra_switch.solve_with_toppra(*problem, model=model)

        topp["toppra"] = theirs
    for _ in range(args.repeat):
        for name, f in topp.items():
            start = time.perf_counter()
            f()
            t = time.perf_counter() - start
            results[name] = min(results.get(name, t), t)

    ratios = {}
    if pin is not None:
        ratios["rnea per call, gendyn / pinocchio"] = results["gendyn.rnea"] / results["pinocchio.rnea"]
        ratios["mass matrix per call, gendyn / pinocchio crba"] = results["gendyn.mass_matrix"] / results["pinocchio.crba"]
        ratios["batch throughput, gendyn / pinocchio loop"] = (
            results["python loop over pinocchio.rnea"] / results["gendyn.rnea_batch"]
        )
    if "toppra" in results:
        ratios["TOPP speed-up, toppra time / gendyn time"] = results["toppra"] / results["gendyn.topp.solve"]
        ratios["TOPP duration |gendyn / toppra - 1|"] = abs(durations["gendyn.topp.solve"] / durations["toppra"] - 1)
    if args.json:
        print(json.dumps({"seconds": results, "ratios": ratios, "durations": durations}, indent=2))
        return
    for name, t in results.items():
        unit, scale = ("µs", 1e6) if t > 1e-6 else ("ns", 1e9)
        if t > 1e-3:
            unit, scale = "ms", 1e3
        print(f"{name:40s} {t * scale:9.2f} {unit}{' per row' if 'batch' in name or 'loop' in name else ''}")
    for name, r in ratios.items():
        print(f"{name:52s} {r:.3g}")
    if pin is None or ta is None:
        print("(pinocchio and/or toppra not installed: their figures are left out)")


if __name__ == "__main__":
    main()
