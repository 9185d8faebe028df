"""Damaged sweep folders through the real CLI: unreadable parts and manifests (issue 10, class 6).

A part truncated, overwritten with garbage or left empty is named on stderr, set aside
under a new name (never deleted) by ``--resume``, and its runs run again, so the table
ends equal to an uninterrupted sweep's; ``sweep report`` reports on the readable parts.
A manifest that is not a uvms sweep manifest (``[]``, ``{}``, not JSON, not UTF-8) is a
one-line error naming the file; nothing in the folder changes.
"""

from __future__ import annotations

import hashlib

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from _sweep_helpers import FAKE_LOAD, FAKE_RUN, comparable

from uvms.cli import main
from uvms.sweep import read_results
from uvms.sweep.store import SweepStore

FAKE_ARGS = ["--run-fn", FAKE_RUN, "--loader", FAKE_LOAD]
#: 12 runs in parts of 3 rows: part-00001 .. part-00004.
SPEC = """\
base = "fake"
seed = 21
[overrides]
duration = 2.0
[grid]
controller.L = [0.01, 0.05, 0.2]
[random]
n = 4
disturbance.amplitude = { dist = "uniform", low = 0.0, high = 1.0 }
"""
RUN = ["--workers", "1", "--chunk-rows", "3", "--no-progress", *FAKE_ARGS]


def _damage(path, how: str) -> None:
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "garbage":
        path.write_bytes(b"this is not parquet\n" * 20)
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "footer-ok":  # a valid footer over overwritten data pages
        body = bytearray(data)
        body[8:200] = b"\xff" * 192
        path.write_bytes(bytes(body))
    elif how == "foreign":  # a valid Parquet file that is no sweep part
        pq.write_table(pa.table({"x": [1.0, 2.0]}), path)
    else:  # pragma: no cover
        raise AssertionError(how)


def _snapshot(folder) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()
    }


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The spec file and the table of an uninterrupted sweep."""
    root = tmp_path_factory.mktemp("reference")
    spec = root / "spec.toml"
    spec.write_text(SPEC)
    out = root / "out"
    assert main(["sweep", "run", str(spec), "--out", str(out), *RUN]) == 0
    assert len(SweepStore(out).parts()) == 4
    return spec, read_results(out)


@pytest.fixture
def swept(tmp_path, reference, capsys):
    spec, _ = reference
    out = tmp_path / "out"
    assert main(["sweep", "run", str(spec), "--out", str(out), *RUN]) == 0
    capsys.readouterr()
    return spec, out


@pytest.mark.parametrize("how", ["truncated", "garbage", "empty", "footer-ok", "foreign"])
def test_resume_sets_a_damaged_part_aside_and_reruns_its_runs(swept, reference, capsys, how):
    spec, out = swept
    part = out / "part-00002.parquet"
    _damage(part, how)
    damaged_bytes = part.read_bytes()

    # The report leaves the part out and names it; 9 of the 12 runs are readable.
    assert main(["sweep", "report", str(out), "--no-plots"]) == 0
    cap = capsys.readouterr()
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err
    assert cap.err.startswith(f"uvms: warning: {part}: unreadable part left out of the report (")
    assert cap.out.startswith("9/12 runs (ok 9; 1 unreadable parts left out)")

    assert main(["sweep", "run", str(spec), "--out", str(out), "--resume", *RUN]) == 0
    cap = capsys.readouterr()
    moved = out / "part-00002.parquet.damaged-1"
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err
    assert cap.err.startswith(f"uvms: warning: {part}: unreadable part set aside as {moved.name} (")
    assert "3 runs in" in cap.out and "12/12 runs" in cap.out
    assert moved.read_bytes() == damaged_bytes  # set aside, never deleted nor changed
    pd.testing.assert_frame_equal(comparable(read_results(out)), comparable(reference[1]))

    # The folder is whole again: report without warnings, a second resume has nothing to do.
    assert main(["sweep", "report", str(out), "--no-plots"]) == 0
    cap = capsys.readouterr()
    assert cap.err == "" and cap.out.startswith("12/12 runs (ok")
    assert main(["sweep", "run", str(spec), "--out", str(out), "--resume", *RUN]) == 0
    cap = capsys.readouterr()
    assert cap.err == "" and cap.out.startswith("0 runs in")
    pd.testing.assert_frame_equal(comparable(read_results(out)), comparable(reference[1]))


def test_several_damaged_parts_and_a_second_damage_of_the_same_name(swept, reference, capsys):
    spec, out = swept
    for name, how in (
        ("part-00001.parquet", "truncated"),
        ("part-00003.parquet", "garbage"),
        ("part-00004.parquet", "empty"),
    ):
        _damage(out / name, how)
    assert main(["sweep", "report", str(out), "--no-plots"]) == 0
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert len(lines) == 3 and all(line.startswith("uvms: warning: ") for line in lines)
    assert "(empty file;" in lines[2]
    assert cap.out.startswith("3/12 runs")
    assert main(["sweep", "run", str(spec), "--out", str(out), "--resume", *RUN]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert [line.split(" unreadable part set aside as ")[1].split(" ")[0] for line in lines] == [
        "part-00001.parquet.damaged-1",
        "part-00003.parquet.damaged-1",
        "part-00004.parquet.damaged-1",
    ]
    pd.testing.assert_frame_equal(comparable(read_results(out)), comparable(reference[1]))
    # The same part damaged again: the first set-aside copy is kept, the new one gets -2.
    again = out / "part-00003.parquet"  # rewritten by the resume, its first damaged copy kept
    assert again.exists() and (out / "part-00003.parquet.damaged-1").exists()
    _damage(again, "garbage")
    expected = "part-00003.parquet.damaged-2"
    assert main(["sweep", "run", str(spec), "--out", str(out), "--resume", *RUN]) == 0
    assert f"set aside as {expected} (" in capsys.readouterr().err
    assert (out / expected).exists()
    pd.testing.assert_frame_equal(comparable(read_results(out)), comparable(reference[1]))


def test_report_with_no_readable_part_is_a_clean_error(swept, capsys):
    _, out = swept
    for part in SweepStore(out).parts():
        _damage(part, "garbage")
    before = _snapshot(out)
    assert main(["sweep", "report", str(out), "--no-plots"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 5 and all(line.startswith("uvms: warning: ") for line in lines[:4])
    assert (
        lines[4] == f"uvms: error: {out}: no readable part (4 unreadable) (allowed: a sweep with at least "
        "one readable part; --resume reruns the runs)"
    )
    assert _snapshot(out) == before and not (out / "report").exists()


def test_resume_refused_for_another_spec_leaves_damaged_parts_alone(swept, capsys, tmp_path):
    _spec, out = swept
    _damage(out / "part-00002.parquet", "garbage")
    other = tmp_path / "other.toml"
    other.write_text(SPEC.replace("seed = 21", "seed = 22"))
    before = _snapshot(out)
    assert main(["sweep", "run", str(other), "--out", str(out), "--resume", *RUN]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uvms: error: --resume: the spec differs") and err.count("\n") == 1
    assert _snapshot(out) == before  # a refused input writes (and renames) nothing


MANIFESTS = {
    "list": (b"[]", "not a sweep manifest (a JSON list, expected an object"),
    "empty-object": (b"{}", "not a uvms sweep manifest (format None, expected 'uvms-sweep/1')"),
    "not-json": (b"not json", ":1: not JSON (Expecting value, column 1)"),
    "empty-file": (b"", ":1: not JSON (Expecting value, column 1)"),
    "not-utf8": (
        b'{"format": "uvms-sweep/1",\n "spec_digest": "\xff\xfe"}',
        ":2: not UTF-8 text (byte 0xff at column 18, offset 44)",
    ),
    "foreign": (
        b'{"format": "something-else/3", "rows": 12}',
        "not a uvms sweep manifest (format 'something-else/3'",
    ),
    "mistyped": (None, "damaged sweep manifest ('n_runs' is 'twelve')"),
}


@pytest.mark.parametrize("kind", list(MANIFESTS))
def test_damaged_manifest_is_a_one_line_error_naming_the_file(swept, capsys, kind):
    spec, out = swept
    manifest = out / "manifest.json"
    data, message = MANIFESTS[kind]
    if data is None:
        data = manifest.read_bytes().replace(b'"n_runs": 12', b'"n_runs": "twelve"')
    manifest.write_bytes(data)
    before = _snapshot(out)
    for argv in (
        ["sweep", "run", str(spec), "--out", str(out), "--resume", *RUN],
        ["sweep", "report", str(out), "--no-plots"],
    ):
        assert main(argv) == 2
        cap = capsys.readouterr()
        assert cap.err.count("\n") == 1 and "Traceback" not in cap.err, cap.err
        assert cap.err.startswith(f"uvms: error: {manifest}")
        assert message in cap.err
        assert cap.err.rstrip().endswith(
            "this folder cannot be resumed: run the sweep again into a new folder"
        )
        assert _snapshot(out) == before  # nothing renamed, rewritten or deleted
    # Without --resume the folder is refused as holding a sweep, as before.
    assert main(["sweep", "run", str(spec), "--out", str(out), *RUN]) == 2
    assert "already holds a sweep" in capsys.readouterr().err
    assert _snapshot(out) == before


def test_read_results_names_a_damaged_part(swept):
    from uvms.errors import FileFormatError

    _, out = swept
    _damage(out / "part-00003.parquet", "truncated")
    with pytest.raises(
        FileFormatError, match=r"part-00003\.parquet: unreadable sweep part \(not a Parquet file"
    ):
        read_results(out)


def test_real_simulator_sweep_resumes_over_a_truncated_part(tmp_path, capsys):
    """The same with the real closed loop: paper-fig10 shortened to 0.05 s, 4 runs."""
    spec = tmp_path / "real.toml"
    spec.write_text(
        'base = "paper-fig10"\nseed = 4\n[overrides]\nduration = 0.05\n'
        '[random]\nn = 4\n"plant.m_l" = { dist = "uniform", low = 15.0, high = 25.0 }\n'
    )
    run = ["--workers", "1", "--chunk-rows", "2", "--no-progress"]
    ref, out = tmp_path / "ref", tmp_path / "out"
    assert main(["sweep", "run", str(spec), "--out", str(ref), *run]) == 0
    assert main(["sweep", "run", str(spec), "--out", str(out), *run]) == 0
    capsys.readouterr()
    part = out / "part-00001.parquet"
    _damage(part, "truncated")
    assert main(["sweep", "run", str(spec), "--out", str(out), "--resume", *run]) == 0
    cap = capsys.readouterr()
    assert cap.err.startswith(
        f"uvms: warning: {part}: unreadable part set aside as part-00001.parquet.damaged-1 ("
    )
    assert "4/4 runs" in cap.out
    pd.testing.assert_frame_equal(comparable(read_results(out)), comparable(read_results(ref)))


@pytest.mark.parametrize("where", ["file", "empty"])
def test_report_dir_that_is_a_file_or_empty_is_refused(swept, capsys, tmp_path, where):
    _, folder = swept
    target = tmp_path / "afile"
    target.write_text("keep")
    arg = str(target) if where == "file" else ""
    assert main(["sweep", "report", str(folder), "--report-dir", arg]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uvms: error: --report-dir: ") and err.count("\n") == 1, err
    assert target.read_text() == "keep"
    assert not (folder / "report").exists()
