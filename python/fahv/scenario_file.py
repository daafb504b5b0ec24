"""Scenario files: a custom manoeuvre as TOML, mapped one-to-one onto `fahv.Scenario`.

    name = "my-climb"
    vehicle = "parker2007"        # shipped name, or a vehicle TOML path (relative to this file)
    V0 = 7710.0                   # initial trim, ft/s
    h0 = 85000.0                  # ft
    dV = 100.0                    # step commands, ft/s and ft
    dh = 2000.0
    controller = "hosm_smdo"      # hosm_smdo | hosm | smc_sign | smc_sat
    dt = 0.001
    duration = 300.0
    record_every = 10

    [controller_options]          # any field of fahv.ControllerOptions
    lambda_V = 0.5
    limits = { phi_c = [0.05, 1.5], delta_e = [-0.35, 0.35] }

    [prefilter]
    omega = 0.06
    zeta = 0.95
    order = 2

    [uncertainty]                 # multipliers on the truth plant (eq 4)
    C_L = 0.95

    [metrics]                     # metric windows (s)
    tracking_from = 30.0

    [montecarlo]                  # used by `fahv montecarlo FILE`
    runs = 200
    seed = 0

    [compare]                     # used by `fahv compare FILE`
    controllers = ["hosm_smdo", "smc_sign"]
    dts = [0.001, 0.0005]

The file's keys are the fields of the core's scenario schema (crates/fahv-core/src/schema),
parsed by the core: errors carry `.file`, `.line`, `.column` and `.field` (the key's dotted
path). Syntax errors, unknown keys and wrong types raise `ScenarioFileError` (a
`fahv.VehicleFileError`); values the simulator rejects (dt <= 0, an unknown controller, no
trim at V0, h0, ...) raise `ScenarioValueError` (a `fahv.InvalidInputError`).
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any, Optional, Union

from . import _core
from ._files import as_path, check_text, read_text_file
from .errors import FahvError, InvalidInputError, ScenarioFileError, ScenarioValueError, TrimError
from .scenario import ControllerOptions, Scenario
from .vehicle import Vehicle


@dataclasses.dataclass
class ScenarioFile:
    """A parsed scenario file: the scenario plus the optional [montecarlo] / [compare] settings."""

    scenario: Scenario
    path: str
    montecarlo: dict
    compare: dict
    description: Optional[str] = None


def _resolve_vehicle(value: Optional[str], base: Optional[Path]) -> Optional[str]:
    """A vehicle given as a path is relative to the scenario file."""
    if value is not None and (value.endswith(".toml") or "/" in value or os.sep in value):
        p = Path(value).expanduser()
        if not p.is_absolute() and base is not None:
            p = base / p
        return str(p)
    return value


def _scenario(spec: dict, base: Optional[Path]) -> Scenario:
    spec = dict(spec)
    opts = spec.pop("controller_options")
    opts = {k: (tuple(v) if isinstance(v, list) else v) for k, v in opts.items()}
    if opts.get("limits") is not None:
        opts["limits"] = {k: tuple(v) for k, v in opts["limits"].items()}
    for key in ("vehicle", "design_vehicle"):
        spec[key] = _resolve_vehicle(spec[key], base)
    return Scenario(**spec, controller_options=ControllerOptions(**opts))


def loads(text: str, file: str = "<string>", *, validate: bool = True) -> ScenarioFile:
    """Parse scenario-file text. `validate` also checks the values the simulator would reject
    (it computes the initial trim, a few milliseconds)."""
    if not isinstance(file, str):
        raise InvalidInputError(f"file: expected the file's name as str, got {type(file).__name__}", field="file")
    doc = _core.parse_scenario_file(check_text(text, file, ScenarioFileError), file)
    base = Path(file).parent if file != "<string>" else None
    sc = _scenario(doc["scenario"], base)
    compare = dict(doc["compare"])
    if "controllers" in compare:
        compare["controllers"] = tuple(compare["controllers"])
    if "dts" in compare:
        compare["dts"] = tuple(compare["dts"])
    if validate:
        try:
            sc.validate()
        except (InvalidInputError, TrimError) as e:
            raise _located(e, text, file) from None
    return ScenarioFile(sc, file, dict(doc["montecarlo"]), compare, doc["description"])


def _located(e: FahvError, text: str, file: str) -> ScenarioValueError:
    """The error of a value the file gave, at the value's line and column."""
    field = e.field or ("V0" if isinstance(e, TrimError) else None)
    line, column = _core.locate_field(text, file, field) if field else (None, None)
    where = file + (f":{line}:{column}" if line else "")
    what = "V0, h0: no level-flight trim" if isinstance(e, TrimError) else ""
    msg = f"{where}: {what} ({e})" if what else f"{where}: {e}"
    return ScenarioValueError(msg, field=field, file=file, line=line, column=column)


def load(path: Union[str, os.PathLike], *, validate: bool = True) -> ScenarioFile:
    """Read and parse a scenario file."""
    p = as_path(path, "path")
    return loads(read_text_file(p, ScenarioFileError, "scenario file"), str(p), validate=validate)


def load_scenario(path: Union[str, os.PathLike], *, validate: bool = True) -> Scenario:
    """The `fahv.Scenario` of a scenario file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML scenario file (vehicle paths in it are relative to the file).
    validate : bool
        Also check the values the simulator would reject.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioFileError
        For a malformed file (with file, line, column and the key).
    ScenarioValueError
        For an invalid value (with its location and field).
    """
    return load(path, validate=validate).scenario


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def scenario_dict(sc: Scenario) -> dict:
    """The scenario as plain data (vehicle objects as their files, else their names)."""
    def veh(v):
        if isinstance(v, Vehicle):
            return v.file if v.file and v.file != "<string>" and Path(v.file).exists() else v.name
        return v

    d = sc.to_spec()
    d["vehicle"], d["design_vehicle"] = veh(sc.vehicle), veh(sc.design_vehicle)
    return d


def dumps(sc: Scenario) -> str:
    """TOML text that `loads` turns back into an equal scenario."""
    d = scenario_dict(sc)
    tables = {k: d.pop(k) for k in [k for k, v in d.items() if isinstance(v, dict)]}
    lines = [f"{k} = {_toml_value(v)}" for k, v in d.items() if v is not None]
    for table, values in tables.items():
        lines.append(f"\n[{table}]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in values.items() if v is not None)
    return "\n".join(lines) + "\n"


__all__ = ["ScenarioFile", "ScenarioFileError", "ScenarioValueError", "dumps", "load", "load_scenario", "loads",
           "scenario_dict"]
