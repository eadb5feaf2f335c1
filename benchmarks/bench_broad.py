"""Broad-phase benchmark: cell-list pair search per body, OBB rejection and cost.

    python benchmarks/bench_broad.py

1. find_body_pairs (cell-list build + search + sort) per body, N = 1,500 and 20,000, on
   a jittered FCC bed of spheres.
2. A packed bed of random-orientation superquadrics (a = b, c = 1.5 a, n1 = n2 = 4) on a
   jittered FCC lattice at 55% nominal packing: of the bounding-sphere pairs whose true
   shapes do not touch (surface sampling with the shape function), the fraction the OBB
   screens reject (contact.obb: the 15 box axes with the boxes, with the rounded boxes;
   the contact sweep's screen, rounded boxes then the origin line on the true shapes;
   all 16 axes on the true shapes); ns per test with and without the cached axis.
3. Multi-superquadric bed: element pairs and OBB sweep time when all element pairs of a
   near body pair are kept against pruned by element spheres.
4. In production: the settled 1500-grain pour (runs/bench/pour_superquadric.toml, the
   checkpoint of settled.py), 300 steps of the contact sweep; per step, how many
   candidate element pairs are skipped on their separation budget, rejected by the
   screens, solved apart (Newton work on a pair that does not touch) and touching.
   Counts only, no timing.
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from pardem.contact.broad import expand_element_pairs, find_body_pairs
from pardem.contact.obb import (NO_AXIS, SCREEN_BOXES, SCREEN_EXACT, SCREEN_ROUNDED, SCREEN_SWEEP,
                                obb_sweep)
from pardem.shapes import Element, MultiSuperquadric, ShapeTable, Superquadric
from pardem.shapes.kernels import shape_function
from pardem.shapes.quaternion import quat_to_matrix


def best_time(fn, repeats=5):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def fcc_sites(n, spacing, rng, jitter):
    """n sites of a jittered FCC lattice of cube side `spacing` (4 sites per cube)."""
    cubes = int(np.ceil((n / 4) ** (1 / 3)))
    g = np.arange(cubes)
    corner = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    sites = ((corner + basis) * spacing).reshape(-1, 3)[:n]
    return sites + rng.uniform(-jitter, jitter, size=sites.shape)


def random_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def bench_cell_list():
    rng = np.random.default_rng(0)
    print("1. cell list: find_body_pairs, spheres r = 1, skin 0.1, FCC 60% jittered")
    for n in (1500, 20000):
        spacing = (4 * (4 / 3) * np.pi / 0.6) ** (1 / 3)
        position = fcc_sites(n, spacing, rng, 0.1)
        radius = np.ones(n)
        gid = rng.permutation(n).astype(np.int64)
        n_owned = int(0.8 * n)
        find_body_pairs(position, radius, gid, n_owned, 0.1)  # compile
        t = best_time(lambda: find_body_pairs(position, radius, gid, n_owned, 0.1))
        pairs = find_body_pairs(position, radius, gid, n_owned, 0.1)
        print(f"   N = {n:6d}: {t * 1e3:8.2f} ms, {t / n * 1e9:7.0f} ns/body, "
              f"{len(pairs) / n:.2f} pairs/body")


@njit(cache=True)
def _touching(pairs, position, quaternion, elem_params, elem_offset, elem_quat, directions):
    """1 where some surface sample of one element lies inside the other (true overlap)."""
    out = np.zeros(pairs.shape[0], dtype=np.bool_)
    body_i = np.empty((3, 3))
    body_j = np.empty((3, 3))
    rot_e = np.empty((3, 3))
    for p in range(pairs.shape[0]):
        quat_to_matrix(quaternion[pairs[p, 0]], body_i)
        quat_to_matrix(quaternion[pairs[p, 2]], body_j)
        poses = []
        for side in range(2):
            body = body_i if side == 0 else body_j
            e = pairs[p, 1 + 2 * side]
            quat_to_matrix(elem_quat[e], rot_e)
            poses.append((body @ rot_e, position[pairs[p, 2 * side]] + body @ elem_offset[e], e))
        for side in range(2):
            rot_a, centre_a, a = poses[side]
            rot_b, centre_b, b = poses[1 - side]
            for s in range(directions.shape[0]):
                d = directions[s]
                t = (shape_function(elem_params[a], d[0], d[1], d[2]) + 1.0) ** (-1.0 / elem_params[a, 6])
                local = rot_b.T @ (centre_a + rot_a @ (t * d) - centre_b)
                if shape_function(elem_params[b], local[0], local[1], local[2]) < 0.0:
                    out[p] = True
                    break
            if out[p]:
                break
    return out


def single_element_pairs(body_pairs, table, shape):
    start = table.shape_elem_start[shape]
    return np.column_stack([body_pairs[:, 0], start[body_pairs[:, 0]],
                            body_pairs[:, 1], start[body_pairs[:, 1]]]).astype(np.int64)


def bench_obb():
    rng = np.random.default_rng(1)
    shape_obj = Superquadric(1.0, 1.0, 1.5, 4.0, 4.0)
    table = ShapeTable.from_shapes([shape_obj])
    n = 1500
    spacing = (4 * shape_obj.volume / 0.55) ** (1 / 3)
    position = fcc_sites(n, spacing, rng, 0.05 * spacing)
    quaternion = random_quaternions(rng, n)
    shape = np.zeros(n, dtype=np.int64)
    skin = 0.05
    body_pairs = find_body_pairs(position, table.shape_bound_radius[shape], np.arange(n), n, skin)
    pairs = single_element_pairs(body_pairs, table, shape)
    directions = rng.normal(size=(4000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    touching = _touching(pairs, position, quaternion, table.elem_params, table.elem_offset,
                         table.elem_quat, directions)
    print(f"2. OBB on {n} superquadrics a=b=1, c=1.5, n=4, FCC 55% nominal, random orientation")
    print(f"   {len(pairs)} bounding-sphere pairs (skin {skin}), {np.count_nonzero(touching)} touch "
          f"(sampled), {np.count_nonzero(~touching)} do not")
    for screen in (SCREEN_BOXES, SCREEN_ROUNDED, SCREEN_SWEEP, SCREEN_EXACT):
        args = (pairs, position, quaternion, table.elem_params, table.elem_offset, table.elem_quat,
                screen)
        cache = np.full(len(pairs), NO_AXIS, dtype=np.int64)
        separated = np.zeros(len(pairs), dtype=np.bool_)
        obb_sweep(*args, cache, separated)
        rejected = np.count_nonzero(separated & ~touching) / max(1, np.count_nonzero(~touching))
        filled = cache.copy()
        fresh = np.full(len(pairs), NO_AXIS, dtype=np.int64)

        def sweep_from(start):
            cache[:] = start
            obb_sweep(*args, cache, separated)

        copy_only = best_time(lambda: cache.__setitem__(slice(None), filled), 20)
        t_without = best_time(lambda: sweep_from(fresh), 20) - copy_only
        t_with = best_time(lambda: sweep_from(filled), 20) - copy_only
        label = {SCREEN_BOXES: "boxes (15 axes)", SCREEN_ROUNDED: "rounded boxes (15 axes)",
                 SCREEN_SWEEP: "rounded + origin line (sweep)",
                 SCREEN_EXACT: "true shapes, all 16 axes"}[screen]
        print(f"   {label:30s}: rejects {rejected:.1%} of non-touching pairs; separated but touching: "
              f"{np.count_nonzero(separated & touching)} (must be 0); per test "
              f"{t_without / len(pairs) * 1e9:.0f} ns without cached axis, "
              f"{t_with / len(pairs) * 1e9:.0f} ns with")


def bench_multi_prune():
    rng = np.random.default_rng(2)
    arm = Superquadric(0.5, 0.25, 0.25, 3.0, 3.0)
    # A four-element "cross" body: elements far from the centroid, where pruning helps most.
    cross = MultiSuperquadric(tuple(
        Element(arm, offset=tuple(0.45 * np.array(v)), orientation=q) for v, q in (
            ((1, 0, 0), (1, 0, 0, 0)), ((-1, 0, 0), (1, 0, 0, 0)),
            ((0, 1, 0), (np.sqrt(0.5), 0, 0, np.sqrt(0.5))),
            ((0, -1, 0), (np.sqrt(0.5), 0, 0, np.sqrt(0.5))))))
    table = ShapeTable.from_shapes([cross])
    n = 3000
    spacing = (4 * cross.volume / 0.35) ** (1 / 3)
    position = fcc_sites(n, spacing, rng, 0.05 * spacing)
    quaternion = random_quaternions(rng, n)
    shape = np.zeros(n, dtype=np.int64)
    skin = 0.05
    body_pairs = find_body_pairs(position, table.shape_bound_radius[shape], np.arange(n), n, skin)
    print(f"3. multi-superquadric crosses (4 elements), {n} bodies, {len(body_pairs)} body pairs")
    for prune in (False, True):
        build = (body_pairs, position, quaternion, shape, table.shape_elem_start, table.elem_offset,
                 table.elem_bound_radius, skin)
        expand_element_pairs(*build, prune=prune)
        t_expand = best_time(lambda: expand_element_pairs(*build, prune=prune))
        pairs = expand_element_pairs(*build, prune=prune)
        args = (pairs, position, quaternion, table.elem_params, table.elem_offset, table.elem_quat,
                SCREEN_SWEEP)
        cache = np.full(len(pairs), NO_AXIS, dtype=np.int64)
        separated = np.zeros(len(pairs), dtype=np.bool_)
        obb_sweep(*args, cache, separated)
        t_sweep = best_time(lambda: obb_sweep(*args, cache, separated), 10)
        print(f"   prune={prune!s:5}: {len(pairs):7d} element pairs, expand {t_expand * 1e3:6.2f} ms, "
              f"OBB sweep per step (cached axes) {t_sweep * 1e3:6.2f} ms, "
              f"{np.count_nonzero(~separated)} left for the narrow phase")


def bench_production(steps=300):
    """Section 4: the sweep's own counters in a settled bed."""
    from pathlib import Path

    from mpi4py import MPI

    from pardem.forces.sweep import STAT_SKIPPED
    from pardem.scene import load_scene
    from pardem.simulation import Simulation
    from settled import settled_checkpoint

    scene_path = str(Path(__file__).resolve().parents[1] / "runs" / "bench" / "pour_superquadric.toml")
    scene = load_scene(scene_path)
    sim = Simulation.from_checkpoint(scene, settled_checkpoint(scene, scene_path, 30000),
                                     comm=MPI.COMM_SELF)
    rows = []
    for _ in range(steps):
        sim.step(1)
        s = sim.stats
        rows.append((len(sim.pairs), sim._pair_stats[STAT_SKIPPED], s.solves, s.contacts))
    pairs, skipped, solves, touching = np.mean(np.array(rows, dtype=float), axis=0)
    screened = pairs - skipped - solves
    apart = pairs - touching
    print(f"4. settled 1500-grain bed, {steps} steps, per step: {pairs:.0f} candidate element "
          f"pairs, {touching:.0f} touching; of the {apart:.0f} apart, {skipped:.0f} skipped on "
          f"their budget, {screened:.0f} rejected by the screens, {solves - touching:.0f} solved "
          f"(Newton work on a pair apart: {(solves - touching) / apart:.2%})")


if __name__ == "__main__":
    bench_cell_list()
    bench_obb()
    bench_multi_prune()
    bench_production()
