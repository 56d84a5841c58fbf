"""The numba cache is keyed by the package's whole source, not by where it lies."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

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


_KERNEL = """
import sys, numpy as np
import seff_gym
from seff_gym import compile_cache
from seff_gym.dynamics.attitude import rk4_step
assert seff_gym.__file__.startswith(sys.argv[1]), seff_gym.__file__
eye = np.eye(3)
rk4_step(np.array([1.0, 0, 0, 0]), np.array([0.1, 0, 0]), np.zeros(3), eye, eye, 0.1)
print(sum(rk4_step.stats.cache_hits.values()), sum(rk4_step.stats.cache_misses.values()))
print(compile_cache.cache_folder())
"""


def _clone(src, dst, mtime):
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    for path in dst.rglob("*.py"):
        os.utime(path, (mtime, mtime))


def _python(code, arg, cache, **env_extra):
    """``python -c code arg`` with numba's cache at ``cache`` (and no locator override),
    which must succeed; its stdout and stderr."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), **env_extra}
    env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
    done = subprocess.run(
        [sys.executable, "-c", code, str(arg)],
        cwd=env_extra.get("PYTHONPATH"),
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout, done.stderr


def _run_kernel(root, cache):
    out, err = _python(_KERNEL, root, cache, PYTHONPATH=str(root))
    counts, folder = out.strip().splitlines()
    hits, misses = map(int, counts.split())
    return hits, misses, folder, err


def test_a_second_clone_of_the_same_source_loads_the_firsts_kernels(tmp_path):
    """Two copies of the package at different paths, written at different times: what
    the first compiles, the second loads (one progress line, from the compile only)."""
    package = Path(seff_gym.__file__).resolve().parent
    first, second, cache = tmp_path / "first", tmp_path / "second", tmp_path / "cache"
    _clone(package, first / "seff_gym", 1_000_000_000)
    _clone(package, second / "seff_gym", 1_500_000_000)
    hits, misses, folder, err = _run_kernel(first, cache)
    assert (hits, misses) == (0, 1)
    assert err.count("seff-gym: compiling the numba kernels") == 1
    assert folder in err and folder.startswith(str(cache))
    hits, misses, folder_2, err = _run_kernel(second, cache)
    assert (hits, misses) == (1, 0), err[-3000:]
    assert folder_2 == folder and "seff-gym: compiling" not in err
    # filed by the path in the package, no absolute path in the folder's names
    assert (Path(folder) / "dynamics").is_dir()
    assert not any(p.name.startswith("dynamics_") for p in Path(folder).iterdir())


def test_the_locator_claims_only_the_packages_files():
    locator = _numba_cache.SourceKeyedLocator
    assert locator is not None  # installed with numba's caching API of this venv
    assert locator.from_function(test_the_locator_claims_only_the_packages_files, __file__) is None
    from seff_gym.dynamics.attitude import rk4_step

    mine = locator.from_function(rk4_step.py_func, rk4_step.py_func.__code__.co_filename)
    assert mine.get_source_stamp() == _numba_cache._source_hash()
    assert mine.get_cache_path() == str(Path(numba.config.CACHE_DIR) / "dynamics")


def test_the_progress_line_is_printed_once_and_only_for_the_packages_kernels(monkeypatch, capsys):
    class Fake:
        def __init__(self, fn):
            self.py_func = fn

    from seff_gym.dynamics.attitude import rk4_step

    monkeypatch.setitem(_numba_cache._state, "printed", False)
    _numba_cache._on_compile(Fake(test_the_locator_claims_only_the_packages_files))
    _numba_cache._on_compile(None)
    assert capsys.readouterr().err == ""
    _numba_cache._on_compile(Fake(rk4_step.py_func))
    _numba_cache._on_compile(Fake(rk4_step.py_func))
    err = capsys.readouterr().err
    assert err.count("seff-gym: compiling the numba kernels") == 1
    assert str(_numba_cache.cache_folder()) in err


_TREE_MAIN = """
import sys
from seff_gym.compile_cache import key_by_source
key_by_source(sys.argv[1])
sys.path.insert(0, sys.argv[1])
import caller
print(caller.twice(), sum(caller.twice.stats.cache_hits.values()))
"""


def _run_tree(tree, cache):
    value, hits = _python(_TREE_MAIN, tree, cache)[0].split()
    return float(value), int(hits)


def test_a_registered_tree_recompiles_a_caller_when_its_callees_file_changes(tmp_path):
    """A kernel that calls another file's kernel keeps a copy of its code in its cache;
    numba's own stamp (the caller's file) would serve the stale copy after an edit of the
    callee's file. key_by_source stamps the tree's kernels with the tree's source hash."""
    tree, cache = tmp_path / "proj", tmp_path / "cache"
    tree.mkdir()
    (tree / "callee.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef value():\n    return 1.0\n"
    )
    (tree / "caller.py").write_text(
        "from numba import njit\nfrom callee import value\n\n"
        "@njit(cache=True)\ndef twice():\n    return 2.0 * value()\n"
    )
    assert _run_tree(tree, cache) == (2.0, 0)  # compiled
    assert _run_tree(tree, cache) == (2.0, 1)  # loaded
    stat = (tree / "caller.py").stat()
    (tree / "callee.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef value():\n    return 5.0\n"
    )
    os.utime(tree / "caller.py", ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert _run_tree(tree, cache) == (10.0, 0)  # the edit is seen, not the stale copy
    folders = [p.name for p in next(cache.glob("seff-gym/numba/*")).iterdir()]
    assert sum(name.startswith("proj-") for name in folders) == 2  # one per source state
