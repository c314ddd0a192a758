"""gendyn: compiled robot dynamics, exact tracking and time-optimal motion, from Python.

Robots are :class:`Model` objects: ``gendyn.robots.panda()`` and the other shipped robots
answer from kernels generated at build time; ``gendyn.Model.from_urdf(path)`` loads any URDF
the ``gendyn`` command-line tool accepts (the generic model). Method names follow
Pinocchio's (``mass_matrix``, ``rnea``, ``aba``, ``nonlinear_effects``, ``gravity``,
``coriolis``, ``frame_placement``, ``jacobian``, ``rnea_derivatives``); arrays are NumPy
float64, matrices C-ordered. ``gendyn.topp.solve`` is the time-optimal path
parameterisation with a toppra-like call. ``gendyn.Constraint(model, text)`` derives
constraint rows ``A q̈ = b`` from text at run time, and ``gendyn.Tracker(model, constraint)``
is one step of the exact tracking law on them.

Bad input (wrong shape or dtype, NaN, an unknown link) raises ``ValueError`` or
``TypeError`` with the message the command-line tool gives.
"""

from ._gendyn import (
    SHIPPED_ROBOTS,
    Constraint,
    ConstraintTerms,
    InfeasibleError,
    Model,
    ToppResult,
    Tracker,
    __version__,
)
from . import robots, topp

__all__ = [
    "Model",
    "Constraint",
    "ConstraintTerms",
    "Tracker",
    "ToppResult",
    "InfeasibleError",
    "SHIPPED_ROBOTS",
    "robots",
    "topp",
    "__version__",
]
