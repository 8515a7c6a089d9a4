"""Soft-fingertip grasp simulation and multibody dynamics (Python bindings of softgrasp).

See docs/python.md of the repository for the guide, the error types and measured overheads.
"""

from ._softgrasp import (
    Data,
    FaultError,
    FieldError,
    FileError,
    Fingertip,
    FormatError,
    GraspError,
    InputError,
    Model,
    OutputError,
    ReferenceFrame,
    RunResult,
    Scenario,
    SoftgraspError,
    SoftgraspWarning,
    SweepResult,
    __version__,
    sweep,
)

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
