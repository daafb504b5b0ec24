"""Shared by the examples: quick mode for the tests and where to write files."""

import os
import tempfile
from pathlib import Path

#: FAHV_EXAMPLE_QUICK=1 shortens every run (the tests set it); unset runs the paper's 300 s.
QUICK = os.environ.get("FAHV_EXAMPLE_QUICK", "") not in ("", "0")


def out_dir(name: str) -> Path:
    """FAHV_EXAMPLE_OUT/<name>, else a fresh temporary folder."""
    base = os.environ.get("FAHV_EXAMPLE_OUT")
    p = Path(base) / name if base else Path(tempfile.mkdtemp(prefix=f"fahv-{name}-"))
    p.mkdir(parents=True, exist_ok=True)
    return p
