"""fahv.sweep: cartesian grids of scenario fields through the core's batch runner; compare(workers=)."""

import concurrent.futures

import fahv
import numpy as np
import pytest

pd = pytest.importorskip("pandas")

DURATION = 5.0


@pytest.fixture(scope="module")
def base():
    return fahv.scenarios.case1().copy(duration=DURATION)


def test_one_row_per_combination_with_fields_and_metrics(base):
    grid = {"controller_options.lambda_h": [0.5, 1.0, 2.0], "dt": [1e-3, 2e-3]}
    df = fahv.sweep(base, grid, workers=2, progress=False)
    assert len(df) == 6
    assert list(df.columns[:2]) == ["controller_options.lambda_h", "dt"]
    assert list(zip(df["controller_options.lambda_h"], df["dt"])) == [
        (0.5, 1e-3), (0.5, 2e-3), (1.0, 1e-3), (1.0, 2e-3), (2.0, 1e-3), (2.0, 2e-3)]
    one = fahv.simulate(base.copy(dt=2e-3, controller_options=fahv.ControllerOptions(lambda_h=2.0)))
    for k, v in one.metrics.items():
        assert k in df.columns
        assert df.iloc[5][k] == v or (np.isnan(v) and np.isnan(df.iloc[5][k]))  # bitwise the same run
    assert {"success", "message", "t_end"} <= set(df.columns)
    assert df["success"].all()
    # The swept gain changes the altitude tracking.
    assert df["max_abs_err_h"].nunique() >= 3


def test_dict_fields_and_same_results_whatever_the_executor(base):
    grid = {"uncertainty.C_L": [0.9, 1.1], "uncertainty.C_D": [1.0, 1.05]}
    a = fahv.sweep(base, grid, workers=1, progress=False)
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        b = fahv.sweep(base, grid, executor=ex, progress=False)
    pd.testing.assert_frame_equal(a, b)
    assert a["max_abs_err_V"].nunique() == 4
    one = fahv.simulate(base.copy(uncertainty={"C_L": 1.1, "C_D": 1.05, "C_M": 1.0, "C_T": 1.0}))
    assert a.iloc[3]["max_abs_err_V"] == one.metrics["max_abs_err_V"]


def test_dask_executor(base):
    distributed = pytest.importorskip("distributed")
    grid = {"controller_options.lambda_V": [0.5, 1.0]}
    a = fahv.sweep(base, grid, workers=1, progress=False)
    with distributed.Client(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as client:
        b = fahv.sweep(base, grid, executor=client.get_executor(), progress=False)
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.parametrize("path", ["nope", "controller_options.nope", "uncertainty.C_X", "dt.x",
                                  "controller_options.lambda_h.x", ""])
def test_invalid_paths_raise_with_the_field(base, path):
    with pytest.raises(fahv.InvalidInputError) as e:
        fahv.sweep(base, {path: [1.0]}, progress=False)
    assert e.value.field == path


def test_invalid_grids_raise(base):
    with pytest.raises(fahv.InvalidInputError):
        fahv.sweep(base, {}, progress=False)
    with pytest.raises(fahv.InvalidInputError) as e:
        fahv.sweep(base, {"dt": []}, progress=False)
    assert e.value.field == "dt"
    with pytest.raises(fahv.InvalidInputError):
        fahv.sweep(base, {"dt": 1e-3}, progress=False)


def test_a_rejected_value_is_a_failed_row_not_a_crash(base):
    df = fahv.sweep(base, {"dt": [1e-3, -1.0]}, workers=2, progress=False)
    assert df["success"].tolist() == [True, False]
    assert df["message"][1].startswith("rejected:") and "dt" in df["message"][1]


def test_progress_callback_counts_every_run(base):
    calls = []
    fahv.sweep(base, {"dt": [1e-3, 2e-3, 4e-3]}, workers=1, chunk_size=1, progress=lambda d, n: calls.append((d, n)))
    assert calls == [(1, 3), (2, 3), (3, 3)]


def test_compare_with_workers_is_bitwise_the_serial_one():
    sc = fahv.scenarios.case3().copy(duration=DURATION)
    a = fahv.compare(sc, controllers=("hosm_smdo", "smc_sign"), workers=1, lanes=1)  # `simulate`, run by run
    b = fahv.compare(sc, controllers=("hosm_smdo", "smc_sign"), workers=2)  # native threads, in lanes
    c = fahv.compare(sc, controllers=("hosm_smdo", "smc_sign"), workers=1)  # one native thread, in lanes
    assert a.results.keys() == b.results.keys()
    for other in (b, c):
        for k in a.results:
            np.testing.assert_array_equal(a.results[k].states, other.results[k].states)
            np.testing.assert_array_equal(list(a.results[k].metrics.values()), list(other.results[k].metrics.values()))
    with pytest.raises(fahv.InvalidInputError):
        fahv.compare(sc, workers=0)


def test_set_path_copies_and_leaves_the_base_alone(base):
    from fahv.sweep import set_path

    a = set_path(base, "uncertainty.C_L", 1.1)
    b = set_path(a, "controller_options.lambda_h", 3.0)
    c = set_path(b, "prefilter.omega", 0.1)
    assert base.uncertainty["C_L"] == 1.0 and base.controller_options.lambda_h != 3.0
    assert c.uncertainty["C_L"] == 1.1 and c.controller_options.lambda_h == 3.0 and c.prefilter["omega"] == 0.1
    assert base.prefilter["omega"] != 0.1
