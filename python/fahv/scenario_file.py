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

Errors name the file, the line and the key: TOML syntax errors raise `ScenarioFileError`
(a `fahv.VehicleFileError`), unknown keys and wrong types `ScenarioFileError`, and values the
simulator rejects (dt <= 0, an unknown controller, ...) `ScenarioValueError` (a
`fahv.InvalidInputError`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any, Optional, Union

from .errors import InvalidInputError, TrimError, VehicleFileError
from .plant import UNCERTAINTY_KEYS
from .scenario import CONTROLLERS, ControllerOptions, Scenario
from .vehicle import Vehicle

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


class ScenarioFileError(VehicleFileError):
    """A scenario file is malformed (syntax, unknown key, wrong type). Names file, line, key."""


class ScenarioValueError(InvalidInputError):
    """A scenario file parses but a value is invalid (names file, line, key)."""


# Expected types: "float", "int", "str", "bool", ("floats", n) for a list of n numbers,
# ("strs", None) / ("floats", None) for lists of any length.
_TOP = {
    "name": "str",
    "description": "str",
    "vehicle": "str",
    "design_vehicle": "str",
    "V0": "float",
    "h0": "float",
    "dV": "float",
    "dh": "float",
    "controller": "str",
    "dt": "float",
    "duration": "float",
    "record_every": "int",
    "initial_state": ("floats", 13),
    "initial_inputs": ("floats", 2),
    "mass_scale": "float",
    "inertia_scale": "float",
    # Metric windows may also sit at the top level (they are Scenario fields).
    "tracking_from": "float",
    "chatter_from": "float",
    "final_window": "float",
    "settle_eps": "float",
    "highpass_hz": "float",
}
_METRICS = {k: "float" for k in ("tracking_from", "chatter_from", "final_window", "settle_eps", "highpass_hz")}
_OPTIONS = {
    "lambda_V": "float",
    "lambda_h": "float",
    "gains_V": ("floats", 3),
    "gains_h": ("floats", 4),
    "p": "float",
    "smdo_L": "float",
    "smdo_lambda": ("floats", 3),
    "observer_step": "str",
    "law_step": "str",
    "elevator_lift": "str",
    "lift_tau": "float",
    "smc_lambda": ("floats", 2),
    "smc_k": ("floats", 2),
    "smc_boundary": ("floats", 2),
    "limits": "table",
}
_LIMITS = {"phi_c": ("floats", 2), "delta_e": ("floats", 2)}
_PREFILTER = {"omega": "float", "zeta": "float", "order": "int"}
_UNCERTAINTY = {k: "float" for k in UNCERTAINTY_KEYS}
_DISPERSIONS = {"V0": "float", "h0": "float", "mass": "float", "inertia": "float"}
_MONTECARLO = {"runs": "int", "seed": "int", "workers": "int", "record_every": "int"}
_COMPARE = {"controllers": ("strs", None), "dts": ("floats", None)}
_TABLES = {
    "controller_options": _OPTIONS,
    "prefilter": _PREFILTER,
    "uncertainty": _UNCERTAINTY,
    "dispersions": _DISPERSIONS,
    "metrics": _METRICS,
    "montecarlo": _MONTECARLO,
    "compare": _COMPARE,
}

_ALIASES = {"controller_options.limits": _LIMITS}


@dataclasses.dataclass
class ScenarioFile:
    """A parsed scenario file: the scenario plus the optional [montecarlo] / [compare] settings."""

    scenario: Scenario
    path: str
    montecarlo: dict
    compare: dict


def find_line(text: str, key: str, table: Optional[str] = None) -> Optional[int]:
    """1-based line of `key = ...` inside `[table]` (or at the top level when table is None;
    "a.b" finds `b = { key = ... }` in `[a]` or `key = ...` in `[a.b]`), else the first line
    mentioning the key; None if not found."""
    lines = text.splitlines()
    k = re.escape(key)
    key_re = re.compile(r"^\s*(?:\"%s\"|'%s'|%s)\s*=" % (k, k, k))
    inline_re = re.compile(r"[{,]\s*(?:\"%s\"|%s)\s*=" % (k, k))
    header_re = re.compile(r"^\s*\[\s*([^\]]+?)\s*\]")
    parent, child = (table.split(".", 1) + [None])[:2] if table else (None, None)
    current = None
    for i, line in enumerate(lines, 1):
        m = header_re.match(line)
        if m:
            current = m.group(1).strip().strip('"')
            continue
        if current == table and key_re.match(line):
            return i
        if table is not None:
            # an inline table: `child = { key = ... }` in [parent], or `table = { key = ...}` on top
            holder, name = (parent, child) if child else (None, table)
            if current == holder and re.match(r"^\s*%s\s*=" % re.escape(name), line) and inline_re.search(line):
                return i
    word = re.compile(r"\b%s\b" % k)
    for i, line in enumerate(lines, 1):
        if word.search(line.split("#", 1)[0]):
            return i
    return None


def _where(file: str, text: str, key: str, table: Optional[str]) -> str:
    line = find_line(text, key.rsplit(".", 1)[-1], table)
    full = f"{table}.{key}" if table else key
    return f"{file}:{line}: {full}" if line else f"{file}: {full}"


def _type_name(v: Any) -> str:
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}.get(type(v), type(v).__name__)


def _check(value: Any, kind: Any) -> Optional[str]:
    """None if `value` matches `kind`, else a description of what was expected."""
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return "a number"
        if not math.isfinite(float(value)):
            return "a finite number"
        return None
    if kind == "int":
        return None if isinstance(value, int) and not isinstance(value, bool) else "an integer"
    if kind == "str":
        return None if isinstance(value, str) else "a string"
    if kind == "table":
        return None if isinstance(value, dict) else "a table"
    what, n = kind
    if not isinstance(value, list):
        return f"an array of {n or 'any number of'} {'numbers' if what == 'floats' else 'strings'}"
    if n is not None and len(value) != n:
        return f"an array of {n} numbers (got {len(value)})"
    for v in value:
        bad = _check(v, "float" if what == "floats" else "str")
        if bad:
            return f"an array of {'numbers' if what == 'floats' else 'strings'} (an element is {_type_name(v)} {v!r})"
    return None


def _validate_table(doc: dict, schema: dict, file: str, text: str, table: Optional[str]) -> None:
    for key, value in doc.items():
        if table is None and key in _TABLES:
            if not isinstance(value, dict):
                raise ScenarioFileError(f"{_where(file, text, key, None)}: expected a table, got {_type_name(value)}")
            _validate_table(value, _TABLES[key], file, text, key)
            continue
        if key not in schema:
            allowed = sorted(schema) + (sorted(f"[{t}]" for t in _TABLES) if table is None else [])
            raise ScenarioFileError(f"{_where(file, text, key, table)}: unknown key; expected one of {', '.join(allowed)}")
        bad = _check(value, schema[key])
        if bad:
            raise ScenarioFileError(f"{_where(file, text, key, table)}: expected {bad}, got {_type_name(value)} {value!r}")
        sub = _ALIASES.get(f"{table}.{key}")
        if sub is not None:
            _validate_table(value, sub, file, text, f"{table}.{key}")


def _resolve_vehicle(value: str, base: Optional[Path]) -> str:
    if value.endswith(".toml") or "/" in value or os.sep in value:
        p = Path(value).expanduser()
        if not p.is_absolute() and base is not None:
            p = base / p
        return str(p)
    return value


def loads(text: str, file: str = "<string>", *, validate: bool = True) -> ScenarioFile:
    """Parse scenario-file text. `validate` also checks the values the simulator would reject
    (it computes the initial trim, a few milliseconds)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"at line (\d+)", str(e))
        at = f"{file}:{m.group(1)}" if m else file
        raise ScenarioFileError(f"{at}: TOML syntax error: {e}") from None
    _validate_table(doc, _TOP, file, text, None)
    base = Path(file).parent if file != "<string>" else None
    fields: dict = {}
    for key, value in doc.items():
        if key in _TABLES or key == "description":
            continue
        if key in ("vehicle", "design_vehicle"):
            value = _resolve_vehicle(value, base)
        elif _TOP[key] == "float":
            value = float(value)
        fields[key] = value
    for key, value in doc.get("metrics", {}).items():
        if key in fields:
            raise ScenarioFileError(f"{_where(file, text, key, 'metrics')}: also given at the top level")
        fields[key] = float(value)
    if "name" not in fields:
        fields["name"] = Path(file).stem if file != "<string>" else "custom"
    opts = dict(doc.get("controller_options", {}))
    for k, v in list(opts.items()):
        if k == "limits":
            opts[k] = {kk: tuple(float(x) for x in vv) for kk, vv in v.items()}
            missing = {"phi_c", "delta_e"} - set(opts[k])
            if missing:
                raise ScenarioFileError(f"{_where(file, text, 'limits', 'controller_options')}: missing {sorted(missing)}")
        elif isinstance(v, list):
            opts[k] = tuple(float(x) for x in v)
        elif _OPTIONS[k] == "float":
            opts[k] = float(v)
    prefilter = {"omega": 0.06, "zeta": 0.95, "order": 2}
    prefilter.update(doc.get("prefilter", {}))
    uncertainty = {k: 1.0 for k in UNCERTAINTY_KEYS}
    uncertainty.update({k: float(v) for k, v in doc.get("uncertainty", {}).items()})
    dispersions = {k: float(v) for k, v in doc.get("dispersions", {}).items()}
    sc = Scenario(**fields, controller_options=ControllerOptions(**opts), prefilter=prefilter, uncertainty=uncertainty,
                  dispersions=dispersions)
    mc = dict(doc.get("montecarlo", {}))
    cmp = dict(doc.get("compare", {}))
    if "controllers" in cmp:
        cmp["controllers"] = tuple(cmp["controllers"])
        for c in cmp["controllers"]:
            if c not in CONTROLLERS:
                raise ScenarioValueError(f"{_where(file, text, 'controllers', 'compare')}: unknown controller {c!r}; expected one of {list(CONTROLLERS)}")
    if "dts" in cmp:
        cmp["dts"] = tuple(float(x) for x in cmp["dts"])
        if any(not d > 0 for d in cmp["dts"]):
            raise ScenarioValueError(f"{_where(file, text, 'dts', 'compare')}: every step must be > 0, got {list(cmp['dts'])}")
    for k in ("runs", "workers", "record_every"):
        if k in mc and mc[k] < 1:
            raise ScenarioValueError(f"{_where(file, text, k, 'montecarlo')}: must be >= 1, got {mc[k]}")
    if validate:
        try:
            sc.to_native()
        except InvalidInputError as e:
            raise _locate(e, file, text) from None
        except TrimError as e:
            line = find_line(text, "V0") or find_line(text, "h0")
            at = f"{file}:{line}" if line else file
            raise ScenarioValueError(f"{at}: V0, h0: no level-flight trim ({e})") from None
    return ScenarioFile(sc, file, mc, cmp)


def _locate(e: InvalidInputError, file: str, text: str) -> InvalidInputError:
    """Re-raise a field-named InvalidInputError ("dt: must be > 0") with the file and line."""
    msg = str(e)
    field = msg.split(":", 1)[0].strip()
    if " " in field or not field:
        return ScenarioValueError(f"{file}: {msg}")
    parts = field.split(".")
    key = parts[-1]
    table = ".".join(parts[:-1]) or None
    if table is None and key in _METRICS and find_line(text, key, None) is None:
        table = "metrics"
    line = find_line(text, key, table)
    rest = msg.split(":", 1)[1].strip() if ":" in msg else msg
    cls = ScenarioValueError
    if line is None:
        return cls(f"{file}: {field}: {rest}")
    return cls(f"{file}:{line}: {field}: {rest}")


def load(path: Union[str, os.PathLike], *, validate: bool = True) -> ScenarioFile:
    """Read and parse a scenario file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise ScenarioFileError(f"{p}: cannot read ({e.strerror})") from None
    return loads(text, str(p), validate=validate)


def load_scenario(path: Union[str, os.PathLike], *, validate: bool = True) -> Scenario:
    """The `fahv.Scenario` of a scenario file."""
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
    """The scenario as plain data (vehicle objects as their names or files)."""
    def veh(v):
        if isinstance(v, Vehicle):
            return v.file if v.file and v.file != "<string>" and Path(v.file).exists() else v.name
        return v

    d: dict = {}
    for f in dataclasses.fields(Scenario):
        v = getattr(sc, f.name)
        if f.name in ("vehicle", "design_vehicle"):
            v = veh(v)
        elif f.name == "controller_options":
            v = {k: (list(x) if isinstance(x, tuple) else x) for k, x in dataclasses.asdict(v).items()}
            if v.get("limits") is not None:
                v["limits"] = {k: [float(a) for a in x] for k, x in v["limits"].items()}
        elif f.name in ("initial_state", "initial_inputs") and v is not None:
            v = [float(x) for x in v]
        elif isinstance(v, dict):
            v = dict(v)
        d[f.name] = v
    return d


def dumps(sc: Scenario) -> str:
    """TOML text that `loads` turns back into an equal scenario."""
    d = scenario_dict(sc)
    lines = []
    for k in ("name", "vehicle", "design_vehicle", "V0", "h0", "dV", "dh", "controller", "dt", "duration",
              "record_every", "initial_state", "initial_inputs", "mass_scale", "inertia_scale"):
        if d[k] is not None:
            lines.append(f"{k} = {_toml_value(d[k])}")
    lines.append("\n[controller_options]")
    for k, v in d["controller_options"].items():
        if v is not None:
            lines.append(f"{k} = {_toml_value(v)}")
    tables = [("prefilter", None), ("uncertainty", None), ("metrics", list(_METRICS))]
    if d["dispersions"]:
        tables.insert(2, ("dispersions", None))
    for table, keys in tables:
        lines.append(f"\n[{table}]")
        src = d[table] if keys is None else {k: d[k] for k in keys}
        for k, v in src.items():
            lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


__all__ = ["ScenarioFile", "ScenarioFileError", "ScenarioValueError", "dumps", "find_line", "load",
           "load_scenario", "loads", "scenario_dict"]
