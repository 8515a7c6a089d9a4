"""Soft-fingertip grasp simulation and multibody dynamics (Python bindings of softgrasp).

See docs/python.md of the repository for the guide, the error types and measured overheads.
"""

from os import PathLike
from typing import Any, ClassVar, Dict, List, Literal, Optional, Protocol, Sequence, Tuple, Union, final


import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "Data",
    "FaultError",
    "FieldError",
    "FileError",
    "Fingertip",
    "FormatError",
    "GraspError",
    "InputError",
    "Model",
    "OutputError",
    "ReferenceFrame",
    "RunResult",
    "Scenario",
    "SoftgraspError",
    "SoftgraspWarning",
    "SweepResult",
    "sweep",
]

_Path = Union[str, "PathLike[str]"]
_Vector = Union[npt.NDArray[np.float64], Sequence[float], Sequence[Sequence[float]]]
_Array = npt.NDArray[np.float64]

class SoftgraspError(Exception):
    """Base class of the errors softgrasp raises itself."""

class InputError(SoftgraspError):
    """A file or value the Rust side refuses (a URDF, a scenario, a sweep, an output
    directory), with its one-line message naming the file, the field and the reason."""

class FileError(InputError):
    """A file cannot be read: missing, not a regular file, too large or not UTF-8."""

    file: str
    field: None

class FormatError(InputError):
    """A file is not TOML of its schema: a syntax error, an unknown field, a value of the
    wrong type (the message has the line)."""

    file: str
    field: None

class FieldError(InputError):
    """A field's value is refused: out of its bounds, inconsistent with another field or with
    the robot; ``field`` is its path, e.g. ``fingers[1].radius``."""

    file: str
    field: str

class GraspError(InputError):
    """Every field is valid but the initial grasp is not: unreachable, singular, or the
    closed loop cannot be solved there; ``field`` names the fields to change."""

    file: str
    field: str

class OutputError(InputError):
    """An output directory cannot be written: ``kind`` is ``"busy"`` (another process writes
    it), ``"refused"`` (it is not softgrasp's to replace) or ``"io"``."""

    kind: Literal["busy", "refused", "io"]

class FaultError(SoftgraspError):
    """A fault event stopped a run (``Scenario.run(..., raise_on_fault=True)``);
    ``.result`` holds the record up to the event."""

    result: "RunResult"

class SoftgraspWarning(UserWarning):
    """A loader or scenario warning (one line)."""

@final
class ReferenceFrame:
    """Where a frame's spatial velocity is taken and in which axes, as Pinocchio's
    ``pinocchio.ReferenceFrame`` (the same integer values): ``WORLD`` at the world origin in
    world axes, ``LOCAL`` at the frame's origin in its own axes, ``LOCAL_WORLD_ALIGNED`` at the
    frame's origin in world axes. Methods also take the names as strings."""

    WORLD: ClassVar["ReferenceFrame"]
    LOCAL: ClassVar["ReferenceFrame"]
    LOCAL_WORLD_ALIGNED: ClassVar["ReferenceFrame"]
    def __int__(self) -> int: ...

_Frame = Union[str, int]
_ReferenceFrame = Union[ReferenceFrame, Literal["LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED"]]

@final
class Data:
    """The preallocated buffers of the algorithms for one ``Model`` (Pinocchio's ``Data``):
    give each thread its own to run calls on one model in parallel."""

    def __new__(cls, model: "Model") -> "Data":
        """Buffers for ``model`` (as ``model.create_data()``)."""

@final
class Model:
    """A robot loaded from a URDF: immutable, so threads share it, each with its own ``Data``.

    Every algorithm takes float64 arrays (or anything ``numpy.asarray`` converts), one state
    ``(n,)`` or a batch ``(K, n)``, and returns new arrays (with a leading axis of K for a
    batch); a wrong shape or a non-finite element raises ``ValueError`` naming the argument.
    ``gravity=None`` means no gravity (as ``softgrasp dynamics`` without ``--gravity``); pass
    e.g. ``[0, 0, -9.81]``. ``data`` is a ``Data`` of this model (``create_data()``); without
    it, calls share the model's own, one at a time. The GIL is released while Rust computes.
    """

    @staticmethod
    def from_urdf(path: _Path, strict: bool = False) -> "Model":
        """Load a URDF; ``strict=True`` refuses what otherwise loads with a warning.
        Raises ``InputError`` with the loader's one-line message."""
    def create_data(self) -> Data:
        """New buffers for this model's algorithms, for one thread."""
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def frame_names(self) -> List[str]:
        """Every link; a frame's id is its index here."""
    @property
    def warnings(self) -> List[str]: ...
    def frame_id(self, name: str) -> int:
        """The id of a link (its index in ``frame_names``); ``ValueError`` if unknown."""
    def mass_matrix(self, q: _Vector, *, data: Optional[Data] = None) -> _Array:
        """``H(q)``, (nv, nv), both triangles (CRBA); (K, nv, nv) for a batch."""
    def rnea(
        self,
        q: _Vector,
        v: _Vector,
        a: _Vector,
        gravity: Optional[_Vector] = None,
        *,
        data: Optional[Data] = None,
    ) -> _Array:
        """Inverse dynamics ``tau = H a + h``, (nv,); (K, nv) for a batch."""
    def nonlinear_effects(
        self, q: _Vector, v: _Vector, gravity: Optional[_Vector] = None, *, data: Optional[Data] = None
    ) -> _Array:
        """The bias ``h(q, v)``, (nv,); (K, nv) for a batch."""
    def aba(
        self,
        q: _Vector,
        v: _Vector,
        tau: _Vector,
        gravity: Optional[_Vector] = None,
        *,
        data: Optional[Data] = None,
    ) -> _Array:
        """Forward dynamics ``a = H^-1 (tau - h)``, (nv,); (K, nv) for a batch."""
    def frame_placement(self, name: _Frame, q: _Vector, *, data: Optional[Data] = None) -> _Array:
        """World placement of a link (name or id), (4, 4) homogeneous ``[[R, p], [0, 1]]``;
        (K, 4, 4) for a batch."""
    def frame_jacobian(
        self,
        name: _Frame,
        q: _Vector,
        reference_frame: _ReferenceFrame = ...,
        *,
        data: Optional[Data] = None,
    ) -> _Array:
        """Jacobian of a link (name or id) in ``reference_frame`` (default
        ``LOCAL_WORLD_ALIGNED``), (6, nv): linear rows, then angular; (K, 6, nv) for a batch."""
    def frame_bias_acceleration(
        self,
        name: _Frame,
        q: _Vector,
        v: _Vector,
        reference_frame: _ReferenceFrame = ...,
        *,
        data: Optional[Data] = None,
    ) -> _Array:
        """``J̇ v`` of a link (name or id) at ``a = 0`` in ``reference_frame``, (6,): linear,
        then angular; no gravity. The classical acceleration of its origin for
        ``LOCAL_WORLD_ALIGNED`` (the default), the spatial one for ``WORLD`` and ``LOCAL``;
        (K, 6) for a batch."""

@final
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

@final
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

@final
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

@final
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
