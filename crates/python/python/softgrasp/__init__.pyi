"""Soft-fingertip grasp simulation and multibody dynamics (Python bindings of softgrasp).

See docs/python.md of the repository for the guide, the error types and measured overheads.
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Protocol, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "PathLike[str]"]
_Vector = Union[npt.NDArray[np.float64], Sequence[float]]
_Array = npt.NDArray[np.float64]

class SoftgraspError(Exception):
    """Base class of the errors softgrasp raises itself."""

class InputError(SoftgraspError):
    """A file or value the Rust side refuses (a URDF, a scenario, a sweep, an output
    directory), with its one-line message naming the file, the field and the reason."""

class FaultError(SoftgraspError):
    """A fault event stopped a run (``Scenario.run(..., raise_on_fault=True)``);
    ``.result`` holds the record up to the event."""

    result: "RunResult"

class SoftgraspWarning(UserWarning):
    """A loader or scenario warning (one line)."""

class Model:
    """A robot loaded from a URDF, with its preallocated buffers.

    Methods take float64 arrays (or anything ``numpy.asarray`` converts) and return new
    arrays; a wrong shape or a non-finite element raises ``ValueError`` naming the
    argument. ``gravity=None`` means no gravity (as ``softgrasp dynamics`` without
    ``--gravity``); pass e.g. ``[0, 0, -9.81]``.
    """

    @staticmethod
    def from_urdf(path: _Path, strict: bool = False) -> "Model":
        """Load a URDF; ``strict=True`` refuses what otherwise loads with a warning.
        Raises ``InputError`` with the loader's one-line message."""
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def frame_names(self) -> List[str]: ...
    @property
    def warnings(self) -> List[str]: ...
    def mass_matrix(self, q: _Vector) -> _Array:
        """``H(q)``, (nv, nv), both triangles (CRBA)."""
    def rnea(self, q: _Vector, v: _Vector, a: _Vector, gravity: Optional[_Vector] = None) -> _Array:
        """Inverse dynamics ``tau = H a + h`` (nv,)."""
    def nonlinear_effects(self, q: _Vector, v: _Vector, gravity: Optional[_Vector] = None) -> _Array:
        """The bias ``h(q, v)`` (nv,)."""
    def aba(self, q: _Vector, v: _Vector, tau: _Vector, gravity: Optional[_Vector] = None) -> _Array:
        """Forward dynamics ``a = H^-1 (tau - h)`` (nv,)."""
    def frame_placement(self, name: str, q: _Vector) -> _Array:
        """World placement of a link, (4, 4) homogeneous ``[[R, p], [0, 1]]``."""
    def frame_jacobian(self, name: str, q: _Vector) -> _Array:
        """World-aligned Jacobian of a link's origin, (6, nv): linear rows, then angular."""
    def frame_bias_acceleration(self, name: str, q: _Vector, v: _Vector) -> _Array:
        """``J̇ v`` of a link's origin at ``a = 0``, (6,): linear, then angular; no gravity."""

class Fingertip:
    """One fingertip's kinematics as a controller sees them (world frame, n joints)."""

    @property
    def p_W(self) -> _Array:
        """Centre of the fingertip hemisphere (3,)."""
    @property
    def v_W(self) -> _Array:
        """Its velocity (3,)."""
    @property
    def omega_W(self) -> _Array:
        """Angular velocity of the fingertip link (3,)."""
    @property
    def jacobian_linear(self) -> _Array:
        """``J_0i`` (3, n)."""
    @property
    def jacobian_angular(self) -> _Array:
        """``J_Ωi`` (3, n)."""
    @property
    def bias_linear(self) -> _Array:
        """``J̇_0i q̇`` (3,)."""
    @property
    def bias_angular(self) -> _Array:
        """``J̇_Ωi q̇`` (3,)."""

class _Controller(Protocol):
    """What ``Scenario.run(controller=...)`` calls (a protocol: any object with these)."""

    def torques(
        self, t: float, q: _Array, qd: _Array, fingertips: List[Fingertip], R_measured: _Array
    ) -> _Vector:
        """Joint torques (n,) at time ``t`` from the joint state, the fingertips and the
        measured object attitude (3, 3), world from object."""
    # Optional: ``def desired_attitude(self, t: float) -> Optional[_Array]`` adds the
    # ``Rd_*`` and ``attitude_error`` columns.

class RunResult:
    """What a run produced."""

    columns: Dict[str, _Array]
    """Every column of ``timeseries.csv``, in its order."""
    values: _Array
    """The same table, (rows, columns)."""
    summary: Dict[str, Any]
    """``summary.json`` as a dict."""
    fault: Optional[Dict[str, Any]]
    """``None`` or the fault event: ``time``, ``kind``, ``finger``, ``phase``, ``message``."""
    interrupted: bool
    """Whether the run stopped before its end (Ctrl-C, or a controller's exception)."""
    def __len__(self) -> int: ...

class Scenario:
    """A scenario file, validated, with its initial grasp solved."""

    @staticmethod
    def load(path: _Path) -> "Scenario":
        """Read and validate a scenario (TOML); raises ``InputError``."""
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def record_interval(self) -> float: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def n_fingers(self) -> int: ...
    @property
    def initial_q(self) -> _Array: ...
    @property
    def warnings(self) -> List[str]: ...
    def run(
        self,
        duration: Optional[float] = None,
        out: Optional[_Path] = None,
        controller: Optional[_Controller] = None,
        raise_on_fault: bool = False,
    ) -> RunResult:
        """Settling phase, then ``duration`` s of attitude control (default: the
        scenario's), in memory; ``out`` also writes the files of ``softgrasp run --out``.
        ``controller`` replaces the paper's controller during attitude control. The GIL is
        released; Ctrl-C (or a controller's exception) stops the run and raises with
        ``.result`` holding the record so far; ``raise_on_fault`` raises ``FaultError``."""

class SweepResult:
    """The rows of a sweep."""

    columns: Dict[str, Union[_Array, List[str]]]
    """Every column of ``sweep.csv``; non-numeric ones (``outcome``) as lists of str."""
    rows: int
    runs: int
    complete: bool
    def __len__(self) -> int: ...

def sweep(spec: _Path, jobs: Optional[int] = None, shard: Optional[Tuple[int, int]] = None) -> SweepResult:
    """Run a sweep file as ``softgrasp sweep`` does, on ``jobs`` threads; ``shard=(k, n)``
    runs only block k of n. Raises ``InputError``; Ctrl-C raises ``KeyboardInterrupt`` with
    ``.result`` holding the rows done."""
