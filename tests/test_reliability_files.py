"""Files and paths (issue 21, class 3): scenario files of any bytes and any nesting depth are
a ScenarioFileError with the file and the line; a scenario's name is a label, never a path;
`fahv.vehicle(path)` reads regular files of bounded size only and never quotes a file that is
not a vehicle file; exports to a folder, a missing folder or an unwritable place are a FahvError."""

from __future__ import annotations

import json
import os
import random
import sys

import fahv
import pytest
from _support import child_result
from fahv import cli, scenario_file
from fahv.errors import ScenarioFileError, VehicleFileError

rng = random.Random(3)

# (label, file content as bytes, line of the error)
BYTES = [
    ("random bytes", bytes(rng.randrange(256) for _ in range(4000)), None),
    ("bytes ff fe on line 3", b'name = "x"\n\n# \xff\xfe\n', 3),
    ("a lone continuation byte", b'name = "x"\ndt = 0.001 \x80\n', 2),
    ("NUL byte", b'name = "x"\0\n', 1),
    ("control characters", b'name = "x\x01\x02"\n', 1),
    ("an ELF header", b"\x7fELF\x02\x01\x01\0" + bytes(200), 1),
    ("a UTF-16 file", '\ufeffname = "x"\n'.encode("utf-16"), 1),
    ("CR alone", b'name = "x"\rdt = 0.001\r', 1),
    ("deep arrays", b"a = " + b"[" * 100_000 + b"]" * 100_000 + b"\n", 1),
    ("deep inline tables", b"a = " + b"{b = " * 20_000 + b"1" + b"}" * 20_000 + b"\n", 1),
    ("deep dotted keys", b".".join([b"a"] * 50_000) + b" = 1\n", 1),
    ("deep table header", b"[" + b".".join([b"a"] * 50_000) + b"]\n", 1),
    ("an unclosed string over 100000 lines", b'name = """' + b"x\n" * 100_000, 100_001),
]


@pytest.mark.parametrize("label,data,line", BYTES, ids=[b[0] for b in BYTES])
def test_scenario_files_of_any_bytes_are_scenario_file_errors_with_file_and_line(tmp_path, label, data, line):
    path = tmp_path / "odd.toml"
    path.write_bytes(data)
    with pytest.raises(ScenarioFileError) as info:
        scenario_file.load(path)
    e = info.value
    assert e.file == str(path) and e.line is not None and e.column is not None, str(e)
    assert str(e).startswith(f"{path}:{e.line}:{e.column}: "), str(e)
    if line is not None:
        assert e.line == line, str(e)
    # The command line says the same and exits 2, without a traceback.
    rc = cli.main(["simulate", str(path)])
    assert rc == 2


@pytest.mark.parametrize("text", ['name = "x"\ud800\n', '\n\ndt = "\udcff"\n'])
def test_text_that_utf8_cannot_encode(text):
    with pytest.raises(ScenarioFileError, match=r"^my\.toml:\d+:\d+: not UTF-8") as info:
        scenario_file.loads(text, "my.toml")
    assert info.value.line == text[: text.index(next(c for c in text if "\ud800" <= c <= "\udfff"))].count("\n") + 1
    with pytest.raises(VehicleFileError, match="not UTF-8"):
        fahv.Vehicle.from_toml(text, "v.toml")


def test_a_bom_and_crlf_are_fine():
    sf = scenario_file.loads('\ufeffname = "x"\r\ndt = 0.002\r\n', "my.toml")
    assert sf.scenario.name == "x" and sf.scenario.dt == 0.002


@pytest.mark.parametrize("call,field", [
    (lambda: scenario_file.loads(b'name = "x"', "my.toml"), "text"),
    (lambda: scenario_file.loads(None, "my.toml"), "text"),
    (lambda: scenario_file.loads('name = "x"', 5), "file"),
    (lambda: scenario_file.load(123), "path"),
    (lambda: scenario_file.load(None), "path"),
    (lambda: scenario_file.load("a\0b.toml"), "path"),
    (lambda: fahv.vehicle("a\0b.toml"), "vehicle"),
    (lambda: fahv.vehicle("../vehicles/parker2007"), "vehicle"),
])
def test_malformed_paths_and_texts_are_invalid_input(call, field):
    with pytest.raises(fahv.InvalidInputError) as info:
        call()
    assert info.value.field == field, str(info.value)


def _nested(depth):
    d = {}
    cur = d
    for _ in range(depth):
        cur["C_L"] = {}
        cur = cur["C_L"]
    return d


def _self_containing():
    d = {}
    d["C_L"] = d
    return d


@pytest.mark.parametrize("field,value", [
    ("uncertainty", _nested(5000)), ("uncertainty", _self_containing()), ("initial_state", [[[[[[[[[[1.0]]]]]]]]]]),
    ("prefilter", _nested(100)),
])
def test_data_nested_deeper_than_the_schema_is_invalid_input(field, value):
    """Used to be a RecursionError from Scenario.to_spec()."""
    sc = fahv.scenarios.case1().copy(**{field: value})
    with pytest.raises(fahv.InvalidInputError) as info:
        sc.to_spec()
    assert info.value.field == field and str(info.value).startswith(f"{field}: nested deeper"), str(info.value)


# ---- vehicle files ---------------------------------------------------------------------------

NOT_REGULAR = """
import json, os, sys, fahv
try:
    fahv.vehicle(sys.argv[1])
    print(json.dumps({"ok": True}))
except BaseException as e:
    print(json.dumps({"cls": type(e).__name__, "msg": str(e), "file": getattr(e, "file", None)}))
"""


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX devices and pipes")
@pytest.mark.parametrize("what", ["/dev/zero", "/dev/urandom", "fifo"])
def test_vehicle_reads_regular_files_only(tmp_path, what):
    """/dev/zero used to be read until memory ran out, a pipe to block for ever."""
    path = what
    if what == "fifo":
        path = str(tmp_path / "v.toml")
        os.mkfifo(path)
    got = child_result(NOT_REGULAR.replace("sys.argv[1]", repr(path)), timeout=60)
    assert got.get("cls") == "VehicleFileError" and got["file"] == path, got
    assert "must be a regular file" in got["msg"], got


def test_vehicle_files_are_bounded_in_size(tmp_path):
    path = tmp_path / "huge.toml"
    with open(path, "wb") as f:
        f.truncate(64 * 2**20)  # sparse: 64 MB of zeros
    with pytest.raises(VehicleFileError, match="larger than the 4194304 bytes a vehicle file may have") as info:
        fahv.vehicle(path)
    assert info.value.file == str(path)
    with pytest.raises(ScenarioFileError, match="a scenario file may have"):
        scenario_file.load(path)


SECRETS = [
    ("/etc/passwd-like", "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n"),
    ("a shell script", "#!/bin/sh\nexport TOKEN=s3cr3t-t0ken-value\ncurl https://example.org/$TOKEN\n"),
    ("an INI file", "[credentials]\npassword: hunter2-very-secret\n"),
    ("JSON", '{"api_key": "sk-abcdefghijklmnop", "user": "someone"}\n'),
    ("binary-ish text", "\x1b[31mred\x1b[0m secret-escape\n"),
]


@pytest.mark.parametrize("label,text", SECRETS, ids=[s[0] for s in SECRETS])
def test_a_file_that_is_not_a_vehicle_file_is_never_quoted(tmp_path, label, text):
    path = tmp_path / "not-a-vehicle"
    path.write_text(text)
    with pytest.raises(VehicleFileError) as info:
        fahv.vehicle(path)
    msg = str(info.value).replace(str(path), "")
    words = {w for line in text.splitlines() for w in line.replace(":", " ").replace("=", " ").split() if len(w) >= 5}
    assert not any(w in msg for w in words), msg
    if os.path.exists("/etc/passwd"):
        with pytest.raises(VehicleFileError) as info:
            fahv.vehicle("/etc/passwd")
        with open("/etc/passwd") as f:
            first = f.readline().strip()
        assert first[:8] not in str(info.value).replace("/etc/passwd", "")


# ---- names are labels ------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["../../../escaped", "ABSOLUTE", "a/b/c", "..", ".hidden",
                                  "C:\\Windows\\x", "con", "spaces and\nnewlines", "ünïcödé/../x", ""])
def test_a_scenario_name_never_leaves_the_out_folder(tmp_path, name):
    work = tmp_path / "work"
    out = work / "a" / "b" / "out"
    name = name.replace("ABSOLUTE", str(tmp_path / "absolute"))  # an absolute path outside --out
    f = tmp_path / "s.toml"
    f.write_text(f"name = {json.dumps(name)}\nduration = 0.5\n")
    before = set(tmp_path.rglob("*"))
    rc = cli.main(["simulate", str(f), "--out", str(out), "--no-figures"])
    assert rc == 0
    new = set(tmp_path.rglob("*")) - before
    files = {p for p in new if p.is_file()}
    assert files and all(p.parent == out for p in files), sorted(map(str, files))
    assert all(not p.name.startswith(".") for p in files)


def test_safe_stem():
    from fahv._files import safe_stem

    assert safe_stem("case1") == "case1"
    assert safe_stem("../../x") == "x"
    assert safe_stem("/etc/passwd") == "etc_passwd"
    assert safe_stem("..") == "scenario" and safe_stem("") == "scenario"
    assert safe_stem("NUL") == "scenario_NUL"
    assert len(safe_stem("x" * 1000)) == 100


# ---- exports ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def result():
    return fahv.simulate(fahv.scenarios.case1().copy(duration=0.2))


@pytest.mark.parametrize("fmt", ["csv", "npz", "parquet", "mat"])
def test_exports_to_a_folder_a_missing_folder_or_an_unwritable_place(tmp_path, result, fmt):
    from fahv.export import export

    with pytest.raises(fahv.InvalidInputError, match="is a folder") as info:
        export(result, tmp_path, fmt)
    assert info.value.field == "path"
    with pytest.raises(fahv.InvalidInputError, match="does not exist"):
        export(result, tmp_path / "missing" / f"run.{fmt}")
    (tmp_path / "file").write_text("x")
    with pytest.raises(fahv.InvalidInputError, match="file is a file, not a folder"):
        export(result, tmp_path / "file" / f"run.{fmt}")
    if sys.platform.startswith("linux"):
        with pytest.raises(fahv.InvalidInputError, match="cannot write"):
            export(result, f"/proc/fahv-run.{fmt}")
    # Nothing half-written is left behind; a good path still works.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
    assert export(result, tmp_path / f"run.{fmt}").stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", f"run.{fmt}"]


def test_the_report_writer_checks_its_folder(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    with pytest.raises(fahv.InvalidInputError, match="is a file, not a folder") as info:
        fahv.report.write(None, f)
    assert info.value.field == "out"
    with pytest.raises(fahv.InvalidInputError, match="is a file, not a folder"):
        fahv.report.reproduce(f, runs=1, duration=1.0)
