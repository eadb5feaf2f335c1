"""Defaults for the MPI library's transport, set in the environment before MPI starts.

Open MPI's shared-memory transport (btl "vader", "sm" from Open MPI 5) sends a message
above its eager limit, 4 KB by default, by a rendezvous: a handshake, then a
single-copy transfer. A ghost refresh between two ranks on one node is 10 - 30 KB
(1500-grain beds), and there the rendezvous doubles the Alltoallv: 5.2 - 6.5 us against
2.5 - 2.8 us for 14.5 KB with the limit at 32 KB, which is the transport's largest
fragment (btl_vader_max_send_size) and so the most it can send eagerly
(benchmarks/bench_alltoallv.py, benchmarks/README.md "Shared-memory eager limit").
Larger messages keep the rendezvous.

A failure on one rank ends the job by MPI_Abort (pardem.parallel.abort) after pardem has
printed its own line; Open MPI then prints an 8-line MPI_ABORT banner from the rank,
which buries that line (bad input is one line, interface.md). orte_execute_quiet, set in
the ranks' environment before MPI_Init, keeps the ranks' help messages quiet (mpirun's
own report of a rank killed by a signal still comes out).

A user's own setting of any of these wins; other MPI libraries ignore the names.
"""
from __future__ import annotations

import os
from collections.abc import MutableMapping

SHARED_MEMORY_EAGER_LIMIT = 32768  # bytes
EAGER_LIMIT_VARIABLES = ("OMPI_MCA_btl_vader_eager_limit", "OMPI_MCA_btl_sm_eager_limit")


QUIET_HELP_VARIABLE = "OMPI_MCA_orte_execute_quiet"


def set_transport_defaults(environ: MutableMapping[str, str] = os.environ) -> None:
    """Set the shared-memory eager limit and the quiet help messages where the user has
    not: call before MPI_Init (pardem's package import does, before anything imports
    mpi4py.MPI)."""
    for name in EAGER_LIMIT_VARIABLES:
        environ.setdefault(name, str(SHARED_MEMORY_EAGER_LIMIT))
    environ.setdefault(QUIET_HELP_VARIABLE, "1")
