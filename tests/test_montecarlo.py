"""Monte-Carlo campaigns (issue 6): reproducible, resumable, distributed."""

import pickle

import fahv
import matplotlib.figure
import numpy as np
import pytest
from fahv.montecarlo import draw_multipliers


def short_case2(duration=20.0):
    sc = fahv.scenarios.case2()
    sc.duration = duration
    return sc


def same_summary(a, b):
    assert len(a.summary) == len(b.summary)
    for ra, rb in zip(a.summary, b.summary):
        np.testing.assert_equal(ra, rb)  # exact, NaN-aware
    for k in a.traces:
        np.testing.assert_array_equal(a.traces[k], b.traces[k])


def test_draws_depend_only_on_seed_and_run():
    d = draw_multipliers(7, 3)
    assert d == draw_multipliers(7, 3) and d != draw_multipliers(7, 4) and d != draw_multipliers(8, 3)
    assert set(d) == {"C_L", "C_D", "C_M", "C_T"}
    many = np.array([list(draw_multipliers(0, i).values()) for i in range(2000)])
    assert many.min() >= 0.9 and many.max() <= 1.1
    assert abs(many.mean() - 1.0) < 0.005  # uniform on [0.9, 1.1]


def test_full_paper_campaign_succeeds_and_tracks():
    """Case 2: 200 runs on parker2007, all succeed and converge (worst case stated in docs)."""
    c = fahv.monte_carlo(fahv.scenarios.case2(), runs=200, seed=0, progress=False)
    assert c.n_success == 200 and len(c.summary) == 200
    w = c.worst()
    assert w["final_abs_err_V"]["value"] < 1e-3
    assert w["final_abs_err_h"]["value"] < 0.1
    assert w["max_abs_err_V_after"]["value"] < 0.5
    assert w["max_abs_alpha"]["value"] < np.radians(3)
    assert isinstance(c.plot(), matplotlib.figure.Figure)
    assert isinstance(c.plot_histograms(), matplotlib.figure.Figure)
    assert c.traces["V"].shape == (200, c.time.size)


def test_same_seed_same_results_whatever_the_workers():
    sc = short_case2()
    a = fahv.monte_carlo(sc, runs=6, seed=3, workers=1, progress=False)
    b = fahv.monte_carlo(sc, runs=6, seed=3, workers=2, progress=False, chunk_size=5)
    same_summary(a, b)
    c = fahv.monte_carlo(sc, runs=6, seed=4, workers=2, progress=False)
    assert a.summary[0]["C_L"] != c.summary[0]["C_L"]


def test_thread_pool_executor_matches():
    from concurrent.futures import ThreadPoolExecutor

    sc = short_case2()
    a = fahv.monte_carlo(sc, runs=5, seed=1, progress=False)
    with ThreadPoolExecutor(2) as ex:
        b = fahv.monte_carlo(sc, runs=5, seed=1, executor=ex, progress=False)
    same_summary(a, b)


def test_dask_local_cluster_matches():
    distributed = pytest.importorskip("distributed")  # in the test extra; optional for users
    sc = short_case2()
    a = fahv.monte_carlo(sc, runs=5, seed=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        b = fahv.monte_carlo(sc, runs=5, seed=2, executor=client.get_executor(), progress=False)
    same_summary(a, b)


def test_resume_after_interruption_gives_the_uninterrupted_campaign(tmp_path):
    sc = short_case2(duration=5.0)
    full = fahv.monte_carlo(sc, runs=200, seed=5, progress=False)

    def stop_midway(done, total):
        if done >= 100:
            raise KeyboardInterrupt

    with pytest.raises(fahv.CampaignInterrupted) as info:
        fahv.monte_carlo(sc, runs=200, seed=5, out=tmp_path, progress=stop_midway, chunk_size=10)
    assert 100 <= len(info.value.campaign.summary) < 200
    assert len(list(tmp_path.glob("run-*.npz"))) == len(info.value.campaign.summary)
    resumed = fahv.monte_carlo(sc, runs=200, seed=5, out=tmp_path, progress=False)
    assert [r["run"] for r in resumed.summary] == list(range(200))
    assert len(list(tmp_path.glob("run-*.npz"))) == 200
    same_summary(full, resumed)
    # A folder holding another campaign is refused.
    with pytest.raises(fahv.InvalidInputError, match="different campaign"):
        fahv.monte_carlo(sc, runs=200, seed=6, out=tmp_path, progress=False)


def test_failed_runs_are_recorded_and_the_campaign_goes_on():
    sc = fahv.scenarios.case2("parker2007").copy(duration=30.0)
    sc.dh = 40000.0  # every run of the rigid vehicle leaves the envelope
    c = fahv.monte_carlo(sc, runs=3, seed=0, progress=False)
    assert c.n_success == 0 and len(c.summary) == 3
    assert all("domain" in r["message"] and 0 < r["t_end"] < 30 for r in c.summary)


def test_chunks_are_picklable():
    sc = short_case2()
    again = pickle.loads(pickle.dumps(sc))
    assert again == sc and again.to_spec() == sc.to_spec()


def test_bad_arguments():
    sc = short_case2()
    for kw, match in [({"runs": 0}, "runs"), ({"workers": 0}, "workers"), ({"bound": 1.5}, "bound"),
                      ({"record_every": 0}, "record_every")]:
        with pytest.raises(fahv.InvalidInputError, match=match):
            fahv.monte_carlo(sc, progress=False, **kw)


def test_declared_dispersions_are_drawn_per_run_without_changing_the_multipliers():
    sc = short_case2(duration=10.0)
    base = fahv.monte_carlo(sc, runs=4, seed=9, progress=False)
    sc.dispersions = {"V0": 20.0, "mass": 0.05, "inertia": 0.1}
    disp = fahv.monte_carlo(sc, runs=4, seed=9, progress=False)
    for a, b in zip(base.summary, disp.summary):
        assert [a[k] for k in ("C_L", "C_D", "C_M", "C_T")] == [b[k] for k in ("C_L", "C_D", "C_M", "C_T")]
        assert a["V0"] == 7710.0 and abs(b["V0"] - 7710.0) <= 20.0 and b["V0"] != 7710.0
        assert abs(b["mass_scale"] - 1) <= 0.05 and abs(b["inertia_scale"] - 1) <= 0.1
        assert b["h0"] == 85000.0
        assert b["success"]
    assert base.summary[0]["max_abs_err_V"] != disp.summary[0]["max_abs_err_V"]
    sc.dispersions = {"wind": 1.0}
    with pytest.raises(fahv.InvalidInputError, match="dispersions"):
        fahv.monte_carlo(sc, runs=1, progress=False)


def test_campaign_traces_are_the_runs_own_signals():
    """A campaign's runs record only TRACE_SIGNALS; each is the same run's full record, bitwise."""
    from fahv.montecarlo import TRACE_SIGNALS, _run_scenario

    sc = short_case2(duration=5.0)
    c = fahv.monte_carlo(sc, runs=3, seed=5, progress=False, record_every=7)
    for i in range(3):
        r = fahv.simulate(_run_scenario(sc, 5, i, 0.1, 7))
        np.testing.assert_array_equal(c.time, r.time)
        for k in TRACE_SIGNALS:
            np.testing.assert_array_equal(c.traces[k][i], r.signal(k), err_msg=k)
        np.testing.assert_equal(c.summary[i]["max_abs_err_h"], r.metrics["max_abs_err_h"])


def test_core_records_the_chosen_signals_only():
    triple = short_case2(duration=1.0).native_args()
    names = ["h_d", "V", "surface_h"]
    out = fahv._core.simulate_many([triple], 1, signals=names)[0]
    whole = fahv._core.simulate_many([triple], 1)[0]
    assert out["signal_names"] == ["V", "h_d", "surface_h"] and whole["signal_names"] == []
    assert out["states"].size == 0 and whole["signals"].size == 0
    rows = np.vstack([whole[k] for k in ("states", "inputs", "ref_V", "ref_h", "chain_V", "chain_h", "d_hat",
                                         "surface")])
    assert rows.shape[0] == len(fahv._core.SIGNAL_NAMES) == fahv._core.RECORD_CHANNELS - 1
    want = [rows[fahv._core.SIGNAL_NAMES.index(n)] for n in out["signal_names"]]
    result = fahv.SimulationResult.from_native(whole)  # every core name is a result's signal
    for i, n in enumerate(fahv._core.SIGNAL_NAMES):
        np.testing.assert_array_equal(result.signal(n), rows[i], err_msg=n)
    np.testing.assert_array_equal(out["signals"], np.array(want))
    samples, bytes_ = fahv._core.recorded_samples(*triple, signals=names)
    assert samples == out["time"].size and bytes_ == samples * 4 * 8
    time_only = fahv._core.simulate_many([triple], 1, signals=())[0]
    np.testing.assert_array_equal(time_only["time"], whole["time"])
    assert time_only["signals"].size == 0
    np.testing.assert_equal(time_only["metrics"], whole["metrics"])
    for bad, match in [(["V", "e_V"], "e_V"), ("V", "list of signal names"), ([3], "list")]:
        with pytest.raises(fahv.InvalidInputError, match=match) as e:
            fahv._core.simulate_many([triple], 1, signals=bad)
        assert e.value.field == "signals"
