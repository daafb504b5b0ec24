"""The README's and the API guide's sweep / plant / python-control and native-controller snippets run
as written."""

import re
import shutil
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]


def _block_after(text: str, heading: str) -> str:
    part = text.split(heading, 1)[1]
    return re.search(r"```python\n(.*?)```", part, re.S).group(1)


def _run(code: str, where: str) -> dict:
    ns: dict = {}
    exec(compile(code, where, "exec"), ns)
    return ns


def test_readme_sweep_and_control_snippet():
    pytest.importorskip("pandas")
    pytest.importorskip("control")
    ns = _run(_block_after((ROOT / "README.md").read_text(), "## Sweeps, the plant and python-control"), "README.md")
    assert len(ns["df"]) == 4 and ns["df"]["success"].all()
    assert ns["sys"].nstates == 13
    assert ns["resp"].outputs.shape == (13, 3)
    assert ns["data"].outputs.shape[0] == 13


def test_api_guide_native_controller_snippets():
    pytest.importorskip("scipy")
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    text = (ROOT / "docs" / "api-guide.md").read_text().split("### Compiled controllers: C, Numba", 1)[1]
    blocks = re.findall(r"```python\n(.*?)```", re.split(r"\n##+ ", text, maxsplit=1)[0], re.S)
    ns = _run(blocks[0], "api-guide.md")
    assert ns["res"].success and ns["res"].metrics["max_abs_err_h"] < 200.0
    try:
        import numba  # noqa: F401
    except ImportError:
        return
    exec(compile(blocks[1], "api-guide.md", "exec"), ns)
    assert ns["res_numba"].success
    assert abs(ns["res_numba"].states - ns["res"].states).max() <= 1e-9 * abs(ns["res"].states).max()


@pytest.mark.parametrize("heading", ["## 5.1 Sweeps", "## 5.2 The plant and python-control", "## 5.3 Notebooks and plotting"])
def test_api_guide_snippets(heading, capsys):
    pytest.importorskip("pandas")
    pytest.importorskip("control")
    ns = _run(_block_after((ROOT / "docs" / "api-guide.md").read_text(), heading), "api-guide.md")
    if heading.startswith("## 5.1"):
        assert len(ns["df"]) == 6 and ns["df"]["success"].all()
        assert ns["df"].columns[:2].tolist() == ["controller_options.lambda_h", "uncertainty.C_L"]
    elif heading.startswith("## 5.2"):
        assert "left the model's range" in capsys.readouterr().out
        assert ns["sys"].params["C_L"] == 1.05
        assert ns["resp"].outputs.shape == (13, 201)
    else:
        assert ns["df"].attrs["units"]["h"] == "ft"
        assert all(a.lines for a in ns["axes"].flat)


def test_api_guide_exogenous_snippet():
    """The commands-and-disturbances snippet runs, and what it sets shows in the result."""
    text = (ROOT / "docs" / "api-guide.md").read_text()
    ns = _run(_block_after(text, "## 2b. Commands, disturbances, actuator and sensor"), "api-guide.md")
    res = ns["res"]
    assert res.success, res.message
    assert ns["applied"].shape == res.time.shape and len(ns["fig"].axes) == 8
    assert abs(res.references["V_d"][-1] - 7730) < 20 and res.measured is not None
