"""The folder of a Monte-Carlo campaign: what makes `monte_carlo(out=...)` safe to kill and resume.

    out/manifest.json        the campaign's fingerprint (written once, atomically)
    out/run-000000.npz ...   one file per finished run (written atomically as it finishes)
    out/.fahv-campaign.lock  held (flock) by the one process writing the folder

- A run file is complete or absent: it is written under a temporary name unique to the
  process, thread and call, flushed to the disk, and renamed; a killed writer leaves at most a
  temporary file, which the next writer removes.
- The fingerprint is the sha256 of everything that changes a run: the complete resolved spec
  (`Scenario.to_spec()`, dispersions included), the text of the truth and design vehicle files,
  seed, bound, record_every, runs, the fahv version and `fahv._core.CPU_PATH`. A folder with
  another fingerprint, run files but no manifest, or a damaged file is refused with a
  `CampaignStoreError` naming the file and the remedy. Every run file also carries the
  fingerprint, so `repair=True` can discard exactly the files that are damaged or not this
  campaign's and rerun those runs.
- The lock makes a second writer (another process, or another thread of this one) fail at
  once with a `CampaignStoreError`; the kernel releases it when the writer dies, even by SIGKILL.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
from pathlib import Path
from typing import Any, Optional

import numpy as np

from . import _core
from ._files import as_path, atomic_write
from .errors import CampaignStoreError
from .plant import UNCERTAINTY_KEYS

MANIFEST = "manifest.json"
LOCK = ".fahv-campaign.lock"
FORMAT = 2
TRACE_SIGNALS = ("V", "h", "phi_c", "delta_e", "alpha", "gamma", "V_d", "h_d")
RUN_KEYS = ("V0", "h0", "mass_scale", "inertia_scale")
#: What a run file's metadata holds.
META_KEYS = ("run", *UNCERTAINTY_KEYS, *RUN_KEYS, "success", "message", "t_end", "metrics")
_RUN_FILE = re.compile(r"run-(\d+)\.npz")
_TEMP_FILE = re.compile(r"\..+\.\d+\.\d+\.\d+\.tmp")
_FINGERPRINT_KEYS = ("seed", "bound", "record_every", "runs", "fahv_version", "cpu_path")


def fingerprint(scenario: Any, seed: int, bound: float, record_every: int, runs: int) -> dict:
    """The manifest of a campaign: its sha256 and the values it covers, readable."""
    spec, truth, design = scenario.native_args()
    covered = {"spec": spec, "truth": truth.text, "design": None if design is None else design.text,
               "seed": int(seed), "bound": float(bound), "record_every": int(record_every), "runs": int(runs),
               "fahv_version": _core.__version__, "cpu_path": _core.CPU_PATH}
    blob = json.dumps(covered, sort_keys=True, separators=(",", ":")).encode()
    return {"format": FORMAT, "sha256": hashlib.sha256(blob).hexdigest(), "scenario_name": scenario.name,
            **{k: covered[k] for k in _FINGERPRINT_KEYS}, "spec": spec,
            "truth_sha256": hashlib.sha256(truth.text.encode()).hexdigest(),
            "design_sha256": None if design is None else hashlib.sha256(design.text.encode()).hexdigest()}


def run_name(run: int) -> str:
    return f"run-{run:06d}.npz"


def _leaves(value: Any, prefix: str = "") -> dict:
    """{dotted.path: leaf} of plain JSON data."""
    if isinstance(value, dict):
        out: dict = {}
        for k, v in value.items():
            out.update(_leaves(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: value}


def _differences(old: dict, new: dict) -> list[str]:
    """What differs between two manifests, in words."""
    out = [f"{k} ({old.get(k)!r} there, {new[k]!r} here)" for k in _FINGERPRINT_KEYS if old.get(k) != new[k]]
    before = _leaves(old.get("spec") if isinstance(old.get("spec"), dict) else {})
    now = _leaves(json.loads(json.dumps(new["spec"])))
    out += [f"{k} ({before.get(k)!r} there, {v!r} here)" for k, v in now.items() if before.get(k) != v]
    out += [f"the {w} vehicle file's text" for w in ("truth", "design") if old.get(f"{w}_sha256") != new[f"{w}_sha256"]]
    return out or ["the fingerprint"]


class _Damaged(Exception):
    pass


class CampaignStore:
    """An open campaign folder: locked, checked, with the finished runs loaded."""

    def __init__(self, out: Any, manifest: dict, repair: bool) -> None:
        self.folder = as_path(out, "out")
        self.manifest, self.repair = manifest, bool(repair)
        self.sha = manifest["sha256"]
        self.discarded: list[str] = []
        self._lock_fd: Optional[int] = None

    # -- opening -------------------------------------------------------------------------------

    def open(self) -> dict:
        """Lock the folder, check its manifest and return {run: record} of its finished runs."""
        f = self.folder
        if f.exists() and not f.is_dir():
            raise CampaignStoreError(f"out: {f} is a file, not a folder", field="out", file=str(f))
        try:
            f.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise CampaignStoreError(f"out: cannot create {f} ({e.strerror})", field="out", file=str(f)) from None
        self._lock()
        try:
            return self._load()
        except BaseException:
            self.close()
            raise

    def _load(self) -> dict:
        names = self._listing()
        runs = sorted(n for n in names if _RUN_FILE.fullmatch(n))
        trusted = self._check_manifest(bool(runs))
        done = {}
        for name in runs:
            path = self.folder / name
            try:
                rec = self._read(path, require_campaign=not trusted)
            except _Damaged as why:
                if not self.repair:
                    raise self._damaged(path, str(why)) from None
                self._discard(path)
                continue
            done[rec["run"]] = rec
        if not trusted:
            self._write_manifest()
        return done

    def _listing(self) -> list[str]:
        """The folder's entries; leftovers of killed writers (our temporary names) removed."""
        try:
            names = os.listdir(self.folder)
        except OSError as e:
            raise CampaignStoreError(f"out: cannot list {self.folder} ({e.strerror})", field="out",
                                     file=str(self.folder)) from None
        for n in [n for n in names if _TEMP_FILE.fullmatch(n)]:
            with contextlib.suppress(OSError):
                (self.folder / n).unlink()
        return [n for n in names if not _TEMP_FILE.fullmatch(n)]

    def _check_manifest(self, has_runs: bool) -> bool:
        """True when the folder's manifest is this campaign's (its runs are trusted);
        False for a new folder, or one `repair` takes over (its runs are checked one by one)."""
        path = self.folder / MANIFEST
        if not path.exists():
            if has_runs and not self.repair:
                raise CampaignStoreError(
                    f"out: {self.folder} holds run files but no {MANIFEST}, so they cannot be matched to this "
                    f"campaign; use another folder, delete the run files, or pass repair=True (fahv montecarlo "
                    f"--repair) to keep only the runs that carry this campaign's fingerprint",
                    field="out", file=str(path))
            return False
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(old, dict) or "sha256" not in old:
                raise ValueError("not a fahv campaign manifest")
        except (OSError, ValueError) as e:
            if self.repair:
                return False
            raise CampaignStoreError(
                f"{path}: damaged campaign manifest ({type(e).__name__}: {e}); use another folder, or pass "
                f"repair=True (fahv montecarlo --repair) to rewrite it and keep only the runs that carry this "
                f"campaign's fingerprint", field="out", file=str(path)) from None
        if old.get("sha256") != self.sha:
            diff = "; ".join(_differences(old, self.manifest))
            raise CampaignStoreError(
                f"out: {self.folder} holds a different campaign ({diff} differs); use another folder, or "
                f"delete this one to start over", field="out", file=str(path))
        return True

    def _damaged(self, path: Path, why: str) -> CampaignStoreError:
        return CampaignStoreError(
            f"{path}: damaged run file ({why}); pass repair=True (fahv montecarlo --repair) to discard the "
            f"damaged runs of {self.folder} and run them again", field="out", file=str(path))

    def _discard(self, path: Path) -> None:
        try:
            path.unlink()
        except FileNotFoundError:
            pass
        except OSError as e:
            raise CampaignStoreError(f"{path}: cannot discard ({e.strerror})", field="out", file=str(path)) from None
        self.discarded.append(path.name)

    # -- run files -------------------------------------------------------------------------------

    def _read(self, path: Path, require_campaign: bool) -> dict:
        """A run file's record; `_Damaged` for anything but a complete run file of this campaign."""
        m = _RUN_FILE.fullmatch(path.name)
        run = int(m.group(1)) if m else -1
        if path.name != run_name(run) or not 0 <= run < self.manifest["runs"]:
            raise _Damaged(f"not a run of this {self.manifest['runs']}-run campaign")
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = sorted({"time", "meta", *(f"trace_{k}" for k in TRACE_SIGNALS)} - set(z.files))
                if missing:
                    raise _Damaged(f"missing {', '.join(missing)}")
                meta = json.loads(str(z["meta"][()]))
                time = z["time"]
                traces = {k: z[f"trace_{k}"] for k in TRACE_SIGNALS}
        except _Damaged:
            raise
        except Exception as e:  # truncated, garbage, empty, not a zip, bad JSON: all damage
            raise _Damaged(f"not a complete run file: {type(e).__name__}") from None
        _check_record(meta, time, traces, run)
        if meta.get("campaign", self.sha if not require_campaign else None) != self.sha:
            raise _Damaged("written by another campaign")
        meta.pop("campaign", None)
        return {**meta, "time": time, "traces": traces}

    def save(self, rec: dict) -> None:
        """Store a finished run (atomically; durable before it counts as done)."""
        meta = {k: rec[k] for k in META_KEYS}
        meta["campaign"] = self.sha
        arrays = {f"trace_{k}": v for k, v in rec["traces"].items()}
        path = self.folder / run_name(rec["run"])
        try:
            with atomic_write(path, durable=True) as f:
                np.savez(f, time=rec["time"], meta=np.array(json.dumps(meta)), **arrays)
        except OSError as e:
            raise CampaignStoreError(f"{path}: cannot write ({e.strerror or e})", field="out", file=str(path)) from None

    def _write_manifest(self) -> None:
        path = self.folder / MANIFEST
        try:
            with atomic_write(path, durable=True) as f:
                f.write(json.dumps(self.manifest, indent=2, sort_keys=True).encode())
        except OSError as e:
            raise CampaignStoreError(f"{path}: cannot write ({e.strerror or e})", field="out", file=str(path)) from None

    # -- the lock -------------------------------------------------------------------------------

    def _lock(self) -> None:
        path = self.folder / LOCK
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
        except OSError as e:
            raise CampaignStoreError(f"out: cannot lock {self.folder} ({e.strerror})", field="out", file=str(path)) from None
        if not _try_lock(fd):
            holder = os.read(fd, 64).decode("ascii", "replace").strip() or "?"
            os.close(fd)
            raise CampaignStoreError(
                f"out: {self.folder} is in use by another campaign (process {holder}); wait for it to finish, "
                f"or use another folder", field="out", file=str(path))
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._lock_fd = fd

    def close(self) -> None:
        if self._lock_fd is not None:
            fd, self._lock_fd = self._lock_fd, None
            _unlock(fd)
            os.close(fd)

    def __enter__(self) -> CampaignStore:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _check_record(meta: Any, time: np.ndarray, traces: dict, run: int) -> None:
    """`_Damaged` unless the pieces are a run record of run `run`."""
    if not isinstance(meta, dict):
        raise _Damaged("its metadata is not a JSON object")
    missing = [k for k in META_KEYS if k not in meta]
    if missing:
        raise _Damaged(f"its metadata lacks {', '.join(missing)}")
    if meta["run"] != run or isinstance(meta["run"], bool):
        raise _Damaged(f"it holds run {meta['run']!r}, not run {run}")
    numbers = [meta[k] for k in (*UNCERTAINTY_KEYS, *RUN_KEYS, "t_end")]
    if not isinstance(meta["success"], bool) or not isinstance(meta["message"], str) or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in numbers):
        raise _Damaged("its metadata has values of the wrong type")
    metrics = meta["metrics"]
    if not isinstance(metrics, dict) or not all(
            (isinstance(v, (int, float)) and not isinstance(v, bool)) or v is None for v in metrics.values()):
        raise _Damaged("its metrics are not numbers")
    arrays = [time, *traces.values()]
    if any(a.dtype != np.float64 or a.ndim != 1 or a.shape != time.shape for a in arrays):
        raise _Damaged("its arrays are not 1-D float64 arrays of one length")


def _try_lock(fd: int) -> bool:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def _unlock(fd: int) -> None:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        import msvcrt

        os.lseek(fd, 0, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
        return
    fcntl.flock(fd, fcntl.LOCK_UN)
