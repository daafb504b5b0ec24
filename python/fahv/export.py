"""Export a `SimulationResult` to CSV, NPZ, Parquet (fahv[pandas]) or MATLAB .mat (fahv[matlab]).

Every format carries the same metadata: the scenario's fields, the fahv version, success,
message, t_end and the streaming metrics.

- CSV: `#`-prefixed header lines with the metadata as JSON (`# fahv-metadata: {...}`), then
  one column per signal, time first. Read back with `read_csv`.
- NPZ: one array per signal plus `metadata` (a JSON string). Read back with `read_npz`.
- Parquet: the `to_pandas()` frame; the metadata sits in the schema under the key `fahv`.
- MAT: one variable per signal (row vectors), `metrics` and `scenario` structs, and
  `metadata_json`; in MATLAB `s = load("run.mat"); plot(s.time, s.h)`.
"""

from __future__ import annotations

import csv
import io
import json
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Union

import numpy as np

from ._files import as_path, atomic_write
from ._json import jsonable
from .errors import InvalidInputError

FORMATS = ("csv", "npz", "parquet", "mat")
_EXT = {".csv": "csv", ".npz": "npz", ".parquet": "parquet", ".pq": "parquet", ".mat": "mat"}


def _target(path: Union[str, os.PathLike]) -> Path:
    """The file an export writes: not a folder, in a folder that exists."""
    p = as_path(path, "path")
    if p.is_dir():
        raise InvalidInputError(f"path: {p} is a folder; give a file name in it, e.g. {p / 'run.csv'}", field="path")
    parent = p.parent
    if parent.exists() and not parent.is_dir():
        raise InvalidInputError(f"path: {parent} is a file, not a folder", field="path")
    if not parent.is_dir():
        raise InvalidInputError(f"path: the folder {parent} does not exist; create it first", field="path")
    return p


@contextmanager
def _writing(path: Path):
    """Write `path` atomically (complete or absent); a failure is an `InvalidInputError`
    naming the file and the reason (permission, a full disk, ...)."""
    try:
        with atomic_write(path) as f:
            yield f
    except OSError as e:
        raise InvalidInputError(f"path: cannot write {path} ({e.strerror or e})", field="path") from None



def metadata(result) -> dict:
    """Scenario fields, fahv version, outcome and metrics of a result as plain JSON data."""
    from . import __version__
    from .scenario_file import scenario_dict

    sc = result.scenario
    return jsonable({
        "fahv_version": __version__,
        "scenario": scenario_dict(sc) if sc is not None else None,
        "success": bool(result.success),
        "message": result.message,
        "t_end": float(result.t_end),
        "wall_time": float(result.wall_time),
        "metrics": dict(result.metrics),
    })


def columns(result) -> dict:
    """Every recorded signal as name -> 1-D array, time first (the to_pandas() columns)."""
    cols = {"time": np.asarray(result.time)}
    cols.update({n: result.states[i] for i, n in enumerate(result.state_names)})
    cols.update({n: result.inputs[i] for i, n in enumerate(result.input_names)})
    cols.update(result.references)
    cols.update(result.sliding)
    d = np.asarray(result.disturbance_estimate)
    if d.size:
        cols["d_hat_V"], cols["d_hat_h"] = d[0], d[1]
    return {k: np.asarray(v, dtype=float) for k, v in cols.items()}


def to_csv(result, path: Union[str, os.PathLike]) -> Path:
    path = _target(path)
    cols = columns(result)
    names = list(cols)
    data = np.vstack([cols[n] for n in names]).T if cols["time"].size else np.zeros((0, len(names)))
    with _writing(path) as raw, io.TextIOWrapper(raw, encoding="utf-8", newline="") as f:
        f.write("# fahv simulation result; columns are signals, rows time points (ft, s, slug, lbf, rad)\n")
        f.write("# fahv-metadata: " + json.dumps(metadata(result), separators=(",", ":")) + "\n")
        w = csv.writer(f)
        w.writerow(names)
        for row in data:
            w.writerow([repr(float(x)) for x in row])
    return path


def read_csv(path: Union[str, os.PathLike]) -> tuple[dict, dict]:
    """(columns, metadata) of a CSV written by `to_csv`."""
    meta: dict = {}
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        header = None
        for line in f:
            if line.startswith("#"):
                if line.startswith("# fahv-metadata: "):
                    meta = json.loads(line[len("# fahv-metadata: "):])
                continue
            if header is None:
                header = next(csv.reader([line]))
                continue
            rows.append([float(x) for x in next(csv.reader([line]))])
    arr = np.array(rows, dtype=float).reshape(-1, len(header or []))
    return {n: arr[:, i] for i, n in enumerate(header or [])}, meta


def to_npz(result, path: Union[str, os.PathLike]) -> Path:
    path = _target(path)
    with _writing(path) as f:  # a file object: numpy must not append ".npz"
        np.savez_compressed(f, metadata=np.array(json.dumps(metadata(result))), **columns(result))
    return path


def read_npz(path: Union[str, os.PathLike]) -> tuple[dict, dict]:
    """(columns, metadata) of an NPZ written by `to_npz`."""
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["metadata"]))
        return {k: z[k] for k in z.files if k != "metadata"}, meta


def to_parquet(result, path: Union[str, os.PathLike]) -> Path:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ImportError("Parquet export needs pandas and pyarrow: pip install 'fahv[pandas]'") from None
    path = _target(path)
    table = pa.table(columns(result))
    meta = dict(table.schema.metadata or {})
    meta[b"fahv"] = json.dumps(metadata(result)).encode()
    with _writing(path) as f:
        pq.write_table(table.replace_schema_metadata(meta), f)
    return path


def read_parquet(path: Union[str, os.PathLike]):
    """(DataFrame, metadata) of a Parquet file written by `to_parquet`."""
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise ImportError("Parquet import needs pandas and pyarrow: pip install 'fahv[pandas]'") from None
    table = pq.read_table(path)
    meta = json.loads(table.schema.metadata[b"fahv"])
    return table.to_pandas(), meta


def _mat_struct(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        key = "".join(c if c.isalnum() or c == "_" else "_" for c in str(k))
        if not key or not key[0].isalpha():
            key = "f_" + key
        if isinstance(v, dict):
            out[key] = _mat_struct(v)
        elif v is None:
            out[key] = np.zeros((0, 0))
        elif isinstance(v, (list, tuple)):
            try:
                out[key] = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                out[key] = np.asarray([str(x) for x in v], dtype=object)
        elif isinstance(v, bool):
            out[key] = v
        elif isinstance(v, (int, float)):
            out[key] = float(v)
        else:
            out[key] = str(v)
    return out


def to_mat(result, path: Union[str, os.PathLike]) -> Path:
    try:
        from scipy.io import savemat
    except ImportError:
        raise ImportError("MATLAB export needs scipy: pip install 'fahv[matlab]'") from None
    path = _target(path)
    meta = metadata(result)
    doc = {k: v.reshape(1, -1) for k, v in columns(result).items()}
    doc["metrics"] = _mat_struct({k: (np.nan if v is None else v) for k, v in meta["metrics"].items()})
    doc["scenario"] = _mat_struct(meta["scenario"] or {})
    doc["success"] = meta["success"]
    doc["message"] = meta["message"]
    doc["fahv_version"] = meta["fahv_version"]
    doc["metadata_json"] = json.dumps(meta)
    with _writing(path) as f:
        savemat(f, doc, do_compression=True, oned_as="row")
    return path


def export(result, path: Union[str, os.PathLike], format: str | None = None) -> Path:
    """Write `result` to `path`; the format comes from `format` or the file extension
    (.csv, .npz, .parquet/.pq, .mat)."""
    path = as_path(path, "path")
    fmt = format or _EXT.get(path.suffix.lower())
    if fmt not in FORMATS:
        raise InvalidInputError(f"format: cannot tell the export format of {str(path)!r}; use one of {list(FORMATS)} "
                                f"or an extension in {sorted(_EXT)}")
    return {"csv": to_csv, "npz": to_npz, "parquet": to_parquet, "mat": to_mat}[fmt](result, path)


__all__ = ["FORMATS", "columns", "export", "metadata", "read_csv", "read_npz", "read_parquet", "to_csv", "to_mat",
           "to_npz", "to_parquet"]
