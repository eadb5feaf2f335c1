"""The two-rank harness never hangs: a failure on one rank aborts every rank."""
import os
import pathlib
import shutil
import subprocess
import sys
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
def test_failure_on_one_rank_aborts_all_ranks_promptly():
    if "OMPI_COMM_WORLD_SIZE" in os.environ:
        pytest.skip("spawns its own mpirun; run from the serial suite")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    started = time.monotonic()
    proc = subprocess.run(
        [str(REPO / "scripts" / "mpirun"), "-n", "2", sys.executable, "-m", "pytest", "-q",
         "--with-mpi", "-p", "no:cacheprovider", "--rootdir", str(REPO), "-c", str(REPO / "pyproject.toml"),
         str(REPO / "tests" / "harness" / "failing_on_one_rank.py")],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=120,
    )
    elapsed = time.monotonic() - started
    assert proc.returncode != 0
    assert "deliberate failure on rank 1" in proc.stderr + proc.stdout
    assert "aborting all ranks" in proc.stderr
    assert elapsed < 60, f"abort took {elapsed:.1f} s"
