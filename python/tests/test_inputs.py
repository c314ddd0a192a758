"""Bad input raises ValueError or TypeError with a message naming the argument; nothing
crashes the interpreter. Good input in any real dtype, as lists, or non-contiguous, gives
the same numbers as float64 arrays."""

import math

import numpy as np
import pytest

import gendyn


@pytest.fixture(params=["generated", "generic"])
def panda(request):
    if request.param == "generated":
        return gendyn.robots.panda()
    from conftest import REPO

    return gendyn.Model.from_urdf(REPO / "robots" / "urdf" / "panda.urdf")


Q = np.array([0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7])


def test_lists_integers_float32_and_views_are_converted(panda):
    expected = panda.mass_matrix(Q)
    np.testing.assert_array_equal(panda.mass_matrix(list(Q)), expected)
    np.testing.assert_array_equal(panda.mass_matrix(tuple(Q)), expected)
    ints = np.array([0, 1, 0, -2, 0, 1, 0])
    np.testing.assert_array_equal(panda.mass_matrix(ints), panda.mass_matrix(ints.astype(float)))
    f32 = Q.astype(np.float32)
    np.testing.assert_array_equal(panda.gravity(f32), panda.gravity(f32.astype(np.float64)))
    strided = np.zeros(14)
    strided[::2] = Q
    assert not strided[::2].flags.c_contiguous
    np.testing.assert_array_equal(panda.mass_matrix(strided[::2]), expected)
    reversed_view = Q[::-1][::-1]
    np.testing.assert_array_equal(panda.mass_matrix(reversed_view), expected)
    big_endian = Q.astype(">f8")
    np.testing.assert_array_equal(panda.mass_matrix(big_endian), expected)
    readonly = Q.copy()
    readonly.setflags(write=False)
    np.testing.assert_array_equal(panda.mass_matrix(readonly), expected)


@pytest.mark.parametrize(
    "bad, error, words",
    [
        (np.zeros(3), ValueError, "q: expected shape (7,), got (3,)"),
        (np.zeros((7, 1)), ValueError, "q: expected shape (7,), got (7, 1)"),
        (np.zeros((1, 7)), ValueError, "got (1, 7)"),
        (np.float64(1.0), ValueError, "got ()"),
        ([], ValueError, "got (0,)"),
        (np.zeros(7, dtype=complex), TypeError, "dtype complex128"),
        (["a"] * 7, TypeError, "expected real numbers"),
        (np.array([None] * 7), TypeError, "dtype object"),
        ([[1, 2], [3]], TypeError, "q:"),
        (object(), TypeError, "q:"),
        (None, TypeError, "q:"),
        (np.full(7, np.nan), ValueError, "argument `q` has a non-finite entry at index 0"),
        (np.array([0, 0, 0, np.inf, 0, 0, 0]), ValueError, "non-finite entry at index 3"),
    ],
)
def test_bad_configurations(panda, bad, error, words):
    for call in (
        lambda: panda.mass_matrix(bad),
        lambda: panda.gravity(bad),
        lambda: panda.rnea(bad, np.zeros(7), np.zeros(7)),
        lambda: panda.frame_placement(bad, "panda_hand"),
        lambda: panda.jacobian(bad, "panda_hand"),
        lambda: panda.rnea_derivatives(bad, np.zeros(7), np.zeros(7)),
    ):
        with pytest.raises(error) as e:
            call()
        assert words in str(e.value), str(e.value)


def test_each_argument_is_named(panda):
    z = np.zeros(7)
    with pytest.raises(ValueError, match=r"^v: expected shape \(7,\)"):
        panda.rnea(z, np.zeros(6), z)
    with pytest.raises(ValueError, match=r"^a: expected shape"):
        panda.rnea(z, z, np.zeros(8))
    with pytest.raises(ValueError, match=r"^tau: expected shape"):
        panda.aba(z, z, np.zeros(2))
    with pytest.raises(ValueError, match="argument `qd` has a non-finite entry at index 2"):
        panda.rnea(z, [0, 0, math.nan, 0, 0, 0, 0], z)
    with pytest.raises(ValueError, match="unknown link `no_such_link`"):
        panda.frame_placement(z, "no_such_link")
    with pytest.raises(ValueError, match="unknown link"):
        panda.jacobian(z, "no_such_link", frame="local")
    with pytest.raises(ValueError, match="frame: `body` is not one of world, local"):
        panda.jacobian(z, "panda_hand", frame="body")


def test_results_that_overflow_are_errors_not_infinities(panda):
    with pytest.raises(ValueError, match="not finite"):
        panda.nonlinear_effects(np.zeros(7), np.full(7, 1e200))


def test_out_arrays(panda):
    out = np.empty(7)
    r = panda.gravity(Q, out=out)
    assert r is out
    np.testing.assert_array_equal(out, panda.gravity(Q))
    m = np.empty((7, 7))
    assert panda.mass_matrix(Q, out=m) is m
    np.testing.assert_array_equal(m, panda.mass_matrix(Q))
    j = np.empty((6, 7))
    assert panda.jacobian(Q, "panda_hand", out=j) is j
    np.testing.assert_array_equal(j, panda.jacobian(Q, "panda_hand"))
    with pytest.raises(ValueError, match=r"out: expected shape \(7,\), got \(6,\)"):
        panda.gravity(Q, out=np.empty(6))
    with pytest.raises(TypeError, match="out: expected a float64 numpy array"):
        panda.gravity(Q, out=np.empty(7, dtype=np.float32))
    with pytest.raises(TypeError, match="out: expected a float64 numpy array"):
        panda.gravity(Q, out=[0.0] * 7)
    with pytest.raises(ValueError, match="out: must be C-contiguous"):
        panda.mass_matrix(Q, out=np.empty((7, 7), order="F"))
    frozen = np.empty(7)
    frozen.setflags(write=False)
    with pytest.raises(ValueError, match="out:"):
        panda.gravity(Q, out=frozen)


def test_loader_errors_name_the_file_and_the_reason(tmp_path):
    with pytest.raises(ValueError, match="no_such.urdf"):
        gendyn.Model.from_urdf(tmp_path / "no_such.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        '<robot name="r"><link name="a"><inertial><mass value="abc"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>'
    )
    with pytest.raises(ValueError, match=r'link "a" <inertial> <mass value="abc">'):
        gendyn.Model.from_urdf(bad)
    with pytest.raises(ValueError, match="no shipped robot `pandas` \\(there are: .*panda"):
        gendyn.robots.by_name("pandas")


def test_loader_warnings_are_python_warnings(tmp_path):
    urdf = tmp_path / "frozen.urdf"
    urdf.write_text(
        '<robot name="r"><link name="base"/><link name="l1"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        '<axis xyz="0 0 1"/><limit lower="0" upper="0" effort="1" velocity="1"/></joint></robot>'
    )
    with pytest.warns(UserWarning, match="j1"):
        model = gendyn.Model.from_urdf(urdf)
    assert model.nv == 1


def test_singular_inertia_is_an_error_not_nan(tmp_path):
    urdf = tmp_path / "massless.urdf"
    urdf.write_text(
        '<robot name="r"><link name="base"/><link name="l1"/>'
        '<joint name="j1" type="prismatic"><parent link="base"/><child link="l1"/>'
        '<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    model = gendyn.Model.from_urdf(urdf)
    with pytest.raises(ValueError, match="singular"):
        model.aba([0.0], [0.0], [1.0])
