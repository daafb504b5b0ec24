"""The command line and its outputs (issue 21, class 5): every option and --out are checked
before any run and before any progress line; a parse error exits 2 with a message, never a
traceback; a reader that closes stdout ends the output quietly; a controller that outputs a
non-finite value is reported as the controller's fault."""

from __future__ import annotations

import json
import subprocess
import sys

import fahv
import pytest
from fahv import cli

PROGRESS = ("fahv: simulating", "fahv: Monte-Carlo", "fahv: comparing", "fahv: note:")


def run(capsys, *argv):
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture
def no_runs(monkeypatch):
    """Fail the test if anything runs a simulation."""
    def boom(*a, **k):
        raise AssertionError("a run started before the arguments were checked")

    monkeypatch.setattr(fahv._core, "simulate", boom)
    monkeypatch.setattr(fahv._core, "simulate_many", boom)


BAD = [
    (["compare", "--dts", "0.001,"], "--dts: expected a comma-separated list without empty items"),
    (["compare", "--dts", "0.002,abc"], "--dts: invalid float value: 'abc'"),
    (["compare", "--dts", ","], "--dts"),
    (["compare", "--dts", "nan"], "--dts: must be finite"),
    (["compare", "--dts", "1e400"], "--dts: must be finite"),
    (["compare", "--dts", "0"], "--dts: must be > 0"),
    (["compare", "--dts", "0.001,0.5", "--duration", "1"], "dt: 0.5 s is too large"),
    (["compare", "--controllers", "hosm,,smc_sign"], "--controllers"),
    (["compare", "--controllers", "lqr"], "unknown controller(s) ['lqr']"),
    (["montecarlo", "--seed", "-1"], "--seed: must be >= 0"),
    (["montecarlo", "--seed", "1.5"], "--seed: invalid int value"),
    (["montecarlo", "--workers", "0"], "--workers: must be >= 1"),
    (["montecarlo", "--runs", "-3"], "--runs: must be >= 1"),
    (["montecarlo", "--duration", "1e6"], "duration"),
    (["montecarlo", "--dt", "0.5"], "dt: 0.5 s is too large"),
    (["simulate", "case1", "--format", "csv,xls"], "unknown format(s) ['xls']"),
    (["simulate", "case1", "--record-every", "0"], "--record-every: must be >= 1"),
    (["simulate", "case1", "--dt", "nan"], "dt: must be finite and > 0"),
    (["simulate", "case1", "--duration", "1e6", "--record-every", "1"], "record_every: duration = 1000000 s"),
    (["simulate", "case1", "--controller", "pid"], "controller: unknown name"),
    (["trim", "--V", "nan"], "--V: must be finite"),
    (["reproduce", "--duration", "-1"], "--duration: must be > 0"),
    (["reproduce", "--seed", "-2"], "--seed: must be >= 0"),
    (["reproduce", "--vehicle", "x-43"], "vehicle: unknown vehicle 'x-43'"),
    (["simulate", "case1", "--vehicle", "/dev/zero"], "must be a regular file"),
]


@pytest.mark.parametrize("argv,needle", BAD, ids=[" ".join(b[0]) for b in BAD])
def test_bad_options_exit_2_with_a_message_before_any_run_or_progress(capsys, no_runs, argv, needle):
    rc, _out, err = run(capsys, *argv)
    assert rc == 2, err
    assert needle in err, err
    assert "Traceback" not in err and not any(p in err for p in PROGRESS), err


@pytest.mark.parametrize("cmd", [["simulate", "case1"], ["montecarlo", "--runs", "2"], ["compare"], ["reproduce"]])
def test_an_out_that_is_a_file_fails_before_any_run(capsys, no_runs, tmp_path, cmd):
    f = tmp_path / "a-file"
    f.write_text("x")
    rc, _, err = run(capsys, *cmd, "--duration", "1", "--out", str(f))
    assert rc == 2 and f"--out: {f} is a file, not a folder" in err, err
    assert not any(p in err for p in PROGRESS), err
    rc, _, err = run(capsys, *cmd, "--duration", "1", "--out", str(f / "below"))
    assert rc == 2 and "--out: cannot write into" in err, err


def test_a_campaign_folder_of_another_campaign_fails_before_any_run_or_progress(capsys, tmp_path):
    base = ["montecarlo", "--runs", "2", "--duration", "1", "--out", str(tmp_path)]
    assert run(capsys, *base)[0] == 0
    rc, _, err = run(capsys, *base[:-2], "--seed", "3", "--out", str(tmp_path))
    assert rc == 2 and "holds a different campaign (seed (0 there, 3 here) differs)" in err, err
    assert "Monte-Carlo" not in err


@pytest.mark.parametrize("argv", [["compare", "--dts", "0.001,"], ["montecarlo", "--seed", "-1", "--runs", "1"]])
def test_no_traceback_from_the_installed_command(argv):
    p = subprocess.run([sys.executable, "-m", "fahv", *argv], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr and "error:" in p.stderr, p.stderr


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX pipes")
@pytest.mark.parametrize("argv", [
    ["simulate", "case1", "--duration", "1", "--json"],
    ["montecarlo", "--runs", "60", "--duration", "1", "--json"],
    ["compare", "--duration", "1"],
])
def test_a_reader_that_closes_stdout_early_ends_the_output_quietly(argv):
    """`fahv ... | head -c 10`: used to end in '[Errno 32] Broken pipe' and exit 2."""
    p = subprocess.Popen([sys.executable, "-m", "fahv", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    head = p.stdout.read(10)
    p.stdout.close()
    err = p.stderr.read().decode()
    p.wait(120)
    assert len(head) == 10
    assert p.returncode == 0, err
    for bad in ("Traceback", "BrokenPipe", "Broken pipe", "Exception ignored", "error"):
        assert bad not in err, err


def test_a_non_finite_controller_output_is_the_controllers_fault(capsys, tmp_path):
    f = tmp_path / "huge-gain.toml"
    f.write_text('controller = "smc_sign"\nduration = 2.0\n[controller_options]\nsmc_k = [1e308, 1e308]\n')
    rc, out, _ = run(capsys, "simulate", str(f), "--json")
    assert rc == 1
    d = json.loads(out)
    assert d["message"] == "controller produced a non-finite phi_c at t = 0 s (inf)" and d["t_end"] == 0
    sc = fahv.load_scenario(f)
    res = fahv.simulate(sc)
    assert not res.success and "state V is not finite" not in res.message
    assert res.time.size == 1 and bool((res.states == res.states).all())  # the initial sample, finite
