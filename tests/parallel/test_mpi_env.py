"""The MPI defaults pardem sets before MPI starts (pardem.parallel.mpi_env)."""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from pardem.parallel.mpi_env import (EAGER_LIMIT_VARIABLES, QUIET_HELP_VARIABLE,
                                     SHARED_MEMORY_EAGER_LIMIT, set_transport_defaults)

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_sets_the_eager_limit_where_unset_and_keeps_a_users_value():
    environ = {EAGER_LIMIT_VARIABLES[1]: "8192"}
    set_transport_defaults(environ)
    assert environ[EAGER_LIMIT_VARIABLES[0]] == str(SHARED_MEMORY_EAGER_LIMIT)
    assert environ[EAGER_LIMIT_VARIABLES[1]] == "8192"


def test_importing_pardem_sets_it_before_mpi_starts():
    """A fresh interpreter: after `import pardem` the variable is in the environment, and
    mpi4py.MPI, imported after it, starts with it."""
    env = {k: v for k, v in os.environ.items() if k not in EAGER_LIMIT_VARIABLES}
    code = ("import os, pardem; from mpi4py import MPI; "
            f"print(os.environ[{EAGER_LIMIT_VARIABLES[0]!r}], MPI.Is_initialized())")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(SHARED_MEMORY_EAGER_LIMIT), "True"]



def test_a_user_can_have_open_mpis_help_messages_back():
    environ = {QUIET_HELP_VARIABLE: "0"}
    set_transport_defaults(environ)
    assert environ[QUIET_HELP_VARIABLE] == "0"
    environ = {}
    set_transport_defaults(environ)
    assert environ[QUIET_HELP_VARIABLE] == "1"


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
@pytest.mark.parametrize("ranks, arguments, line", [
    (2, [], "{scene}: simulation.bogus: "),                        # bad scene
    (2, ["--bogus-flag"], "pardem: unrecognized arguments: --bogus-flag"),  # usage error
    (1, [], "{scene}: simulation.bogus: "),  # mpirun -n 1: no "non-zero exit" banner
])
def test_bad_input_on_two_ranks_is_still_one_line(tmp_path, ranks, arguments, line):
    """Rank 0's line and nothing else: not one a rank, no MPI_ABORT banner after it
    (exit 2 still)."""
    if "OMPI_COMM_WORLD_SIZE" in os.environ:
        pytest.skip("spawns its own mpirun; run from the serial suite")
    scene = tmp_path / "bad.toml"
    scene.write_text("[simulation]\nsteps = 10\nbogus = 1\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    out = subprocess.run([str(REPO / "scripts" / "mpirun"), "-n", str(ranks), sys.executable,
                          "-m", "pardem", "run", str(scene), *arguments],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    lines = [text for text in out.stderr.splitlines() if text.strip()]
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith(line.format(scene=scene))
