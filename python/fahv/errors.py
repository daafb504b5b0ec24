"""The fahv exception hierarchy. Every error fahv raises on purpose is a `FahvError`."""

from __future__ import annotations

from typing import Optional


class FahvError(Exception):
    """Base class of all fahv errors.

    Besides the message, every instance carries where the problem is, where known:
    `field` (the dotted path of the offending value, e.g. ``"dt"`` or
    ``"controller_options.gains_h"``) and, for files, `file`, `line` and `column` (1-based).
    """

    def __init__(self, message: str = "", *, field: Optional[str] = None, file: Optional[str] = None,
                 line: Optional[int] = None, column: Optional[int] = None) -> None:
        super().__init__(message)
        self.field = field
        self.file = file
        self.line = line
        self.column = column

    def __reduce__(self):  # keeps the attributes through pickling (process pools, Dask)
        return (_rebuild, (type(self), str(self), self.field, self.file, self.line, self.column))


def _rebuild(cls, message, field, file, line, column):
    return cls(message, field=field, file=file, line=line, column=column)


class InvalidInputError(FahvError, ValueError):
    """An argument is malformed: NaN/inf, wrong shape or length, out of range. The message
    names the field."""


class UnknownNameError(InvalidInputError):
    """A vehicle, controller or scenario name is not known."""


class VehicleFileError(FahvError, ValueError):
    """A vehicle or scenario file is malformed; the message names the file and the key."""


class ScenarioFileError(VehicleFileError):
    """A scenario file is malformed (syntax, unknown key, wrong type); carries file, line,
    column and the key's dotted path."""


class ScenarioValueError(InvalidInputError):
    """A scenario file parses but a value is invalid; carries file, line, column and field."""


class CampaignStoreError(InvalidInputError):
    """A Monte-Carlo campaign folder (`monte_carlo(out=...)`, `fahv montecarlo --out`) cannot be
    used as given: it holds another campaign, run files without a manifest, a damaged file, or
    another process is writing it. `.file` names the file, `.field` is ``"out"``, and the
    message says what to do (for damaged runs: `repair=True`, `--repair`)."""


class TrimError(FahvError, RuntimeError):
    """No level-flight trim exists (or Newton could not find it) at the requested point."""


class DomainError(FahvError, RuntimeError):
    """The vehicle left the model's domain."""


class SingularMatrixError(FahvError, ArithmeticError):
    """The decoupling matrix B of the input-output linearization is singular."""


class InternalError(FahvError, RuntimeError):
    """A bug in fahv (a Rust panic caught at the boundary). Please report it."""


__all__ = [
    "CampaignStoreError",
    "DomainError",
    "FahvError",
    "InternalError",
    "InvalidInputError",
    "ScenarioFileError",
    "ScenarioValueError",
    "SingularMatrixError",
    "TrimError",
    "UnknownNameError",
    "VehicleFileError",
]
