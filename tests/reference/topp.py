"""Reference durations for gendyn's time-optimal path parameterisation: the toppra
package (TOPPRA, default seidel LP solver, collocation) on the shipped Panda
(robots/urdf/panda.urdf, inverse dynamics by pinocchio.rnea), joint velocity and torque
limits, on seeded random 5-waypoint not-a-knot spline paths.

Each problem is stored in the format `gendyn topp --problem` reads (waypoints in the robot's
coordinate order, which for the Panda chain is Pinocchio's), with toppra's duration at 1000
stages for collocation and interpolation, and for the first seed a grid-refinement series and
the ṡ profile. Written to tests/reference/topp.json by generate.py; never edit the JSON."""
import numpy as np
import pinocchio as pin
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint
from importlib.metadata import version

N_PROBLEMS = 20
STAGES = 1000
REFINEMENT = [100, 250, 500, 1000, 2000, 4000]
# "urdf": the URDF's velocity and torque limits (velocity-dominated on these paths);
# "vel_x5": five times the velocity limits, so the torque limits bind.
VARIANTS = {"urdf": 1.0, "vel_x5": 5.0}


def toppra_solve(model, data, ss, waypoints, vmax, taumax, stages, scheme):
    path = ta.SplineInterpolator(ss, waypoints)  # scipy CubicSpline, not-a-knot
    pc_vel = constraint.JointVelocityConstraint(np.vstack([-vmax, vmax]).T)
    pc_tau = constraint.JointTorqueConstraint(
        lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd),
        np.vstack([-taumax, taumax]).T, np.zeros(model.nv), discretization_scheme=scheme)
    grid = np.linspace(0.0, 1.0, stages + 1)
    inst = algo.TOPPRA([pc_vel, pc_tau], path, gridpoints=grid)
    sdd, sd, _, _ = inst.compute_parameterization(0.0, 0.0, return_data=True)
    assert inst.problem_data.return_code == algo.ParameterizationReturnCode.Ok
    # Grid-point times under constant s̈ per stage, as toppra's ParametrizeSpline stamps them.
    duration = float(np.sum(np.diff(grid) / ((sd[:-1] + sd[1:]) / 2)))
    return duration, sd


def generate(root, seed):
    model = pin.buildModelFromUrdf(f"{root}/robots/urdf/panda.urdf")
    data = model.createData()
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    vmax, taumax = model.velocityLimit.copy(), model.effortLimit.copy()
    rng = np.random.default_rng(seed)
    ss = np.linspace(0.0, 1.0, 5)
    col, interp = constraint.DiscretizationType.Collocation, constraint.DiscretizationType.Interpolation
    problems = []
    for k in range(N_PROBLEMS):
        waypoints = lo + (hi - lo) * (0.1 + 0.8 * rng.random((5, model.nq)))
        for variant, scale in VARIANTS.items():
            problem = {"waypoints": waypoints.tolist(), "ss_waypoints": ss.tolist(),
                       "spline": "not-a-knot", "velocity_limit": (vmax * scale).tolist(),
                       "torque_limit": taumax.tolist()}
            d_col, sd = toppra_solve(model, data, ss, waypoints, vmax * scale, taumax, STAGES, col)
            d_int, _ = toppra_solve(model, data, ss, waypoints, vmax * scale, taumax, STAGES, interp)
            entry = {"index": k, "variant": variant, "problem": problem, "stages": STAGES,
                     "duration_collocation": d_col, "duration_interpolation": d_int}
            if k == 0:
                entry["refinement"] = [
                    {"stages": n, "duration_collocation":
                     toppra_solve(model, data, ss, waypoints, vmax * scale, taumax, n, col)[0]}
                    for n in REFINEMENT]
                entry["sd_collocation"] = sd.tolist()
            problems.append(entry)
    return {"generator": "tests/reference/generate.py (topp.py)",
            "versions": {"toppra": version("toppra"), "pin": pin.__version__,
                         "numpy": np.__version__},
            "seed": seed, "robot": "panda", "joint_names": list(model.names)[1:],
            "waypoint_generator": "numpy default_rng(seed): lo + (hi-lo)*(0.1+0.8*rng.random((5,7))) per problem",
            "solver": "toppra.algorithm.TOPPRA (seidel), sd_start = sd_end = 0, gridpoints linspace(0,1,stages+1)",
            "duration": "sum_i (s_{i+1}-s_i) / ((sd_i+sd_{i+1})/2)",
            "variants": {"urdf": "URDF velocity and torque limits",
                         "vel_x5": "5x URDF velocity limits, URDF torque limits"},
            "problems": problems}
