"""Type stubs of the compiled module ``gendyn._gendyn`` (re-exported by ``gendyn``)."""

from os import PathLike
from typing import List, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

_ArrayLike = Union[npt.ArrayLike, Sequence[float]]
_Array = npt.NDArray[np.float64]

__all__ = [
    "Model",
    "ToppResult",
    "Constraint",
    "ConstraintTerms",
    "Tracker",
    "solve_waypoints",
    "InfeasibleError",
    "SHIPPED_ROBOTS",
    "__version__",
]
__version__: str
SHIPPED_ROBOTS: List[str]

@final
class InfeasibleError(ValueError):
    """No motion along the path satisfies the bounds; ``s`` is where it first fails."""

    s: float

@final
class Model:
    """A robot's rigid-body dynamics ``M(q) a + h(q, v) = tau`` (see ``gendyn``)."""

    @staticmethod
    def from_urdf(
        path: Union[str, PathLike], floating_base: bool = False, repair_inertia: bool = False
    ) -> "Model": ...
    @staticmethod
    def shipped(name: str) -> "Model": ...
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def is_generated(self) -> bool: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def velocity_names(self) -> List[str]: ...
    @property
    def lower_position_limit(self) -> _Array: ...
    @property
    def upper_position_limit(self) -> _Array: ...
    @property
    def velocity_limit(self) -> _Array: ...
    @property
    def effort_limit(self) -> _Array: ...
    def neutral(self) -> _Array: ...
    def random_configuration(self, seed: int = 0) -> _Array: ...
    def mass_matrix(self, q: _ArrayLike, out: Optional[_Array] = None) -> _Array: ...
    def rnea(
        self, q: _ArrayLike, v: _ArrayLike, a: _ArrayLike, out: Optional[_Array] = None
    ) -> _Array: ...
    def nonlinear_effects(
        self, q: _ArrayLike, v: _ArrayLike, out: Optional[_Array] = None
    ) -> _Array: ...
    def gravity(self, q: _ArrayLike, out: Optional[_Array] = None) -> _Array: ...
    def aba(
        self, q: _ArrayLike, v: _ArrayLike, tau: _ArrayLike, out: Optional[_Array] = None
    ) -> _Array: ...
    def coriolis(self, q: _ArrayLike, v: _ArrayLike, out: Optional[_Array] = None) -> _Array: ...
    def frame_placement(self, q: _ArrayLike, link: str) -> _Array: ...
    def jacobian(
        self, q: _ArrayLike, link: str, frame: str = "world", out: Optional[_Array] = None
    ) -> _Array: ...
    def rnea_derivatives(
        self, q: _ArrayLike, v: _ArrayLike, a: _ArrayLike
    ) -> Tuple[_Array, _Array, _Array]: ...
    def aba_derivatives(
        self, q: _ArrayLike, v: _ArrayLike, tau: _ArrayLike
    ) -> Tuple[_Array, _Array, _Array]: ...
    def center_of_mass(self, q: _ArrayLike) -> _Array: ...
    def kinetic_energy(self, q: _ArrayLike, v: _ArrayLike) -> float: ...
    def potential_energy(self, q: _ArrayLike) -> float: ...
    def rnea_batch(self, q: _ArrayLike, v: _ArrayLike, a: _ArrayLike) -> _Array: ...
    def aba_batch(self, q: _ArrayLike, v: _ArrayLike, tau: _ArrayLike) -> _Array: ...
    def mass_matrix_batch(self, q: _ArrayLike) -> _Array: ...

@final
class ToppResult:
    """A time-optimal parameterisation (see ``gendyn.topp``)."""

    @property
    def duration(self) -> float: ...
    @property
    def grid(self) -> _Array: ...
    @property
    def sd(self) -> _Array: ...
    @property
    def sdd(self) -> _Array: ...
    @property
    def times(self) -> _Array: ...
    @property
    def torques(self) -> _Array: ...
    @property
    def stages(self) -> int: ...
    @property
    def initial_stages(self) -> int: ...
    @property
    def refinement_rounds(self) -> int: ...
    @property
    def estimated_error(self) -> Optional[float]: ...
    @property
    def converged(self) -> bool: ...
    @property
    def method(self) -> str: ...
    @property
    def discretisation(self) -> str: ...
    @property
    def warnings(self) -> List[str]: ...
    def resample(self, rate: float) -> Tuple[_Array, _Array, _Array, _Array]: ...

def solve_waypoints(
    model: Model,
    waypoints: _ArrayLike,
    ss: Optional[_ArrayLike] = None,
    velocity_limit: Optional[_ArrayLike] = None,
    torque_limit: Optional[_ArrayLike] = None,
    acceleration_limit: Optional[_ArrayLike] = None,
    grid: int = 1000,
    method: str = "reach",
    discretisation: str = "interpolation",
    fixed_grid: bool = False,
    tolerance: float = 0.005,
    spline: str = "not-a-knot",
) -> ToppResult: ...

@final
class ConstraintTerms:
    """``A, b, Φ, Φ̇, Ψ`` of a constraint at one state."""

    @property
    def A(self) -> _Array: ...
    @property
    def b(self) -> _Array: ...
    @property
    def phi(self) -> _Array: ...
    @property
    def phi_dot(self) -> _Array: ...
    @property
    def psi(self) -> _Array: ...

_Params = Union[Mapping[str, float], _ArrayLike, None]

@final
class Constraint:
    """Constraint rows ``A(q, q̇, t) q̈ = b`` derived from text, interpreted at run time."""

    def __new__(cls, model: Model, text: str, name: str = "constraint") -> "Constraint": ...
    @property
    def rows(self) -> int: ...
    @property
    def holonomic_rows(self) -> int: ...
    @property
    def row_sources(self) -> List[str]: ...
    @property
    def parameters(self) -> List[str]: ...
    @property
    def references(self) -> List[str]: ...
    def evaluate(
        self,
        q: _ArrayLike,
        v: _ArrayLike,
        t: float = 0.0,
        params: _Params = None,
        reference: Optional[_ArrayLike] = None,
        reference_d: Optional[_ArrayLike] = None,
        reference_dd: Optional[_ArrayLike] = None,
    ) -> ConstraintTerms: ...

@final
class Tracker:
    """One step of the exact tracking law on a model and a constraint."""

    def __new__(
        cls,
        model: Model,
        constraint: Constraint,
        baumgarte: float = 0.0,
        posture: Union[str, _ArrayLike, None] = "damping",
        compensate_null_space: bool = False,
    ) -> "Tracker": ...
    def control(
        self,
        q: _ArrayLike,
        v: _ArrayLike,
        t: float = 0.0,
        params: _Params = None,
        reference: Optional[_ArrayLike] = None,
        reference_d: Optional[_ArrayLike] = None,
        reference_dd: Optional[_ArrayLike] = None,
        out: Optional[_Array] = None,
    ) -> _Array: ...
    @property
    def residual(self) -> _Array: ...
    @property
    def rank(self) -> int: ...
    @property
    def acceleration(self) -> _Array: ...
    @property
    def terms(self) -> ConstraintTerms: ...
