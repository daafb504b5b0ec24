"""The `fahv` command line.

Exit codes: 0 success; 1 a run finished but failed (diverged, left the envelope, missed a
check); 2 bad usage or invalid input; 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Optional, Sequence

import numpy as np

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def _trim(args) -> int:
    import fahv

    t = fahv.trim(args.vehicle, V=args.V, h=args.h)
    lin = fahv.linearize(args.vehicle, t.state, t.inputs)
    ev = lin.eigenvalues
    if args.json:
        print(json.dumps({"trim": t.as_dict(), "eigenvalues": [[float(e.real), float(e.imag)] for e in ev]}, indent=2))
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


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fahv", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("trim", help="level-flight trim and linearization at (V, h)")
    t.add_argument("--vehicle", default="parker2007", help="shipped vehicle name or path to a vehicle TOML")
    t.add_argument("--V", type=float, default=7710.0, help="speed, ft/s (default 7710)")
    t.add_argument("--h", type=float, default=85000.0, help="altitude, ft (default 85000)")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=_trim)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    from .errors import FahvError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except FahvError as e:
        print(f"fahv: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("fahv: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
