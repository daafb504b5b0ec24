"""`fahv reproduce`: run the paper's three cases and write every figure plus a report.

    rep = fahv.report.run(runs=200)            # Case 1, Case 2 Monte-Carlo, Case 3 comparison
    paths = fahv.report.write(rep, "results")  # PNGs, report.md, report.html, metrics.json
    rep, paths = fahv.report.reproduce("results", runs=200)   # both

`report.html` is self-contained (figures as base64 data URIs, inline CSS, no script), so it
can be mailed or archived as one file. Both reports hold the metric tables, the paper's
claims checked, the model provenance (every coefficient with its confidence tag) and the
deviations from the paper.

The package, one concept a module:

    runner.py      runs the three cases -> `Reproduction` (results, trims, timings, metrics())
    claims.py      the paper's section-4 claims checked against the results; its Table 1
    provenance.py  coefficient tables with confidence tags; docs/model-provenance.md; deviations
    figures.py     the figures: file names, captions, the plot that makes each
    render.py      the report's Markdown, and HTML from it (markdown-it-py) with its CSS
    output.py      write() the files of a reproduction; reproduce() = run() + write(), the
                   figures of each case drawn in a thread while the later cases run
    stages.py      StageClock: wall and CPU time of every stage (`fahv reproduce --timings`)

Metric units, meanings and number formatting are fahv._tables (shared with the CLI, results,
campaigns and comparisons).
"""

from .._tables import CASE1_METRICS, CASE2_METRICS, METRIC_INFO
from .claims import PAPER_TABLE1, claims
from .figures import FIGURES, figures
from .output import reproduce, write
from .provenance import TAGS, deviations_markdown, provenance_document, provenance_markdown, tag_legend_markdown
from .render import CSS, html_document, markdown, markdown_to_html
from .runner import Reproduction, run
from .stages import Stage, StageClock

__all__ = [
    "CASE1_METRICS",
    "CASE2_METRICS",
    "CSS",
    "FIGURES",
    "METRIC_INFO",
    "PAPER_TABLE1",
    "TAGS",
    "Reproduction",
    "Stage",
    "StageClock",
    "claims",
    "deviations_markdown",
    "figures",
    "html_document",
    "markdown",
    "markdown_to_html",
    "provenance_document",
    "provenance_markdown",
    "reproduce",
    "run",
    "tag_legend_markdown",
    "write",
]
