"""Export of a SimulationResult to CSV, NPZ, Parquet and MAT, with metadata."""

import json
import math
import sys

import fahv
import numpy as np
import pytest
from fahv import export as ex


@pytest.fixture(scope="module")
def result():
    sc = fahv.scenarios.case1()
    sc.duration = 8.0
    sc.uncertainty = {"C_L": 0.95, "C_D": 1.05, "C_M": 1.0, "C_T": 1.0}
    return fahv.simulate(sc)


def _check_meta(meta, res):
    assert meta["fahv_version"] == fahv.__version__
    assert meta["success"] is True and meta["message"] == res.message
    assert meta["scenario"]["uncertainty"]["C_D"] == 1.05
    assert meta["scenario"]["controller"] == "hosm_smdo"
    assert meta["scenario"]["controller_options"]["gains_h"] == list(res.scenario.controller_options.gains_h)
    assert meta["metrics"].keys() == res.metrics.keys()
    for k, v in res.metrics.items():
        if math.isnan(v):  # a window the short run never reached: stored as null
            assert meta["metrics"][k] is None
        else:
            assert meta["metrics"][k] == pytest.approx(v, rel=0, abs=0)


def test_columns_cover_every_signal(result):
    cols = ex.columns(result)
    assert list(cols)[:3] == ["time", "V", "gamma"]
    n = result.time.size
    assert all(v.shape == (n,) for v in cols.values())
    assert {"phi_c", "delta_e", "h_d", "V_d_ddot", "s2_dddot", "d_hat_h", "eta3_dot"} <= set(cols)


def test_csv_round_trip_is_exact(result, tmp_path):
    p = ex.export(result, tmp_path / "run.csv")
    cols, meta = ex.read_csv(p)
    ref = ex.columns(result)
    assert list(cols) == list(ref)
    for k in ref:
        np.testing.assert_array_equal(cols[k], ref[k])
    _check_meta(meta, result)
    # A plain CSV reader sees the header after the comment lines.
    lines = p.read_text().splitlines()
    assert lines[0].startswith("#") and lines[1].startswith("# fahv-metadata: ")
    assert lines[2].split(",")[:2] == ["time", "V"]


def test_npz_round_trip(result, tmp_path):
    p = ex.to_npz(result, tmp_path / "run.npz")
    cols, meta = ex.read_npz(p)
    np.testing.assert_array_equal(cols["h"], result.states[4])
    np.testing.assert_array_equal(cols["delta_e"], result.inputs[1])
    _check_meta(meta, result)


def test_parquet_round_trip(result, tmp_path):
    pytest.importorskip("pyarrow")
    pytest.importorskip("pandas")
    p = ex.export(result, tmp_path / "run.parquet")
    df, meta = ex.read_parquet(p)
    assert len(df) == result.time.size
    np.testing.assert_array_equal(df["alpha"].to_numpy(), result.states[2])
    _check_meta(meta, result)


def test_mat_file_loads_with_scipy(result, tmp_path):
    sio = pytest.importorskip("scipy.io")
    p = ex.export(result, tmp_path / "run.mat")
    s = sio.loadmat(p, simplify_cells=True)
    np.testing.assert_array_equal(s["h"], result.states[4])
    np.testing.assert_array_equal(s["time"], result.time)
    assert s["metrics"]["max_abs_err_h"] == result.metrics["max_abs_err_h"]
    assert s["scenario"]["controller"] == "hosm_smdo"
    np.testing.assert_array_equal(s["scenario"]["controller_options"]["gains_V"], [0.5, 0.5, 5.0])
    _check_meta(json.loads(s["metadata_json"]), result)


def test_failed_run_exports_its_data_and_reason(tmp_path):
    sc = fahv.scenarios.case1().copy(dh=40000.0, duration=600.0)
    r = fahv.simulate(sc)
    assert not r.success
    cols, meta = ex.read_npz(ex.export(r, tmp_path / "bad.npz"))
    assert meta["success"] is False and "left the model's domain" in meta["message"]
    assert cols["time"][-1] <= meta["t_end"] < 600


def test_unknown_format_is_invalid_input(result, tmp_path):
    with pytest.raises(fahv.InvalidInputError, match="format"):
        ex.export(result, tmp_path / "run.xlsx")


@pytest.mark.parametrize("module,fn,extra", [("pyarrow", "to_parquet", "fahv[pandas]"), ("scipy", "to_mat", "fahv[matlab]")])
def test_missing_optional_dependency_names_the_extra(result, tmp_path, monkeypatch, module, fn, extra):
    for name in list(sys.modules):
        if name == module or name.startswith(module + "."):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)  # import fails
    with pytest.raises(ImportError, match=extra.replace("[", r"\[").replace("]", r"\]")):
        getattr(ex, fn)(result, tmp_path / "x")
