"""Notebook and plotting habits (issue 20, item 7): ax= on every plot, _repr_html_, tqdm
progress, units in to_pandas().attrs."""

import io
import sys

import fahv
import matplotlib

matplotlib.use("Agg")
import matplotlib.figure
import matplotlib.pyplot as plt
import pytest

DURATION = 5.0


@pytest.fixture(scope="module")
def res():
    return fahv.simulate(fahv.scenarios.case1().copy(duration=DURATION))


@pytest.fixture(scope="module")
def camp():
    return fahv.monte_carlo(fahv.scenarios.case2().copy(duration=DURATION), runs=3, seed=1, progress=False)


@pytest.mark.parametrize("method, shape", [("plot", (2, 2)), ("plot_tracking", (2, 2)),
                                           ("plot_flight_states", (2, 2)), ("plot_elastic", (3, 2)),
                                           ("plot_sliding", (2, 2))])
def test_result_plots_draw_on_given_axes(res, method, shape):
    fig = getattr(res, method)()
    assert isinstance(fig, matplotlib.figure.Figure)
    plt.close(fig)
    fig, axes = plt.subplots(*shape)
    got = getattr(res, method)(ax=axes)
    assert got.shape == shape and all(a is b for a, b in zip(got.flat, axes.flat))
    assert all(a.lines for a in axes.flat)  # every panel drawn
    assert len(fig.axes) == axes.size  # nothing added
    # A flat list of the same number of Axes works too and keeps its shape.
    _fig2, flat = plt.subplots(1, axes.size)
    assert getattr(res, method)(ax=list(flat)).shape == (axes.size,)
    plt.close("all")


def test_wrong_number_of_axes_is_an_error(res):
    _fig, axes = plt.subplots(1, 3)
    with pytest.raises(fahv.InvalidInputError, match="2 x 2 panels; got 3") as e:
        res.plot(ax=axes)
    assert e.value.field == "ax"
    with pytest.raises(fahv.InvalidInputError):
        res.plot(ax=axes[0])
    plt.close("all")


def test_campaign_and_comparison_plots_take_ax(camp):
    _, axes = plt.subplots(3, 2)
    assert camp.plot(ax=axes) is not None
    # Every panel has the runs (one line collection) and V, h their reference line too.
    assert all(len(a.collections) == 1 and len(a.collections[0].get_paths()) == 3 for a in axes.flat)
    assert [len(a.lines) for a in axes.flat] == [1, 1, 0, 0, 0, 0]
    _, one = plt.subplots()
    got = camp.plot_histograms(metrics=("final_abs_err_V",), ax=one)
    assert got is one and one.patches
    assert isinstance(camp.plot_histograms(), matplotlib.figure.Figure)
    cmp = fahv.compare(fahv.scenarios.case3().copy(duration=DURATION), controllers=("hosm_smdo", "smc_sign"))
    _fig, axes = plt.subplots(2, 2)
    got = cmp.plot(ax=axes, zoom_at=0)
    assert got.shape == (2, 2) and all(len(a.lines) == 2 for a in axes.flat)
    plt.close("all")


def test_plotting_functions_take_ax(res):
    from fahv import plotting

    _fig, axes = plt.subplots(2, 2)
    got = plotting.plot_comparison([res, res], ["a", "b"], ax=axes)
    assert got.shape == (2, 2) and len(axes[0, 0].lines) == 2
    plt.close("all")


def test_repr_html(res, camp):
    h = res._repr_html_()
    assert h.startswith("<table>") and "success" in h and "yes" in h
    assert f"{DURATION:g} s" in h and "max_abs_err_h_after [ft]" in h
    failed = fahv.simulate(fahv.scenarios.case1().copy(duration=5.0, dh=-1e5))
    assert "<b>no</b>" in failed._repr_html_() and "left the model" in failed._repr_html_()
    c = camp._repr_html_()
    assert "Campaign" in c and "3/3" in c and f"{camp.n_success} of 3" in c and "worst max_abs_err_V_after" in c


def test_units_in_pandas_attrs(res, camp):
    pytest.importorskip("pandas")
    df = res.to_pandas()
    units = df.attrs["units"]
    assert set(units) == set(df.columns)
    assert units["time"] == "s" and units["V"] == "ft/s" and units["h"] == "ft" and units["alpha"] == "rad"
    assert units["delta_e"] == "rad" and units["V_d_dot"] == "ft/s^2" and units["h_d"] == "ft"
    assert all(units[c] for c in df.columns)
    cdf = camp.to_pandas()
    assert set(cdf.attrs["units"]) == set(cdf.columns)
    assert cdf.attrs["units"]["max_abs_err_h_after"] == "ft" and cdf.attrs["units"]["V0"] == "ft/s"


class _TTY(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_a_tqdm_bar_with_eta_on_a_terminal(monkeypatch):
    sc = fahv.scenarios.case2().copy(duration=1.0)
    fake = _TTY()
    monkeypatch.setattr(sys, "stderr", fake)
    fahv.monte_carlo(sc, runs=2, seed=0, chunk_size=1, workers=1)
    out = fake.getvalue()
    assert "Monte-Carlo" in out and "2/2" in out and "<" in out  # tqdm's [elapsed<remaining]
    fake = _TTY()
    monkeypatch.setattr(sys, "stderr", fake)
    fahv.sweep(sc, {"dt": [1e-3, 2e-3]}, workers=1)
    assert "sweep" in fake.getvalue() and "2/2" in fake.getvalue()


def test_progress_is_off_when_not_a_terminal_unless_asked(monkeypatch):
    sc = fahv.scenarios.case2().copy(duration=1.0)
    quiet = io.StringIO()
    monkeypatch.setattr(sys, "stderr", quiet)
    fahv.monte_carlo(sc, runs=2, seed=0)
    fahv.sweep(sc, {"dt": [1e-3]})
    assert quiet.getvalue() == ""
    fahv.sweep(sc, {"dt": [1e-3]}, progress=True)
    assert "1/1" in quiet.getvalue()
