"""Atomic writes (whole files or none, with the permissions a plain ``open`` would give),
guarded reads, and output folders written as one unit."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest

from seff_gym.io import atomic_write_bytes, atomic_write_text


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_new_files_get_the_umask_mode_not_0600(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        p = atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644
    assert p.read_text() == "x"


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_replacing_a_file_keeps_its_mode(tmp_path: Path) -> None:
    p = tmp_path / "b.bin"
    p.write_bytes(b"old")
    p.chmod(0o640)
    atomic_write_bytes(p, b"new")
    assert stat.S_IMODE(p.stat().st_mode) == 0o640 and p.read_bytes() == b"new"
    assert [q.name for q in tmp_path.iterdir()] == ["b.bin"]  # no temporary left


def test_read_text_file_refuses_what_is_not_a_regular_utf8_file(tmp_path: Path) -> None:
    from seff_gym.io import read_text_file

    with pytest.raises(ValueError, match="not a regular file"):
        read_text_file(tmp_path, 100)
    (tmp_path / "big.txt").write_text("x" * 101)
    with pytest.raises(ValueError, match="big.txt: 101 bytes, more than LIMIT = 100"):
        read_text_file(tmp_path / "big.txt", 100, "LIMIT")
    (tmp_path / "bad.txt").write_bytes(b"ok \xff")
    with pytest.raises(ValueError, match=r"bad.txt: not UTF-8 text \(byte 3"):
        read_text_file(tmp_path / "bad.txt", 100)
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe")
        with pytest.raises(ValueError, match="pipe: not a regular file"):
            read_text_file(tmp_path / "pipe", 100)  # would block forever if opened


def test_parse_data_is_safe_and_names_the_source() -> None:
    from seff_gym.io import parse_data

    assert parse_data("a: [1, 2.5]\n", "f.yaml") == {"a": [1, 2.5]}
    with pytest.raises(ValueError, match="f.yaml: .*invalid YAML"):
        parse_data("!!python/object/apply:os.system ['true']\n", "f.yaml")  # no code runs
    with pytest.raises(ValueError, match="f.json: nested too deeply"):
        parse_data("[" * 100_000 + "]" * 100_000, "f.json", json_format=True)


def test_output_unit_lists_this_runs_files_and_marks_an_unfinished_one(tmp_path: Path) -> None:
    from seff_gym.io import OUTPUT_MANIFEST, output_unit, verify_output

    out = tmp_path / "out"
    out.mkdir()
    (out / "old.txt").write_text("an earlier run's file")
    with output_unit(out, "test") as folder:
        atomic_write_text(folder / "a.json", "{}")
        atomic_write_text(folder / "plots" / "b.png", "png")
    record = json.loads((out / OUTPUT_MANIFEST).read_text())
    assert sorted(record["files"]) == ["a.json", "plots/b.png"]  # not old.txt
    assert verify_output(out) == []
    (out / "a.json").write_text('{"changed": 1}')
    assert any("changed since" in p for p in verify_output(out))
    with pytest.raises(RuntimeError), output_unit(out, "test"):
        raise RuntimeError("killed half-way")
    assert not (out / OUTPUT_MANIFEST).exists()
    assert any("did not finish" in p for p in verify_output(out))


@pytest.mark.skipif(os.name != "posix", reason="fcntl locks")
def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path: Path) -> None:
    import subprocess
    import sys

    from seff_gym.io import output_unit

    with output_unit(tmp_path, "first"):
        code = (
            "import sys; from seff_gym.io import output_unit\n"
            "try:\n    output_unit(sys.argv[1], 'second').__enter__()\n"
            "except ValueError as e:\n    print(e); sys.exit(3)\n"
        )
        done = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True)
        assert done.returncode == 3 and b"being written by another run" in done.stdout
    with output_unit(tmp_path, "third"):  # released when the first finished
        pass
