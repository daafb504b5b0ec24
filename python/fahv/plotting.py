"""The paper's figures from simulation results. Each function returns a matplotlib Figure."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _fig(rows: int, cols: int, size=(11, 7)):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(rows, cols, figsize=size, constrained_layout=True, squeeze=False)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("Time [s]")
    return fig, axes


def plot_tracking(res, title: str | None = None):
    """Fig 2(a): V and h against their references; phi_c and delta_e."""
    fig, ax = _fig(2, 2)
    t = res.time
    ax[0, 0].plot(t, res.references["V_d"], "--", label=r"$V_d$")
    ax[0, 0].plot(t, res.states[0], label="$V$")
    ax[0, 0].set_ylabel("Velocity tracking [ft/s]")
    ax[0, 1].plot(t, res.references["h_d"], "--", label=r"$h_d$")
    ax[0, 1].plot(t, res.states[4], label="$h$")
    ax[0, 1].set_ylabel("Altitude tracking [ft]")
    ax[1, 0].plot(t, res.inputs[0])
    ax[1, 0].set_ylabel(r"$\phi_c$ control input")
    ax[1, 1].plot(t, np.degrees(res.inputs[1]))
    ax[1, 1].set_ylabel(r"$\delta_e$ control input [deg]")
    for a in ax[0]:
        a.legend()
    fig.suptitle(title or f"Response to +100 ft/s and +2000 ft step commands ({_label(res)})")
    return fig


def plot_flight_states(res, title: str | None = None):
    """Fig 2(b): alpha, Q, canard deflection delta_c, flight-path angle gamma."""
    fig, ax = _fig(2, 2)
    t = res.time
    for a, name, label in ((ax[0, 0], "alpha", r"$\alpha$ [deg]"), (ax[0, 1], "Q", "Q [deg/s]"),
                           (ax[1, 0], "delta_c", r"$\delta_c$ [deg]"), (ax[1, 1], "gamma", r"$\gamma$ [deg]")):
        a.plot(t, np.degrees(res.signal(name)))
        a.set_ylabel(label)
    if res.k_ec == 0:
        ax[1, 0].set_title("no canard on this vehicle (k_ec = 0)", fontsize=9)
    fig.suptitle(title or f"Other flight states ({_label(res)})")
    return fig


def plot_elastic(res, title: str | None = None):
    """Fig 3: the six elastic states."""
    fig, ax = _fig(3, 2, size=(11, 8))
    for i in range(3):
        for j, suffix in enumerate(("", "_dot")):
            name = f"eta{i + 1}{suffix}"
            ax[i, j].plot(res.time, res.signal(name))
            unit = "ft slug$^{1/2}$" + ("/s" if suffix else "")
            ax[i, j].set_ylabel(rf"$\eta_{i + 1}{chr(39) if suffix else ''}$ [{unit}]".replace("'", r"'"))
    if not np.any(res.states[7:]):
        fig.text(0.5, 0.5, "all elastic states are zero: this vehicle has no aeroelastic coupling",
                 ha="center", va="center", fontsize=12, color="tab:red", alpha=0.8)
    fig.suptitle(title or f"Elastic states ({_label(res)})")
    return fig


def plot_sliding(res, title: str | None = None):
    """Fig 4: s1, s2 and their derivatives; log scale shows the finite-time convergence."""
    fig, ax = _fig(2, 2)
    t = res.time
    groups = (("s1", "s1_dot", "s1_ddot"), ("s2", "s2_dot", "s2_ddot", "s2_dddot"))
    for row, names in enumerate(groups):
        for n in names:
            ax[row, 0].plot(t, res.sliding[n], label=n)
            ax[row, 1].semilogy(t, np.maximum(np.abs(res.sliding[n]), 1e-300), label=f"|{n}|")
        ax[row, 0].set_ylabel(f"channel {'V' if row == 0 else 'h'}")
        ax[row, 1].set_ylim(1e-16, None)
        for a in ax[row]:
            a.legend(fontsize=8)
    fig.suptitle(title or f"Sliding variables ({_label(res)})")
    return fig


def plot_comparison(results: Sequence, labels: Sequence[str], title: str | None = None):
    """Fig 6 style: tracking errors and controls of several controllers side by side."""
    fig, ax = _fig(2, 2)
    for res, lab in zip(results, labels):
        t = res.time
        ax[0, 0].plot(t, res.errors["e_V"], label=lab)
        ax[0, 1].plot(t, res.errors["e_h"], label=lab)
        ax[1, 0].plot(t, res.inputs[0], label=lab)
        ax[1, 1].plot(t, np.degrees(res.inputs[1]), label=lab)
    for a, lab in zip(ax.flat, (r"$V - V_d$ [ft/s]", r"$h - h_d$ [ft]", r"$\phi_c$", r"$\delta_e$ [deg]")):
        a.set_ylabel(lab)
        a.legend(fontsize=8)
    fig.suptitle(title or "Controller comparison (Fig 6)")
    return fig


def _label(res) -> str:
    sc = res.scenario
    if sc is None:
        return ""
    v = sc.vehicle if isinstance(sc.vehicle, str) else sc.vehicle.name
    return f"{sc.controller}, {v}, dt = {sc.dt:g} s"
