"""Every shipped robot from Python against the committed Pinocchio/CasADi reference data:
M, h, g, RNEA, ABA, C, the RNEA derivatives, placements and Jacobians, through the
generated kernels (``gendyn.robots``) and the generic model (``Model.from_urdf``)."""

import numpy as np
import pytest

import gendyn
from conftest import FIXED_BASE, REPO, Permutation, deviation, load_reference

TOL = 1e-10


def models(name):
    generated = gendyn.robots.by_name(name)
    reference = load_reference(name)
    urdf = REPO / reference["urdf"]
    generic = gendyn.Model.from_urdf(urdf, floating_base=reference.get("root") == "free-flyer")
    return reference, [generated, generic]


@pytest.mark.parametrize("name", FIXED_BASE + ["solo12", "talos"])
def test_dynamics_match_reference(name):
    reference, both = models(name)
    for model in both:
        perm = Permutation(model, reference)
        for k, s in enumerate(reference["states"]):
            q, qd = perm.vector_q(s["q"]), perm.vector(s["qd"])
            qdd, tau_in = perm.vector(s["qdd"]), perm.vector(s["tau_in"])
            where = f"{model!r} state {k}"
            assert deviation(model.mass_matrix(q), perm.matrix(s["M"])) <= TOL, where
            assert deviation(model.nonlinear_effects(q, qd), perm.vector(s["h"])) <= TOL, where
            assert deviation(model.gravity(q), perm.vector(s["g"])) <= TOL, where
            assert deviation(model.rnea(q, qd, qdd), perm.vector(s["tau"])) <= TOL, where
            assert deviation(model.aba(q, qd, tau_in), perm.vector(s["aba"])) <= 1e-8, where
            dq, dv, da = model.rnea_derivatives(q, qd, qdd)
            assert deviation(dq, perm.matrix(s["dtau_dq"])) <= 1e-9, where
            assert deviation(dv, perm.matrix(s["dtau_dqd"])) <= 1e-9, where
            assert deviation(da, perm.matrix(s["M"])) <= TOL, where
            ddq_dq, ddq_dv, ddq_dtau = model.aba_derivatives(q, qd, tau_in)
            assert deviation(ddq_dq, perm.matrix(s["daba_dq"])) <= 1e-8, where
            assert deviation(ddq_dv, perm.matrix(s["daba_dqd"])) <= 1e-8, where
            assert deviation(ddq_dtau, perm.matrix(s["daba_dtau"])) <= 1e-8, where
            if "C" in s:
                assert deviation(model.coriolis(q, qd), perm.matrix(s["C"])) <= TOL, where


@pytest.mark.parametrize("name", FIXED_BASE)
def test_kinematics_match_reference(name):
    reference, both = models(name)
    for model in both:
        perm = Permutation(model, reference)
        for k, s in enumerate(reference["states"][:3]):
            q = perm.vector_q(s["q"])
            for link in reference["links"]:
                where = f"{model!r} state {k} link {link}"
                placement = s["placements"][link]
                h = model.frame_placement(q, link)
                assert deviation(h[:3, :3], placement["rotation"]) <= TOL, where
                assert deviation(h[:3, 3], placement["translation"]) <= TOL, where
                np.testing.assert_array_equal(h[3], [0, 0, 0, 1])
                for frame in ["LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED"]:
                    j = model.jacobian(q, link, frame=frame.lower())
                    expected = perm.columns(s["jacobians"][link][frame])
                    assert deviation(j, expected) <= TOL, f"{where} {frame}"


def test_coriolis_is_the_christoffel_form():
    """dM/dt = C + Cᵀ along q̇ (a closed identity, no reference data), by central
    differences of M."""
    model = gendyn.robots.panda()
    q, v = model.random_configuration(3), np.linspace(-1, 1, model.nv)
    c = model.coriolis(q, v)
    e = 1e-6
    m_dot = (model.mass_matrix(q + e * v) - model.mass_matrix(q - e * v)) / (2 * e)
    np.testing.assert_allclose(c + c.T, m_dot, atol=1e-7)
    np.testing.assert_allclose(c @ v + model.gravity(q), model.nonlinear_effects(q, v), atol=1e-12)


@pytest.mark.parametrize("name", ["solo12", "talos"])
def test_configuration_space_matches_reference(name):
    """integrate against Pinocchio's; difference inverts it; normalize gives unit
    quaternions that the dynamics then accept."""
    reference, both = models(name)
    for model in both:
        perm = Permutation(model, reference)
        for k, s in enumerate(reference["states"]):
            q, step = perm.vector_q(s["q"]), perm.vector(s["step"])
            q1 = model.integrate(q, step)
            assert deviation(q1, perm.vector_q(s["integrated"])) <= 1e-12, f"{model!r} state {k}"
            assert deviation(model.difference(q, q1), step) <= 1e-10, f"{model!r} state {k}"
        q = model.neutral()
        q[3:7] = [0.0, 0.0, 3.0, 4.0]
        with pytest.raises(ValueError, match="norm 5, not 1"):
            model.gravity(q)
        np.testing.assert_allclose(model.normalize(q)[3:7], [0, 0, 0.6, 0.8])
        model.gravity(model.normalize(q))
