"""Side by side with the peers' own Python packages where they are installed: Pinocchio's
bindings (``pin``) for the dynamics and Jacobians, toppra for TOPP durations. Skipped, and
said so, where a peer is missing (CI checks against the committed reference data instead)."""

import numpy as np
import pytest

import gendyn
from conftest import REPO, deviation

pin = pytest.importorskip("pinocchio", reason="Pinocchio's Python bindings (pip install pin) are not installed")


def pin_model(name, floating=False):
    path = str(REPO / "robots" / "urdf" / f"{name}.urdf")
    if floating:
        return pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    return pin.buildModelFromUrdf(path)


@pytest.mark.parametrize("name", ["panda", "ur5", "iiwa14"])
def test_fixed_base_robots_agree_with_pinocchio(name):
    ours = gendyn.robots.by_name(name)
    model = pin_model(name)
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    perm = [ours.joint_names.index(n) for n in names]  # pin index -> ours
    rng = np.random.default_rng(3)
    for _ in range(20):
        qp = pin.randomConfiguration(model)
        vp, ap = rng.uniform(-2, 2, model.nv), rng.uniform(-2, 2, model.nv)
        q, v, a = (np.zeros(ours.nq) for _ in range(3))
        q[perm], v[perm], a[perm] = qp, vp, ap
        back = lambda x: np.asarray(x)[perm]
        assert deviation(back(ours.rnea(q, v, a)), pin.rnea(model, data, qp, vp, ap)) <= 1e-10
        m = pin.crba(model, data, qp)
        m = np.triu(m) + np.triu(m, 1).T
        assert deviation(ours.mass_matrix(q)[np.ix_(perm, perm)], m) <= 1e-10
        tau = rng.uniform(-5, 5, model.nv)
        t = np.zeros(ours.nv)
        t[perm] = tau
        assert deviation(back(ours.aba(q, v, t)), pin.aba(model, data, qp, vp, tau)) <= 1e-8
        assert deviation(back(ours.gravity(q)), pin.computeGeneralizedGravity(model, data, qp)) <= 1e-10
        frame = model.frames[model.nframes - 1].name
        fid = model.getFrameId(frame)
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        for ours_frame, ref in [("world", pin.WORLD), ("local", pin.LOCAL), ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED)]:
            j = pin.getFrameJacobian(model, data, fid, ref)
            assert deviation(ours.jacobian(q, frame, frame=ours_frame)[:, perm], j) <= 1e-10
        assert deviation(ours.frame_placement(q, frame), data.oMf[fid].homogeneous) <= 1e-10


def test_solo12_agrees_with_pinocchio():
    ours = gendyn.robots.solo12()
    model = pin_model("solo12", floating=True)
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    assert names[1:] == ours.joint_names[1:] or sorted(names[1:]) == sorted(ours.joint_names[1:])
    if names != ours.joint_names:
        pytest.skip("joint orders differ; tests/reference/floating covers the mapping")
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v, a = rng.uniform(-1, 1, model.nv), rng.uniform(-1, 1, model.nv)
        assert deviation(ours.rnea(q, v, a), pin.rnea(model, data, q, v, a)) <= 1e-10
        assert deviation(ours.aba(q, v, pin.rnea(model, data, q, v, a)), a) <= 1e-8


def test_topp_duration_matches_toppra_at_the_same_grid():
    """The README's example problem and a seeded one, both solved by toppra here."""
    pytest.importorskip("toppra", reason="toppra is not installed")
    import sys

    sys.path.insert(0, str(REPO / "python" / "examples"))
    import toppra_switch

    panda = gendyn.robots.panda()
    rng = np.random.default_rng(20261221)
    lo, hi = panda.lower_position_limit, panda.upper_position_limit
    seeded = (np.linspace(0, 1, 5), lo + (hi - lo) * (0.1 + 0.8 * rng.random((5, 7))), panda.velocity_limit, panda.effort_limit)
    for problem in (toppra_switch.reference_problem(), seeded):
        ours = toppra_switch.solve_with_gendyn(*problem).duration
        theirs = toppra_switch.solve_with_toppra(*problem)
        assert abs(ours / theirs - 1) <= 1e-4
