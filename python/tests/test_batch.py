"""Batches equal row-by-row single calls (generated and generic, fixed and floating base),
run with the GIL released, and refuse bad rows naming the row."""

import threading
import time

import numpy as np
import pytest

import gendyn
from conftest import REPO


def configurations(model, n, seed=0):
    return np.array([model.random_configuration(seed + i) for i in range(n)])


@pytest.mark.parametrize(
    "make",
    [
        gendyn.robots.panda,
        gendyn.robots.solo12,
        lambda: gendyn.Model.from_urdf(REPO / "robots" / "urdf" / "ur5.urdf"),
    ],
)
def test_batches_equal_single_calls(make):
    model = make()
    rng = np.random.default_rng(7)
    n = 300
    q = configurations(model, n)
    v = rng.uniform(-1, 1, (n, model.nv))
    a = rng.uniform(-1, 1, (n, model.nv))
    tau = model.rnea_batch(q, v, a)
    assert tau.shape == (n, model.nv)
    qdd = model.aba_batch(q, v, tau)
    m = model.mass_matrix_batch(q)
    assert m.shape == (n, model.nv, model.nv)
    for i in range(0, n, 37):
        np.testing.assert_array_equal(tau[i], model.rnea(q[i], v[i], a[i]))
        np.testing.assert_array_equal(m[i], model.mass_matrix(q[i]))
        np.testing.assert_array_equal(qdd[i], model.aba(q[i], v[i], tau[i]))
    # ABA ∘ RNEA = identity.
    np.testing.assert_allclose(qdd, a, atol=1e-8)


def test_batch_inputs_are_checked():
    panda = gendyn.robots.panda()
    q = np.zeros((5, 7))
    with pytest.raises(ValueError, match=r"Q: expected shape \(N, 7\), got \(5, 6\)"):
        panda.rnea_batch(np.zeros((5, 6)), q, q)
    with pytest.raises(ValueError, match=r"V: has 4 rows, Q has 5"):
        panda.rnea_batch(q, np.zeros((4, 7)), q)
    with pytest.raises(ValueError, match=r"Q: expected shape \(N, 7\), got \(7,\)"):
        panda.mass_matrix_batch(np.zeros(7))
    bad = q.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="row 3: argument `A` has a non-finite entry at index 2"):
        panda.rnea_batch(q, q, bad)
    with pytest.raises(TypeError, match="TAU: expected real numbers"):
        panda.aba_batch(q, q, np.zeros((5, 7), dtype=complex))
    assert panda.rnea_batch(np.zeros((0, 7)), np.zeros((0, 7)), np.zeros((0, 7))).shape == (0, 7)
    # Non-contiguous and Fortran-ordered batches are read correctly.
    rng = np.random.default_rng(1)
    big = rng.uniform(-1, 1, (10, 14))
    f = np.asfortranarray(big[:, :7])
    np.testing.assert_array_equal(
        panda.rnea_batch(big[:, ::2], f, f),
        panda.rnea_batch(np.ascontiguousarray(big[:, ::2]), big[:, :7].copy(), big[:, :7].copy()),
    )


def test_batches_release_the_gil():
    """While one long batch runs in another thread, this thread keeps running Python: the
    longest pause between its ticks stays well below the batch's duration (a batch holding
    the GIL would stall it for all of it). And the batch's numbers are right."""
    model = gendyn.robots.panda()
    q = np.tile(np.linspace(-1, 1, 7), (400_000, 1))
    result = []
    worker = threading.Thread(target=lambda: result.append(model.rnea_batch(q, q, q)))
    ticks = []
    start = time.perf_counter()
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    duration = time.perf_counter() - start
    gaps = np.diff([start] + ticks)
    assert duration > 0.01, duration  # long enough for a stall to show
    assert gaps.max() < 0.5 * duration, (gaps.max(), duration)
    np.testing.assert_array_equal(result[0][-1], model.rnea(q[0], q[0], q[0]))
