"""MPI: slabs, ghost exchange, migration, load balance; mpi4py is used here only."""
