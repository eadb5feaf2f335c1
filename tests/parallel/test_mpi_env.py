"""The MPI transport defaults pardem sets before MPI starts (pardem.parallel.mpi_env)."""
import os
import subprocess
import sys

from pardem.parallel.mpi_env import (EAGER_LIMIT_VARIABLES, SHARED_MEMORY_EAGER_LIMIT,
                                     set_transport_defaults)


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

