"""Narrow-phase speed and accuracy (seed Eqs. 12-13). One core, serial sweep.

1. Simulation-like warm re-solve: pairs solved once, then re-solved after a relative
   motion of 1e-4 of the size (a DEM step) or none (bodies falling together); n1 = n2 = 4
   (integer path) and 3.5 (pow path), touching (1e-6..0.1 of the size) and separated
   (gap 1e-6..0.1); solves/s as the median of repeats. Spheres (analytic) give the floor
   of the sweep itself.
2. Separation estimate (pairs apart): relative error against the reference gap along n.
3. Work-precision: tolerance, iteration cap, morph steps, G vs raw F, cold and warm;
   overlap error against the independent reference (bisection of the reference F along
   the returned normal, every pair; scipy solve of Eq. 12, a subsample) and solves/s.
4. Warm solves in SIMD batches (contact.warm_batch) against the same solves one at a
   time (narrow.solve_element_pair in a Numba loop), both from the elements' world
   poses, surface points included; bed-like pairs (plain n = 4 or 2, aspect ratios up to
   3, overlaps within +-2 % of the size) moved by 1e-6 ... 1e-4 of the size since their
   last solve. The batch's figure includes the re-solve of every lane it leaves.

    python benchmarks/bench_narrow.py [--pairs 4000] [--repeat 5] [--reference 40]
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

import stress_narrow as stress
from pardem.contact import narrow
from pardem.contact.api import ElementPairBatch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "contact"))
import narrow_reference as ref  # noqa: E402
from test_warm_batch import warm_pairs  # noqa: E402
from numba import njit  # noqa: E402
from pardem.contact import warm_batch as wb  # noqa: E402


@njit(cache=False)
def _one_at_a_time(P_i, O_i, R_i, r_i, P_j, O_j, R_j, r_j, X, lam, overlap, tolerance):
    work, system, morph = np.zeros((narrow.WORK_ROWS, 3)), np.zeros((4, 5)), np.zeros((2, 8))
    midway, normal, point = np.zeros(3), np.zeros(3), np.zeros(3)
    for k in range(P_i.shape[0]):
        midway[:] = X[k]
        overlap[k], _, _, _ = narrow.solve_element_pair(
            P_i[k], O_i[k], R_i[k], r_i[k], P_j[k], O_j[k], R_j[k], r_j[k], midway, lam[k],
            True, tolerance, 20, 2, 2.0, normal, point, work, system, morph, None)


@njit(cache=False)
def _in_batches(P_i, O_i, R_i, r_i, P_j, O_j, R_j, r_j, X, lam, overlap, tolerance):
    work, system, morph = np.zeros((narrow.WORK_ROWS, 3)), np.zeros((4, 5)), np.zeros((2, 8))
    midway, normal, point = np.zeros(3), np.zeros(3), np.zeros(3)
    batch = np.zeros(wb.WB_ROWS * wb.WARM_BATCH)
    left = 0
    for start in range(0, P_i.shape[0], wb.WARM_BATCH):
        count = min(wb.WARM_BATCH, P_i.shape[0] - start)
        for c in range(count):
            k = start + c
            wb.queue_warm_pair(batch, c, O_i[k], R_i[k], O_j[k], R_j[k], X[k], lam[k],
                               P_i[k], P_j[k], min(r_i[k], r_j[k]))
        wb.solve_warm_batch(batch, count, tolerance, 20)
        for c in range(count):
            k = start + c
            overlap[k] = batch[wb.WB_OVERLAP * wb.WARM_BATCH + c]
            if batch[wb.WB_OK * wb.WARM_BATCH + c] == 0.0:
                left += 1
                midway[:] = X[k]
                overlap[k], _, _, _ = narrow.solve_element_pair(
                    P_i[k], O_i[k], R_i[k], r_i[k], P_j[k], O_j[k], R_j[k], r_j[k], midway,
                    lam[k], True, tolerance, 20, 2, 2.0, normal, point, work, system,
                    morph, None)
    return left


def batched_warm_solves(rng, P, repeat):
    print(f"\n4. warm solves in SIMD batches of {wb.WARM_BATCH} against one at a time, {P} "
          f"bed-like pairs, median of {repeat}")
    print(f"{'n':>4s} {'motion':>6s} {'one at a time /s':>16s} {'batched /s':>12s} "
          f"{'speed-up':>8s} {'left to scalar':>14s}")
    for n in (4.0, 2.0):
        for motion in (1e-6, 1e-5, 1e-4):
            arrays = [np.array(column) for column in zip(*warm_pairs(rng, P, n, motion,
                                                                     (-0.02, 0.02)))]
            rates, left = [], 0
            for kernel in (_one_at_a_time, _in_batches):
                overlap = np.zeros(P)
                kernel(*arrays, overlap, 1e-10)  # compile
                times = []
                for _ in range(repeat):
                    started = time.perf_counter()
                    result = kernel(*arrays, overlap, 1e-10)
                    times.append(time.perf_counter() - started)
                left = result if result is not None else left
                rates.append(P / np.median(times))
            print(f"{n:4.0f} {motion:6.0e} {rates[0]:16,.0f} {rates[1]:12,.0f} "
                  f"{rates[1] / rates[0]:8.2f} {left / P:14.2%}")


def make_batch(rng, P, n_range, depth_range=(-6, -1), sign=1.0, aspect=3.0):
    pi = stress.random_params(rng, P, n_range, aspect)
    pj = stress.random_params(rng, P, n_range, aspect)
    direction = rng.normal(size=(P, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    batch = ElementPairBatch(pi, np.zeros((P, 3)), stress.random_quaternions(rng, P), pj, direction,
                             stress.random_quaternions(rng, P))
    stress.place_at_overlap(batch, direction, sign * 10.0 ** rng.uniform(*depth_range, P), steps=40)
    return batch


def warm_rate(batch, rng, repeat, step):
    """Median solves/s of warm re-solves, each after a random motion of j by step * size."""
    P = len(batch.params_i)
    size = stress.scale_of(batch)[:, None]
    batch.solve()
    times = []
    for _ in range(repeat):
        batch.move(origin_j=batch.arrays["position"][P:] + step * size * rng.normal(size=(P, 3)))
        t = time.perf_counter()
        out = batch.solve()
        times.append(time.perf_counter() - t)
    return P / np.median(times), out


def simulation_like(rng, P, repeat):
    print(f"1. warm re-solve, {P} pairs, median of {repeat}")
    print(f"{'case':>30s} {'motion':>6s} {'solves/s':>10s} {'med_it':>6s} {'max_it':>6s} {'touching':>8s} {'not_conv':>8s}")
    cases = [("spheres (analytic floor)", (2.0, 2.0), 1.0, 1.0)]
    for n in (4.0, 3.5):
        cases += [(f"n={n:g} touching", (n, n), 1.0, 3.0), (f"n={n:g} separated", (n, n), -1.0, 3.0)]
    for label, n_range, sign, aspect in cases:
        batch = make_batch(rng, P, n_range, sign=sign, aspect=aspect)
        for step in (1e-4, 0.0):
            rate, out = warm_rate(batch, rng, repeat, step)
            print(f"{label:>30s} {step:6.0e} {rate:10.0f} {np.median(out['iterations']):6.0f} {out['iterations'].max():6d} "
                  f"{np.mean(out['overlap'] > 0):8.2f} {np.mean(out['status'] % 3 != 0):8.1e}")


def separation_error(rng, P):
    print(f"\n2. separation estimate of pairs apart (n in [2, 10], {P} pairs per row): -overlap / reference gap along n")
    print(f"{'gap/size':>10s} {'median':>9s} {'min':>9s} {'max':>9s}")
    for lo in (-6, -4, -2, -1):
        batch = make_batch(rng, P, (2.0, 10.0), depth_range=(lo, lo), sign=-1.0)
        out = batch.solve()
        apart = out["overlap"] < 0
        _, ov_ref, _ = stress.independent_check(batch, out)
        ratio = (out["overlap"] / ov_ref)[apart & np.isfinite(ov_ref)]
        print(f"{10.0 ** lo:10.0e} {np.median(ratio):9.6f} {ratio.min():9.6f} {ratio.max():9.6f}")


def scipy_overlaps(batch, rows):
    a = batch.arrays
    P = len(batch.params_i)
    result = []
    for k in rows:
        e_i = ref.Element(a["elem_params"][k], a["position"][k], a["quaternion"][k])
        e_j = ref.Element(a["elem_params"][P + k], a["position"][P + k], a["quaternion"][P + k])
        try:
            result.append(ref.contact(e_i, e_j)[0])
        except (RuntimeError, ValueError):
            result.append(np.nan)
    return np.array(result)


def work_precision(rng, P, repeat, n_reference):
    print(f"\n3. work-precision, {P} pairs (n in [2, 10], touching 1e-6..0.1 of the size); warm = after a "
          f"1e-4 motion; err: |overlap / reference - 1| on touching pairs; scipy: {n_reference} pairs")
    print(f"{'tol':>7s} {'cap':>4s} {'morph':>5s} {'iter':>4s} {'mode':>5s} {'solves/s':>10s} {'med_it':>6s} "
          f"{'p99_it':>6s} {'max_it':>6s} {'not_conv':>8s} {'retry':>7s} {'max_err':>9s} {'p99_err':>9s} {'scipy_max':>9s}")
    batch = make_batch(rng, P, (2.0, 10.0))
    base = batch.arrays["position"][P:].copy()
    moved = base + 1e-4 * stress.scale_of(batch)[:, None] * rng.normal(size=(P, 3))
    batch.move(origin_j=moved)
    rows = rng.choice(P, n_reference, replace=False)
    reference = scipy_overlaps(batch, rows)
    configs = [(tol, 40, 2, "G") for tol in (1e-4, 1e-6, 1e-8, 1e-10, 1e-12)]
    configs += [(1e-10, cap, 2, "G") for cap in (10, 20)]
    configs += [(1e-10, 40, morph, "G") for morph in (0, 4)]
    configs += [(1e-10, 40, morph, "F") for morph in (0, 2, 4)]
    for tol, cap, morph, iterate in configs:
        batch.tolerance, batch.max_iterations, batch.morph_steps = tol, cap, morph
        batch.distance_min_blockiness = 2.0 if iterate == "G" else np.inf
        for mode in ("cold", "warm"):
            times = []
            for _ in range(repeat):
                if mode == "warm":
                    batch.move(origin_j=base)
                    batch.forget()
                    batch.solve()
                    batch.move(origin_j=moved)
                else:
                    batch.forget()
                t = time.perf_counter()
                out = batch.solve()
                times.append(time.perf_counter() - t)
            _, ov_ref, _ = stress.independent_check(batch, out)
            touching = (out["overlap"] > 0) & np.isfinite(ov_ref)
            err = np.abs(out["overlap"] / ov_ref - 1.0)[touching]
            scipy_err = np.nanmax(np.abs(out["overlap"][rows] / reference - 1.0)[reference > 0])
            its = out["iterations"]
            print(f"{tol:7.0e} {cap:4d} {morph:5d} {iterate:>4s} {mode:>5s} {P / np.median(times):10.0f} "
                  f"{np.median(its):6.0f} {np.percentile(its, 99):6.0f} {its.max():6d} "
                  f"{np.mean((out['status'] == 1) | (out['status'] == 2)):8.1e} {np.mean(out['status'] == 3):7.1e} "
                  f"{err.max():9.2e} {np.percentile(err, 99):9.2e} {scipy_err:9.2e}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=4000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--reference", type=int, default=40, help="pairs checked by the scipy solve")
    parser.add_argument("--only", choices=("simulation", "separation", "precision", "batch"))
    args = parser.parse_args(argv)
    rng = np.random.default_rng(2)
    if args.only in (None, "simulation"):
        simulation_like(rng, args.pairs, args.repeat)
    if args.only in (None, "separation"):
        separation_error(rng, min(args.pairs, 1000))
    if args.only in (None, "precision"):
        work_precision(rng, args.pairs, args.repeat, args.reference)
    if args.only in (None, "batch"):
        batched_warm_solves(rng, args.pairs, args.repeat)
    print(f"\ndefaults: tol {narrow.DEFAULT_TOLERANCE:g}, max_iter {narrow.DEFAULT_MAX_ITERATIONS}, "
          f"morph {narrow.DEFAULT_MORPH_STEPS}, G from n1 >= {narrow.DEFAULT_DISTANCE_MIN_BLOCKINESS:g}")


if __name__ == "__main__":
    main()
