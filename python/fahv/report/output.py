"""Writes a reproduction to a folder: the figures (PNG), report.md, the self-contained
report.html and metrics.json."""

from __future__ import annotations

import base64
import io
import json
import os
from typing import Callable, Optional, Union

from .._files import writable_folder
from .figures import FIGURES, figures
from .render import html_document, markdown
from .runner import Progress, Reproduction, _stderr_progress, run
from .stages import StageClock

TITLE = "fahv reproduction of Wang et al. (2014)"


def _png(make: Callable, dpi: int) -> bytes:
    """Draw one figure and return it as PNG bytes. The figure is not pyplot's
    (`detached_figures`): any thread may draw it, whatever backend pyplot has."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from ..plotting import detached_figures

    with detached_figures():
        fig = make()
    # One Agg canvas for the layout and the drawing, so that both use one renderer and its
    # caches (mathtext parses, text extents); laid out once at the saving dpi, then the
    # engine is dropped: with an engine, savefig would draw the whole figure once without
    # output just to lay it out, then draw it again.
    FigureCanvasAgg(fig)
    fig.dpi = dpi
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)
        fig.set_layout_engine(None)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def write(rep: Reproduction, out: Union[str, os.PathLike], dpi: int = 110,
          progress: Progress = _stderr_progress, clock: Optional[StageClock] = None) -> dict:
    """Write the figures (PNG), report.md, report.html and metrics.json into `out`.
    Returns name -> path of everything written. `clock` times every figure and file."""
    say = progress or (lambda msg: None)
    out = writable_folder(out, "out")  # a file, or a place fahv cannot write, is an InvalidInputError
    clock = clock or StageClock()
    written: dict = {}
    for key, make in figures(rep).items():
        name = FIGURES[key][0]
        with clock.stage(f"figure {key}"):
            (out / name).write_bytes(_png(make, dpi))
        written[key] = out / name
    say(f"wrote {len(written)} figures to {out}")
    with clock.stage("report.md"):
        md = markdown(rep, {k: FIGURES[k][0] for k in written})
        (out / "report.md").write_text(md, encoding="utf-8")
    with clock.stage("report.html"):
        images = {p.name: "data:image/png;base64," + base64.b64encode(p.read_bytes()).decode("ascii")
                  for p in written.values()}
        (out / "report.html").write_text(html_document(md, images, TITLE), encoding="utf-8")
    with clock.stage("metrics.json"):
        (out / "metrics.json").write_text(json.dumps(rep.metrics(), indent=2), encoding="utf-8")
    written.update({"report.md": out / "report.md", "report.html": out / "report.html",
                    "metrics.json": out / "metrics.json"})
    say(f"wrote {out / 'report.md'} and {out / 'report.html'}")
    return written


def reproduce(out: Union[str, os.PathLike] = "results", runs: int = 200, vehicle: str = "parker2007-flex", seed: int = 0,
              duration: Optional[float] = None, workers: Optional[int] = None,
              progress: Progress = _stderr_progress, clock: Optional[StageClock] = None) -> tuple[Reproduction, dict]:
    """`run` then `write`: the whole of `fahv reproduce` (`out` is checked before the runs).
    `clock` (a `StageClock`) times every stage."""
    writable_folder(out, "out")
    clock = clock or StageClock()
    rep = run(vehicle=vehicle, runs=runs, seed=seed, duration=duration, workers=workers, progress=progress, clock=clock)
    return rep, write(rep, out, progress=progress, clock=clock)
