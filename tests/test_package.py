"""Package-level behaviour: the Numba cache folder follows the source."""
import os
import subprocess
import sys


def _cache_dir(env):
    return subprocess.run([sys.executable, "-c", "import os, pardem; print(os.environ['NUMBA_CACHE_DIR'])"],
                          capture_output=True, text=True, env=env, check=True).stdout.strip()


def test_numba_cache_folder_is_keyed_by_the_source_and_user_choice_wins(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    first = _cache_dir(env)
    assert first.startswith(str(tmp_path / "pardem" / "numba")) and first == _cache_dir(env)
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    assert _cache_dir(env) == str(tmp_path / "mine")


def test_kernels_cache_in_that_folder_even_when_numba_was_imported_first(tmp_path):
    """A script that imports Numba before pardem (benchmarks/bench_broad.py does) must not
    cache pardem's kernels beside their sources, where Numba's own check misses changes to
    functions in other files (stale machine code after an update)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    code = ("import numba, os, pardem; from pardem.contact import obb; "
            "print(os.environ['NUMBA_CACHE_DIR']); print(obb.obb_sweep._cache._cache_path)")
    folder, kernel_cache = subprocess.run([sys.executable, "-c", code], capture_output=True,
                                          text=True, env=env, check=True).stdout.split()
    assert folder.startswith(str(tmp_path / "pardem" / "numba"))
    assert kernel_cache.startswith(folder)
