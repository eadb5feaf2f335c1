"""Narrow-phase run time against error (seed Eqs. 12-13).

For random element pairs touching by 1e-6..0.1 of the smaller size: element-pair solves
per second (surface points included) and the overlap error against the independent
reference check of stress_narrow.py, for tolerances 1e-4..1e-12, iteration caps, morph
steps, cold and warm; then the cost of a superquadric contact relative to a sphere
contact, for integer and non-integer blockiness. One core, serial sweep.

    python benchmarks/bench_narrow.py [--pairs 20000] [--repeat 3]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import stress_narrow as stress
from pardem.contact import narrow
from pardem.contact.api import ElementPairBatch


def make_batch(rng, P, n_range, aspect=3.0, **options):
    pi = stress.random_params(rng, P, n_range, aspect)
    pj = stress.random_params(rng, P, n_range, aspect)
    direction = rng.normal(size=(P, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    batch = ElementPairBatch(pi, np.zeros((P, 3)), stress.random_quaternions(rng, P), pj, direction,
                             stress.random_quaternions(rng, P), **options)
    stress.place_at_overlap(batch, direction, 10.0 ** rng.uniform(-6, -1, P), steps=40)
    return batch


def timed(batch, repeat, warm, rng):
    best = np.inf
    P = len(batch.params_i)
    base = batch.arrays["position"][P:].copy()
    for _ in range(repeat):
        if warm:
            batch.solve()
            batch.move(origin_j=base + 1e-4 * rng.normal(size=(P, 3)))
        else:
            batch.forget()
        t = time.perf_counter()
        out = batch.solve()
        best = min(best, time.perf_counter() - t)
    return P / best, out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(2)
    P = args.pairs
    batch = make_batch(rng, P, (2.0, 8.0))
    print(f"{'tol':>7s} {'cap':>4s} {'morph':>5s} {'mode':>5s} {'solves/s':>10s} {'med_it':>6s} {'max_it':>6s} "
          f"{'not_conv':>8s} {'max_rel_err':>11s} {'p99_rel_err':>11s}")
    for tol in (1e-4, 1e-6, 1e-8, 1e-10, 1e-12):
        for cap in (10, 40):
            for morph in (0, 2, 4):
                if cap == 10 and morph != narrow.DEFAULT_MORPH_STEPS:
                    continue
                batch.tolerance, batch.max_iterations, batch.morph_steps = tol, cap, morph
                for warm in (False, True):
                    rate, out = timed(batch, args.repeat, warm, rng)
                    _, ov_ref, _ = stress.independent_check(batch, out)
                    err = np.abs(out["overlap"] - ov_ref) / np.abs(ov_ref)
                    err = err[np.isfinite(err)]
                    print(f"{tol:7.0e} {cap:4d} {morph:5d} {'warm' if warm else 'cold':>5s} {rate:10.0f} "
                          f"{np.median(out['iterations']):6.0f} {out['iterations'].max():6d} "
                          f"{np.mean(out['status'] % 3 != 0):8.1e} {err.max():11.2e} {np.percentile(err, 99):11.2e}")
    print("\ncost relative to a sphere-sphere contact (default options, warm, best of repeats)")
    print(f"{'shape':>26s} {'solves/s':>10s} {'relative':>8s} {'med_it':>6s}")
    sphere_rate = None
    for label, n_range, aspect in (("sphere (analytic)", (2.0, 2.0), 1.0), ("ellipsoid n=2", (2.0, 2.0), 3.0),
                                   ("n1=n2=4 (integer path)", (4.0, 4.0), 3.0), ("n1=n2=3.5 (pow path)", (3.5, 3.5), 3.0),
                                   ("n1=n2=10 (integer path)", (10.0, 10.0), 3.0)):
        b = make_batch(rng, P, n_range, aspect)
        rate, out = timed(b, args.repeat, True, rng)
        sphere_rate = sphere_rate or rate
        print(f"{label:>26s} {rate:10.0f} {sphere_rate / rate:8.1f} {np.median(out['iterations']):6.0f}")


if __name__ == "__main__":
    main()
