"""Atomic writes: whole files or none, with the permissions a plain ``open`` would give."""

from __future__ import annotations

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
