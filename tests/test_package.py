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


def test_caches_of_other_sources_unused_for_a_month_are_removed(tmp_path):
    """Each version of the source compiles into a folder of its own: an import marks its
    folder used and removes the siblings no import has used for CACHE_KEEP_DAYS."""
    import time

    from pardem import CACHE_KEEP_DAYS

    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    base = tmp_path / "pardem" / "numba"
    stale, recent = base / "0123456789abcdef", base / "fedcba9876543210"
    for folder in (stale, recent):
        (folder / "forces_x").mkdir(parents=True)
        (folder / "forces_x" / "sweep.nbi").write_bytes(b"index")
    now = time.time()
    os.utime(stale, (now, now - (CACHE_KEEP_DAYS + 1) * 86400.0))
    os.utime(recent, (now, now - (CACHE_KEEP_DAYS - 1) * 86400.0))
    active = _cache_dir(env)
    assert not stale.exists()
    assert (recent / "forces_x" / "sweep.nbi").exists()
    assert os.path.isdir(active) and time.time() - os.path.getmtime(active) < 600
    # a folder of the user's choice is theirs: nothing beside it is touched
    os.utime(recent, (now, now - (CACHE_KEEP_DAYS + 1) * 86400.0))
    env["NUMBA_CACHE_DIR"] = str(base / "mine")
    _cache_dir(env)
    assert recent.exists()
