"""Stress suite for the midway-point narrow phase (seed Eqs. 12-13).

Random element pairs (n1, n2 in [2, 10], aspect ratios 1-5, size ratios 1-5, random
orientations) placed at target overlaps from 1e-9 to 0.2 of the smaller size, plus hard
cases (nearly parallel flat faces, edge on edge, corner on face, a small element on a
large flat face). Each pair is solved cold, then warm after a small random motion.

Error against an independent reference (tests/contact/narrow_reference.py, numpy):
  - every pair: the Eq. 12 residual at the returned midway point, evaluated with the
    reference's own F and grad F; the overlap recomputed by vectorised bisection of the
    reference F along the reference normal at that point;
  - a subsample: the full scipy solve (SLSQP + root + brentq).
Pairs are placed by bisection on the distance (production solver, only to place them).

    python benchmarks/stress_narrow.py [--pairs 100000] [--reference 200] [--seed 1]
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "contact"))
import narrow_reference as ref  # noqa: E402

from pardem.contact import narrow  # noqa: E402
from pardem.contact.api import ElementPairBatch  # noqa: E402


def random_quaternions(rng, P):
    q = rng.normal(size=(P, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


def random_params(rng, P, n_range=(2.0, 10.0), aspect=5.0, size=(1.0, 1.0)):
    """(P, 8) superquadrics: semi-axes with max/min <= aspect, scaled by uniform size."""
    ratio = np.exp(rng.uniform(0, np.log(aspect), (P, 3)))
    ratio /= ratio.min(axis=1)[:, None]
    axes = ratio / np.cbrt(np.prod(ratio, axis=1))[:, None] * rng.uniform(*size, (P, 1))
    params = np.repeat(axes, 2, axis=1)
    return np.concatenate([params, rng.uniform(*n_range, (P, 2))], axis=1)


def place_at_overlap(batch, direction, depth, steps=60):
    """Move j along direction until the overlap is depth (relative to the smaller equal radius)."""
    a = batch.arrays
    P = len(depth)
    r = a["elem_equal_radius"]
    target = depth * np.minimum(r[:P], r[P:])
    reach = np.max(batch.params_i[:, :6], axis=1) + np.max(batch.params_j[:, :6], axis=1)
    lo, hi = np.zeros(P), reach * 1.01
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        batch.move(origin_j=direction * mid[:, None])
        ov = batch.solve()["overlap"]
        deeper = ov > target
        lo = np.where(deeper, mid, lo)
        hi = np.where(deeper, hi, mid)
    batch.move(origin_j=direction * (0.5 * (lo + hi))[:, None])
    return target


def hard_cases(rng, P):
    """(params_i, q_i, params_j, q_j, direction) of the four hard families, P each."""
    cases = []
    n = rng.uniform(6, 10, (P, 1))
    flat = lambda a, b, c: np.concatenate([np.repeat(np.array([[a, b, c]]), P, 0).repeat(2, axis=1), n, n], axis=1)
    tilt = lambda angle: np.stack([np.cos(angle / 2), *(np.sin(angle / 2)[None] * rng.normal(size=(3, P)) /
                                   np.linalg.norm(rng.normal(size=(3, P)), axis=0))], axis=1)
    z = np.tile([0.0, 0.0, 1.0], (P, 1))
    ident = np.tile([1.0, 0.0, 0.0, 0.0], (P, 1))
    small_tilt = lambda: random_small_rotation(rng, P, 1e-4)
    # nearly parallel flat faces
    cases.append(("parallel faces", flat(1, 1, 0.5), small_tilt(), flat(1, 1, 0.5), small_tilt(), z))
    # edge on edge: two cubes rotated 45 deg about x and about z respectively
    e1 = np.tile([np.cos(np.pi / 8), np.sin(np.pi / 8), 0, 0], (P, 1))
    e2 = np.tile([np.cos(np.pi / 8), 0, 0, np.sin(np.pi / 8)], (P, 1))
    cases.append(("edge on edge", flat(1, 1, 1), e1, flat(1, 1, 1), e2, z))
    # corner on face: j's body diagonal along z
    corner = np.tile(diagonal_to_z(), (P, 1))
    cases.append(("corner on face", flat(2, 2, 1), ident, flat(0.5, 0.5, 0.5), corner, z))
    # small element on a large flat face, off the face centre
    small = random_params(rng, P, (2, 10), 2.0, (0.15, 0.25))
    direction = np.tile([0.3, -0.2, 1.0], (P, 1))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    cases.append(("small on large face", flat(5, 5, 1), ident, small, random_quaternions(rng, P), direction))
    return cases


def random_small_rotation(rng, P, angle):
    axis = rng.normal(size=(P, 3))
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    half = 0.5 * angle * rng.uniform(0, 1, (P, 1))
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=1)


def diagonal_to_z():
    """Quaternion turning (1, 1, 1)/sqrt(3) onto -z (a corner pointing down)."""
    u = np.array([1.0, 1.0, 1.0]) / np.sqrt(3)
    v = np.array([0.0, 0.0, -1.0])
    axis = np.cross(u, v)
    angle = np.arccos(u @ v)
    axis /= np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def independent_check(batch, out):
    """Reference Eq. 12 residual at the returned X0 and the reference overlap along n there."""
    a = batch.arrays
    P = len(out["overlap"])
    pos, quat, params = a["position"], a["quaternion"], a["elem_params"]
    Rs = np.array([ref.rotation(q) for q in quat])
    X0 = pos[:P] + np.einsum("pij,pj->pi", Rs[:P], a["warm_point"])
    lam = a["warm_lambda"]

    def value_grad(rows, X):
        # the reference's scalar-parameter F broadcasts over rows with params transposed
        local = np.einsum("pji,pj->pi", Rs[rows], X - pos[rows])
        F, g = ref.own_value_grad(params[rows].T, local)
        return F, np.einsum("pij,pj->pi", Rs[rows], g)

    rows_i, rows_j = np.arange(P), np.arange(P, 2 * P)
    Fi, gi = value_grad(rows_i, X0)
    Fj, gj = value_grad(rows_j, X0)
    # the production code solves Eq. 12 for G = (F+1)^(1/m) - 1; lambda is the same, so
    # the F-residual scaled by |grad F_i| is the invariant measure
    scale = np.minimum(a["elem_equal_radius"][:P], a["elem_equal_radius"][P:])
    resid = np.maximum(np.linalg.norm(gi + lam[:, None] ** 2 * gj, axis=1) / np.linalg.norm(gi, axis=1),
                       np.abs(Fi - Fj))
    n = gi / np.linalg.norm(gi, axis=1)[:, None]
    touching = Fi < 0

    def crossing(rows, sign):
        """Distance from X0 along sign * n to the element's surface (X0 inside or outside)."""
        lo = np.zeros(P)
        # inside: any point beyond the element; outside: the line's closest approach to
        # the element's origin (inside for the shapes here, else NaN: the line misses)
        beyond = 3.0 * np.max(params[rows, :6], axis=1) + np.linalg.norm(X0 - pos[rows], axis=1)
        closest = np.einsum("pi,pi->p", pos[rows] - X0, sign[:, None] * n)
        hi = np.where(touching, beyond, closest)
        bracketed = touching | (value_grad(rows, X0 + sign[:, None] * hi[:, None] * n)[0] < 0)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            on_start_side = (value_grad(rows, X0 + sign[:, None] * mid[:, None] * n)[0] < 0) == touching
            lo = np.where(on_start_side, mid, lo)
            hi = np.where(on_start_side, hi, mid)
        return np.where(bracketed, 0.5 * (lo + hi), np.nan)

    # touching: gamma - tau (surface points along +n and -n); apart: minus the gap along n,
    # from X0 back to i (-n) and to j (+n)
    towards_i = np.where(touching, 1.0, -1.0)
    ov_ref = np.where(touching, 1.0, -1.0) * (crossing(rows_i, towards_i) + crossing(rows_j, -towards_i))
    return resid, ov_ref, scale


def summarise(name, out, resid, ov_ref, target, scale):
    st = out["status"]
    its = out["iterations"]
    err = np.abs(out["overlap"] - ov_ref) / np.maximum(np.abs(ov_ref), 1e-300)
    finite = np.isfinite(err)
    return (f"{name:24s} {len(st):7d} {np.mean(st == 1) + np.mean(st == 2):9.2e} {np.mean(st == 3):8.1e} "
            f"{np.median(its):4.0f} {np.percentile(its, 99):4.0f} {its.max():4d} "
            f"{np.nanmax(err[finite]) if finite.any() else np.nan:9.2e} {np.nanmedian(err):9.2e} {resid.max():9.2e}")


HEADER = (f"{'case':24s} {'pairs':>7s} {'not_conv':>9s} {'retry':>8s} {'med':>4s} {'p99':>4s} {'max':>4s} "
          f"{'max_rel_err':>9s} {'med_rel':>9s} {'max_resid':>9s}")


def run_family(name, params_i, q_i, params_j, q_j, direction, depth, rng, rows):
    P = len(depth)
    batch = ElementPairBatch(params_i, np.zeros((P, 3)), q_i, params_j, direction, q_j)
    target = place_at_overlap(batch, direction, depth)
    batch.forget()
    cold = {k: v.copy() for k, v in batch.solve().items()}  # includes the cold poses
    resid, ov_ref, scale = independent_check(batch, cold)
    rows.append(summarise(name + " cold", cold, resid, ov_ref, target, scale))
    # warm: a small random motion (1e-3 of the size, 1e-3 rad) from the previous solution
    batch.move(origin_j=batch.arrays["position"][P:] + 1e-3 * scale_of(batch)[:, None] * rng.normal(size=(P, 3)),
               quat_j=batch.arrays["quaternion"][P:] + 5e-4 * rng.normal(size=(P, 4)))
    warm = {k: v.copy() for k, v in batch.solve().items()}
    resid, ov_ref, scale = independent_check(batch, warm)
    rows.append(summarise(name + " warm", warm, resid, ov_ref, target, scale))
    return batch, cold


def scale_of(batch):
    r = batch.arrays["elem_equal_radius"]
    P = len(r) // 2
    return np.minimum(r[:P], r[P:])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=100000)
    parser.add_argument("--hard", type=int, default=2000, help="pairs per hard family")
    parser.add_argument("--reference", type=int, default=200, help="pairs checked by the full scipy solve")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    t0 = time.time()
    rows = [HEADER]
    P = args.pairs
    depth = 10.0 ** rng.uniform(-9, np.log10(0.2), P)
    direction = rng.normal(size=(P, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    size_ratio = rng.uniform(1, 5, (P, 1))
    pi = random_params(rng, P)
    pj = random_params(rng, P)
    pj[:, :6] *= size_ratio
    low = np.maximum(pi[:, 6:].max(axis=1), pj[:, 6:].max(axis=1)) <= 8.0
    for label, sel in (("random n<=8", low), ("random n>8", ~low)):
        batch, cold = run_family(label, pi[sel], random_quaternions(rng, sel.sum()), pj[sel],
                                 random_quaternions(rng, sel.sum()), direction[sel], depth[sel], rng, rows)
        if label == "random n<=8":
            sample_batch, sample_out = batch, cold
    for name, a, qa, b, qb, d in hard_cases(rng, args.hard):
        run_family(name, a, qa, b, qb, d, 10.0 ** rng.uniform(-9, np.log10(0.2), args.hard), rng, rows)
    # full scipy reference on a subsample of the random n <= 8 pairs (cold results)
    errs = []
    arr = sample_out  # the cold solve's own copies of poses and parameters
    Pn = len(sample_out["overlap"])
    for k in rng.choice(Pn, size=min(args.reference, Pn), replace=False):
        e_i = ref.Element(arr["elem_params"][k], arr["position"][k], arr["quaternion"][k])
        e_j = ref.Element(arr["elem_params"][Pn + k], arr["position"][Pn + k], arr["quaternion"][Pn + k])
        try:
            ov = ref.contact(e_i, e_j)[0]
        except (RuntimeError, ValueError):
            continue
        errs.append(abs(sample_out["overlap"][k] - ov) / abs(ov))
    errs = np.array(errs)
    print("\n".join(rows))
    print(f"\nfull scipy reference, {len(errs)} random n<=8 pairs: max rel overlap error {errs.max():.2e}, "
          f"median {np.median(errs):.2e}")
    print(f"statuses: 0 converged, 1 last iterate, 2 sphere fallback (both counted in not_conv), 3 retry converged")
    print(f"defaults: tol {narrow.DEFAULT_TOLERANCE:g}, max_iter {narrow.DEFAULT_MAX_ITERATIONS}, "
          f"morph {narrow.DEFAULT_MORPH_STEPS}; wall time {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
