"""Vehicle coefficients for the peers, read from fahv's own vehicle TOML files (the same
numbers fahv's Rust core uses)."""

from __future__ import annotations

import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

VEHICLE_DIR = Path(__file__).resolve().parents[2] / "python" / "fahv" / "vehicles"


def load(name: str = "parker2007") -> dict:
    """Flat dict section_key -> value (e.g. p["lift_CL_alpha"]), plus "thrust_qbar"."""
    doc = tomllib.loads((VEHICLE_DIR / f"{name}.toml").read_text(encoding="utf-8"))
    p = {"thrust_qbar": doc["thrust_law"] == "qbar"}
    for section, table in doc.items():
        if isinstance(table, dict) and section != "fit":
            for key, c in table.items():
                if isinstance(c, dict) and "value" in c:
                    p[key] = c["value"]
    return p
