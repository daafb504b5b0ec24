#!/usr/bin/env python3
"""Regenerate the documents that the report code builds from the repository's sources.

    PYTHONPATH=python python tools/write_generated_docs.py

writes docs/model-provenance.md (from the coefficient tables of python/fahv/vehicles/*.toml)
and copies docs/paper-deviations.md to python/fahv/data/paper-deviations.md (the copy shipped
in the wheel, which the report reads when fahv does not run from a checkout).
tests/test_report.py fails when either is stale.
"""

from __future__ import annotations

from pathlib import Path

from fahv.report import provenance_document

ROOT = Path(__file__).resolve().parents[1]
PROVENANCE = ROOT / "docs" / "model-provenance.md"
DEVIATIONS = ROOT / "docs" / "paper-deviations.md"
PACKAGED_DEVIATIONS = ROOT / "python" / "fahv" / "data" / "paper-deviations.md"


def main() -> None:
    PROVENANCE.write_text(provenance_document() + "\n", encoding="utf-8")
    print("wrote", PROVENANCE)
    PACKAGED_DEVIATIONS.write_text(DEVIATIONS.read_text(encoding="utf-8"), encoding="utf-8")
    print("wrote", PACKAGED_DEVIATIONS)


if __name__ == "__main__":
    main()
