"""The ghost refresh's Alltoallv called from inside the step kernels.

On K ranks a step used to return to Python once a step for the refresh (stepping:
pack, return, mpi4py's Alltoallv, call again, unpack): a kernel dispatch, the argument
tuples and mpi4py's call, 8 - 24 us a step against a step of 70 - 170 us in the sphere
pour on two ranks (benchmarks/README.md, "The refresh inside the kernel"). With the
addresses of MPI_Alltoallv and MPI_Wtime the kernel makes the call itself and runs the
whole stretch between two rebuilds in one call, as on one rank.

The functions are called through their addresses, passed in as integers at run time
(`NativeExchange`), not through symbols or ctypes objects baked into the compiled code:
Numba refuses to cache a function that holds a ctypes pointer, and a kernel compiled
against the symbol MPI_Alltoallv could not be loaded by a serial run that never loaded
libmpi. The handles (communicator, MPI_DOUBLE) are pointers in Open MPI's ABI, passed
the same way; an MPI whose handles are not pointer-sized (MPICH's are ints) gets no
native exchange and keeps the Python one (`native_exchange` returns None).
"""
from __future__ import annotations

import ctypes
from typing import NamedTuple

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from pardem.jit import kernel

POINTER_BYTES = ctypes.sizeof(ctypes.c_void_p)


class NativeExchange(NamedTuple):
    """What a kernel needs to call MPI itself: function addresses and handles (int)."""
    alltoallv: int
    wtime: int
    comm: int
    double: int


NO_NATIVE = NativeExchange(0, 0, 0, 0)


def _libmpi_path() -> str | None:
    """The libmpi that mpi4py loaded (this process's memory map)."""
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                name = line.split()[-1]
                if "/libmpi.so" in name or name.startswith("libmpi.so"):
                    return name
    except OSError:
        return None
    return None


def native_exchange(comm) -> NativeExchange | None:
    """The addresses and handles for `comm`, or None when this MPI cannot be called
    natively (handles not pointer-sized, libmpi not found)."""
    from mpi4py import MPI

    if MPI._sizeof(MPI.Comm) != POINTER_BYTES or MPI._sizeof(MPI.Datatype) != POINTER_BYTES:
        return None
    path = _libmpi_path()
    if path is None:
        return None
    try:
        lib = ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
        alltoallv = ctypes.cast(lib.MPI_Alltoallv, ctypes.c_void_p).value
        wtime = ctypes.cast(lib.MPI_Wtime, ctypes.c_void_p).value
    except (OSError, AttributeError):
        return None
    return NativeExchange(int(alltoallv), int(wtime), int(MPI._handleof(comm)),
                          int(MPI._handleof(MPI.DOUBLE)))


@intrinsic
def _call_alltoallv(typingctx, function, send, send_counts, send_displs, send_type, recv,
                    recv_counts, recv_displs, recv_type, comm):
    """MPI_Alltoallv at address `function`; every argument an int64 address or handle."""
    signature = types.int32(*([types.int64] * 10))

    def codegen(context, builder, sig, args):
        pointer = ir.IntType(8).as_pointer()
        function_type = ir.FunctionType(ir.IntType(32), [pointer] * 9)
        callee = builder.inttoptr(args[0], function_type.as_pointer())
        return builder.call(callee, [builder.inttoptr(a, pointer) for a in args[1:]])

    return signature, codegen


@intrinsic
def _call_wtime(typingctx, function):
    """MPI_Wtime at address `function`."""
    signature = types.float64(types.int64)

    def codegen(context, builder, sig, args):
        function_type = ir.FunctionType(ir.DoubleType(), [])
        return builder.call(builder.inttoptr(args[0], function_type.as_pointer()), [])

    return signature, codegen


@kernel(inline="always")
def alltoallv_doubles(native, send_buffer, send_counts, send_displs, recv_buffer,
                      recv_counts, recv_displs, counters):
    """One MPI_Alltoallv of float64 (counts and displacements int32, in float64 units)
    with `native` (NativeExchange as a tuple); adds its duration to counters[0] and one
    to counters[1]. Returns MPI's error code (0: success)."""
    alltoallv, wtime, comm, double = native
    started = _call_wtime(wtime)
    code = _call_alltoallv(alltoallv, send_buffer.ctypes.data, send_counts.ctypes.data,
                           send_displs.ctypes.data, double, recv_buffer.ctypes.data,
                           recv_counts.ctypes.data, recv_displs.ctypes.data, double, comm)
    counters[0] += _call_wtime(wtime) - started
    counters[1] += 1.0
    return code


@kernel
def alltoallv_doubles_call(native, send_buffer, send_counts, send_displs, recv_buffer,
                           recv_counts, recv_displs, counters):
    """alltoallv_doubles as a call of its own (tests)."""
    return alltoallv_doubles(native, send_buffer, send_counts, send_displs, recv_buffer,
                             recv_counts, recv_displs, counters)
