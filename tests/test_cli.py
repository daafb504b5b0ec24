"""The `fahv` command line: subcommands, --json, --out, --help and exit codes."""

import csv
import json
import shutil
import subprocess
import sys

import fahv
import numpy as np
import pytest
from fahv import cli
from fahv.export import read_csv

COMMANDS = ["trim", "simulate", "montecarlo", "compare", "reproduce"]


def run(capsys, *argv):
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("cmd", [[]] + [[c] for c in COMMANDS], ids=["fahv", *COMMANDS])
def test_help_everywhere(capsys, cmd):
    rc, out, _ = run(capsys, *cmd, "--help")
    assert rc == 0
    assert out.startswith("usage: fahv")
    assert "exit codes" in out


def test_console_script_is_installed():
    exe = shutil.which("fahv")
    assert exe, "the fahv console script is not on PATH (pip install -e .)"
    p = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == f"fahv {fahv.__version__}"
    p = subprocess.run([sys.executable, "-m", "fahv", "simulate", "case9"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "unknown scenario 'case9'" in p.stderr


def test_trim_json(capsys):
    rc, out, _ = run(capsys, "trim", "--V", "7810", "--h", "87000", "--json")
    assert rc == 0
    d = json.loads(out)
    t = fahv.trim(fahv.scenarios.TRUTH, 7810, 87000)
    assert d["trim"]["alpha"] == pytest.approx(t.alpha, abs=1e-12)
    assert len(d["eigenvalues"]) == 13


def test_simulate_json_matches_the_api(capsys):
    rc, out, err = run(capsys, "simulate", "case1", "--duration", "35", "--json")
    assert rc == 0, err
    d = json.loads(out)
    sc = fahv.scenarios.case1()
    sc.duration = 35.0
    ref = fahv.simulate(sc)
    assert d["success"] is True and d["t_end"] == pytest.approx(35.0)
    # JSON has no NaN: metrics whose window the 35-s run never reached come back as null.
    got = {k: (float("nan") if v is None else v) for k, v in d["metrics"].items()}
    assert got == pytest.approx(ref.metrics, nan_ok=True)
    assert d["metrics"]["tv_delta_e"] is None and d["metrics"]["max_abs_err_V_after"] is not None
    assert "simulating case1" in err  # progress on stderr, stdout stays pure JSON


def test_simulate_scenario_file_with_out(capsys, tmp_path):
    f = tmp_path / "climb.toml"
    f.write_text('name = "climb"\ndh = 500.0\ndV = 20.0\nduration = 12.0\ncontroller = "hosm"\n[uncertainty]\nC_T = 0.95\n')
    out = tmp_path / "res"
    rc, stdout, err = run(capsys, "simulate", str(f), "--out", str(out), "--format", "csv,npz,mat")
    assert rc == 0, err
    assert "climb: ok" in stdout
    names = {p.name for p in out.iterdir()}
    assert {"climb.csv", "climb.npz", "climb.mat", "climb.scenario.toml", "climb_tracking.png", "climb_sliding.png"} <= names
    cols, meta = read_csv(out / "climb.csv")
    assert meta["scenario"]["uncertainty"]["C_T"] == 0.95 and meta["scenario"]["controller"] == "hosm"
    assert cols["h_d"][-1] > 85000.0
    # The written scenario reproduces the run.
    again = fahv.simulate(fahv.load_scenario(out / "climb.scenario.toml"))
    np.testing.assert_array_equal(again.states[4], cols["h"])


@pytest.mark.parametrize("argv,needle", [
    (["simulate", "case9"], "unknown scenario"),
    (["simulate", "case1", "--dt", "-1"], "dt: must be finite and > 0"),
    (["simulate", "case1", "--controller", "pid"], "controller: unknown name"),
    (["simulate", "case1", "--vehicle", "x-15"], "unknown vehicle"),
    (["simulate", "/nonexistent/file.toml"], "cannot read"),
    (["simulate"], "required"),
    (["simulate", "case1", "--duration", "abc"], "invalid float"),
    (["frobnicate"], "invalid choice"),
    (["trim", "--V", "100"], ""),
    (["montecarlo", "--runs", "0", "--duration", "5"], "runs"),
    (["compare", "--dts", "0.001,-1", "--duration", "5"], "dts"),
    (["reproduce", "--runs", "0"], "--runs"),
])
def test_usage_and_invalid_input_exit_2(capsys, argv, needle):
    rc, _, err = run(capsys, *argv)
    assert rc == 2, err
    assert needle in err


def test_malformed_scenario_file_exit_2_names_line(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('name = "bad"\n\n[controller_options]\nlamda_V = 0.5\n')
    rc, _, err = run(capsys, "simulate", str(f))
    assert rc == 2
    assert f"{f}:4:1: controller_options.lamda_V: unknown field" in err


def test_diverging_run_exits_1(capsys, tmp_path):
    f = tmp_path / "too-far.toml"
    f.write_text('dh = 40000.0\nduration = 600.0\n')
    rc, out, _ = run(capsys, "simulate", str(f), "--json")
    assert rc == 1
    d = json.loads(out)
    assert d["success"] is False and "left the model's domain" in d["message"]


def test_interrupt_exits_130(capsys, monkeypatch):
    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(fahv, "simulate", boom)
    rc, _, err = run(capsys, "simulate", "case1")
    assert rc == 130 and "interrupted" in err


def test_montecarlo_json_and_out(capsys, tmp_path):
    rc, out, err = run(capsys, "montecarlo", "--runs", "3", "--duration", "35", "--seed", "7", "--json",
                       "--out", str(tmp_path))
    assert rc == 0, err
    d = json.loads(out)
    assert d["runs"] == 3 and d["n_success"] == 3 and d["seed"] == 7
    with open(tmp_path / "summary.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["run"]) for r in rows] == [0, 1, 2]
    # The multipliers are the campaign's draws, inside the eq (4) box.
    for r, s in zip(rows, d["summary"]):
        assert 0.9 <= float(r["C_L"]) <= 1.1 and float(r["C_L"]) == s["C_L"]
    with np.load(tmp_path / "traces.npz") as z:
        assert z["h"].shape[0] == 3 and z["time"].size == z["h"].shape[1]
    assert (tmp_path / "montecarlo.png").stat().st_size > 10_000


def test_compare_shows_sign_law_chattering(capsys, tmp_path):
    rc, out, err = run(capsys, "compare", "--duration", "60", "--controllers", "hosm_smdo,smc_sign",
                       "--dts", "0.002,0.001", "--json", "--out", str(tmp_path))
    assert rc == 0, err
    d = json.loads(out)
    tv = {(r["controller"], r["dt"]): r["tv_delta_e"] for r in d["table"]}
    assert len(tv) == 4
    # Halving the step roughly doubles a sign law's total variation; a continuous law's does not grow.
    assert tv[("smc_sign", 0.001)] / tv[("smc_sign", 0.002)] > 1.6
    assert tv[("hosm_smdo", 0.001)] / tv[("hosm_smdo", 0.002)] < 1.2
    assert (tmp_path / "comparison.md").read_text().count("\n") == 6
