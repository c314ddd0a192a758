"""Converged reference durations for a sweep of seeded random time-optimal problems: the
grid-convergence check of gendyn's TOPP (docs/theory.md §5, "Grid refinement").

Problems: the shipped Panda and UR5 alternately (robots/urdf/, inverse dynamics by
pinocchio.rnea), 2-12 waypoints uniform in the central 80 % of each joint's range at evenly
spaced knots on [0, 1], not-a-knot spline, velocity limits 0.5-5x and torque limits 0.3-1.5x
the URDF's (one factor per problem, drawn log-uniformly). Values are rounded to 6 decimals
before solving: the JSON defines the problem.

Each problem is solved with the toppra package (TOPPRA, seidel) at FINE stages with both
discretisations (at FINER where those differ by more than BRACKET_RTOL; `stages` says which). Interpolation enforces the bounds at both ends of every stage and converges
from above, collocation at the stage's start only and is typically below, so the pair brackets
the converged duration: the reference is the interpolation value and `bracket` their
difference (its uncertainty). toppra's own answers at 200 stages (collocation) and 1000
(interpolation) are kept for the comparison of fixed grids. A problem toppra finds infeasible
at the fine grid is kept with `feasible: false`.

Written to tests/reference/topp_sweep.json by generate.py (--only-topp-sweep); never edit the
JSON. Run time: about 10 minutes on two cores."""
import os
from multiprocessing import Pool
from importlib.metadata import version

import numpy as np
import pinocchio as pin
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

N_PROBLEMS = 1000
FINE = 4000
# Where the two discretisations at FINE differ by more than BRACKET_RTOL of the duration,
# both are solved again at FINER.
FINER = 16000
BRACKET_RTOL = 1e-3
ROBOTS = ["panda", "ur5"]
COL = constraint.DiscretizationType.Collocation
INT = constraint.DiscretizationType.Interpolation
_MODELS = {}


def model_of(root, robot):
    if robot not in _MODELS:
        model = pin.buildModelFromUrdf(f"{root}/robots/urdf/{robot}.urdf")
        _MODELS[robot] = (model, model.createData())
    return _MODELS[robot]


def toppra_duration(model, data, problem, stages, scheme):
    """toppra's duration on a uniform grid of `stages`, or None when it reports failure."""
    ss = np.array(problem["ss_waypoints"])
    path = ta.SplineInterpolator(ss, np.array(problem["waypoints"]))  # scipy CubicSpline, not-a-knot
    vmax, taumax = np.array(problem["velocity_limit"]), np.array(problem["torque_limit"])
    pc_vel = constraint.JointVelocityConstraint(np.vstack([-vmax, vmax]).T)
    pc_tau = constraint.JointTorqueConstraint(
        lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd),
        np.vstack([-taumax, taumax]).T, np.zeros(model.nv), discretization_scheme=scheme)
    grid = np.linspace(ss[0], ss[-1], stages + 1)
    inst = algo.TOPPRA([pc_vel, pc_tau], path, gridpoints=grid)
    sdd, sd, _, _ = inst.compute_parameterization(0.0, 0.0, return_data=True)
    if inst.problem_data.return_code != algo.ParameterizationReturnCode.Ok or sd is None:
        return None
    v = (sd[:-1] + sd[1:]) / 2
    if np.any(v <= 0):
        return None
    return float(np.sum(np.diff(grid) / v))


def make_problem(rng, root, index):
    robot = ROBOTS[index % len(ROBOTS)]
    model, _ = model_of(root, robot)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    k = int(rng.integers(2, 13))
    waypoints = lo + (hi - lo) * (0.1 + 0.8 * rng.random((k, model.nq)))
    velocity_scale = float(np.exp(rng.uniform(np.log(0.5), np.log(5.0))))
    torque_scale = float(np.exp(rng.uniform(np.log(0.3), np.log(1.5))))
    return {"index": index, "robot": robot,
            "velocity_scale": round(velocity_scale, 6), "torque_scale": round(torque_scale, 6),
            "problem": {"waypoints": np.round(waypoints, 6).tolist(),
                        "ss_waypoints": np.round(np.linspace(0.0, 1.0, k), 12).tolist(),
                        "spline": "not-a-knot",
                        "velocity_limit": np.round(model.velocityLimit * velocity_scale, 6).tolist(),
                        "torque_limit": np.round(model.effortLimit * torque_scale, 6).tolist()}}


def solve_entry(args):
    root, entry = args
    model, data = model_of(root, entry["robot"])
    p = entry["problem"]
    fine_int = toppra_duration(model, data, p, FINE, INT)
    fine_col = toppra_duration(model, data, p, FINE, COL)
    stages = FINE
    if fine_int is not None and (fine_col is None or abs(fine_int - fine_col) > BRACKET_RTOL * fine_int):
        fine_int = toppra_duration(model, data, p, FINER, INT)
        fine_col = toppra_duration(model, data, p, FINER, COL)
        stages = FINER
    out = dict(entry)
    out["feasible"] = fine_int is not None
    if fine_int is not None:
        out["stages"] = stages
        out["duration"] = fine_int
        out["bracket"] = None if fine_col is None else fine_int - fine_col
        out["toppra_collocation_200"] = toppra_duration(model, data, p, 200, COL)
        out["toppra_interpolation_1000"] = toppra_duration(model, data, p, 1000, INT)
    return out


def generate(root, seed, n_problems=N_PROBLEMS, processes=None):
    rng = np.random.default_rng(seed)
    entries = [make_problem(rng, root, i) for i in range(n_problems)]
    with Pool(processes or os.cpu_count()) as pool:
        problems = pool.map(solve_entry, [(root, e) for e in entries], chunksize=4)
    return {"generator": "tests/reference/generate.py (topp_sweep.py)",
            "versions": {"toppra": version("toppra"), "pin": pin.__version__,
                         "numpy": np.__version__},
            "seed": seed, "fine_stages": FINE, "finer_stages": FINER, "bracket_rtol": BRACKET_RTOL,
            "problem_generator": "numpy default_rng(seed); robot alternating panda, ur5; k = integers(2, 13) "
                                 "waypoints lo + (hi-lo)*(0.1+0.8*random((k, nq))) at linspace(0, 1, k); "
                                 "velocity and torque limits the URDF's times exp(uniform(log 0.5, log 5)) and "
                                 "exp(uniform(log 0.3, log 1.5)); values rounded to 6 decimals",
            "solver": "toppra.algorithm.TOPPRA (seidel), sd_start = sd_end = 0, uniform grids",
            "duration": "interpolation at `stages` (fine_stages, or finer_stages where the fine bracket exceeds "
                        "bracket_rtol); bracket = that minus collocation at `stages`; "
                        "sum_i (s_{i+1}-s_i) / ((sd_i+sd_{i+1})/2)",
            "problems": problems}
