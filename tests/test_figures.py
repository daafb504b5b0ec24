"""What the figures and tables promise a reader: units, words, full-rate zooms, honest settle times."""

import math

import fahv
import matplotlib
import numpy as np

matplotlib.use("Agg")

SHORT = fahv.scenarios.case1().copy(duration=20.0)


def test_a_settle_time_never_reached_is_nan_not_the_run_length():
    r = fahv.simulate(SHORT)  # 20 s: the chains are still far above 1e-3
    assert math.isnan(r.metrics["settle_time_s1"]) and math.isnan(r.metrics["settle_time_s2"])
    from fahv._tables import metric_value

    assert metric_value("settle_time_s1", r.metrics["settle_time_s1"]) == "not reached"


def test_tables_show_angles_in_degrees():
    from fahv._tables import metric_unit, metric_value

    assert metric_unit("max_abs_delta_e") == "deg" and metric_unit("tv_delta_e") == "deg/s"
    assert metric_value("max_abs_alpha", math.radians(2.0)) == "2"


def test_comparison_figure_has_a_full_rate_zoom_of_the_inputs():
    cmp = fahv.compare(SHORT.copy(duration=6.0), controllers=("smc_sign", "hosm_smdo"), dts=(1e-3,))
    fig = cmp.plot()
    axes = fig.axes
    assert len(axes) == 6
    zoom = [line.get_xdata() for line in axes[5].get_lines()]
    steps = np.diff(zoom[0])
    assert np.allclose(steps, 1e-3)  # every step drawn
    header = cmp.markdown_table().splitlines()[0]
    assert "tv_delta_e [deg/s]" in header


def test_histograms_are_titled_in_words_with_units():
    c = fahv.monte_carlo(fahv.scenarios.case2().copy(duration=35.0), runs=3, seed=1, progress=False)
    fig = c.plot_histograms()
    for ax in fig.axes:
        assert "_" not in ax.get_title().replace("V_d", "").replace("h_d", ""), ax.get_title()
        assert ax.get_xlabel().startswith("["), ax.get_xlabel()


def test_sliding_log_panels_are_scaled_to_the_data():
    fig = fahv.simulate(SHORT).plot_sliding()
    lo, hi = fig.axes[1].get_ylim()
    assert lo > 1e-12 and hi < 1e3
    assert "ft/s" in " ".join(t.get_text() for t in fig.axes[0].get_legend().get_texts())
