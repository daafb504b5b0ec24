"""Min/max decimation of long traces to the pixel grid (fahv._envelope): every pixel column's
extremes are drawn, short traces are drawn as given, gaps stay gaps, the plots keep their
handles, and the picture is the one the full data draws."""

import io

import fahv
import matplotlib

matplotlib.use("Agg")
import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest
from fahv import plotting
from fahv._envelope import EnvelopeCollection, EnvelopeLine, envelope_indices, envelope_mask
from matplotlib.figure import Figure
from matplotlib.lines import Line2D


def _brute_force(columns, values):
    """column -> (nanmin, nanmax), or None for an all-NaN column."""
    out = {}
    for c in np.unique(columns):
        v = values[columns == c]
        out[c] = None if np.all(np.isnan(v)) else (np.nanmin(v), np.nanmax(v))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_envelope_keeps_every_columns_min_and_max(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4000))
    columns = np.sort(rng.integers(0, int(rng.integers(1, 300)), n))
    values = rng.standard_normal(n) * 10 ** rng.uniform(-8, 8)
    values[rng.random(n) < rng.choice([0, 0.05, 0.5])] = np.nan  # scattered NaN
    if n > 50 and seed % 3 == 0:
        values[n // 3: n // 2] = np.nan  # a gap spanning whole columns
    if seed % 4 == 1:
        values[rng.integers(0, n)] = np.inf
    keep = envelope_indices(columns, values)
    assert np.all(np.diff(keep) > 0) and keep[0] == 0 and keep[-1] == n - 1
    assert keep.size <= 2 * np.unique(columns).size + 2
    want, got = _brute_force(columns, values), _brute_force(columns[keep], values[keep])
    assert set(got) == set(want)  # every column is still there
    for c, extremes in want.items():
        assert got[c] == extremes, c  # the same min and max, exactly (None: an all-NaN column stays NaN)


def test_envelope_mask_of_many_lines_is_that_of_each_line():
    rng = np.random.default_rng(7)
    columns = np.repeat(np.arange(50), rng.integers(1, 30, 50))
    values = rng.standard_normal((5, columns.size))
    values[2, 100:300] = np.nan
    mask = envelope_mask(columns, values)
    for row, m in zip(values, mask):
        assert np.array_equal(np.flatnonzero(m), envelope_indices(columns, row))


def test_envelope_of_nothing_and_of_one_sample():
    assert envelope_indices(np.zeros(0, int), np.zeros(0)).size == 0
    assert list(envelope_indices([3], [np.nan])) == [0]


def _drawn(monkeypatch, fig):
    """Render `fig` with Agg; the data points every trace drew (not the ticks)."""
    drawn = []
    original = Line2D.draw

    def record(self, renderer):
        if isinstance(self, EnvelopeLine):
            drawn.append(self.get_xydata().copy())
        return original(self, renderer)

    monkeypatch.setattr(Line2D, "draw", record)
    fig.savefig(io.BytesIO(), format="png", dpi=100)
    return drawn


def _per_pixel_column(ax, x, y):
    """Brute force on the axes' pixel grid (after drawing): column -> (min, max) height."""
    to_px = ax.transData.transform
    columns = np.floor(to_px(np.column_stack((x, np.zeros_like(x))))[:, 0])
    heights = to_px(np.column_stack((np.zeros_like(y), y)))[:, 1]
    return _brute_force(columns, heights)


def _chattering(n=30_001):
    t = np.linspace(0, 300, n)
    y = np.exp(-t / 50) + 1e-3 * np.sign(np.sin(np.pi * np.arange(n) / 2 + 0.1))  # switches every 2 samples
    y[n // 2] = 3.0  # one isolated spike
    return t, y


def test_drawn_line_keeps_each_pixel_columns_min_and_max(monkeypatch):
    t, y = _chattering()
    fig = Figure(figsize=(6, 3))
    ax = fig.subplots()
    line = plotting.plot_trace(ax, t, y)
    assert isinstance(line, EnvelopeLine)
    (shown,) = _drawn(monkeypatch, fig)
    assert len(shown) < len(t) / 10  # decimated, and every pixel column spans what the full trace spans in it
    assert _per_pixel_column(ax, shown[:, 0], shown[:, 1]) == _per_pixel_column(ax, t, y)
    assert line.get_xydata().shape == (len(t), 2)  # the artist's data stay whole


def test_a_trace_shorter_than_the_pixel_budget_is_drawn_unchanged(monkeypatch):
    t = np.linspace(0, 1, 500)  # < 2 samples per column of a 6-in axes at 100 dpi
    y = np.sign(np.sin(40 * t))
    fig = Figure(figsize=(6, 3))
    plotting.plot_trace(fig.subplots(), t, y)
    (shown,) = _drawn(monkeypatch, fig)
    assert np.array_equal(shown, np.column_stack((t, y)))


def test_step_and_marker_lines_draw_every_sample(monkeypatch):
    t, y = _chattering()
    fig = Figure(figsize=(6, 3))
    ax = fig.subplots()
    plotting.plot_trace(ax, t, y, drawstyle="steps-post")
    plotting.plot_trace(ax, t, y, "o", ms=1)
    assert [len(s) for s in _drawn(monkeypatch, fig)] == [len(t), len(t)]


def test_nan_gaps_stay_gaps(monkeypatch):
    t, y = _chattering()
    y[10_000:20_000] = np.nan  # t = 100 to 200 s
    y[5_000] = np.nan  # and one isolated NaN
    fig = Figure(figsize=(6, 3))
    ax = fig.subplots()
    plotting.plot_trace(ax, t, y)
    (shown,) = _drawn(monkeypatch, fig)
    assert len(shown) < len(t) / 10
    gap = (shown[:, 0] > 101) & (shown[:, 0] < 199)
    assert gap.any() and np.all(np.isnan(shown[gap, 1]))  # only NaN inside: no segment bridges the gap
    assert np.isfinite(shown[shown[:, 0] < 99, 1]).all() and np.isfinite(shown[shown[:, 0] > 201, 1]).all()
    assert _per_pixel_column(ax, shown[:, 0], shown[:, 1]) == _per_pixel_column(ax, t, y)


def test_path_and_limits_are_the_datas():
    t, y = _chattering()
    fig = Figure(figsize=(6, 3))
    ax_env, ax_plain = fig.subplots(1, 2)
    line = plotting.plot_trace(ax_env, t, y)
    ax_plain.plot(t, y)
    assert np.allclose(ax_env.dataLim.get_points(), ax_plain.dataLim.get_points())
    assert ax_env.get_ylim() == ax_plain.get_ylim() and ax_env.get_xlim() == ax_plain.get_xlim()
    verts = line.get_path().vertices
    assert len(verts) < len(t) / 10
    assert verts[:, 1].max() == y.max() and verts[:, 1].min() == y.min() and verts[0, 0] == 0 and verts[-1, 0] == 300


def _pixels(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return matplotlib.image.imread(io.BytesIO(buf.getvalue()))[..., :3]


def _near(ink, px=1):
    """`ink` grown by `px` pixels in every direction."""
    out = ink.copy()
    for dy in range(-px, px + 1):
        for dx in range(-px, px + 1):
            out |= np.roll(np.roll(ink, dy, axis=0), dx, axis=1)
    return out


@pytest.mark.parametrize("amplitude", [1e-3, 3e-2])  # a sub-pixel band, and a band a few pixels high
def test_the_picture_is_the_full_datas(amplitude):
    t, y = _chattering()
    y += (amplitude / 1e-3 - 1) * (y - np.exp(-t / 50)) * (t != 150)
    ink = []
    for plot in (plotting.plot_trace, lambda ax, x, v: ax.plot(x, v)):
        fig = Figure(figsize=(6, 3))
        plot(fig.subplots(), t, y)
        ink.append(1 - _pixels(fig).mean(axis=2) > 0.2)
    # Whatever either draws, the other draws within a pixel of it (antialiasing at the edges;
    # Agg's own simplification of the full path steps by a pixel here and there).
    assert np.all(ink[0] <= _near(ink[1])) and np.all(ink[1] <= _near(ink[0]))
    assert abs(ink[0].sum() - ink[1].sum()) < 0.05 * ink[1].sum()  # the full path inks ~3 % more: overlapping segments


def test_campaign_lines_are_one_collection_drawn_as_envelopes(monkeypatch):
    t = np.linspace(0, 300, 3001)
    ys = np.sin(t / 20)[None, :] + np.linspace(0, 1, 40)[:, None] + 1e-2 * np.sign(np.sin(np.arange(t.size)))
    ys[5, 2000:] = np.nan  # a run that stopped early
    fig = Figure(figsize=(6, 3))
    ax = fig.subplots()
    lines = plotting.plot_traces(ax, t, ys, lw=0.5, alpha=0.35, color="tab:blue")
    assert isinstance(lines, EnvelopeCollection) and len(lines.get_paths()) == 40
    lo, hi = ax.get_ylim()
    assert lo < np.nanmin(ys) and hi > np.nanmax(ys) and ax.get_xlim()[1] >= 300  # autoscaled to the runs
    seen = []
    original = EnvelopeCollection._envelope_segments

    def record(self):
        seen.append(original(self))
        return seen[-1]

    monkeypatch.setattr(EnvelopeCollection, "_envelope_segments", record)
    fig.savefig(io.BytesIO(), format="png", dpi=100)
    for full, shown in zip(ys, seen[-1]):
        assert len(shown) < len(t)
        assert _per_pixel_column(ax, shown[:, 0], shown[:, 1]) == _per_pixel_column(ax, t, full)


def test_figures_are_made_without_pyplot_in_detached_mode():
    res = fahv.simulate(fahv.scenarios.case1().copy(duration=3.0))
    before = plt.get_fignums()
    with plotting.detached_figures():
        fig = res.plot_sliding()
    assert isinstance(fig, Figure) and plt.get_fignums() == before
    assert all(isinstance(line, EnvelopeLine) for a in fig.axes for line in a.lines)
    assert isinstance(res.plot(), Figure) and len(plt.get_fignums()) == len(before) + 1  # outside: pyplot's
