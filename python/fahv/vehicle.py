"""Vehicle definitions: TOML files with provenance for every coefficient."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

from . import _core
from ._files import check_text, read_text_file
from ._toml import tomllib
from .errors import InvalidInputError, UnknownNameError, VehicleFileError

VEHICLE_DIR = Path(__file__).parent / "vehicles"

# Files in the vehicles folder that are not curve-fit vehicles (physics-model inputs).
_NOT_VEHICLES = {"bolender-physics"}


def vehicles() -> list[str]:
    """Names of the vehicles shipped with fahv.

    Returns
    -------
    list of str
        Names `fahv.vehicle` accepts.
    """
    return sorted(p.stem for p in VEHICLE_DIR.glob("*.toml") if p.stem not in _NOT_VEHICLES)


@dataclass(frozen=True)
class Coefficient:
    section: str
    key: str
    value: Any
    units: str
    tag: str
    source: str


@dataclass(frozen=True, eq=False)
class Vehicle:
    """A parsed vehicle. Pickles as its TOML text, so it can be shipped to other processes."""

    name: str
    file: str
    text: str = field(repr=False)
    _native: Any = field(repr=False, compare=False)

    @classmethod
    def from_toml(cls, text: str, file: str = "<string>") -> Vehicle:
        native = _core.Vehicle(check_text(text, str(file), VehicleFileError), file)
        return cls(native.name, file, text, native)

    def __reduce__(self):
        return (Vehicle.from_toml, (self.text, self.file))

    # Immutable: copies (results keep deep copies of their scenario) share the vehicle.
    def __copy__(self) -> Vehicle:
        return self

    def __deepcopy__(self, memo: dict) -> Vehicle:
        return self

    @property
    def description(self) -> str:
        return str(tomllib.loads(self.text).get("description", ""))

    def coefficients(self) -> list[Coefficient]:
        """Every coefficient with its units, confidence tag and source."""
        doc = tomllib.loads(self.text)
        out = []
        for section, table in doc.items():
            if not isinstance(table, dict) or section == "fit":
                continue
            for key, c in table.items():
                if isinstance(c, dict) and "value" in c:
                    out.append(Coefficient(section, key, c["value"], c["units"], c["tag"], c["source"]))
        return out

    def parameters(self) -> dict[str, Any]:
        """Plain numbers used by the simulator (mass, geometry, envelope, modes)."""
        return dict(self._native.parameters())


def vehicle(name_or_path: Union[str, os.PathLike, Vehicle]) -> Vehicle:
    """Load a shipped vehicle by name (see `vehicles()`) or a vehicle file by path.

    Parameters
    ----------
    name_or_path : str, os.PathLike or Vehicle
        A name, a TOML vehicle file, or a `Vehicle` (returned as is).

    Returns
    -------
    Vehicle

    Raises
    ------
    UnknownNameError
        For an unknown name.
    VehicleFileError
        For a malformed vehicle file.
    """
    if isinstance(name_or_path, Vehicle):
        return name_or_path
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise InvalidInputError(
            f"vehicle: expected a vehicle name, a path to a vehicle file or a fahv.Vehicle, got {type(name_or_path).__name__}",
            field="vehicle")
    s = os.fspath(name_or_path)
    if not isinstance(s, str):
        raise InvalidInputError(f"vehicle: expected a str path, got {type(s).__name__}", field="vehicle")
    if "\0" in s:
        raise InvalidInputError(f"vehicle: the name or path {s!r} contains a NUL byte", field="vehicle")
    path = Path(s)
    if not (s.endswith(".toml") or path.exists()):
        path = VEHICLE_DIR / f"{s}.toml"
        if not path.exists() or s in _NOT_VEHICLES or Path(s).name != s:
            raise UnknownNameError(f"vehicle: unknown vehicle {s!r}; shipped vehicles are {vehicles()}", field="vehicle")
    # A regular file of bounded size; messages never quote a file that is not a vehicle file.
    return Vehicle.from_toml(read_text_file(path, VehicleFileError, "vehicle file"), str(path))
