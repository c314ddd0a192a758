"""The README's toppra → gendyn switch, run: the same Panda problem (the first of
tests/reference/topp.json) at 1000 stages with collocation, by gendyn, and by toppra with
Pinocchio's inverse dynamics when they are installed; prints both durations and times.
`python/benches/speed.py` times these same two functions.

    python python/examples/toppra_switch.py
"""

import json
import time
from pathlib import Path

import numpy as np

import gendyn

REPO = Path(__file__).resolve().parents[2]


def reference_problem():
    """``(ss, waypoints, velocity limit, torque limit)`` of the toppra reference problem."""
    p = json.loads((REPO / "tests" / "reference" / "topp.json").read_text())["problems"][0]["problem"]
    return p["ss_waypoints"], np.array(p["waypoints"]), np.array(p["velocity_limit"]), np.array(p["torque_limit"])


def solve_with_gendyn(ss, waypoints, vlim, tlim, panda=None):
    """gendyn's solve at toppra's grid and discretisation: the ToppResult."""
    panda = panda or gendyn.robots.panda()
    return gendyn.topp.solve(
        panda, waypoints, ss=ss, velocity_limit=vlim, torque_limit=tlim,
        grid=1000, discretisation="collocation", fixed_grid=True,
    )


def solve_with_toppra(ss, waypoints, vlim, tlim, model=None):
    """toppra's TOPPRA with Pinocchio's RNEA (``model``: a Pinocchio Panda, or None to build
    one): the trajectory's duration."""
    import pinocchio as pin
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as tc

    model = model or pin.buildModelFromUrdf(str(REPO / "robots" / "urdf" / "panda.urdf"))
    data = model.createData()
    path = ta.SplineInterpolator(ss, waypoints)
    vel = tc.JointVelocityConstraint(np.vstack([-vlim, vlim]).T)
    tau = tc.JointTorqueConstraint(
        lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd),
        np.vstack([-tlim, tlim]).T,
        np.zeros(7),
        discretization_scheme=tc.DiscretizationType.Collocation,
    )
    grid = np.linspace(0, 1, 1001)
    instance = algo.TOPPRA([vel, tau], path, gridpoints=grid)
    # The parameterisation alone, as gendyn's solve (`compute_trajectory` would add the
    # output spline's construction); the duration under constant s̈ per stage, as toppra
    # stamps its grid points.
    _, sd, _, _ = instance.compute_parameterization(0.0, 0.0, return_data=True)
    return float(np.sum(np.diff(grid) / ((sd[:-1] + sd[1:]) / 2)))


def main():
    problem = reference_problem()
    start = time.perf_counter()
    r = solve_with_gendyn(*problem)
    t, q, qd, qdd = r.resample(1000.0)
    elapsed = (time.perf_counter() - start) * 1e3
    print(f"gendyn: {r.duration:.6f} s in {elapsed:.2f} ms ({len(t)} samples at 1 kHz)")
    try:
        import pinocchio  # noqa: F401
        import toppra  # noqa: F401
    except ImportError:
        print("toppra or pinocchio not installed: pip install toppra pin to compare")
        return
    start = time.perf_counter()
    duration = solve_with_toppra(*problem)
    print(f"toppra: {duration:.6f} s in {(time.perf_counter() - start) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
