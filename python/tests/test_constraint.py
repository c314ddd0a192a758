"""gendyn.Constraint (the interpreter) against independent evaluations through the model's
kinematics, and gendyn.Tracker's torque: the forward dynamics of that torque satisfy
A q̈ = b, and the PD posture / Baumgarte options behave as documented."""

import numpy as np
import pytest

import gendyn

HAND = "panda_hand_tcp"
CIRCLE = """
    let p = position("panda_hand_tcp");
    let r = param("radius");
    let w = param("omega");
    [
        p.x - (param("cx") + r * cos(w * t)),
        p.y - (param("cy") + r * sin(w * t)),
        p.z - param("cz"),
    ]"""


def state(model, seed):
    rng = np.random.default_rng(seed)
    return model.random_configuration(seed), rng.uniform(-1, 1, model.nv)


def test_terms_match_the_kinematics():
    panda = gendyn.robots.panda()
    c = gendyn.Constraint(panda, 'position("panda_hand_tcp").z - param("z0")')
    assert (c.rows, c.holonomic_rows, c.parameters, c.references) == (1, 1, ["z0"], [])
    for seed in range(4):
        q, v = state(panda, seed)
        terms = c.evaluate(q, v, params={"z0": 0.4})
        j = panda.jacobian(q, HAND, frame="local_world_aligned")
        z = panda.frame_placement(q, HAND)[2, 3]
        np.testing.assert_allclose(terms.A, j[2:3], atol=1e-12)
        np.testing.assert_allclose(terms.phi, [z - 0.4], atol=1e-12)
        np.testing.assert_allclose(terms.phi_dot, j[2] @ v, atol=1e-12)
        # b = −J̇q̇ (z row): by central differences of J along the motion.
        e = 1e-6
        jdot = (
            panda.jacobian(q + e * v, HAND, frame="local_world_aligned")
            - panda.jacobian(q - e * v, HAND, frame="local_world_aligned")
        ) / (2 * e)
        np.testing.assert_allclose(terms.b, [-(jdot[2] @ v)], atol=1e-6)
        assert terms.psi.shape == (0,)
        # A sequence in the set's order is the same as the dict.
        np.testing.assert_array_equal(c.evaluate(q, v, params=[0.4]).b, terms.b)


def test_time_and_references():
    panda = gendyn.robots.panda()
    circle = gendyn.Constraint(panda, CIRCLE, name="circle")
    params = dict(radius=0.1, omega=2.0, cx=0.4, cy=0.0, cz=0.5)
    q, v = state(panda, 1)
    p = panda.frame_placement(q, HAND)[:3, 3]
    t = 0.3
    terms = circle.evaluate(q, v, t=t, params=params)
    expected = p - [0.4 + 0.1 * np.cos(2 * t), 0.1 * np.sin(2 * t), 0.5]
    np.testing.assert_allclose(terms.phi, expected, atol=1e-12)
    follow = gendyn.Constraint(
        panda, '[position("panda_hand_tcp").x - reference("x", 0)]', name="follow"
    )
    assert follow.references == ["x[0]"]
    a = follow.evaluate(q, v, reference=[0.2], reference_d=[0.5], reference_dd=[3.0])
    np.testing.assert_allclose(a.phi, [p[0] - 0.2], atol=1e-12)
    b = follow.evaluate(q, v, reference=[0.2], reference_d=[0.5], reference_dd=[0.0])
    np.testing.assert_allclose(b.b - a.b, [-3.0], atol=1e-12)  # b carries + r̈


def test_constraint_errors():
    panda = gendyn.robots.panda()
    with pytest.raises(ValueError, match="link"):
        gendyn.Constraint(panda, 'position("no_such_link").z')
    with pytest.raises(ValueError, match="line 1"):
        gendyn.Constraint(panda, 'position("panda_hand").z +')
    c = gendyn.Constraint(panda, CIRCLE)
    q, v = state(panda, 0)
    with pytest.raises(ValueError, match="params: the constraint has parameters radius, omega"):
        c.evaluate(q, v)
    with pytest.raises(ValueError, match="has no parameter `r`"):
        c.evaluate(q, v, params={"r": 1})
    with pytest.raises(ValueError, match="`cz` is not given"):
        c.evaluate(q, v, params=dict(radius=0.1, omega=2.0, cx=0.4, cy=0.0))
    with pytest.raises(ValueError, match="not finite"):
        c.evaluate(q, v, params=dict(radius=np.nan, omega=2.0, cx=0.4, cy=0.0, cz=0.5))
    with pytest.raises(ValueError, match=r"params: expected shape \(5,\)"):
        c.evaluate(q, v, params=[1, 2])
    with pytest.raises(ValueError, match=r"v: expected shape \(7,\)"):
        c.evaluate(q, np.zeros(3), params=[0.1, 2, 0.4, 0, 0.5])
    with pytest.raises(ValueError, match="t: must be finite"):
        c.evaluate(q, v, t=np.inf, params=[0.1, 2, 0.4, 0, 0.5])


@pytest.mark.parametrize("make", [gendyn.robots.panda, lambda: gendyn.Model.from_urdf(
    __import__("conftest").REPO / "robots" / "urdf" / "panda.urdf")])
def test_tracker_torque_realises_the_constraint(make):
    panda = make()
    circle = gendyn.Constraint(panda, CIRCLE)
    params = dict(radius=0.1, omega=2.0, cx=0.4, cy=0.0, cz=0.5)
    for options in [dict(), dict(baumgarte=20.0), dict(posture=None), dict(posture=panda.neutral(), compensate_null_space=True)]:
        tracker = gendyn.Tracker(panda, circle, **options)
        for seed in range(3):
            q, v = state(panda, seed)
            tau = tracker.control(q, v, t=0.1, params=params)
            qdd = panda.aba(q, v, tau)
            np.testing.assert_allclose(qdd, tracker.acceleration, atol=1e-7)
            terms = tracker.terms
            rhs = terms.b
            if options.get("baumgarte"):
                w = options["baumgarte"]
                rhs = rhs - 2 * w * terms.phi_dot - w * w * terms.phi
            np.testing.assert_allclose(terms.A @ qdd, rhs, atol=1e-7)
            assert np.abs(tracker.residual).max() < 1e-9 and tracker.rank == 3


def test_posture_none_is_the_minimal_law_and_differs_from_damping():
    panda = gendyn.robots.panda()
    circle = gendyn.Constraint(panda, CIRCLE)
    params = [0.1, 2.0, 0.4, 0.0, 0.5]
    q, v = state(panda, 2)
    minimal = gendyn.Tracker(panda, circle, posture=None).control(q, v, params=params)
    damped = gendyn.Tracker(panda, circle).control(q, v, params=params)
    assert np.abs(minimal - damped).max() > 1e-6
    # The minimal law's torque is the M⁻¹-weighted least-norm one among those realising the
    # rows: any other, the minimal one plus a null-space torque, is no smaller in that norm.
    m_inv = np.linalg.inv(panda.mass_matrix(q))
    norm = lambda tau: tau @ m_inv @ tau
    assert norm(minimal) <= norm(damped) + 1e-12


def test_tracker_errors():
    panda = gendyn.robots.panda()
    circle = gendyn.Constraint(panda, CIRCLE)
    with pytest.raises(ValueError, match="derived on a model with nq = 7"):
        gendyn.Tracker(gendyn.robots.ur5(), circle)
    with pytest.raises(TypeError):
        gendyn.Tracker(panda, circle, posture=3)
    with pytest.raises(ValueError, match="posture: `stiff` is not"):
        gendyn.Tracker(panda, circle, posture="stiff")
    with pytest.raises(ValueError, match=r"posture: expected shape \(7,\)"):
        gendyn.Tracker(panda, circle, posture=[0.0] * 3)
    with pytest.raises(ValueError, match="baumgarte"):
        gendyn.Tracker(panda, circle, baumgarte=-1.0)
    tracker = gendyn.Tracker(panda, circle)
    with pytest.raises(ValueError, match="non-finite"):
        tracker.control(np.full(7, np.nan), np.zeros(7), params=[0.1, 2, 0.4, 0, 0.5])
