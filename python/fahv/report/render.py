"""The report as text: its Markdown (one function per section) and the self-contained HTML
page made from it (markdown-it-py, inline CSS, figures as data URIs, no script)."""

from __future__ import annotations

import html
import os
import platform
import re
from typing import TYPE_CHECKING, Optional

from .._tables import CASE1_METRICS, CASE2_METRICS, METRIC_INFO, _cell, _fmt, metric_unit, metric_value
from .claims import PAPER_TABLE1, claims
from .figures import FIGURES
from .provenance import deviations_markdown, provenance_markdown, tag_legend_markdown

if TYPE_CHECKING:
    from markdown_it.token import Token

    from .runner import Reproduction

# --------------------------------------------------------------------------------------------
# Markdown report


def _demote(md: str, levels: int = 1) -> str:
    """Push every heading down `levels` levels (the document's title becomes a section)."""
    out = []
    fence = False
    for line in md.splitlines():
        if line.startswith("```"):
            fence = not fence
        if not fence and re.match(r"^#{1,5} ", line):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out)


def _metric_rows(metrics: dict, keys) -> list[str]:
    lines = ["| metric | value | unit | definition |", "|---|---|---|---|"]
    for k in keys:
        if k in metrics:
            meaning = METRIC_INFO.get(k, ("", ""))[1]
            lines.append(f"| `{k}` | {metric_value(k, metrics[k])} | {metric_unit(k)} | {_cell(meaning)} |")
    return lines


def _unit(metric: str) -> str:
    return metric_unit(metric)


def _figure(key: str) -> str:
    file, caption = FIGURES[key]
    return f"![{caption}]({file})\n\n*{caption}*"


def _figure_lines(keys, figures: dict) -> list[str]:
    out = []
    for key in keys:
        if key in figures:
            out += [_figure(key), ""]
    return out


def _title_and_run(rep: Reproduction) -> list[str]:
    from .. import __version__

    sc1 = rep.case1.scenario
    t = rep.timings
    shortened = " - SHORTENED for a quick check, not the paper" if rep.duration is not None else ""
    out = [
        "# fahv reproduction of Wang, Zong, Su & Tian (2014)",
        "",
        "*Continuous high order sliding mode controller design for a flexible air-breathing hypersonic vehicle*, "
        "ISA Transactions 53 (2014) 690-698, reproduced by fahv.",
        "",
        "| run | |",
        "|---|---|",
        f"| fahv version | {__version__} |",
        f"| truth plant | `{rep.vehicle}` |",
        f"| controller's design model | `{rep.case1.scenario.design_vehicle or rep.vehicle}` |",
        f"| controller of Cases 1 and 2 | `{sc1.controller}`"
        + (" (the paper's)" if sc1.controller == "hosm_smdo" else " (**not the paper's**: `fahv reproduce --controller`)")
        + " |",
        f"| started (UTC) | {rep.started} |",
        f"| machine | {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, {platform.system()} |",
        f"| wall time | case 1 {t.get('case1', 0):.1f} s, case 2 {t.get('case2', 0):.1f} s, case 3 {t.get('case3', 0):.1f} s |",
        f"| simulated time per run | {sc1.duration:g} s at dt = {sc1.dt:g} s (RK4){shortened} |",
        f"| overall | {'every run finished' if rep.success else '**some runs failed (see below)**'} |",
        "",
        "The vehicle is not the paper's: the paper's flexible coefficient set is not public, so the "
        "trims differ from its Table 1 (deviation D1 below; model provenance in its own section).",
        "",
        "| trim | V [ft/s] | h [ft] | alpha, paper [deg] | alpha, fahv [deg] | phi, fahv | delta_e, fahv [deg] |",
        "|---|---|---|---|---|---|---|",
    ]
    for k in ("initial", "final"):
        tr, p = rep.trims[k], PAPER_TABLE1[k]
        out.append(f"| {k} | {tr['V']:g} | {tr['h']:g} | {p['alpha_deg']:.4f} | {tr['alpha_deg']:.4f} | "
                   f"{tr['phi']:.4f} | {tr['delta_e_deg']:.4f} |")
    out.append("")
    return out


def _claims_section(rep: Reproduction) -> list[str]:
    out = [
        "## The paper's claims, checked",
        "",
        "Each qualitative claim of the paper's section 4 with the number measured here and the "
        "criterion used (fahv's, stated; the paper gives no numbers).",
        "",
        "| case | claim | measured | criterion | holds |",
        "|---|---|---|---|---|",
    ]
    for c in claims(rep):
        verdict = "n/a" if c["holds"] is None else ("yes" if c["holds"] else "**no**")
        out.append(f"| {c['case']} | {_cell(c['claim'])} | {_cell(c['measured'])} | {_cell(c['criterion'])} | {verdict} |")
    out.append("")
    return out


def _case1_section(rep: Reproduction, figures: dict) -> list[str]:
    c1 = rep.case1
    sc1 = c1.scenario
    out = [
        "## Case 1: nominal test (Figs. 2-4)",
        "",
        f"From trim at 7710 ft/s, 85 000 ft: +100 ft/s and +2000 ft steps through the prefilter "
        f"(omega_f = 0.06 rad/s, zeta_f = 0.95), controller `{sc1.controller}`, nominal aerodynamics. "
        f"Result: {'completed' if c1.success else '**FAILED**: ' + c1.message}. Metric windows: "
        f"tracking from {sc1.tracking_from:g} s, chattering from {sc1.chatter_from:g} s, final {sc1.final_window:g} s.",
        "",
        *_metric_rows(c1.metrics, CASE1_METRICS),
        "",
    ]
    out += _both_truths(rep)
    return out + _figure_lines(("fig2a", "fig2b", "fig3", "fig4"), figures)


def _both_truths(rep: Reproduction) -> list[str]:
    """Case 1 on the flexible truth next to the same run with the rigid design model as truth."""
    flex, rigid = rep.case1, rep.case1_rigid
    if rigid is None:
        return []
    design = flex.scenario.design_vehicle
    out = [f"The controller is designed on the rigid `{design}` and flies the flexible `{rep.vehicle}`, as in the "
           f"paper. Side by side with the same run on the rigid `{design}` as the truth (no elastic coupling):", "",
           f"| metric | truth `{rep.vehicle}` | truth `{design}` | unit |", "|---|---|---|---|"]
    for k in CASE1_METRICS:
        if k in flex.metrics and k in rigid.metrics:
            out.append(f"| `{k}` | {metric_value(k, flex.metrics[k])} | {metric_value(k, rigid.metrics[k])} | "
                       f"{metric_unit(k)} |")
    return [*out, ""]


def _case2_stats(stats: dict) -> list[str]:
    if not stats:
        return []
    out = ["Statistics over the runs that finished:", "",
           "| metric | min | median | max | unit |", "|---|---|---|---|---|"]
    for k, s in stats.items():
        cells = " | ".join(metric_value(k, s[q]) for q in ("min", "median", "max"))
        out.append(f"| `{k}` | {cells} | {_unit(k)} |")
    return [*out, ""]


def _case2_worst(worst: dict, summary: list) -> list[str]:
    if not worst:
        return []
    rows = {r["run"]: r for r in summary}
    out = ["Worst runs (largest value over the runs that finished):", "",
           "| metric | worst value | unit | run | C_L | C_D | C_M | C_T |", "|---|---|---|---|---|---|---|---|"]
    for k in CASE2_METRICS:
        if k in worst:
            w = worst[k]
            r = rows.get(w["run"], {})
            mults = " | ".join(_fmt(r.get(c)) for c in ("C_L", "C_D", "C_M", "C_T"))
            out.append(f"| `{k}` | {metric_value(k, w['value'])} | {_unit(k)} | {w['run']} | {mults} |")
    return [*out, ""]


def _case2_section(rep: Reproduction, metrics: dict, figures: dict) -> list[str]:
    camp = rep.campaign
    m2 = metrics["case2"]
    out = [
        "## Case 2: Monte-Carlo test (Fig. 5)",
        "",
        f"{camp.runs} runs of Case 1, each with multipliers on C_L, C_D, C_M and C_T drawn uniformly in "
        f"[0.9, 1.1] (eq. 4; deviation D5), seed {rep.seed}. **{camp.n_success} of {camp.runs} runs finished.**",
        "",
        *_case2_stats(m2["stats"]),
        *_case2_worst(m2["worst"], m2["summary"]),
    ]
    fails = m2["failures"]
    if fails:
        out += [f"Failed runs ({len(fails)}): " + "; ".join(f"run {f['run']}: {f['message']}" for f in fails[:20])
                + (" ..." if len(fails) > 20 else ""), ""]
    return out + _figure_lines(("fig5", "fig5_hist"), figures)


def _case3_section(rep: Reproduction, figures: dict) -> list[str]:
    cmp = rep.comparison
    out = [
        "## Case 3: comparison with the traditional SMC (Fig. 6)",
        "",
        f"The controllers {', '.join(f'`{c}`' for c in cmp.controllers)} on Case 1's manoeuvre "
        f"({cmp.scenario.name}), each at dt = "
        + " and ".join(f"{d:g} s" for d in cmp.dts)
        + ". A sign-function law chatters: its total variation (`tv_*`) grows as the step shrinks, "
        "while a continuous law's converges.",
        "",
        cmp.markdown_table(),
        "",
    ]
    try:
        growth = ", ".join(f"`{c}` {cmp.dt_growth('tv_delta_e', c):.3g}" for c in cmp.controllers)
    except (ZeroDivisionError, KeyError, ValueError, TypeError):
        growth = None  # no sentence when a growth cannot be had
    if growth is not None:
        out += [f"Total variation of delta_e at the smaller step over the larger: {growth}.", ""]
    out += _sign_law_tracking(cmp)
    return out + _figure_lines(("fig6e", "fig6f"), figures)


def _sign_law_tracking(cmp) -> list[str]:
    """A sentence wherever the sign-function baseline tracks better than the paper's law."""
    dt = cmp.dts[0]
    if ("smc_sign", dt) not in cmp.results or ("hosm_smdo", dt) not in cmp.results:
        return []
    sign, paper = cmp.results[("smc_sign", dt)].metrics, cmp.results[("hosm_smdo", dt)].metrics
    better = [(k, u) for k, u in (("max_abs_err_h_after", "ft"), ("max_abs_err_V_after", "ft/s"),
                                  ("final_abs_err_h", "ft"), ("final_abs_err_V", "ft/s")) if sign[k] < paper[k]]
    if not better:
        return []
    cells = "; ".join(f"`{k}` {_fmt(sign[k])} against {_fmt(paper[k])} {u}" for k, u in better)
    return [f"Where the traditional SMC tracks better than the paper's law (dt = {dt:g} s): {cells}. The sign "
            "law holds its surface at zero by switching at every step, which rejects the design model's error "
            "at every level of the chain, at the price of the chattering above; the paper's observer cancels "
            "only what enters at the top of each chain (docs/results.md).", ""]


def _provenance_and_deviations(rep: Reproduction) -> list[str]:
    dev = re.sub(r"\A# [^\n]*\n", "", deviations_markdown())  # the document title
    return [
        "## Model provenance",
        "",
        "Every coefficient of the vehicle used above, with its confidence tag:",
        "",
        tag_legend_markdown(),
        "",
        provenance_markdown(rep.vehicle, "###"),
        "",
        "## Deviations from the paper",
        "",
        _demote(dev, 1).strip(),
        "",
    ]


def markdown(rep: Reproduction, figures: dict) -> str:
    """The report as Markdown; `figures` maps FIGURES keys to written PNG names."""
    m = rep.metrics()
    lines = [
        *_title_and_run(rep),
        *_claims_section(rep),
        *_case1_section(rep, figures),
        *_case2_section(rep, m, figures),
        *_case3_section(rep, figures),
        *_provenance_and_deviations(rep),
    ]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# HTML: CommonMark + GitHub tables by markdown-it-py, with four changes to its output: headings
# get ids (for the table of contents), a paragraph that is a lone image becomes a <figure>,
# image paths are replaced by the srcs given (data URIs), tables sit in a scrolling <div>, and
# raw HTML is shown as text (HTML comments are dropped).

CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 2em auto; padding: 0 1.5em; color: #1b1f23; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .3em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .2em; margin-top: 2em; }
h3, h4 { margin-top: 1.4em; }
code { background: #f2f2f2; padding: 0 .25em; border-radius: 3px; font-size: 90%; }
pre { background: #f6f8fa; padding: .8em; overflow-x: auto; }
div.table { overflow-x: auto; margin: .8em 0; }
table { border-collapse: collapse; font-size: 88%; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; vertical-align: top; }
th { background: #eef1f4; }
tr:nth-child(even) td { background: #fafafa; }
figure { margin: 1.2em 0 .2em 0; }
figure img, p img { max-width: 100%; height: auto; border: 1px solid #ddd; }
nav { background: #f6f8fa; padding: .5em 1em; border: 1px solid #ddd; }
"""


def _slug(text: str, seen: dict) -> str:
    """GitHub-like anchor of a heading's source text, unique within one document."""
    s = re.sub(r"[^a-z0-9]+", "-", re.sub("[`*]", "", text).lower()).strip("-") or "section"
    n = seen.get(s, 0)
    seen[s] = n + 1
    return s if n == 0 else f"{s}-{n}"


def _heading_open(self, tokens: list[Token], idx: int, options, env) -> str:
    tokens[idx].attrSet("id", _slug(tokens[idx + 1].content, env.setdefault("slugs", {})))
    return self.renderToken(tokens, idx, options, env)


def _table_open(self, tokens, idx, options, env) -> str:
    return '<div class="table">' + self.renderToken(tokens, idx, options, env)


def _table_close(self, tokens, idx, options, env) -> str:
    return self.renderToken(tokens, idx, options, env) + "</div>\n"


def _raw_html(self, tokens, idx, options, env) -> str:
    content = tokens[idx].content
    if content.lstrip().startswith("<!--"):
        return ""
    return html.escape(content, quote=False)


def _parser():
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": True}).enable("table")
    md.add_render_rule("heading_open", _heading_open)
    md.add_render_rule("table_open", _table_open)
    md.add_render_rule("table_close", _table_close)
    md.add_render_rule("html_block", _raw_html)
    md.add_render_rule("html_inline", _raw_html)
    return md


def _images_and_figures(tokens: list[Token], images: dict) -> None:
    """Point the images at their replacement srcs; a paragraph holding only an image is a figure."""
    from urllib.parse import unquote

    for i, tok in enumerate(tokens):
        if tok.type != "inline" or not tok.children:
            continue
        for child in tok.children:
            if child.type == "image":
                src = str(child.attrGet("src"))
                child.attrSet("src", images.get(src, images.get(unquote(src), src)))
        if (len(tok.children) == 1 and tok.children[0].type == "image" and 0 < i < len(tokens) - 1
                and tokens[i - 1].type == "paragraph_open"):
            tokens[i - 1].tag = tokens[i + 1].tag = "figure"


def markdown_to_html(md: str, images: Optional[dict] = None) -> str:
    """HTML body of a Markdown text; `images` maps image paths to replacement srcs."""
    parser = _parser()
    env: dict = {}
    tokens = parser.parse(md, env)
    _images_and_figures(tokens, images or {})
    return parser.renderer.render(tokens, parser.options, env)


def html_document(md: str, images: dict, title: str) -> str:
    """A self-contained HTML page: inline CSS, images as data URIs."""
    body = markdown_to_html(md, images)
    toc = "".join(f'<li><a href="#{m.group(1)}">{m.group(2)}</a></li>'
                  for m in re.finditer(r'<h2 id="([^"]+)">(.*?)</h2>', body))
    body = body.replace("<h2 ", f"<nav><strong>Contents</strong><ul>{toc}</ul></nav>\n<h2 ", 1) if toc else body
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n")
