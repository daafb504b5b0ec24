"""Writes a reproduction to a folder: the figures (PNG), report.md, the self-contained
report.html and metrics.json."""

from __future__ import annotations

import base64
import io
import json
import os
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any, Callable, Optional, Union

from .._files import writable_folder
from .figures import FIGURES, case_figures, figures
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


class _FigureRenderer:
    """Draws the report's figures as the cases finish: in one background thread (the
    native runs release the GIL, so drawing overlaps them) or, without it, in the caller's
    thread when asked. The PNG bytes do not depend on which."""

    def __init__(self, dpi: int, clock: StageClock, background: bool) -> None:
        self._dpi, self._clock = dpi, clock
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="fahv-figures") if background else None
        self._jobs: dict[str, Union[Future, Callable]] = {}

    def add(self, makers: dict[str, Callable]) -> None:
        """Queue figures: FIGURES key -> the function that draws it."""
        for key, make in makers.items():
            self._jobs[key] = self._pool.submit(self._render, key, make) if self._pool else make

    def add_case(self, case: str, result: Any) -> None:
        """Queue the figures of one finished case (`case_figures`)."""
        self.add(case_figures(case, result))

    def _render(self, key: str, make: Callable) -> bytes:
        with self._clock.stage(f"figure {key}"):
            return _png(make, self._dpi)

    def pngs(self) -> dict[str, bytes]:
        """FIGURES key -> PNG bytes, in FIGURES order (waits for the background thread)."""
        out = {}
        for key in FIGURES:
            job = self._jobs[key]
            out[key] = job.result() if isinstance(job, Future) else self._render(key, job)
        return out

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


def _write_files(rep: Reproduction, out: Path, pngs: dict[str, bytes], clock: StageClock, say) -> dict:
    """Write the PNGs, report.md, report.html and metrics.json; name -> path."""
    written: dict = {}
    with clock.stage("write the PNG files"):
        for key, png in pngs.items():
            written[key] = out / FIGURES[key][0]
            written[key].write_bytes(png)
    say(f"wrote {len(written)} figures to {out}")
    with clock.stage("report.md"):
        md = markdown(rep, {k: FIGURES[k][0] for k in written})
        (out / "report.md").write_text(md, encoding="utf-8")
    with clock.stage("report.html"):
        images = {FIGURES[k][0]: "data:image/png;base64," + base64.b64encode(png).decode("ascii")
                  for k, png in pngs.items()}
        (out / "report.html").write_text(html_document(md, images, TITLE), encoding="utf-8")
    with clock.stage("metrics.json"):
        (out / "metrics.json").write_text(json.dumps(rep.metrics(), indent=2), encoding="utf-8")
    written.update({"report.md": out / "report.md", "report.html": out / "report.html",
                    "metrics.json": out / "metrics.json"})
    say(f"wrote {out / 'report.md'} and {out / 'report.html'}")
    return written


def write(rep: Reproduction, out: Union[str, os.PathLike], dpi: int = 110,
          progress: Progress = _stderr_progress, clock: Optional[StageClock] = None) -> dict:
    """Write the figures (PNG), report.md, report.html and metrics.json into `out`.
    Returns name -> path of everything written. `clock` times every figure and file."""
    say = progress or (lambda msg: None)
    out = writable_folder(out, "out")  # a file, or a place fahv cannot write, is an InvalidInputError
    clock = clock or StageClock()
    renderer = _FigureRenderer(dpi, clock, background=False)
    renderer.add(figures(rep))
    return _write_files(rep, out, renderer.pngs(), clock, say)


def reproduce(out: Union[str, os.PathLike] = "results", runs: int = 200, vehicle: str = "parker2007-flex", seed: int = 0,
              duration: Optional[float] = None, workers: Optional[int] = None,
              progress: Progress = _stderr_progress, dpi: int = 110, clock: Optional[StageClock] = None,
              background_figures: bool = True, controller: str = "hosm_smdo") -> tuple[Reproduction, dict]:
    """`run` then `write`: the whole of `fahv reproduce` (`out` is checked before the runs).
    With `background_figures` each case's figures are drawn in a thread while the later
    cases run (same files as without). `clock` (a `StageClock`) times every stage;
    `controller` flies Cases 1 and 2 (the paper's by default)."""
    out = writable_folder(out, "out")
    say = progress or (lambda msg: None)
    clock = clock or StageClock()
    renderer = _FigureRenderer(dpi, clock, background=background_figures)
    try:
        rep = run(vehicle=vehicle, runs=runs, seed=seed, duration=duration, workers=workers, progress=progress,
                  clock=clock, on_case=renderer.add_case, controller=controller)
        with clock.stage("figures not drawn by the end of the runs"):
            pngs = renderer.pngs()
    finally:
        renderer.close()
    return rep, _write_files(rep, out, pngs, clock, say)
