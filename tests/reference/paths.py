"""Reference values for gendyn's cubic-spline paths: scipy.interpolate.CubicSpline (the
interpolator toppra's SplineInterpolator uses) on seeded random waypoints, for the end
conditions not-a-knot (scipy's default), natural and clamped, with 2 to 7 waypoints.
Written to tests/reference/paths.json by generate.py; never edit the JSON by hand."""
import numpy as np
import scipy
from scipy.interpolate import CubicSpline


def generate(seed):
    rng = np.random.default_rng(seed)
    cases = []
    for k in [2, 3, 4, 5, 7]:
        for bc in ["not-a-knot", "natural", "clamped"]:
            for _ in range(3):
                dof = int(rng.integers(1, 8))
                ss = np.sort(rng.uniform(0.0, 1.0, k))
                ss[0], ss[-1] = 0.0, 1.0
                ss = np.unique(ss)
                if len(ss) < k:
                    continue
                way = rng.uniform(-2.0, 2.0, (k, dof))
                if bc == "clamped":
                    start, end = rng.uniform(-1, 1, dof), rng.uniform(-1, 1, dof)
                    spline = CubicSpline(ss, way, bc_type=((1, start), (1, end)))
                    ends = {"start": start.tolist(), "end": end.tolist()}
                else:
                    spline = CubicSpline(ss, way, bc_type=bc)
                    ends = None
                s = np.concatenate([np.linspace(0.0, 1.0, 23), ss, [-0.1, 1.1]])
                cases.append({
                    "bc": bc, "ss": ss.tolist(), "waypoints": way.tolist(), "ends": ends,
                    "s": s.tolist(), "q": spline(s).tolist(), "dq": spline(s, 1).tolist(),
                    "ddq": spline(s, 2).tolist(),
                })
    return {"generator": "tests/reference/generate.py (paths.py)",
            "versions": {"scipy": scipy.__version__, "numpy": np.__version__},
            "seed": seed, "note": "q/dq/ddq[i][j]: sample i, coordinate j; s includes knots and two extrapolated points",
            "cases": cases}
