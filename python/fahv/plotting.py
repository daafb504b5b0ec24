"""The paper's figures from simulation results.

Every function takes ``ax=``: None (default) draws on a new figure and returns that
`matplotlib.figure.Figure`; an array of Axes shaped as the function's panels (e.g. 2 x 2,
or 4 Axes in any shape), or a single Axes for a one-panel plot, draws there (no suptitle:
the figure is the caller's) and returns those Axes as a NumPy array of the panels' shape.

Every trace is drawn through `plot_trace` (one line) or `plot_traces` (many lines on one
time grid): long traces are drawn as their min/max envelope on the pixel grid
(`fahv._envelope`), which keeps chattering visible as a band at a fraction of the cost.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from contextlib import contextmanager

import numpy as np

_THREAD = threading.local()


@contextmanager
def detached_figures():
    """Within it, new figures in this thread are plain `matplotlib.figure.Figure` objects
    that pyplot does not know: safe to make and save in a worker thread, whatever backend
    pyplot uses, and nothing to close."""
    before = getattr(_THREAD, "detached", False)
    _THREAD.detached = True
    try:
        yield
    finally:
        _THREAD.detached = before


def plot_trace(ax, x, y, *fmt, **kwargs):
    """`ax.plot(x, y, *fmt, **kwargs)` for one trace, drawn as its pixel-column min/max
    envelope when it has more samples than 2 a pixel column (`fahv._envelope.EnvelopeLine`).
    Returns the line."""
    from ._envelope import EnvelopeLine

    (line,) = ax.plot(x, y, *fmt, **kwargs)
    line.__class__ = EnvelopeLine  # adds only the drawing; keeps ax.plot's colour cycle and format
    return line


def plot_traces(ax, x, ys, **kwargs):
    """Many traces over the same `x` (rows of `ys`; NaN leaves a gap) as one line collection,
    each line drawn as its pixel-column envelope (`fahv._envelope.EnvelopeCollection`).
    Returns the collection."""
    from ._envelope import EnvelopeCollection

    ys = np.atleast_2d(np.asarray(ys, dtype=float))
    segments = np.empty((*ys.shape, 2))
    segments[..., 0], segments[..., 1] = np.asarray(x, dtype=float), ys
    lines = EnvelopeCollection(segments, **kwargs)
    ax.add_collection(lines, autolim=False)
    # The data limits from the extremes: matplotlib's own pass over 200 paths costs more
    # than drawing them.
    finite = np.isfinite(ys)
    if finite.any():
        xs = segments[..., 0][finite]
        ax.update_datalim([(xs.min(), ys[finite].min()), (xs.max(), ys[finite].max())])
    ax.autoscale_view()
    return lines


def _fig(rows: int, cols: int, size=(11, 7), ax=None):
    """(figure, axes as a (rows, cols) array): new ones, or the caller's `ax`."""
    if ax is None and getattr(_THREAD, "detached", False):
        from matplotlib.figure import Figure

        fig = Figure(figsize=size, constrained_layout=True)
        axes = fig.subplots(rows, cols, squeeze=False)
    elif ax is None:
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(rows, cols, figsize=size, constrained_layout=True, squeeze=False)
    else:
        axes = np.asarray(ax, dtype=object)
        if axes.size != rows * cols:
            from .errors import InvalidInputError

            raise InvalidInputError(f"ax: this plot has {rows} x {cols} panels; got {axes.size} Axes", field="ax")
        axes = axes.reshape(rows, cols)
        fig = axes.flat[0].figure
    for a in axes.flat:
        a.grid(True, alpha=0.3)
    for a in axes[-1]:
        a.set_xlabel("Time [s]")
    return fig, axes


def _done(fig, axes, ax, title: str):
    """What a plot function returns: the new figure (titled), or the caller's Axes."""
    if ax is None:
        fig.suptitle(title)
        return fig
    return axes.reshape(np.shape(ax)) if np.ndim(ax) else axes.flat[0]


def _tracking_panels(ax, res) -> None:
    """V and h against their references, on the two Axes `ax`."""
    t = res.time
    plot_trace(ax[0], t, res.references["V_d"], "--", label=r"$V_d$")
    plot_trace(ax[0], t, res.states[0], label="$V$")
    ax[0].set_ylabel("Velocity tracking [ft/s]")
    plot_trace(ax[1], t, res.references["h_d"], "--", label=r"$h_d$")
    plot_trace(ax[1], t, res.states[4], label="$h$")
    ax[1].set_ylabel("Altitude tracking [ft]")


def plot_tracking(res, title: str | None = None, ax=None):
    """Fig 2(a): V and h against their references; phi_c and delta_e."""
    ax_in = ax
    fig, ax = _fig(2, 2, ax=ax_in)
    t = res.time
    _tracking_panels(ax[0], res)
    plot_trace(ax[1, 0], t, res.inputs[0])
    ax[1, 0].set_ylabel(r"$\phi_c$ control input")
    plot_trace(ax[1, 1], t, np.degrees(res.inputs[1]))
    ax[1, 1].set_ylabel(r"$\delta_e$ control input [deg]")
    for a in ax[0]:
        a.legend()
    return _done(fig, ax, ax_in, title or f"Response to +100 ft/s and +2000 ft step commands ({_label(res)})")


def _note(ax, text: str) -> None:
    """A remark inside the axes' top-left corner, clear of titles and axis labels."""
    ax.text(0.02, 0.96, text, transform=ax.transAxes, ha="left", va="top", fontsize=8.5, color="tab:red",
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"})


def plot_flight_states(res, title: str | None = None, ax=None):
    """Fig 2(b): alpha, Q, canard deflection delta_c, flight-path angle gamma."""
    ax_in = ax
    fig, ax = _fig(2, 2, ax=ax_in)
    t = res.time
    for a, name, label in ((ax[0, 0], "alpha", r"$\alpha$ [deg]"), (ax[0, 1], "Q", "Q [deg/s]"),
                           (ax[1, 0], "delta_c", r"$\delta_c$ [deg]"), (ax[1, 1], "gamma", r"$\gamma$ [deg]")):
        plot_trace(a, t, np.degrees(res.signal(name)))
        a.set_ylabel(label)
    if res.k_ec == 0:
        _note(ax[1, 0], "no canard on this vehicle (k_ec = 0)")
    return _done(fig, ax, ax_in, title or f"Other flight states ({_label(res)})")


def plot_elastic(res, title: str | None = None, ax=None):
    """Fig 3: the six elastic states."""
    ax_in = ax
    fig, ax = _fig(3, 2, size=(11, 8), ax=ax_in)
    for i in range(3):
        for j, suffix in enumerate(("", "_dot")):
            name = f"eta{i + 1}{suffix}"
            plot_trace(ax[i, j], res.time, res.signal(name))
            unit = "ft slug$^{1/2}$" + ("/s" if suffix else "")
            ax[i, j].set_ylabel(rf"$\eta_{i + 1}{chr(39) if suffix else ''}$ [{unit}]")
    if not np.any(res.states[7:]):
        _note(ax[0, 0], "all elastic states are zero: this vehicle has no aeroelastic coupling")
    return _done(fig, ax, ax_in, title or f"Elastic states ({_label(res)})")


#: Units of the sliding variables: s1 = e_V + lambda int e_V is in ft/s, s2 in ft.
_SLIDING_UNITS = {"s1": "ft/s", "s1_dot": "ft/s$^2$", "s1_ddot": "ft/s$^3$",
                  "s2": "ft", "s2_dot": "ft/s", "s2_ddot": "ft/s$^2$", "s2_dddot": "ft/s$^3$"}


def plot_sliding(res, title: str | None = None, ax=None):
    """Fig 4: s1, s2 and their derivatives; the log panels show the convergence and the small
    periodic motion the chains end in (docs/results.md)."""
    ax_in = ax
    fig, ax = _fig(2, 2, ax=ax_in)
    t = res.time
    groups = (("s1", "s1_dot", "s1_ddot"), ("s2", "s2_dot", "s2_ddot", "s2_dddot"))
    for row, names in enumerate(groups):
        mags = []
        for n in names:
            label = f"{n} [{_SLIDING_UNITS[n]}]"
            plot_trace(ax[row, 0], t, res.sliding[n], label=label)
            m = np.abs(res.sliding[n])
            mags.append(m[m > 0])
            ax[row, 1].set_yscale("log")
            plot_trace(ax[row, 1], t, np.where(m > 0, m, np.nan), label=f"|{label}|")
        chain = "velocity chain $s_1$" if row == 0 else "altitude chain $s_2$"
        ax[row, 0].set_ylabel(f"{chain} (units in legend)")
        ax[row, 1].set_ylabel(f"|{chain}| (log)")
        allm = np.concatenate(mags) if mags else np.zeros(0)
        if allm.size:
            # Scaled to the data: the 0.1th percentile keeps isolated zero crossings from
            # stretching the axis down to the rounding floor.
            ax[row, 1].set_ylim(max(np.percentile(allm, 0.1) / 3, 1e-300), allm.max() * 3)
        for a in ax[row]:
            a.legend(fontsize=8)
    return _done(fig, ax, ax_in, title or f"Sliding variables ({_label(res)})")


def plot_comparison(results: Sequence, labels: Sequence[str], title: str | None = None,
                    zoom: Sequence | None = None, ax=None):
    """Fig 6 style: tracking errors and controls of several controllers side by side. `zoom`,
    runs of the same controllers recorded at every step, adds a row with a short window of
    the inputs at full rate (the recorded traces are decimated, which would alias a sign
    law's switching at every step)."""
    ax_in = ax
    fig, ax = _fig(3 if zoom else 2, 2, size=(11, 9.5 if zoom else 7), ax=ax_in)
    for res, lab in zip(results, labels):
        t = res.time
        plot_trace(ax[0, 0], t, res.errors["e_V"], label=lab)
        plot_trace(ax[0, 1], t, res.errors["e_h"], label=lab)
        plot_trace(ax[1, 0], t, res.inputs[0], label=lab, lw=0.8)
        plot_trace(ax[1, 1], t, np.degrees(res.inputs[1]), label=lab, lw=0.8)
    names = (r"$V - V_d$ [ft/s]", r"$h - h_d$ [ft]", r"$\phi_c$ [-]", r"$\delta_e$ [deg]")
    for a, lab in zip(ax.flat, names):
        a.set_ylabel(lab)
        a.legend(fontsize=8)
    if zoom:
        _zoom_row(ax[2], zoom, labels, names[2:])
    return _done(fig, ax, ax_in, title or "Controller comparison (Fig 6)")


def _zoom_row(ax, runs: Sequence, labels: Sequence[str], names: Sequence[str]) -> None:
    """The inputs of full-rate runs over their last 0.5 s (every step drawn)."""
    t1 = runs[0].time[-1]
    for res, lab in zip(runs, labels):
        t = res.time
        keep = t >= t[-1] - 0.5
        plot_trace(ax[0], t[keep], res.inputs[0][keep], label=lab, lw=0.8, drawstyle="steps-post")
        plot_trace(ax[1], t[keep], np.degrees(res.inputs[1][keep]), label=lab, lw=0.8, drawstyle="steps-post")
    for a, lab in zip(ax, names):
        a.set_ylabel(f"{lab}, every step")
        a.set_title(f"zoom: t = {t1 - 0.5:g} to {t1:g} s, every step drawn", fontsize=9)
        a.legend(fontsize=8)


def _label(res) -> str:
    sc = res.scenario
    if sc is None:
        return ""
    v = sc.vehicle if isinstance(sc.vehicle, str) else sc.vehicle.name
    return f"{getattr(res, 'controller', '') or sc.controller}, {v}, dt = {sc.dt:g} s"


def plot_exogenous(res, title: str | None = None, ax=None):
    """Commands and what acted on the loop from outside: the references with V and h, the
    disturbances and the gust, the commanded and applied elevator, and the measurement error
    of h (delay and noise). Channels the run did not have are drawn as zero and say so."""
    ax_in = ax
    fig, ax = _fig(4, 2, size=(11, 10), ax=ax_in)
    t, exo = res.time, res.exogenous
    _tracking_panels(ax[0], res)
    for a in ax[0]:
        a.ticklabel_format(axis="y", useOffset=False)
    panels = ((ax[1, 0], "d_V", 1.0, r"$d_V$ on $\dot V$ [ft/s$^2$]"),
              (ax[1, 1], "w_gust", 1.0, "vertical gust $w$ [ft/s]"),
              (ax[2, 0], "d_gamma", np.degrees(1.0), r"$d_\gamma$ on $\dot\gamma$ [deg/s]"),
              (ax[2, 1], "d_Q", np.degrees(1.0), r"$d_Q$ on $\dot Q$ [deg/s$^2$]"))
    for a, name, scale, label in panels:
        plot_trace(a, t, scale * exo.get(name, np.zeros_like(t)))
        a.set_ylabel(label)
        if not np.any(exo.get(name, 0.0)):
            _note(a, "none in this run")
    plot_trace(ax[3, 0], t, np.degrees(res.inputs[1]), label="commanded", lw=0.8)
    plot_trace(ax[3, 0], t, np.degrees(exo.get("delta_e_applied", res.inputs[1])), "--", label="applied", lw=0.8)
    ax[3, 0].set_ylabel(r"$\delta_e$ [deg]")
    if res.scenario is None or getattr(res.scenario, "actuator", None) is None:
        _note(ax[3, 0], "no actuator: applied = commanded")
    plot_trace(ax[3, 1], t, res.signal("h_measured") - res.states[4], lw=0.6)
    ax[3, 1].set_ylabel("measured - true $h$ [ft]")
    if res.measured is None or not np.any(res.signal("h_measured") - res.states[4]):
        _note(ax[3, 1], "ideal sensor for h")
    for a in (ax[0, 0], ax[0, 1], ax[3, 0]):
        a.legend(fontsize=8)
    return _done(fig, ax, ax_in, title or f"Commands, disturbances, actuator and sensor ({_label(res)})")
