"""Never hang (pardem.parallel.abort): an exception that only one rank meets, in the
middle of a two-rank run, ends every rank with the traceback, and leaves no output file
that looks complete, whether it comes while the other rank steps or while both write a
checkpoint (the files' clean-up is collective, so it is skipped after such an error)."""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]

SCENE = """
[simulation]
dt = 1e-5
t_end = 0.02
gravity = [0.0, 0.0, -9.81]
output_every = 0.002
checkpoint_every = 0.004
decomposition_axis = "x"

[shapes.grain]
kind = "superquadric"
semi_axes = [0.002, 0.002, 0.002]
blockiness = [2.0, 2.0]

[[insert]]
shape = "grain"
count = 40
region = [[-0.02, -0.02, 0.003], [0.02, 0.02, 0.03]]
seed = 5

[container]
box = [[-0.02, -0.02, 0.0], [0.02, 0.02, 0.05]]
"""

# Rank 1 alone raises at the named function's CALLS-th call, rank 0 goes on.
DRIVER = """
import sys
import {module} as target
from pardem.cli import main
from mpi4py import MPI

original = target.{name}
calls = [0]

def failing(*args, **kwargs):
    calls[0] += 1
    if MPI.COMM_WORLD.rank == 1 and calls[0] == {calls}:
        raise RuntimeError("injected failure on rank 1")
    return original(*args, **kwargs)

target.{name} = failing
sys.exit(main(["run", {scene!r}, "--out", {out!r}]))
"""


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
@pytest.mark.parametrize("module, name, calls", [
    ("pardem.simulation", "find_body_pairs", 5),          # at a rebuild, mid-run
    ("pardem.io.checkpoint", "write_rows_collective", 2),  # inside a checkpoint's write
])
def test_an_error_on_one_rank_ends_both_without_hanging(tmp_path, module, name, calls):
    if "OMPI_COMM_WORLD_SIZE" in os.environ:
        pytest.skip("spawns its own mpirun; run from the serial suite")
    scene = tmp_path / "bed.toml"
    scene.write_text(SCENE)
    out = tmp_path / "bed.h5"
    code = DRIVER.format(module=module, name=name, calls=calls, scene=str(scene),
                         out=str(out))
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    result = subprocess.run([str(REPO / "scripts" / "mpirun"), "-n", "2", sys.executable,
                             "-c", code], env=env, capture_output=True, text=True,
                            timeout=180)
    assert result.returncode != 0
    assert "RuntimeError: injected failure on rank 1" in result.stderr
    assert not out.exists()  # the frames so far stay in bed.h5.partial
