"""The numba cache is keyed by the package's whole source."""

import numba

import seff_gym
from seff_gym import compile_cache as _numba_cache


def test_cache_folder_is_keyed_by_the_source_hash():
    assert numba.config.CACHE_DIR.endswith(_numba_cache._source_hash())
    assert seff_gym.__version__


def test_editing_any_source_file_changes_the_key(tmp_path, monkeypatch):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    monkeypatch.setattr(_numba_cache, "_PACKAGE", tmp_path)
    before = _numba_cache._source_hash()
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert _numba_cache._source_hash() != before


def test_unwritable_cache_base_keeps_numba_default(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(blocker))  # a file: no folder can go there
    monkeypatch.setattr(numba.config, "CACHE_DIR", "unchanged")
    _numba_cache.use_source_keyed_cache()
    assert numba.config.CACHE_DIR == "unchanged"
