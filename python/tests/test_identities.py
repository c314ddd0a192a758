"""Identities that need no reference data: M symmetric positive-definite, ABA ∘ RNEA = I,
h = RNEA(q, v, 0), g = RNEA(q, 0, 0), energy, generated = generic on every shipped robot."""

import numpy as np
import pytest

import gendyn
from conftest import REPO

ROBOTS = gendyn.SHIPPED_ROBOTS


@pytest.mark.parametrize("name", ROBOTS)
def test_identities(name):
    model = gendyn.robots.by_name(name)
    rng = np.random.default_rng(5)
    for seed in range(5):
        q = model.random_configuration(seed)
        v = rng.uniform(-1, 1, model.nv)
        a = rng.uniform(-1, 1, model.nv)
        m = model.mass_matrix(q)
        np.testing.assert_allclose(m, m.T, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0
        tau = model.rnea(q, v, a)
        np.testing.assert_allclose(model.aba(q, v, tau), a, atol=1e-7 * max(1, np.abs(a).max()))
        np.testing.assert_allclose(model.nonlinear_effects(q, v), model.rnea(q, v, np.zeros(model.nv)), atol=1e-10)
        np.testing.assert_allclose(model.gravity(q), model.rnea(q, np.zeros(model.nv), np.zeros(model.nv)), atol=1e-10)
        np.testing.assert_allclose(m @ a + model.nonlinear_effects(q, v), tau, atol=1e-9)
        np.testing.assert_allclose(model.kinetic_energy(q, v), 0.5 * v @ m @ v, rtol=1e-10)


@pytest.mark.parametrize("name", ROBOTS)
def test_generated_equals_generic(name):
    generated = gendyn.robots.by_name(name)
    assert generated.is_generated
    urdf = {
        "dual_panda": None,
    }.get(name, REPO / "robots" / "urdf" / f"{name}.urdf")
    floating = generated.nq != generated.nv and name in ("solo12", "talos")
    generic = gendyn.Model.from_urdf(urdf, floating_base=floating)
    assert not generic.is_generated
    assert (generic.nq, generic.nv) == (generated.nq, generated.nv)
    assert generic.joint_names == generated.joint_names
    rng = np.random.default_rng(11)
    q = generated.random_configuration(2)
    v = rng.uniform(-1, 1, generated.nv)
    for f in ("mass_matrix", "gravity"):
        np.testing.assert_allclose(getattr(generated, f)(q), getattr(generic, f)(q), atol=1e-10)
    np.testing.assert_allclose(generated.nonlinear_effects(q, v), generic.nonlinear_effects(q, v), atol=1e-10)
    np.testing.assert_allclose(generated.center_of_mass(q), generic.center_of_mass(q), atol=1e-12)
    for link in ["panda_hand", "tool0", "iiwa_link_ee"]:
        try:
            expected = generic.jacobian(q, link)
        except ValueError:
            continue
        np.testing.assert_allclose(generated.jacobian(q, link), expected, atol=1e-12)
        np.testing.assert_allclose(generated.frame_placement(q, link), generic.frame_placement(q, link), atol=1e-12)


def test_shipped_robot_properties():
    panda = gendyn.robots.panda()
    assert (panda.nq, panda.nv, panda.name) == (7, 7, "panda")
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert panda.velocity_names == panda.joint_names
    np.testing.assert_array_equal(panda.effort_limit, [87, 87, 87, 87, 12, 12, 12])
    assert (panda.lower_position_limit < panda.upper_position_limit).all()
    solo = gendyn.robots.solo12()
    assert (solo.nq, solo.nv) == (19, 18)
    assert solo.joint_names[0] == "root_joint"
    assert solo.velocity_names[:6] == ["root_joint"] * 6
    np.testing.assert_array_equal(solo.neutral()[:7], [0, 0, 0, 0, 0, 0, 1])
    assert np.isinf(solo.lower_position_limit[:7]).all()
    assert sorted(gendyn.robots.names()) == sorted(gendyn.SHIPPED_ROBOTS)
    assert "generated kernels" in repr(panda)
