"""The hand-written stub of fahv._core names exactly what the native module exports, and the
native test-vector entry points reproduce reference values of Hong's law (paper eq 18, with the
exponents of docs/paper-deviations.md D10-D11) and of the observer's rate (eq 26 with A_i in
its input, D13), the same ones the core crate's unit tests check."""

import ast
from pathlib import Path

import fahv
import numpy as np
import pytest
from fahv import _core

STUB = Path(fahv.__file__).with_name("_core.pyi")


def stub_names():
    tree = ast.parse(STUB.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names - {"FloatArray"}


def test_stub_matches_module():
    exported = {n for n in dir(_core) if not n.startswith("_") or n == "__version__"}
    exported = {n for n in exported if not n.startswith("__") or n == "__version__"}
    assert stub_names() == exported
    assert (Path(fahv.__file__).parent / "py.typed").exists()


def test_native_hong_and_smdo_vectors():
    w = _core.hong_virtual_controls([-20.0, 3.0, 1.0, -0.5], [0.2, 0.3, 0.5, 7.0], -0.1)
    np.testing.assert_allclose(w, [2.964537796, -0.0248726213, -0.5019783453, -0.3184831765], rtol=1e-9)
    r = _core.smdo_rate([0.5, 0.1, -0.2], 0.3, 0.05, -0.1)
    np.testing.assert_allclose(r, [-0.6898636223, -2.136777882, -3.3], rtol=1e-9)
    with pytest.raises(fahv.InvalidInputError, match="p must lie"):
        _core.hong_virtual_controls([0.0] * 4, [1.0] * 4, 0.1)
