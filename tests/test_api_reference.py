"""The public API has numpydoc docstrings, its examples run, and the pdoc reference builds
without a warning (issue 20, item 8)."""

import doctest
import inspect
import os
import subprocess
import sys

import fahv
import pytest

#: Public functions and methods that must carry numpydoc Parameters/Returns sections.
NUMPYDOC = [
    fahv.simulate, fahv.sweep, fahv.monte_carlo, fahv.compare, fahv.trim, fahv.linearize,
    fahv.io_linearization, fahv.envelope_map, fahv.load_scenario, fahv.vehicle, fahv.vehicles,
    fahv.Plant, fahv.Plant.derivatives, fahv.Plant.to_nlsys, fahv.SimulationResult.to_pandas,
    fahv.SimulationResult.to_control, fahv.controllers.CFunction,
]


def _public():
    for name in fahv.__all__:
        obj = getattr(fahv, name)
        if callable(obj) and not inspect.ismodule(obj):
            yield name, obj


@pytest.mark.parametrize("name, obj", list(_public()), ids=lambda v: v if isinstance(v, str) else "")
def test_every_export_is_documented(name, obj):
    doc = inspect.getdoc(obj)
    assert doc and len(doc) > 20, f"{name} has no docstring"


@pytest.mark.parametrize("obj", NUMPYDOC, ids=lambda o: o.__qualname__)
def test_numpydoc_sections(obj):
    doc = inspect.getdoc(obj)
    sections = [s for s in ("Parameters\n----------", "Returns\n-------") if s in doc]
    assert sections, f"{obj.__qualname__}: no numpydoc Parameters/Returns section"
    if "Parameters\n----------" in doc and not inspect.isclass(obj):
        params = [p for p in inspect.signature(obj).parameters if p not in ("self",)]
        body = doc.split("Parameters\n----------", 1)[1]
        for p in params:
            assert f"\n{p} :" in "\n" + body or f"{p}, " in body or f", {p} :" in body, \
                f"{obj.__qualname__}: parameter {p} undocumented"


@pytest.mark.parametrize("obj", [fahv.simulate, fahv.sweep, fahv.trim, fahv.Plant, fahv.Plant.to_nlsys,
                                 fahv.controllers.CFunction],
                         ids=lambda o: o.__qualname__)
def test_docstring_examples_run(obj):
    pytest.importorskip("pandas")
    pytest.importorskip("control")
    finder, runner = doctest.DocTestFinder(recurse=False), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    tests = finder.find(obj, obj.__qualname__, globs={})
    assert tests and tests[0].examples, f"{obj.__qualname__}: no Examples"
    for t in tests:
        runner.run(t)
    assert runner.failures == 0


def test_pdoc_reference_builds_without_warnings(tmp_path):
    pytest.importorskip("pdoc")
    out = tmp_path / "api"
    env = dict(os.environ, MPLBACKEND="Agg")
    # pdoc has no warnings-as-errors switch: Python's -W error turns its warnings.warn
    # calls into failures, and stderr is checked for anything it printed.
    p = subprocess.run([sys.executable, "-W", "error", "-m", "pdoc", "-d", "numpy", "fahv", "-o", str(out)],
                       capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "warn" not in p.stderr.lower(), p.stderr[-3000:]
    page = (out / "fahv.html").read_text()
    for name in ("sweep", "to_nlsys", "to_control", "Plant", "simulate"):
        assert name in page, name
    assert (out / "fahv" / "sweep.html").exists()
    assert "Parameters" in (out / "fahv" / "sweep.html").read_text()
