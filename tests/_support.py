"""Helpers shared by several test modules."""

import importlib.util
import sys
from pathlib import Path
from typing import Optional

ROOT = Path(__file__).resolve().parents[1]


def load_script(filename: str):
    """tools/`filename` as a module (the tools are scripts, not part of the package), loaded
    once under the name the tools themselves use for each other (fahv_<stem>_script)."""
    name = f"fahv_{Path(filename).stem}_script"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / filename)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def same_run(a, b):
    """Assert two `SimulationResult`s bitwise equal: time, states, inputs, every metric."""
    import numpy as np

    assert np.array_equal(a.time, b.time)
    assert np.array_equal(a.states, b.states)
    assert np.array_equal(a.inputs, b.inputs)
    for k in a.metrics:
        assert np.array_equal(a.metrics[k], b.metrics[k], equal_nan=True), k


def load_fit_script():
    """tools/fit_derived.py as a module."""
    return load_script("fit_derived.py")


def run_python(code: str, timeout: float = 120, env: Optional[dict] = None, **kw):
    """Run `code` in a fresh interpreter (a crash or a hang there cannot take the test run
    with it); returns the CompletedProcess, or raises subprocess.TimeoutExpired."""
    import os
    import subprocess

    full_env = dict(os.environ, PYTHONUNBUFFERED="1", **(env or {}))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout,
                          env=full_env, **kw)


def child_result(code: str, timeout: float = 120, env: Optional[dict] = None) -> dict:
    """Run `code` in a child that must print one JSON line last; returns that line's data, with
    the child's return code (a signal is negative) under "returncode" when it printed nothing."""
    import json

    p = run_python(code, timeout=timeout, env=env)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"returncode": p.returncode, "stderr": p.stderr[-2000:]}
    return json.loads(lines[-1])
