"""File-system plumbing shared by the package: bounded reads of the text files fahv parses,
atomic writes with unique temporary names, and labels turned into safe file names."""

from __future__ import annotations

import itertools
import os
import re
import stat
import threading
import unicodedata
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO, Any, Union

from .errors import InvalidInputError

#: The largest vehicle or scenario file fahv reads (the shipped ones are about 10 kB).
MAX_TEXT_FILE_BYTES = 4 * 2**20

_COUNTER = itertools.count()
_COUNTER_LOCK = threading.Lock()


def as_path(value: Any, field: str) -> Path:
    """`value` (str or os.PathLike) as a Path, or `InvalidInputError` naming `field`."""
    if isinstance(value, bytes) or not isinstance(value, (str, os.PathLike)):
        raise InvalidInputError(f"{field}: expected a path (str or os.PathLike), got {type(value).__name__}", field=field)
    s = os.fspath(value)
    if not isinstance(s, str):
        raise InvalidInputError(f"{field}: expected a str path, got {type(s).__name__}", field=field)
    if "\0" in s:
        raise InvalidInputError(f"{field}: the path {s!r} contains a NUL byte", field=field)
    return Path(s)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a pipe"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def read_text_file(path: Path, error: type, what: str, limit: int = MAX_TEXT_FILE_BYTES) -> str:
    """The UTF-8 text of the regular file `path`, of at most `limit` bytes. Anything else (a
    folder, a device, a pipe, a larger file, other bytes) raises `error` with only `.file` set;
    the message never quotes the file's content."""
    s = str(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(s, flags)  # O_NONBLOCK: opening a pipe must not wait for a writer
    except OSError as e:
        raise error(f"{s}: cannot read ({e.strerror})", file=s) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise error(f"{s}: cannot read (Is a directory)", file=s)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{s}: cannot read ({_kind(st.st_mode)}; a {what} must be a regular file)", file=s)
        too_big = f"{s}: cannot read (larger than the {limit} bytes a {what} may have)"
        if st.st_size > limit:
            raise error(too_big, file=s)
        with os.fdopen(fd, "rb") as f:
            fd = -1  # the file object closes it
            data = f.read(limit + 1)
    except OSError as e:
        raise error(f"{s}: cannot read ({e.strerror})", file=s) from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > limit:
        raise error(too_big, file=s)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = len(data[data.rfind(b"\n", 0, e.start) + 1: e.start].decode("utf-8", "replace")) + 1
        raise error(f"{s}:{line}:{column}: not UTF-8 text ({e.reason} at byte {e.start})", file=s, line=line,
                    column=column) from None


def check_text(text: Any, file: str, error: type) -> str:
    """`text` if it is a str that UTF-8 can encode (no lone surrogates), else `error`."""
    if not isinstance(text, str):
        raise InvalidInputError(f"text: expected the TOML text as str, got {type(text).__name__}", field="text")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as e:
        line = text.count("\n", 0, e.start) + 1
        column = e.start - (text.rfind("\n", 0, e.start) + 1) + 1
        raise error(f"{file}:{line}:{column}: not UTF-8 text ({e.reason} at character {e.start})", file=file,
                    line=line, column=column) from None
    return text


def unique_temp(path: Path) -> Path:
    """A temporary name next to `path`, unique per process, thread and call."""
    with _COUNTER_LOCK:
        n = next(_COUNTER)
    return path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.{n}.tmp")


@contextmanager
def atomic_write(path: Path, *, durable: bool = False) -> Iterator[IO[bytes]]:
    """Write `path` through a uniquely named temporary file that replaces it at the end: the
    file is complete or absent (and, with `durable`, flushed to the disk before the rename).
    On any error the temporary file is removed."""
    tmp = unique_temp(path)
    try:
        with open(tmp, "xb") as f:
            yield f
            if durable:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with suppress(OSError):
            tmp.unlink()
        raise


_WINDOWS_RESERVED = {"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(1, 10)), *(f"LPT{i}" for i in range(1, 10))}


def safe_stem(label: Any, default: str = "scenario") -> str:
    """A scenario's name (a label) as a file-name stem that stays inside its folder: letters,
    digits and `._+-` kept, runs of anything else (path separators, `..`, spaces, control
    characters) become `_`, no leading dot, at most 100 characters."""
    s = unicodedata.normalize("NFKC", str(label))
    s = re.sub(r"[^A-Za-z0-9._+-]+", "_", s).strip("._-")[:100].rstrip("._-")
    if not s or s.upper().split(".")[0] in _WINDOWS_RESERVED:
        return default if not s else f"{default}_{s}"
    return s


def writable_folder(value: Union[str, os.PathLike], field: str) -> Path:
    """The folder `value`, created if missing, checked to be a folder fahv can write into."""
    p = as_path(value, field)
    if p.exists() and not p.is_dir():
        raise InvalidInputError(f"{field}: {p} is a file, not a folder", field=field)
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = unique_temp(p / "fahv-write-check")
        with open(probe, "xb"):
            pass
        probe.unlink()
    except OSError as e:
        raise InvalidInputError(f"{field}: cannot write into {p} ({e.strerror or e})", field=field) from None
    return p
