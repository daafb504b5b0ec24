"""The report's figures: file names, captions and the plot that makes each one."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:
    from .runner import Reproduction

#: key -> (PNG file name, caption).
FIGURES = {
    "fig2a": ("fig2a_tracking.png", "Fig. 2(a) - Case 1: velocity and altitude tracking, control inputs phi_c and delta_e"),
    "fig2b": ("fig2b_flight_states.png",
              "Fig. 2(b) - Case 1: angle of attack, pitch rate, canard deflection, flight-path angle"),
    "fig3": ("fig3_elastic.png", "Fig. 3 - Case 1: the six flexible states"),
    "fig4": ("fig4_sliding.png",
             "Fig. 4 - Case 1: sliding variables s1, s2 and their derivatives. On the flexible truth the chains "
             "settle at non-zero offsets (s2 near -8.6 ft, held by its integral term while the tracking errors "
             "vanish): the law's lower derivatives come from the rigid design model. On the rigid truth they end "
             "in a band near 1e-6 set by the design model's elevator-lift filter (docs/results.md)"),
    "fig5": ("fig5_montecarlo.png", "Fig. 5 - Case 2: Monte-Carlo envelopes under the eq (4) uncertainty"),
    "fig5_hist": ("fig5_histograms.png", "Case 2: distribution of the tracking metrics over the runs"),
    "fig6e": ("fig6e_comparison.png",
              "Fig. 6(e) - Case 3: traditional SMC next to continuous HOSM + SMDO; the bottom row redraws the "
              "inputs at every step over half a second (the upper rows are recorded every 10th step, which "
              "hides a switching that changes sign at every step)"),
    "fig6f": ("fig6f_smc_flight_states.png", "Fig. 6(f) - Case 3: other flight states under the traditional SMC"),
}


def case_figures(case: str, result: Any) -> dict[str, Callable]:
    """FIGURES key -> a function that draws that figure, for the figures of one case's result
    (a SimulationResult for "case1", a Campaign for "case2", a Comparison for "case3")."""
    if case == "case1":
        return {"fig2a": result.plot, "fig2b": result.plot_flight_states, "fig3": result.plot_elastic,
                "fig4": result.plot_sliding}
    if case == "case2":
        return {"fig5": result.plot, "fig5_hist": result.plot_histograms}
    dt0 = result.dts[0]
    smc = "smc_sign" if ("smc_sign", dt0) in result.results else result.controllers[0]
    return {"fig6e": result.plot, "fig6f": result.results[(smc, dt0)].plot_flight_states}


def figures(rep: Reproduction) -> dict[str, Callable]:
    """FIGURES key -> a function that draws that figure (a matplotlib Figure), in FIGURES order."""
    makers = {**case_figures("case1", rep.case1), **case_figures("case2", rep.campaign),
              **case_figures("case3", rep.comparison)}
    return {k: makers[k] for k in FIGURES}
