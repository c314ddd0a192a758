"""Shared helpers for the reference generator and the conformance script: converting
between our coordinates (one angle per continuous joint) and Pinocchio's ((cos, sin)), and
sampling states within joint limits."""
import numpy as np
import pinocchio as pin


def moving_joints(model):
    """(pinocchio joint id, name, idx_q, idx_v, nq) for every joint with a coordinate."""
    return [(i, model.names[i], model.joints[i].idx_q, model.joints[i].idx_v, model.joints[i].nq)
            for i in range(1, model.njoints)]


def check_supported(model):
    for i in range(1, model.njoints):
        j = model.joints[i]
        if j.nv != 1 or j.nq not in (1, 2):
            raise ValueError(f"joint {model.names[i]}: {j.shortname()} is not a 1-DoF joint")


def to_pin_q(model, theta):
    """Our coordinates (v-ordered, one angle per continuous joint) -> Pinocchio q."""
    q = np.zeros(model.nq)
    for _, _, iq, iv, nq in moving_joints(model):
        if nq == 1:
            q[iq] = theta[iv]
        else:
            q[iq], q[iq + 1] = np.cos(theta[iv]), np.sin(theta[iv])
    return q


def sample_state(model, rng):
    """theta uniform within [lower, upper] (clipped to +-pi rad / +-1 m; an empty range is
    replaced by +-pi / +-1; continuous joints +-pi); qd uniform in +-min(velocity limit, 10)
    (+-2 without a limit); qdd uniform in +-5; tau uniform in +-min(effort, 50) (+-10 without)."""
    theta = np.zeros(model.nv)
    for jid, _, iq, iv, nq in moving_joints(model):
        rot = model.joints[jid].shortname().replace("JointModel", "").startswith("R")
        lim = np.pi if rot else 1.0
        if nq == 2:
            lo, hi = -np.pi, np.pi
        else:
            lo, hi = max(model.lowerPositionLimit[iq], -lim), min(model.upperPositionLimit[iq], lim)
            if not hi > lo:
                lo, hi = -lim, lim
        theta[iv] = rng.uniform(lo, hi)
    vl = np.where((model.velocityLimit > 0) & np.isfinite(model.velocityLimit), np.minimum(model.velocityLimit, 10.0), 2.0)
    el = np.where((model.effortLimit > 0) & np.isfinite(model.effortLimit), np.minimum(model.effortLimit, 50.0), 10.0)
    return theta, rng.uniform(-vl, vl), rng.uniform(-5.0, 5.0, model.nv), rng.uniform(-el, el)


def close(a, b, tol):
    """The norm of docs/theory.md §1: ||a - b||_inf <= tol * max(1, ||b||_inf)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.max(np.abs(a - b), initial=0.0) <= tol * max(1.0, np.max(np.abs(b), initial=0.0))


def deviation(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b), initial=0.0) / max(1.0, np.max(np.abs(b), initial=0.0)))


def round_floats(o):
    """Floats to 15 significant digits (what the JSON files store)."""
    if isinstance(o, float):
        return float(f"{o:.15g}")
    if isinstance(o, dict):
        return {k: round_floats(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [round_floats(v) for v in o]
    return o
