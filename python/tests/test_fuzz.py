"""Seeded random arguments to every public call: each ends in a result of the documented
shape and finite values, or in ValueError / TypeError with a message. A Rust panic would
surface as pyo3's PanicException (a BaseException), a crash would end the interpreter:
either fails this test."""

import numpy as np
import pytest

import gendyn

GOOD = (ValueError, TypeError)


def candidates(rng, n, valid=None):
    """An argument that is sometimes right and often wrong (``valid``: a right one, for
    configurations with quaternions)."""
    kind = rng.integers(0, 14)
    if kind == 0:
        return rng.uniform(-3, 3, n) if valid is None else valid(int(rng.integers(0, 1000)))
    if kind == 1:
        return rng.uniform(-3, 3, int(rng.integers(0, 2 * n + 2)))
    if kind == 2:
        return rng.uniform(-3, 3, (n, 1))
    if kind == 3:
        x = rng.uniform(-3, 3, n)
        x[rng.integers(0, n)] = rng.choice([np.nan, np.inf, -np.inf])
        return x
    if kind == 4:
        return rng.uniform(-1, 1, n) * 10.0 ** rng.integers(100, 300)
    if kind == 5:
        return list(rng.integers(-3, 3, n))
    if kind == 6:
        return rng.uniform(-3, 3, n).astype(rng.choice(["f4", "i4", "u1", "c16", "?", ">f8", "U3", "O"]))
    if kind == 7:
        return rng.uniform(-3, 3, 2 * n)[::2]
    if kind == 8:
        return None
    if kind == 9:
        return "q" * n
    if kind == 10:
        return [[0.0] * n]
    if kind == 11:
        return object()
    if kind == 12:
        return float(rng.uniform())
    return np.zeros(0)


@pytest.mark.parametrize("name", ["panda", "solo12", "planar2"])
def test_random_arguments_end_in_results_or_clear_errors(name):
    model = gendyn.robots.by_name(name)
    nq, nv = model.nq, model.nv
    q = model.random_configuration
    links = ["panda_hand", "base_link", "FL_FOOT", "link2", "nope", ""]
    rng = np.random.default_rng(20261221)
    calls = [
        ("mass_matrix", lambda: model.mass_matrix(candidates(rng, nq, q)), (nv, nv)),
        ("rnea", lambda: model.rnea(candidates(rng, nq, q), candidates(rng, nv), candidates(rng, nv)), (nv,)),
        ("nonlinear_effects", lambda: model.nonlinear_effects(candidates(rng, nq, q), candidates(rng, nv)), (nv,)),
        ("gravity", lambda: model.gravity(candidates(rng, nq, q)), (nv,)),
        ("aba", lambda: model.aba(candidates(rng, nq, q), candidates(rng, nv), candidates(rng, nv)), (nv,)),
        ("coriolis", lambda: model.coriolis(candidates(rng, nq, q), candidates(rng, nv)), (nv, nv)),
        ("frame_placement", lambda: model.frame_placement(candidates(rng, nq, q), rng.choice(links)), (4, 4)),
        ("jacobian", lambda: model.jacobian(candidates(rng, nq, q), rng.choice(links), frame=rng.choice(["world", "local", "x"])), (6, nv)),
        ("center_of_mass", lambda: model.center_of_mass(candidates(rng, nq, q)), (3,)),
        ("rnea_batch", lambda: model.rnea_batch(*(np.tile(candidates(rng, k, v), (3, 1)) for k, v in ((nq, q), (nv, None), (nv, None)))), (3, nv)),
        ("gravity out", lambda: model.gravity(candidates(rng, nq, q), out=candidates(rng, nv)), (nv,)),
    ]
    outcomes = {"ok": 0, "error": 0}
    for _ in range(300):
        for what, call, shape in calls:
            try:
                result = call()
            except GOOD as e:
                assert str(e), what
                outcomes["error"] += 1
                continue
            assert result.shape == shape, what
            assert np.isfinite(result).all(), what
            outcomes["ok"] += 1
    assert outcomes["ok"] > 100 and outcomes["error"] > 100, outcomes


def test_random_topp_problems_end_in_results_or_clear_errors():
    panda = gendyn.robots.panda()
    rng = np.random.default_rng(7)
    lo, hi = panda.lower_position_limit, panda.upper_position_limit
    outcomes = {"ok": 0, "error": 0}
    for _ in range(60):
        k = int(rng.integers(1, 6))
        waypoints = lo + (hi - lo) * rng.uniform(0.1, 0.9, (k, 7))
        if rng.random() < 0.2:
            waypoints[rng.integers(0, k), rng.integers(0, 7)] = rng.choice([np.nan, 1e300])
        kwargs = {}
        if rng.random() < 0.5:
            kwargs["torque_limit"] = panda.effort_limit * 10.0 ** rng.uniform(-2, 0.5)
        if rng.random() < 0.3:
            kwargs["velocity_limit"] = candidates(rng, 7)
        if rng.random() < 0.3:
            kwargs["ss"] = np.sort(rng.uniform(0, 1, k)) if rng.random() < 0.7 else rng.uniform(0, 1, k)
        kwargs["grid"] = int(rng.choice([1, 2, 50, 300]))
        kwargs["fixed_grid"] = bool(rng.random() < 0.5)
        kwargs["method"] = str(rng.choice(["reach", "integrate"]))
        try:
            r = gendyn.topp.solve(panda, waypoints, **kwargs)
        except GOOD as e:
            assert str(e)
            outcomes["error"] += 1
            continue
        assert np.isfinite(r.duration) and r.duration > 0
        assert np.isfinite(r.sd).all() and np.isfinite(r.torques).all()
        outcomes["ok"] += 1
    assert outcomes["ok"] > 5 and outcomes["error"] > 5, outcomes
