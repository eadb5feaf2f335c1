"""Time the shape-function kernels: ns per call, integer fast path vs general pow path.

    python benchmarks/bench_kernels.py [points]

Each kernel is called from a compiled loop over random own-frame points of a
poly-superquadric (all octants), so the figure excludes Python dispatch. Rows:
  n=4 int   the public kernel (integer exponents by repeated squaring)
  n=4 pow   the same kernel with the fast path switched off (use_int=False)
  n=3.5     non-integer exponents (always the pow path)
  n1=4,n2=2 integer pair with n1 != n2 (u^(n1/n2 - 1) integer as well)
  n1=2,n2=4 integer pair whose nested exponent n1/n2 - 1 = -1/2 still needs pow
"""
from __future__ import annotations

import sys
import time

import numpy as np
from numba import njit

from pardem.shapes import kernels as K


@njit(cache=True)
def _loop_value(kernel, p, points, use_int):
    total = 0.0
    for i in range(points.shape[0]):
        total += kernel(p, points[i, 0], points[i, 1], points[i, 2], use_int)
    return total


@njit(cache=True)
def _loop_grad(kernel, p, points, use_int, grad):
    total = 0.0
    for i in range(points.shape[0]):
        total += kernel(p, points[i, 0], points[i, 1], points[i, 2], grad, use_int) + grad[0]
    return total


@njit(cache=True)
def _loop_grad_hess(kernel, p, points, use_int, grad, hess):
    total = 0.0
    for i in range(points.shape[0]):
        total += kernel(p, points[i, 0], points[i, 1], points[i, 2], grad, hess, use_int) + hess[0, 1]
    return total


@njit(cache=True)
def _loop_support(p, directions, out):
    total = 0.0
    for i in range(directions.shape[0]):
        K.support_point(p, directions[i, 0], directions[i, 1], directions[i, 2], out)
        total += out[0]
    return total


def _ns_per_call(run, count, repeats=15):
    run()  # compile
    best = min(_timed(run) for _ in range(repeats))
    return 1e9 * best / count


def _timed(run):
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def main(count=200_000):
    rng = np.random.default_rng(1)
    points = rng.uniform(-1.3, 1.3, (count, 3))
    directions = rng.normal(size=(count, 3))
    grad = np.zeros(3)
    hess = np.zeros((3, 3))
    out = np.zeros(3)
    cases = [
        ("n=4 int", 4.0, 4.0, True),
        ("n=4 pow", 4.0, 4.0, False),
        ("n=3.5", 3.5, 3.5, True),
        ("n1=4,n2=2 int", 4.0, 2.0, True),
        ("n1=4,n2=2 pow", 4.0, 2.0, False),
        ("n1=2,n2=4 int", 2.0, 4.0, True),
        ("n=10 int", 10.0, 10.0, True),
        ("n=10 pow", 10.0, 10.0, False),
    ]
    header = f"{'case':16s}{'F':>8s}{'F+grad':>8s}{'F+g+H':>8s}{'G+g+H':>8s}{'support':>9s}   (ns per call)"
    print(header)
    for name, n1, n2, use_int in cases:
        p = np.array([1.0, 0.6, 0.8, 1.2, 1.1, 0.9, n1, n2])
        row = [
            _ns_per_call(lambda: _loop_value(K._shape_function, p, points, use_int), count),
            _ns_per_call(lambda: _loop_grad(K._shape_function_grad, p, points, use_int, grad), count),
            _ns_per_call(lambda: _loop_grad_hess(K._shape_function_grad_hess, p, points, use_int, grad, hess), count),
            _ns_per_call(lambda: _loop_grad_hess(K._distance_function_grad_hess, p, points, use_int, grad, hess), count),
            _ns_per_call(lambda: _loop_support(p, directions, out), count),
        ]
        print(f"{name:16s}" + "".join(f"{t:8.1f}" for t in row[:4]) + f"{row[4]:9.1f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200_000)
