"""pardem: MPI-parallel DEM for superquadric, poly-superquadric and multi-superquadric grains.

Implements the particle models of Wang, Marmysh & Ji (2020), "Construction of irregular
particles with superquadric equation in DEM".
"""
import hashlib
import os
import shutil
import sys
import time
from pathlib import Path

CACHE_KEEP_DAYS = 30  # another source's kernel cache unused this long is removed


def _numba_cache_dir() -> str:
    """A Numba cache folder per version of pardem's source.

    Numba notices a change to the file that defines a cached kernel, but not to the
    functions it calls from other files, whose code it compiled in: after an update the
    old machine code could run silently. Keying the folder by a hash of every source file
    makes any change recompile everything once (tens of seconds), never run stale code.
    """
    package = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for source in sorted(package.rglob("*.py")):
        digest.update(str(source.relative_to(package)).encode())
        digest.update(source.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "pardem" / "numba"
    return str(base / digest.hexdigest()[:16])


def _prune_stale_caches(active: Path) -> None:
    """Mark `active` as used now and remove its siblings (the caches of other versions of
    the source, one folder each, about 5 MB) that no import has used for CACHE_KEEP_DAYS:
    without it every update or edit left its folder behind for good."""
    try:
        active.mkdir(parents=True, exist_ok=True)
        os.utime(active)
        cutoff = time.time() - CACHE_KEEP_DAYS * 86400.0
        for folder in active.parent.iterdir():
            if folder != active and folder.is_dir() and folder.stat().st_mtime < cutoff:
                shutil.rmtree(folder, ignore_errors=True)
    except OSError:  # a read-only or shared cache: leave it as it is
        pass


# A user's own choice wins. Numba reads the setting when it is first imported: a script
# that imported it before pardem would otherwise cache pardem's kernels beside their
# sources, where Numba's own check misses a change to a called function in another file.
if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
    _prune_stale_caches(Path(os.environ["NUMBA_CACHE_DIR"]))
if "numba" in sys.modules:
    from numba.core import config as _numba_config

    _numba_config.reload_config()

from pardem.parallel.mpi_env import set_transport_defaults  # noqa: E402

set_transport_defaults()  # before any module imports mpi4py.MPI, which starts MPI

from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Superquadric", "PolySuperquadric", "MultiSuperquadric", "Element", "contacts",
           "Contact"]


def __getattr__(name: str):
    # The contact kernels load lazily so that `pardem check` stays quick to start.
    if name in ("contacts", "Contact"):
        from pardem.contact import api

        return getattr(api, name)
    raise AttributeError(f"module 'pardem' has no attribute {name!r}")
