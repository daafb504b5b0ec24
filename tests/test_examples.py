"""Every script in examples/ runs (quick mode: FAHV_EXAMPLE_QUICK=1 shortens the runs)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("[0-9]*.py"))

# What each example must print (it computed something, not just started).
EXPECT = {
    "01_case1.py": "max |h - h_d| after",
    "02_scenario_file.py": "CSV round trip:",
    "03_monte_carlo.py": "4/4 runs finished",
    "04_compare.py": "smc_sign: total variation of delta_e at dt/2 over dt = ",
    "05_reproduce.py": "report:",
    "06_sweep_and_control.py": "sweep: 6 runs, best lambda_h = ",
    "07_user_controller.py": "Simulator gives the same bits: True",
    "08_lqr.py": "LQR through simulate and through Simulator, the same bits: True",
}


def test_every_example_is_covered():
    assert {p.name for p in EXAMPLES} == set(EXPECT)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path):
    env = dict(os.environ, FAHV_EXAMPLE_QUICK="1", FAHV_EXAMPLE_OUT=str(tmp_path), MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    assert EXPECT[path.name] in p.stdout, p.stdout[-2000:]
    if path.name == "04_compare.py":  # a sign law switches about every step: TV doubles at dt/2
        growth = float(re.search(r"smc_sign: total variation of delta_e at dt/2 over dt = ([\d.]+)", p.stdout).group(1))
        assert growth >= 1.8, p.stdout[-2000:]
    if path.name == "06_sweep_and_control.py":  # the envelope guard and the bridge ran
        assert "outside the envelope: state: alpha" in p.stdout and "to_control: 13 outputs" in p.stdout
    assert any(tmp_path.rglob("*.png")) or path.name == "02_scenario_file.py"
