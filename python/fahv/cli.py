"""The `fahv` command line.

    fahv trim [--V 7710 --h 85000]          level-flight trim and linearization
    fahv simulate SCENARIO                  one run: case1|case2|case3 or a scenario TOML
    fahv montecarlo [SCENARIO] --runs 200   Case 2: the eq (4) Monte-Carlo
    fahv compare [SCENARIO]                 Case 3: the five controllers at dt and dt/2
    fahv reproduce --out results            the whole paper: figures, report.md, report.html

Every command takes --json (machine-readable metrics on stdout) and most take --out DIR
(figures as PNG, arrays via fahv.export). Progress goes to stderr.

Exit codes: 0 success; 1 a run finished but failed (diverged, left the envelope, a
Monte-Carlo run failed); 2 bad usage or invalid input (unknown name, malformed scenario
file, no trim, an unusable --out); 130 interrupted (Ctrl-C).

Every option and the scenario are checked, and --out is created and checked to be a
writable folder, before any run and before any progress line. A reader that closes stdout
early (`fahv simulate case1 --json | head`) ends the output quietly; the exit code stays the
run's.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ._json import jsonable
from .compare import COMPARED
from .scenario import CONTROLLERS

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

EXIT_CODES_HELP = ("exit codes: 0 ok; 1 a run failed (diverged, left the envelope); "
                   "2 usage error or invalid input; 130 interrupted")


def _say(msg: str) -> None:
    print(f"fahv: {msg}", file=sys.stderr, flush=True)


class _QuietStdout:
    """sys.stdout for a reader that may go away (`| head`): once the pipe is closed, the rest
    of the output goes to the null device instead of raising BrokenPipeError."""

    def __init__(self, stream: Any) -> None:
        self._stream, self.closed_by_reader = stream, False

    def _gone(self) -> None:
        self.closed_by_reader = True
        try:  # later writes and the interpreter's final flush of this descriptor go nowhere
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, self._stream.fileno())
            os.close(null)
        except (OSError, ValueError, AttributeError):
            pass

    def write(self, text: str) -> int:
        if not self.closed_by_reader:
            try:
                return self._stream.write(text)
            except BrokenPipeError:
                self._gone()
        return len(text)

    def flush(self) -> None:
        if not self.closed_by_reader:
            try:
                self._stream.flush()
            except BrokenPipeError:
                self._gone()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _print_json(obj: Any) -> None:
    print(json.dumps(jsonable(obj), indent=2))


# ---- option types: a bad value is argparse's usage error (exit 2), never a traceback ------

def _finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid float value: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return v


def _positive(text: str) -> float:
    v = _finite(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def _whole(minimum: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {v}")
        return v
    parse.__name__ = "int"
    return parse


def _items(text: str) -> list:
    items = [x.strip() for x in text.split(",")]
    if not text.strip() or any(not x for x in items):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list without empty items, got {text!r}")
    return items


def _steps(text: str) -> tuple:
    return tuple(_positive(x) for x in _items(text))


def _controllers(text: str) -> tuple:
    from .scenario import CONTROLLERS

    names = tuple(_items(text))
    unknown = [c for c in names if c not in CONTROLLERS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown controller(s) {unknown}; expected from {list(CONTROLLERS)}")
    return names


def _formats(text: str) -> list:
    from .export import FORMATS

    names = [x.strip() for x in text.split(",") if x.strip()]
    unknown = [f for f in names if f not in FORMATS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown format(s) {unknown}; expected from {list(FORMATS)}")
    return names


def _agg() -> None:
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")


def _savefig(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _outdir(path: str) -> Path:
    """--out, created and checked to be a folder fahv can write into (before any run)."""
    from ._files import writable_folder
    from .errors import InvalidInputError

    try:
        return writable_folder(path, "--out")
    except InvalidInputError as e:
        raise _usage(str(e)) from None


# ---- scenario selection -----------------------------------------------------------------

def _load(spec: str, args) -> tuple:
    """(Scenario, ScenarioFile or None) from a case name or a TOML path, with overrides."""
    from . import scenarios
    from .scenario_file import load

    sf = None
    if spec.endswith(".toml") or Path(spec).is_file():
        sf = load(spec)
        sc = sf.scenario
        if getattr(args, "vehicle", None):
            sc.vehicle = args.vehicle
    else:
        sc = scenarios.get(spec, getattr(args, "vehicle", None) or scenarios.TRUTH)
    for name in ("controller", "dt", "duration", "record_every"):
        v = getattr(args, name, None)
        if v is not None:
            setattr(sc, name, v)
    return sc, sf


def _add_overrides(p: argparse.ArgumentParser, controller: bool = True) -> None:
    p.add_argument("--vehicle", help="shipped vehicle name or vehicle TOML path (default: the scenario's)")
    if controller:
        p.add_argument("--controller", help=f"{' | '.join(CONTROLLERS)} (default: the scenario's)")
    # The core checks dt and duration (with the scenario), before any run.
    p.add_argument("--dt", type=float, help="integration step, s (default: the scenario's, 0.001)")
    p.add_argument("--duration", type=float, help="simulated time, s (default: the scenario's, 300)")
    p.add_argument("--json", action="store_true", help="print machine-readable metrics on stdout")
    p.add_argument("--out", metavar="DIR", help="write figures (PNG) and arrays into DIR")


# ---- commands ---------------------------------------------------------------------------

def _trim(args) -> int:
    import fahv

    t = fahv.trim(args.vehicle, V=args.V, h=args.h)
    lin = fahv.linearize(args.vehicle, t.state, t.inputs)
    ev = lin.eigenvalues
    if args.json:
        _print_json({"trim": t.as_dict(), "eigenvalues": [[float(e.real), float(e.imag)] for e in ev]})
        return EXIT_OK
    print(f"Level-flight trim of {t.vehicle} at V = {t.V:g} ft/s, h = {t.h:g} ft (Newton, {t.iterations} iterations)")
    print(f"  {'alpha':<10}{np.degrees(t.alpha):>14.6f} deg")
    print(f"  {'phi':<10}{t.phi:>14.6f}")
    print(f"  {'delta_e':<10}{np.degrees(t.delta_e):>14.6f} deg")
    for i, e in enumerate(t.eta, 1):
        print(f"  {'eta' + str(i):<10}{e:>14.6g} ft slug^0.5")
    print(f"  {'residual':<10}{t.residual:>14.2e} (max |dx/dt|)")
    print("Linearization (13 states, inputs phi_c, delta_e, outputs V, h): eigenvalues [1/s]")
    for e in ev:
        kind = "unstable" if e.real > 1e-9 else ""
        print(f"  {e.real:>12.5f} {e.imag:+12.5f}j  {kind}")
    return EXIT_OK


def _print_metrics(metrics: dict, indent: str = "  ") -> None:
    from ._tables import METRIC_INFO, _fmt

    for k, v in metrics.items():
        unit = METRIC_INFO.get(k, ("",))[0]
        print(f"{indent}{k:<22}{_fmt(v):>12} {unit}")


def _warn_windows(sc) -> None:
    if sc.duration <= sc.tracking_from or sc.duration <= sc.chatter_from:
        _say(f"note: duration {sc.duration:g} s <= tracking_from ({sc.tracking_from:g} s) or chatter_from "
             f"({sc.chatter_from:g} s): the *_after, tv_*, hp_rms_* and max_step_* metrics cover an empty window")


def _simulate(args) -> int:
    import fahv

    from ._files import safe_stem
    from .export import export
    from .scenario_file import dumps

    sc, _ = _load(args.scenario, args)
    sc.validate()
    out = _outdir(args.out) if args.out else None
    _warn_windows(sc)
    _say(f"simulating {sc.name}: {sc.controller} on {sc.vehicle if isinstance(sc.vehicle, str) else sc.vehicle.name}, "
         f"{sc.duration:g} s at dt = {sc.dt:g} s")
    res = fahv.simulate(sc)
    written = []
    if out is not None:
        _agg()
        stem = safe_stem(sc.name)  # a label, never a path: the files stay inside --out
        for fmt in args.format:
            written.append(export(res, out / f"{stem}.{fmt}", fmt))
        (out / f"{stem}.scenario.toml").write_text(dumps(sc), encoding="utf-8")
        written.append(out / f"{stem}.scenario.toml")
        if not args.no_figures:
            for suffix, make in (("tracking", res.plot), ("flight_states", res.plot_flight_states),
                                 ("elastic", res.plot_elastic), ("sliding", res.plot_sliding)):
                written.append(_savefig(make(), out / f"{stem}_{suffix}.png"))
        _say(f"wrote {len(written)} files to {out}")
    if args.json:
        _print_json({"scenario": sc.name, "success": res.success, "message": res.message, "t_end": res.t_end,
                     "wall_time": res.wall_time, "metrics": res.metrics, "files": [str(p) for p in written]})
    else:
        print(f"{sc.name}: {'ok' if res.success else 'FAILED'} ({res.message}), t_end = {res.t_end:g} s, "
              f"wall time {res.wall_time:.2f} s")
        _print_metrics(res.metrics)
    return EXIT_OK if res.success else EXIT_FAILED


def _write_summary_csv(rows: list, path: Path) -> Path:
    import csv

    keys: list = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for k, v in r.items()})
    return path


def _montecarlo(args) -> int:
    from .montecarlo import monte_carlo

    sc, sf = _load(args.scenario, args)
    mc = dict(sf.montecarlo) if sf is not None else {}
    runs = args.runs if args.runs is not None else mc.get("runs", 200)
    seed = args.seed if args.seed is not None else mc.get("seed", 0)
    workers = args.workers if args.workers is not None else mc.get("workers")
    record_every = mc.get("record_every", 100)
    out = _outdir(args.out) if args.out else None
    store = out / "runs" if out is not None else None
    last = [0]

    def progress(done, total):
        if done == 0:  # every argument, the scenario and the store checked: the runs start
            _warn_windows(sc)
            stored = f"; {runs - total} stored in {store}, resuming" if runs > total else ""
            _say(f"Monte-Carlo {sc.name}: {runs} runs of {sc.duration:g} s, seed {seed}{stored}")
            return
        step = max(1, total // 10)
        if done - last[0] >= step or done == total:
            last[0] = done
            _say(f"{done}/{total} runs")

    camp = monte_carlo(sc, runs=runs, seed=seed, workers=workers, progress=progress, record_every=record_every,
                       out=store, repair=args.repair)
    if camp.discarded:
        _say(f"discarded {len(camp.discarded)} damaged run file(s) of {store} and ran them again")
    written = []
    if out is not None:
        _agg()
        written.append(_write_summary_csv(camp.summary, out / "summary.csv"))
        tr = camp.traces
        np.savez_compressed(out / "traces.npz", time=camp.time, **tr)
        written.append(out / "traces.npz")
        written.append(_savefig(camp.plot(), out / "montecarlo.png"))
        written.append(_savefig(camp.plot_histograms(), out / "histograms.png"))
        _say(f"wrote {len(written)} files to {out}")
    worst = camp.worst()
    failures = [{"run": r["run"], "message": r["message"]} for r in camp.summary if not r["success"]]
    if args.json:
        _print_json({"scenario": sc.name, "runs": camp.runs, "n_success": camp.n_success, "seed": seed,
                     "wall_time": camp.wall_time, "worst": worst, "failures": failures,
                     "summary": camp.summary, "files": [str(p) for p in written]})
    else:
        print(f"{sc.name}: {camp.n_success}/{camp.runs} runs succeeded in {camp.wall_time:.1f} s (seed {seed})")
        from ._tables import METRIC_INFO, _fmt
        for k in ("max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_V", "final_abs_err_h", "max_abs_alpha"):
            if k in worst:
                print(f"  worst {k:<22}{_fmt(worst[k]['value']):>12} {METRIC_INFO.get(k, ('',))[0]:<6} (run {worst[k]['run']})")
        for f in failures[:10]:
            print(f"  run {f['run']} failed: {f['message']}")
    return EXIT_OK if camp.n_success == camp.runs else EXIT_FAILED


def _compare(args) -> int:
    import fahv

    from .compare import planned_runs

    sc, sf = _load(args.scenario, args)
    cfg = dict(sf.compare) if sf is not None else {}
    controllers = args.controllers or cfg.get("controllers", COMPARED)
    dts = args.dts or cfg.get("dts")
    planned_runs(sc, controllers, dts)  # every run checked before the first
    out = _outdir(args.out) if args.out else None
    _warn_windows(sc)
    _say(f"comparing {', '.join(controllers)} on {sc.name} at dt = "
         f"{', '.join(f'{d:g}' for d in (dts or (sc.dt, sc.dt / 2)))} s")
    cmp = fahv.compare(sc, controllers=controllers, dts=dts)
    written = []
    if out is not None:
        _agg()
        written.append(_write_summary_csv(cmp.table, out / "comparison.csv"))
        (out / "comparison.md").write_text(cmp.markdown_table() + "\n", encoding="utf-8")
        written.append(out / "comparison.md")
        written.append(_savefig(cmp.plot(), out / "comparison.png"))
        _say(f"wrote {len(written)} files to {out}")
    ok = all(r.success for r in cmp.results.values())
    if args.json:
        _print_json({"scenario": sc.name, "controllers": list(cmp.controllers), "dts": list(cmp.dts),
                     "success": ok, "table": cmp.table, "files": [str(p) for p in written]})
    else:
        print(cmp.markdown_table())
        for (c, dt), r in cmp.results.items():
            if not r.success:
                print(f"{c} at dt = {dt:g}: FAILED ({r.message})")
    return EXIT_OK if ok else EXIT_FAILED


def _reproduce(args) -> int:
    from . import report
    from .vehicle import vehicle

    vehicle(args.vehicle)  # the vehicle and --out are checked before hours of runs
    _outdir(args.out)
    clock = report.StageClock()
    rep, paths = report.reproduce(args.out, vehicle=args.vehicle, runs=args.runs, seed=args.seed,
                                  duration=args.duration, workers=args.workers, progress=_say, clock=clock,
                                  controller=args.controller)
    if args.timings:
        print("time by stage (wall and CPU, s; see fahv.report.stages):\n" + clock.table(), file=sys.stderr)
    if args.json:
        m = rep.metrics()
        m["case2"].pop("summary", None)
        m["files"] = {k: str(v) for k, v in paths.items()}
        _print_json(m)
    else:
        print(f"Report: {paths['report.html']} (and {paths['report.md'].name}, {len(paths) - 3} figures)")
        c1 = rep.case1.metrics
        print(f"  case 1: {'ok' if rep.case1.success else 'FAILED'}; max |V - V_d| after "
              f"{rep.case1.scenario.tracking_from:g} s = {c1['max_abs_err_V_after']:.3g} ft/s, "
              f"max |h - h_d| = {c1['max_abs_err_h_after']:.3g} ft")
        print(f"  case 2: {rep.campaign.n_success}/{rep.campaign.runs} Monte-Carlo runs finished")
        bad = [f"{c}@{dt:g}" for (c, dt), r in rep.comparison.results.items() if not r.success]
        print(f"  case 3: {len(rep.comparison.results) - len(bad)}/{len(rep.comparison.results)} comparison runs finished"
              + (f" (failed: {', '.join(bad)})" if bad else ""))
    return EXIT_OK if rep.success else EXIT_FAILED


class _UsageError(Exception):
    pass


def _usage(msg: str) -> _UsageError:
    return _UsageError(msg)


# ---- parser -----------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fahv", description="Simulation and continuous HOSM control of a flexible "
                                "air-breathing hypersonic vehicle (Wang et al., ISA Trans. 2014).",
                                epilog=EXIT_CODES_HELP)
    from . import __version__
    p.add_argument("--version", action="version", version=f"fahv {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    t = sub.add_parser("trim", help="level-flight trim and linearization at (V, h)", epilog=EXIT_CODES_HELP)
    t.add_argument("--vehicle", default="parker2007-flex", help="shipped vehicle name or path to a vehicle TOML")
    t.add_argument("--V", type=_finite, default=7710.0, help="speed, ft/s (default 7710)")
    t.add_argument("--h", type=_finite, default=85000.0, help="altitude, ft (default 85000)")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=_trim)

    s = sub.add_parser("simulate", help="one closed-loop run of a case or a scenario file",
                       description="Run one scenario: a paper case (case1, case2, case3) or a scenario TOML "
                                   "(see scenarios/*.toml and docs/api-guide.md).", epilog=EXIT_CODES_HELP)
    s.add_argument("scenario", metavar="SCENARIO", help="case1 | case2 | case3 | path/to/scenario.toml")
    _add_overrides(s)
    s.add_argument("--record-every", dest="record_every", type=_whole(1), help="keep every n-th sample (default 10)")
    s.add_argument("--format", type=_formats, default=["csv", "npz"],
                   help="with --out: comma-separated export formats among csv, npz, parquet, mat (default csv,npz)")
    s.add_argument("--no-figures", action="store_true", help="with --out: write no PNG figures")
    s.set_defaults(func=_simulate)

    m = sub.add_parser("montecarlo", help="Monte-Carlo under the eq (4) uncertainty (Case 2, Fig 5)",
                       description="Run a scenario many times with C_L, C_D, C_M, C_T multiplied by draws from "
                                   "U[0.9, 1.1]. Exit code 1 when any run failed. With --out DIR every finished run "
                                   "is stored in DIR/runs at once; the same command again resumes there (after "
                                   "Ctrl-C, exit 130, or a crash).", epilog=EXIT_CODES_HELP)
    m.add_argument("scenario", metavar="SCENARIO", nargs="?", default="case2",
                   help="case1 | case2 | case3 | path/to/scenario.toml (default case2)")
    _add_overrides(m)
    m.add_argument("--runs", type=_whole(1), help="number of runs (default 200 or the file's [montecarlo] runs)")
    m.add_argument("--seed", type=_whole(0), help="random seed (default 0)")
    m.add_argument("--workers", type=_whole(1), help="threads (default: all cores)")
    m.add_argument("--repair", action="store_true",
                   help="with --out: discard damaged run files of DIR/runs and run them again")
    m.set_defaults(func=_montecarlo)

    c = sub.add_parser("compare", help="controllers side by side at dt and dt/2 (Case 3, Fig 6)",
                       description="Run several controllers on the same scenario at several step sizes and "
                                   "tabulate tracking and chattering metrics.", epilog=EXIT_CODES_HELP)
    c.add_argument("scenario", metavar="SCENARIO", nargs="?", default="case3",
                   help="case1 | case2 | case3 | path/to/scenario.toml (default case3)")
    _add_overrides(c, controller=False)
    c.add_argument("--controllers", type=_controllers, help=f"comma-separated (default {','.join(COMPARED)})")
    c.add_argument("--dts", type=_steps, help="comma-separated step sizes, s (default: dt and dt/2)")
    c.set_defaults(func=_compare)

    r = sub.add_parser("reproduce", help="the whole paper: Cases 1-3, every figure, report.md and report.html",
                       description="Run Case 1 (Figs 2-4), the Case 2 Monte-Carlo (Fig 5) and the Case 3 comparison "
                                   "(Fig 6, five controllers at dt and dt/2); write the figures (PNG), report.md, "
                                   "a self-contained report.html and metrics.json into --out. Progress on stderr.",
                       epilog=EXIT_CODES_HELP)
    r.add_argument("--out", default="results", metavar="DIR", help="output folder (default: results)")
    r.add_argument("--runs", type=_whole(1), default=200, help="Monte-Carlo runs (default 200, as the paper)")
    r.add_argument("--controller", choices=CONTROLLERS, default="hosm_smdo",
                   help="the controller of Cases 1 and 2 (default hosm_smdo, the paper's)")
    r.add_argument("--vehicle", default="parker2007-flex",
                   help="truth vehicle name or file (default parker2007-flex, controlled on the rigid parker2007)")
    r.add_argument("--seed", type=_whole(0), default=0, help="Monte-Carlo seed (default 0)")
    r.add_argument("--workers", type=_whole(1), help="Monte-Carlo threads (default: all cores)")
    r.add_argument("--duration", type=_positive,
                   help="shorten every case to this many seconds (quick checks; the paper's is 300)")
    r.add_argument("--json", action="store_true", help="print the report's metrics as JSON on stdout")
    r.add_argument("--timings", action="store_true", help="print the wall and CPU time of every stage on stderr")
    r.set_defaults(func=_reproduce)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help (0) or a usage error (2)
        return int(e.code) if isinstance(e.code, int) else EXIT_USAGE
    stdout, sys.stdout = sys.stdout, _QuietStdout(sys.stdout)
    try:
        code = _run(args)
        sys.stdout.flush()
        return code
    finally:
        sys.stdout = stdout


def _run(args) -> int:
    """The command, its errors as messages and exit codes."""
    from .errors import FahvError, InvalidInputError, TrimError, VehicleFileError
    from .montecarlo import CampaignInterrupted

    try:
        return args.func(args)
    except (InvalidInputError, VehicleFileError, TrimError, _UsageError) as e:
        print(f"fahv {args.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except FahvError as e:
        print(f"fahv {args.command}: error: {type(e).__name__}: {e}", file=sys.stderr)
        return EXIT_FAILED
    except BrokenPipeError:  # the reader of stderr went away too
        return EXIT_OK
    except OSError as e:
        print(f"fahv {args.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except (KeyboardInterrupt, CampaignInterrupted):
        print("fahv: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
