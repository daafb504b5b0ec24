"""The fahv exception hierarchy. Every error fahv raises on purpose is a `FahvError`."""

from __future__ import annotations


class FahvError(Exception):
    """Base class of all fahv errors."""


class InvalidInputError(FahvError, ValueError):
    """An argument is malformed: NaN/inf, wrong shape or length, out of range. The message
    names the field."""


class UnknownNameError(InvalidInputError):
    """A vehicle, controller or scenario name is not known."""


class VehicleFileError(FahvError, ValueError):
    """A vehicle or scenario file is malformed; the message names the file and the key."""


class TrimError(FahvError, RuntimeError):
    """No level-flight trim exists (or Newton could not find it) at the requested point."""


class DomainError(FahvError, RuntimeError):
    """The vehicle left the model's domain."""


class SingularMatrixError(FahvError, ArithmeticError):
    """The decoupling matrix B of the input-output linearization is singular."""


class InternalError(FahvError, RuntimeError):
    """A bug in fahv (a Rust panic caught at the boundary). Please report it."""


__all__ = [
    "DomainError",
    "FahvError",
    "InternalError",
    "InvalidInputError",
    "SingularMatrixError",
    "TrimError",
    "UnknownNameError",
    "VehicleFileError",
]
