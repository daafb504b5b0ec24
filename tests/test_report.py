"""`fahv reproduce`: figures, report.md, a self-contained report.html that renders in headless
Chromium with every figure loaded, and the generated documents kept in sync."""

import base64
import contextlib
import io
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import fahv
import numpy as np
import pytest
from fahv import cli, report
from fahv.compare import COMPARED

ROOT = Path(__file__).resolve().parents[1]
DURATION = 60.0  # > chatter_from (50 s): every metric window is non-empty
RUNS = 4


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """(exit code, output folder) of `fahv reproduce --timings`; its stderr is kept beside the
    folder (`_stderr`)."""
    out = tmp_path_factory.mktemp("reproduce")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = cli.main(["reproduce", "--out", str(out), "--runs", str(RUNS), "--duration", str(DURATION), "--timings"])
    _stderr(out).write_text(err.getvalue())
    return rc, out


def _stderr(out: Path) -> Path:
    return out.with_name(out.name + "-stderr.txt")


def test_reproduce_writes_every_figure_and_report(reproduced):
    rc, out = reproduced
    assert rc == 0
    for name, _ in report.FIGURES.values():
        png = (out / name).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n", name
        assert len(png) > 15_000, f"{name} looks empty ({len(png)} bytes)"
    assert {"report.md", "report.html", "metrics.json"} <= {p.name for p in out.iterdir()}


def test_report_numbers_come_from_the_runs(reproduced):
    _, out = reproduced
    m = json.loads((out / "metrics.json").read_text())
    sc = fahv.scenarios.case1()
    sc.duration = DURATION
    ref = fahv.simulate(sc).metrics
    assert m["case1"]["metrics"]["max_abs_err_h_after"] == pytest.approx(ref["max_abs_err_h_after"], rel=1e-12)
    assert m["case2"]["runs"] == RUNS and m["case2"]["n_success"] == RUNS
    camp = fahv.monte_carlo(fahv.scenarios.case2().copy(duration=DURATION), runs=RUNS, seed=0, progress=False)
    worst = camp.worst()["max_abs_err_h_after"]
    assert m["case2"]["worst"]["max_abs_err_h_after"]["value"] == pytest.approx(worst["value"], rel=1e-12)
    assert len(m["case3"]["table"]) == 2 * len(COMPARED)  # controllers x (dt, dt/2)
    claims = {c["claim"]: c for c in m["claims"]}
    assert len(claims) == 5
    alpha = next(c for k, c in claims.items() if "angle of attack" in k)
    assert f"{np.ptp(np.degrees(camp.traces['alpha'][:, -1])):.3g} deg" in alpha["measured"]
    chatter = next(c for k, c in claims.items() if "chattering" in k)
    assert chatter["holds"] is True, chatter  # a sign law's total variation doubles with dt/2
    md = (out / "report.md").read_text()
    assert f"{ref['max_abs_err_h_after']:.4g}" in md
    assert f"**{RUNS} of {RUNS} runs finished.**" in md
    assert "SHORTENED" in md  # a quick run says so


def test_report_contents(reproduced):
    _, out = reproduced
    md = (out / "report.md").read_text()
    for name, _caption in report.FIGURES.values():
        assert f"]({name})" in md
    for title in ("## Case 1", "## Case 2", "## Case 3", "## Model provenance", "## Deviations from the paper"):
        assert title in md
    # Every coefficient of the vehicle with its tag.
    for c in fahv.vehicle(fahv.scenarios.TRUTH).coefficients():
        assert re.search(rf"\| {c.section} \| `{c.key}` \| [^|]+ \| [^|]* \| {c.tag} \|", md), c.key
    # Every deviation entry of docs/paper-deviations.md.
    ids = re.findall(r"^### (D\d+)\.", (ROOT / "docs" / "paper-deviations.md").read_text(), re.M)
    assert len(ids) >= 18
    for d in ids:
        assert f"#### {d}." in md


def test_html_is_self_contained(reproduced):
    _, out = reproduced
    page = (out / "report.html").read_text()
    srcs = re.findall(r'<img src="([^"]+)"', page)
    assert len(srcs) == len(report.FIGURES)
    for s in srcs:
        assert s.startswith("data:image/png;base64,")
        assert base64.b64decode(s.split(",", 1)[1])[:4] == b"\x89PNG"
    assert "<style>" in page and "<script" not in page
    assert not re.search(r'<link|src="(?!data:)', page)
    # Tables are well formed: every row has as many cells as its header (escaped pipes).
    for table in re.findall(r"<table>(.*?)</table>", page, re.S):
        head = len(re.findall(r"<th>", table.split("</thead>")[0]))
        for row in re.findall(r"<tr>(.*?)</tr>", table.split("<tbody>")[1], re.S):
            assert len(re.findall(r"<td>", row)) == head, row[:200]


CHECK = """<script>
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0 && i.naturalHeight > 0; });
  var d = document.createElement("div");
  d.id = "fahv-render-check";
  d.setAttribute("data-total", imgs.length);
  d.setAttribute("data-loaded", ok.length);
  d.setAttribute("data-widths", imgs.map(function (i) { return i.naturalWidth; }).join(","));
  d.setAttribute("data-height", document.body.scrollHeight);
  document.body.appendChild(d);
});
</script>"""


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if exe is None:
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail("chromium is not installed (CI must install Debian's chromium: see .ci/run)")
        pytest.skip("chromium not installed (apt-get install chromium)")
    return exe


def test_html_renders_in_headless_chromium_with_every_figure(reproduced, tmp_path):
    exe = _chromium()
    _, out = reproduced
    page = (out / "report.html").read_text()
    probe = tmp_path / "probe.html"  # the report plus a script that records what loaded
    probe.write_text(page.replace("</body>", CHECK + "\n</body>"))
    flags = ["--headless", "--disable-gpu", "--no-sandbox", "--disable-dev-shm-usage", "--hide-scrollbars"]
    p = subprocess.run([exe, *flags, "--virtual-time-budget=15000", "--dump-dom", probe.as_uri()],
                       capture_output=True, text=True, timeout=120)
    m = re.search(r'<div id="fahv-render-check" data-total="(\d+)" data-loaded="(\d+)" data-widths="([\d,]*)" '
                  r'data-height="(\d+)"', p.stdout)
    assert m, f"no render marker; chromium rc {p.returncode}: {p.stderr[-2000:]}"
    total, loaded, widths, height = int(m[1]), int(m[2]), [int(w) for w in m[3].split(",")], int(m[4])
    assert total == len(report.FIGURES) and loaded == total
    assert min(widths) >= 800  # the PNGs' natural size (11 in x 110 dpi)
    assert height > 5000
    # The untouched report renders to a non-blank screenshot.
    shot = tmp_path / "shot.png"
    subprocess.run([exe, *flags, "--window-size=1200,1600", f"--screenshot={shot}", (out / "report.html").as_uri()],
                   capture_output=True, timeout=120, cwd=tmp_path)
    import matplotlib.image

    img = matplotlib.image.imread(shot)
    assert img.shape[0] == 1600 and img.shape[1] == 1200
    gray = img[..., :3].mean(axis=2)
    assert (gray < 0.5).mean() > 0.01 and gray.std() > 0.05  # text, tables and plots, not a blank page


def test_stage_timings_and_figures_drawn_during_the_runs(reproduced):
    """`reproduce` draws each case's figures in a thread while the later cases run;
    --timings prints the stage table."""
    _, out = reproduced
    cells = [[c.strip() for c in line.split("|")[1:-1]] for line in _stderr(out).read_text().splitlines()
             if line.startswith("| ") and not line.startswith("| stage")]
    rows = {c[0]: c[1] for c in cells}
    dt = fahv.scenarios.case3().dt
    first, second = (f"case 3: {len(COMPARED)} runs at dt = {d:g} s" for d in (dt, dt / 2))
    assert {"trims (Table 1)", "case 1: 1 run", first, second, f"case 2: {RUNS} runs", "report.md", "report.html",
            "metrics.json", "**total**"} <= set(rows)
    # Case 3 at dt/2 runs after Case 2, while Fig 5 is drawn.
    starts = {c[0]: float(c[2]) for c in cells if c[0] != "**total**"}
    assert starts[first] < starts[f"case 2: {RUNS} runs"] < starts[second]
    assert {rows[f"figure {k}"] for k in report.FIGURES} == {"fahv-figures_0"}


def test_figures_drawn_during_the_runs_are_the_serial_ones_byte_for_byte(reproduced, tmp_path):
    """run() then write(): every figure drawn in the main thread after all the runs (of a
    second reproduction) gives the same PNG bytes, and pyplot's figures are not touched."""
    import matplotlib.pyplot as plt

    _, out = reproduced
    rep = report.run(runs=RUNS, duration=DURATION, progress=None)
    before, clock = plt.get_fignums(), report.StageClock()
    report.write(rep, tmp_path, progress=None, clock=clock)
    assert plt.get_fignums() == before
    assert {s.thread for s in clock.stages if s.name.startswith("figure ")} == {"main"}
    for name, _ in report.FIGURES.values():
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name


def test_markdown_to_html_basics():
    h = report.markdown_to_html("# T\n\npara `a|b` **bold**\n\n- one\n  cont\n- two\n\n| a | b |\n|---|---|\n| x \\| y | `z` |\n")
    flat = re.sub(r">\s+<", "><", h)  # markdown-it puts a newline between block tags
    assert '<h1 id="t">T</h1>' in h
    assert "<code>a|b</code>" in h and "<strong>bold</strong>" in h
    assert "<li>one\ncont</li><li>two</li>" in flat
    assert '<div class="table"><table>' in flat
    assert "<td>x | y</td><td><code>z</code></td>" in flat
    assert "<img" not in report.markdown_to_html("a <img src=x> b")  # raw HTML is escaped
    assert "hidden" not in report.markdown_to_html("<!-- hidden -->\n\ntext")  # comments are dropped
    fig = report.markdown_to_html("![cap](f.png)\n\n*cap*", {"f.png": "data:image/png;base64,AAAA"})
    assert '<figure><img src="data:image/png;base64,AAAA" alt="cap"' in fig
    assert '<h2 id="a-b-1">' in report.markdown_to_html("## A b\n\n## A `b`\n")  # unique anchors


def test_packaged_deviations_copy_is_in_sync():
    packaged = (ROOT / "python" / "fahv" / "data" / "paper-deviations.md").read_text()
    assert packaged == (ROOT / "docs" / "paper-deviations.md").read_text(), (
        "python/fahv/data/paper-deviations.md (shipped in the wheel for the report) differs from "
        "docs/paper-deviations.md; run: PYTHONPATH=python python tools/write_generated_docs.py")


def test_model_provenance_doc_is_generated_from_the_vehicle_files():
    assert (ROOT / "docs" / "model-provenance.md").read_text() == report.provenance_document() + "\n", (
        "docs/model-provenance.md is stale; run: PYTHONPATH=python python tools/write_generated_docs.py")
    used = {c.tag for v in fahv.vehicles() for c in fahv.vehicle(v).coefficients()}
    assert used <= set(report.TAGS), used - set(report.TAGS)


def test_reproduce_flies_any_controller(tmp_path):
    """`fahv reproduce --controller hosm_red`: Cases 1 and 2 (Fig 5 included) fly that law,
    the report says it is not the paper's, Case 3 still compares every controller."""
    out = tmp_path / "red"
    with contextlib.redirect_stderr(io.StringIO()):
        rc = cli.main(["reproduce", "--out", str(out), "--runs", "2", "--duration", "5", "--controller", "hosm_red"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    want = fahv.simulate(fahv.scenarios.case1().copy(duration=5.0, controller="hosm_red"))
    assert m["case1"]["metrics"]["max_abs_err_h"] == pytest.approx(want.metrics["max_abs_err_h"], rel=1e-12)
    assert "`hosm_red` (**not the paper's**" in (out / "report.md").read_text()
    assert (out / "fig5_montecarlo.png").stat().st_size > 0
    assert {row["controller"] for row in m["case3"]["table"]} == set(COMPARED)
