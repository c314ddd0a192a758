"""gendyn.topp.solve against the committed toppra references (durations at the same grid
and discretisation), its default refined grid, resampling, and its errors."""

import json

import numpy as np
import pytest

import gendyn
from conftest import REFERENCE

TOPP = json.loads((REFERENCE / "topp.json").read_text())


def problem_args(p):
    return dict(
        ss=p["ss_waypoints"],
        velocity_limit=p.get("velocity_limit"),
        torque_limit=p.get("torque_limit"),
    )


@pytest.mark.filterwarnings("ignore:the path leaves joint")
@pytest.mark.parametrize("index", range(0, len(TOPP["problems"]), 4))
def test_fixed_grid_durations_match_toppra(index):
    """Like with like: toppra's collocation at its grid; both are exact for the same
    discrete problem, so they agree far below the 1e-4 the Python package promises."""
    case = TOPP["problems"][index]
    panda = gendyn.robots.panda()
    r = gendyn.topp.solve(
        panda,
        case["problem"]["waypoints"],
        grid=case["stages"],
        discretisation="collocation",
        fixed_grid=True,
        **problem_args(case["problem"]),
    )
    assert r.stages == case["stages"] and not r.converged and r.estimated_error is None
    assert abs(r.duration / case["duration_collocation"] - 1) <= 1e-4


def test_refined_solution_and_resampling():
    case = TOPP["problems"][0]
    panda = gendyn.robots.panda()
    waypoints = np.array(case["problem"]["waypoints"])
    r = gendyn.topp.solve(panda, waypoints, **problem_args(case["problem"]))
    assert r.method == "reach" and r.discretisation == "interpolation"
    assert r.converged and r.estimated_error <= 0.005 / 2
    # The toppra reference converged in its grid: within the tolerance of it.
    finest = case["refinement"][-1]["duration_collocation"]
    assert abs(r.duration / finest - 1) < 0.005
    n = r.stages
    assert r.grid.shape == (n + 1,) and r.sd.shape == (n + 1,) and r.sdd.shape == (n,)
    assert r.times.shape == (n + 1,) and r.times[-1] == pytest.approx(r.duration)
    assert r.sd[0] == 0 and r.sd[-1] == 0
    tau = r.torques
    assert tau.shape == (n + 1, 7)
    limit = np.array(case["problem"]["torque_limit"])
    assert (np.abs(tau) <= limit * (1 + 1e-9)).all()
    t, q, qd, qdd = r.resample(1000.0)
    assert t[0] == 0 and t[-1] == pytest.approx(r.duration)
    assert q.shape == (len(t), 7) and qd.shape == q.shape and qdd.shape == q.shape
    np.testing.assert_allclose(q[0], waypoints[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], waypoints[-1], atol=1e-9)
    # The resampled motion is realisable: RNEA along it stays within the limits (up to
    # the interpolation between grid points).
    torques = panda.rnea_batch(q, qd, qdd)
    assert (np.abs(torques) <= limit * 1.02).all()
    # Velocity limits hold.
    vlim = np.array(case["problem"]["velocity_limit"])
    assert (np.abs(qd) <= vlim * 1.001).all()


def test_integrate_and_defaults_from_the_urdf():
    panda = gendyn.robots.panda()
    waypoints = [[0, 0, 0, -1, 0, 1, 0], [0.5, -0.3, 0.2, -1.5, 0.1, 1.2, 0.3], [1, 0.2, -0.2, -2, 0.3, 1.8, -0.4]]
    reach = gendyn.topp.solve(panda, waypoints)
    integrate = gendyn.topp.solve(panda, waypoints, method="integrate")
    assert integrate.method == "integrate"
    assert integrate.duration == pytest.approx(reach.duration, rel=0.01)
    # The URDF's limits are the defaults: passing them changes nothing.
    explicit = gendyn.topp.solve(
        panda, waypoints, velocity_limit=panda.velocity_limit, torque_limit=panda.effort_limit
    )
    assert explicit.duration == reach.duration
    # Tighter torques, longer motion.
    slower = gendyn.topp.solve(panda, waypoints, torque_limit=panda.effort_limit / 2)
    assert slower.duration > reach.duration


def test_errors():
    panda = gendyn.robots.panda()
    w = np.tile([0.0, 0, 0, -1, 0, 1, 0], (3, 1))
    w[1, 0], w[2, 0] = 0.5, 1.0
    with pytest.raises(ValueError, match=r'"waypoints": need at least 2, got 1'):
        gendyn.topp.solve(panda, w[:1])
    with pytest.raises(ValueError, match=r"waypoints: expected shape \(N, 7\), got \(3, 6\)"):
        gendyn.topp.solve(panda, w[:, :6])
    with pytest.raises(ValueError, match=r'"velocity_limit": every value must be finite and > 0; \[2\] \(panda_joint3\) is 0'):
        gendyn.topp.solve(panda, w, velocity_limit=[1, 1, 0, 1, 1, 1, 1])
    with pytest.raises(ValueError, match=r"torque_limit: expected shape \(7,\)"):
        gendyn.topp.solve(panda, w, torque_limit=[1, 2])
    with pytest.raises(ValueError, match=r"ss: expected shape \(3,\)"):
        gendyn.topp.solve(panda, w, ss=[0, 1])
    with pytest.raises(ValueError, match="increasing"):
        gendyn.topp.solve(panda, w, ss=[0, 1, 0.5])
    with pytest.raises(ValueError, match="method: `fast` is not reach or integrate"):
        gendyn.topp.solve(panda, w, method="fast")
    with pytest.raises(ValueError, match="discretisation: `x` is not interpolation or collocation"):
        gendyn.topp.solve(panda, w, discretisation="x")
    with pytest.raises(ValueError, match=r"grid: the number of stages must be in \[1, 1000000\], got 0"):
        gendyn.topp.solve(panda, w, grid=0)
    with pytest.raises(ValueError, match="tolerance must be in"):
        gendyn.topp.solve(panda, w, tolerance=float("nan"))
    with pytest.raises(ValueError, match=r'"spline": `cubic` is not one of'):
        gendyn.topp.solve(panda, w, spline="cubic")
    with pytest.raises(ValueError, match="vector space"):
        gendyn.topp.solve(gendyn.robots.solo12(), np.zeros((2, 18)))
    with pytest.raises(ValueError, match="argument|non-finite|finite"):
        gendyn.topp.solve(panda, np.full((3, 7), np.nan))
    r = gendyn.topp.solve(panda, w, fixed_grid=True, grid=50)
    for rate in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="rate must be"):
            r.resample(rate)
    with pytest.raises(ValueError, match="at most 1e8"):
        r.resample(1e12)


def test_infeasible_problems_raise_with_the_place_and_the_bound():
    panda = gendyn.robots.panda()
    # Holding the arm stretched out needs more than 1 N·m at the shoulder: no motion
    # starts.
    w = np.zeros((2, 7))
    w[0, 1] = w[1, 1] = 1.2
    w[1, 0] = 1.0
    with pytest.raises(gendyn.InfeasibleError) as e:
        gendyn.topp.solve(panda, w, torque_limit=np.ones(7))
    assert isinstance(e.value, ValueError)
    assert "infeasible at s = " in str(e.value)
    assert "panda_joint" in str(e.value)
    assert 0.0 <= e.value.s <= 1.0


def test_the_readme_example_runs():
    import subprocess
    import sys

    from conftest import REPO

    out = subprocess.run(
        [sys.executable, str(REPO / "python" / "examples" / "toppra_switch.py")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert out.startswith("gendyn: "), out
    duration = float(out.split()[1])
    assert abs(duration / TOPP["problems"][0]["duration_collocation"] - 1) <= 1e-4, out


def test_a_path_ending_where_gravity_beats_the_torques_names_the_joint():
    panda = gendyn.robots.panda()
    w = [[0, 0, 0, -1, 0, 1, 0], [0.5, -0.3, 0.2, -1.5, 0.1, 1.2, 0.3], [1, 0.2, -0.2, -2, 0.3, 1.8, -0.4]]
    with pytest.raises(gendyn.InfeasibleError, match=r'the path ends at rest, but holding the robot at rest there needs .* at joint "panda_joint2"') as e:
        gendyn.topp.solve(panda, w, torque_limit=panda.effort_limit / 3)
    assert e.value.s == 1.0
