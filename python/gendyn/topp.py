"""Time-optimal motion along a path (TOPP), called as toppra users call it.

``solve(model, waypoints)`` fits a C² cubic spline through the joint waypoints (scipy's
not-a-knot by default, at ``ss`` or evenly spaced on [0, 1]) and finds the fastest motion
along it from rest to rest under torque and joint-velocity limits (the URDF's unless given,
symmetric). The options mean what ``gendyn topp`` means by them:

- ``grid``: stages of the starting grid (``grid + 1`` points, as toppra counts).
- ``fixed_grid``: solve on that uniform grid alone (toppra's behaviour; for like-with-like
  comparisons). By default the grid is refined where the profile needs it until the
  duration's estimated discretisation error is within ``tolerance`` (relative).
- ``method``: ``"reach"`` (reachability analysis, TOPP-RA) or ``"integrate"`` (bang-bang
  integration with switching points).
- ``discretisation``: ``"interpolation"`` (bounds at both ends of every stage) or
  ``"collocation"`` (at the stage's start, toppra's default).

An infeasible problem raises :class:`gendyn.InfeasibleError` (a ``ValueError``) whose
message names the joint and the bound, with the path parameter in its ``s`` attribute.
"""

from ._gendyn import InfeasibleError, Model, ToppResult, solve_waypoints

__all__ = ["solve", "ToppResult", "InfeasibleError"]

def solve(
    model: Model,
    waypoints,
    ss=None,
    velocity_limit=None,
    torque_limit=None,
    grid: int = 1000,
    method: str = "reach",
    discretisation: str = "interpolation",
    *,
    acceleration_limit=None,
    fixed_grid: bool = False,
    tolerance: float = 0.005,
    spline: str = "not-a-knot",
) -> ToppResult:
    """The time-optimal parameterisation of the spline through ``waypoints`` (K × nv).

    ``ss``: path parameters of the waypoints (K, increasing). ``velocity_limit``,
    ``torque_limit``, ``acceleration_limit``: symmetric per-joint bounds (nv each).
    ``spline``: ``"not-a-knot"``, ``"natural"`` or ``"clamped"`` (zero end slopes).
    Returns a :class:`ToppResult` with ``duration``, ``grid``, ``sd``, ``sdd``, ``times``,
    ``torques`` and ``resample(rate)``.
    """
    return solve_waypoints(
        model,
        waypoints,
        ss=ss,
        velocity_limit=velocity_limit,
        torque_limit=torque_limit,
        acceleration_limit=acceleration_limit,
        grid=grid,
        method=method,
        discretisation=discretisation,
        fixed_grid=fixed_grid,
        tolerance=tolerance,
        spline=spline,
    )
