"""The campaign store (issue 21, class 2): `monte_carlo(out=...)` and `fahv montecarlo --out`
store every run as it finishes, resume only the campaign that wrote the folder, refuse damaged
or foreign folders with a `CampaignStoreError` naming the file and the remedy, repair on
request, lock out a second writer, and survive SIGKILL at any moment bitwise."""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
import zipfile

import fahv
import numpy as np
import pytest
from fahv import _core, cli
from fahv._json import jsonable

# The files of a campaign folder (docs/reliability.md).
MANIFEST, LOCK = "manifest.json", ".fahv-campaign.lock"

RUNS, SEED = 6, 4


def short(duration=2.0):
    return fahv.scenarios.case2().copy(duration=duration)


def campaign(out=None, sc=None, **kw):
    kw = {"runs": RUNS, "seed": SEED, "record_every": 50, "progress": False, **kw}
    return fahv.monte_carlo(sc or short(), out=out, **kw)


def bits(camp) -> list:
    """Everything a campaign holds, as exact bytes (NaN-safe)."""
    out = []
    for r in camp.records:
        meta = {k: v for k, v in r.items() if k not in ("time", "traces")}
        out.append((json.dumps(meta, sort_keys=True), r["time"].tobytes(),
                    tuple(r["traces"][k].tobytes() for k in sorted(r["traces"]))))
    return out


@pytest.fixture(scope="module")
def reference():
    return bits(campaign())


def run_files(folder):
    return sorted(p.name for p in folder.glob("run-*.npz"))


# ---- storing and resuming ------------------------------------------------------------------

def test_the_cli_stores_each_run_as_it_finishes_and_resumes(tmp_path, capsys, monkeypatch):
    """Ctrl-C (exit 130) used to lose every finished run of `fahv montecarlo --out`."""
    import fahv.montecarlo as mc

    real = mc.run_chunk
    calls = []

    def interrupted_in_the_second_chunk(*a, **k):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return real(*a, **k)

    width = fahv._core.lane_width()  # a chunk is one batch: eight runs with AVX-512, else four
    runs = width + 2
    argv = ["montecarlo", "--runs", str(runs), "--duration", "2", "--seed", "4", "--workers", "1", "--json",
            "--out", str(tmp_path)]
    monkeypatch.setattr(mc, "run_chunk", interrupted_in_the_second_chunk)
    assert cli.main(argv) == 130
    # The first chunk (one batch of the batched loop) is stored.
    assert run_files(tmp_path / "runs") == [f"run-{i:06d}.npz" for i in range(width)]
    assert (tmp_path / "runs" / MANIFEST).exists()
    monkeypatch.setattr(mc, "run_chunk", real)
    capsys.readouterr()
    assert cli.main(argv) == 0
    captured = capsys.readouterr()
    assert f"{width} stored in" in captured.err and "resuming" in captured.err
    resumed = json.loads(captured.out)
    fresh = fahv.monte_carlo(short(), runs=runs, seed=4, workers=1, progress=False)
    np.testing.assert_equal(resumed["summary"], json.loads(json.dumps(jsonable(fresh.summary))))


@pytest.mark.parametrize("change", [
    {"dispersions": {"V0": 5.0}}, {"dispersions": {"mass": 0.01}}, {"controller_options": {"smdo_L": 3.5}},
    {"dh": 1999.0}, {"prefilter": {"omega": 0.07}}, {"highpass_hz": 2.0}, {"name": "renamed"},
    {"seed": SEED + 1}, {"bound": 0.05}, {"record_every": 25}, {"runs": RUNS + 1},
])
def test_a_resume_of_another_campaign_is_refused(tmp_path, change):
    """Every field that changes a run is fingerprinted (dispersions were not, and runs mixed)."""
    campaign(tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    kw = {k: v for k, v in change.items() if k in ("seed", "bound", "record_every", "runs")}
    sc = short()
    for k, v in change.items():
        if k == "controller_options":
            sc.controller_options = fahv.ControllerOptions(**v)
        elif k not in kw:
            setattr(sc, k, {**getattr(sc, k), **v} if isinstance(v, dict) else v)
    with pytest.raises(fahv.CampaignStoreError, match="holds a different campaign") as info:
        campaign(tmp_path, sc=sc, **kw)
    key = next(iter(change))
    assert key in str(info.value) and info.value.file == str(tmp_path / MANIFEST) and info.value.field == "out"
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.name != LOCK} == \
        {k: v for k, v in before.items() if k != LOCK}


def test_the_vehicle_text_fahv_version_and_cpu_path_are_fingerprinted(tmp_path, monkeypatch):
    veh = tmp_path / "v.toml"
    text = fahv.vehicle("parker2007").text
    veh.write_text(text)
    store = tmp_path / "store"
    campaign(store, sc=short().copy(vehicle=str(veh)))
    veh.write_text(text + "\n# edited: another vehicle for the fingerprint\n")
    with pytest.raises(fahv.CampaignStoreError, match="truth vehicle file's text"):
        campaign(store, sc=short().copy(vehicle=str(veh)))
    veh.write_text(text)
    campaign(store, sc=short().copy(vehicle=str(veh)))
    monkeypatch.setattr(_core, "CPU_PATH", "elsewhere")
    with pytest.raises(fahv.CampaignStoreError, match="cpu_path"):
        campaign(store, sc=short().copy(vehicle=str(veh)))
    monkeypatch.setattr(_core, "__version__", "0.0.0-other")
    with pytest.raises(fahv.CampaignStoreError, match="fahv_version"):
        campaign(store, sc=short().copy(vehicle=str(veh)))


def test_the_vehicle_file_is_read_once_per_campaign(tmp_path, reference):
    """Editing (or deleting) a vehicle file while its campaign runs changes none of its runs."""
    veh = tmp_path / "v.toml"
    veh.write_text(fahv.vehicle(fahv.scenarios.TRUTH).text)

    def vandal(done, total):
        if done:
            veh.write_text("not a vehicle [")

    camp = campaign(tmp_path / "store", sc=short().copy(vehicle=str(veh)), progress=vandal, chunk_size=1)
    assert bits(camp) == reference and camp.scenario.vehicle == str(veh)


def test_run_files_without_a_manifest_are_refused_then_repaired(tmp_path, reference):
    campaign(tmp_path)
    (tmp_path / MANIFEST).unlink()
    with pytest.raises(fahv.CampaignStoreError, match=r"no manifest\.json") as info:
        campaign(tmp_path)
    assert "repair=True" in str(info.value) and info.value.file == str(tmp_path / MANIFEST)
    # A run file of another campaign among them is discarded by the repair; the rest are kept.
    other = tmp_path / "other"
    campaign(other, seed=SEED + 1)
    shutil.copy(other / "run-000002.npz", tmp_path / "run-000002.npz")
    shutil.rmtree(other)
    camp = campaign(tmp_path, repair=True)
    assert camp.discarded == ["run-000002.npz"]
    assert bits(camp) == reference and (tmp_path / MANIFEST).exists()


# ---- damaged files ---------------------------------------------------------------------------

def _rewrite(path, meta=None, drop=None, time=None):
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    if meta is not None:
        arrays["meta"] = np.array(json.dumps(meta(json.loads(str(arrays["meta"])))))
    if drop:
        arrays.pop(drop)
    if time is not None:
        arrays["time"] = time
    with open(path, "wb") as f:
        np.savez(f, **arrays)


DAMAGE = {
    "truncated": lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
    "garbage": lambda p: p.write_bytes(os.urandom(3000)),
    "empty": lambda p: p.write_bytes(b""),
    "a pickle": lambda p: p.write_bytes(b"\x80\x04K\x01."),
    "meta is a list": lambda p: _rewrite(p, meta=lambda m: [m]),
    "meta lacks t_end": lambda p: _rewrite(p, meta=lambda m: {k: v for k, v in m.items() if k != "t_end"}),
    "meta has text for a number": lambda p: _rewrite(p, meta=lambda m: {**m, "C_L": "1.0"}),
    "meta names another run": lambda p: _rewrite(p, meta=lambda m: {**m, "run": 5}),
    "metrics not numbers": lambda p: _rewrite(p, meta=lambda m: {**m, "metrics": {"x": "y"}}),
    "missing trace": lambda p: _rewrite(p, drop="trace_h"),
    "missing meta": lambda p: _rewrite(p, drop="meta"),
    "time of another length": lambda p: _rewrite(p, time=np.zeros(3)),
    "a zip of something else": lambda p: zipfile.ZipFile(p, "w").writestr("x.txt", "hello"),
}


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_a_damaged_run_file_is_named_and_repair_reruns_it(tmp_path, reference, damage):
    campaign(tmp_path)
    bad = tmp_path / "run-000003.npz"
    DAMAGE[damage](bad)
    with pytest.raises(fahv.CampaignStoreError) as info:
        campaign(tmp_path)
    e = info.value
    assert e.file == str(bad) and str(e).startswith(f"{bad}: damaged run file") and "repair=True" in str(e), str(e)
    camp = campaign(tmp_path, repair=True)
    assert camp.discarded == [bad.name]
    assert bits(camp) == reference
    assert bits(campaign(tmp_path)) == reference  # and the folder is whole again


@pytest.mark.parametrize("text", ["", "{not json", "[1, 2]", '{"format": 2}', "\xff"])
def test_a_damaged_manifest_is_named_and_repair_rewrites_it(tmp_path, reference, text):
    campaign(tmp_path)
    (tmp_path / MANIFEST).write_text(text, encoding="latin-1")
    with pytest.raises(fahv.CampaignStoreError, match="damaged campaign manifest") as info:
        campaign(tmp_path)
    assert info.value.file == str(tmp_path / MANIFEST)
    camp = campaign(tmp_path, repair=True)
    assert camp.discarded == [] and bits(camp) == reference  # every run carries the fingerprint


def test_a_run_file_beyond_the_campaign_and_leftover_temporaries(tmp_path, reference):
    campaign(tmp_path)
    shutil.copy(tmp_path / "run-000001.npz", tmp_path / f"run-{RUNS + 3:06d}.npz")
    with pytest.raises(fahv.CampaignStoreError, match=f"not a run of this {RUNS}-run campaign"):
        campaign(tmp_path)
    (tmp_path / f"run-{RUNS + 3:06d}.npz").unlink()
    # A writer killed mid-write leaves a temporary file: the next writer removes it.
    from fahv._files import unique_temp

    leftover = unique_temp(tmp_path / "run-000004.npz")
    leftover.write_bytes(b"half a file")
    assert bits(campaign(tmp_path)) == reference and not leftover.exists()


def test_out_that_is_a_file_or_cannot_be_created(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(fahv.CampaignStoreError, match="is a file, not a folder"):
        campaign(f)
    with pytest.raises(fahv.CampaignStoreError, match="cannot create"):
        campaign(f / "below")


# ---- two writers ---------------------------------------------------------------------------

def test_a_second_writer_thread_is_refused(tmp_path, reference):
    started, release = threading.Event(), threading.Event()
    result = {}

    def slow(done, total):
        started.set()
        release.wait(30)

    def first():
        result["camp"] = campaign(tmp_path, progress=slow, chunk_size=RUNS)

    t = threading.Thread(target=first)
    t.start()
    assert started.wait(30)
    try:
        with pytest.raises(fahv.CampaignStoreError, match=f"in use by another campaign \\(process {os.getpid()}\\)"):
            campaign(tmp_path)
    finally:
        release.set()
        t.join(60)
    assert bits(result["camp"]) == reference
    assert bits(campaign(tmp_path)) == reference  # the lock is released at the end


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX process control")
def test_a_second_writer_process_is_refused_and_the_lock_dies_with_its_holder(tmp_path, reference):
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "holding"
        with pytest.raises(fahv.CampaignStoreError, match=f"in use by another campaign \\(process {holder.pid}\\)"):
            campaign(tmp_path)
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(30)
    assert bits(campaign(tmp_path)) == reference  # SIGKILL released the lock


HOLDER = f"""
import sys, time, fahv
def hold(done, total):
    print("holding", flush=True)
    time.sleep(60)
sc = fahv.scenarios.case2().copy(duration=2.0)
fahv.monte_carlo(sc, runs={RUNS}, seed={SEED}, record_every=50, out=sys.argv[1], progress=hold)
"""


def test_temporary_names_are_unique_per_thread_and_call(tmp_path):
    from fahv._files import unique_temp

    names = set()

    def many():
        for _ in range(200):
            names.add(unique_temp(tmp_path / "run-000001.npz").name)

    threads = [threading.Thread(target=many) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(names) == 800 and all(n.startswith(".run-000001.npz.") for n in names)


# ---- draws and arguments -------------------------------------------------------------------

def test_a_draw_outside_the_domain_is_a_failed_run_and_the_campaign_goes_on(tmp_path):
    sc = short()
    sc.dispersions = {"V0": 9000.0}  # some runs start at V0 < 0: the core rejects them
    camp = campaign(tmp_path, sc=sc, runs=8)
    bad = [r for r in camp.summary if not r["success"]]
    good = [r for r in camp.summary if r["success"]]
    assert bad and good and len(camp.summary) == 8 and len(run_files(tmp_path)) == 8
    assert all(r["message"].startswith("rejected: V0: must be finite and > 0") or "trim" in r["message"]
               for r in bad if r["V0"] <= 0), bad
    # A half-width no draw can satisfy is refused before any run or file.
    sc.dispersions = {"mass": 1.0}
    with pytest.raises(fahv.InvalidInputError, match=r"dispersions.mass: must be a relative half-width in \[0, 1\)"):
        campaign(tmp_path / "new", sc=sc)
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("kw,field", [
    ({"seed": -1}, "seed"), ({"seed": 1.5}, "seed"), ({"seed": True}, "seed"), ({"seed": "1"}, "seed"),
    ({"runs": True}, "runs"), ({"runs": 2.0}, "runs"), ({"runs": 0}, "runs"),
    ({"workers": 0}, "workers"), ({"workers": 1.5}, "workers"), ({"workers": True}, "workers"),
    ({"bound": True}, "bound"), ({"bound": float("nan")}, "bound"), ({"bound": -0.1}, "bound"), ({"bound": 1.0}, "bound"),
    ({"bound": "0.1"}, "bound"), ({"record_every": 0}, "record_every"), ({"record_every": 2.0}, "record_every"),
    ({"chunk_size": 0}, "chunk_size"), ({"chunk_size": -1}, "chunk_size"), ({"executor": object()}, "executor"),
    ({"progress": 5}, "progress"), ({"repair": "yes"}, "repair"), ({"out": 5}, "out"),
])
def test_every_argument_is_checked_before_any_run(tmp_path, kw, field):
    with pytest.raises(fahv.InvalidInputError) as info:
        fahv.monte_carlo(short(), **{"runs": 2, "progress": False, **kw})
    assert info.value.field == field and str(info.value).startswith(f"{field}: "), str(info.value)


# ---- SIGKILL at random moments ---------------------------------------------------------------

KILLED = """
import sys, fahv
def started(done, total):
    print("started" if done == 0 else f"stored {done}", flush=True)
sc = fahv.scenarios.case2().copy(duration=2.0)
print("ready", flush=True)
camp = fahv.monte_carlo(sc, runs=12, seed=11, record_every=50, workers=1, chunk_size=1, out=sys.argv[1],
                        progress=started)
print("done", len(camp.records), flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")
def test_sigkill_at_twenty_random_moments_then_resume_is_bitwise_the_uninterrupted_campaign(tmp_path):
    kw = {"runs": 12, "seed": 11, "record_every": 50, "workers": 1, "chunk_size": 1, "progress": False}
    t0 = time.perf_counter()
    full = bits(fahv.monte_carlo(short(), **kw))
    per_run = (time.perf_counter() - t0) / 12
    rng = random.Random(21)
    store = tmp_path / "store"
    progress = []
    deadline = time.monotonic() + 120
    for i in range(20):
        p = subprocess.Popen([sys.executable, "-c", KILLED, str(store)], stdout=subprocess.PIPE, text=True)
        try:
            assert p.stdout.readline().strip() == "ready"
            if i % 4 == 0:  # while the campaign checks its arguments and opens the store
                time.sleep(rng.uniform(0.0, 0.05))
            else:  # while it runs or writes its first or second run (a process's first is the slowest)
                assert p.stdout.readline().strip() == "started"
                for _ in range(rng.choice([0, 0, 1])):
                    p.stdout.readline()
                time.sleep(rng.uniform(0.0, 2.5 * per_run))
        finally:
            p.send_signal(signal.SIGKILL)
            p.wait(30)
        progress.append(len(run_files(store)))
        assert time.monotonic() < deadline, "the test is bounded in time"
    done = subprocess.run([sys.executable, "-c", KILLED, str(store)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "done 12" in done.stdout, done.stderr
    assert bits(fahv.monte_carlo(short(), out=store, **kw)) == full
    assert sorted(os.listdir(store)) == sorted([LOCK, MANIFEST, *(f"run-{i:06d}.npz" for i in range(12))])
    print("runs stored after each kill:", progress)
    assert progress == sorted(progress) and sum(0 < n < 12 for n in progress) >= 5, progress
