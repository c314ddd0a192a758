"""Shared helpers: the repository's committed reference data (Pinocchio/CasADi, toppra),
read as the Rust tests read it, and the map from Pinocchio's joint order to gendyn's."""

import json
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
REFERENCE = REPO / "tests" / "reference"
FIXED_BASE = ["planar2", "planar3", "panda", "ur5", "iiwa14", "testbot"]


def load_reference(name):
    """``tests/reference/<name>.json`` (fixed base) or ``floating/<name>.json``."""
    for path in (REFERENCE / f"{name}.json", REFERENCE / "floating" / f"{name}.json"):
        if path.exists():
            return json.loads(path.read_text())
    pytest.skip(f"no reference data for {name}")


def deviation(ours, theirs):
    """docs/theory.md §1's agreement norm: ||x - ref||inf / max(1, ||ref||inf)."""
    ours, theirs = np.asarray(ours, float), np.asarray(theirs, float)
    assert ours.shape == theirs.shape, (ours.shape, theirs.shape)
    return np.abs(ours - theirs).max() / max(1.0, np.abs(theirs).max())


class Permutation:
    """Index maps from the reference's joint order to the model's, for q and for v."""

    def __init__(self, model, reference):
        if "joints" in reference:  # floating-base data: joints with their nq, nv
            blocks = {j["name"]: (j["nq"], j["nv"]) for j in reference["joints"]}
            ref_order = [j["name"] for j in reference["joints"]]
        else:
            blocks = {n: (1, 1) for n in reference["joint_names"]}
            ref_order = reference["joint_names"]

        def offsets(order, which):
            out, at = {}, 0
            for name in order:
                size = blocks[name][which]
                out[name] = range(at, at + size)
                at += size
            return out

        ours_q, ours_v = offsets(model.joint_names, 0), offsets(model.joint_names, 1)
        ref_q, ref_v = offsets(ref_order, 0), offsets(ref_order, 1)
        self.q = np.zeros(model.nq, dtype=int)
        self.v = np.zeros(model.nv, dtype=int)
        for name in ref_order:
            self.q[list(ref_q[name])] = list(ours_q[name])
            self.v[list(ref_v[name])] = list(ours_v[name])

    def vector_q(self, x):
        out = np.zeros(len(x))
        out[self.q] = x
        return out

    def vector(self, x):
        out = np.zeros(len(x))
        out[self.v] = x
        return out

    def matrix(self, rows):
        """A row-major nv×nv reference matrix in the model's order."""
        m = np.asarray(rows, float)
        out = np.zeros_like(m)
        out[np.ix_(self.v, self.v)] = m
        return out

    def columns(self, rows):
        """A reference matrix with nv columns (a Jacobian) in the model's column order."""
        m = np.asarray(rows, float)
        out = np.zeros_like(m)
        out[:, self.v] = m
        return out
