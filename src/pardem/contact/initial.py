"""The deepest overlap among a scene's explicit [[particles]] as given, before any run
(`pardem check`; a run finds the same in its set-up's force evaluation and refuses it,
Simulation._refuse_initial_overlap).

The measure is the run's: an element pair's overlap over the smaller of the two
elements' equal-volume radii. Only body pairs whose bounding spheres overlap by more
than the limit times the smallest element radius of the two can exceed it (a shape
lies inside its bounding sphere, so two shapes cannot interpenetrate deeper than their
spheres do); those few are solved exactly with pardem.contacts, so a scene whose
particles are apart costs one cell-list sweep.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pardem.contact.api import contacts
from pardem.contact.broad import find_body_pairs
from pardem.errors import InputError

if TYPE_CHECKING:
    from pardem.scene import Scene


def deepest_initial_overlap(scene: Scene, limit: float) -> tuple[float, int, int]:
    """(ratio, i, j), i < j explicit particle indices, of the deepest overlap beyond
    `limit`; (0.0, -1, -1) when none is."""
    particles = scene.particles
    if len(particles) < 2:
        return 0.0, -1, -1
    shapes = [scene.shapes[p.shape].shape for p in particles]
    position = np.array([p.position for p in particles], dtype=np.float64)
    bound = np.array([s.bounding_radius for s in shapes])
    smallest = np.array([min(e.shape.equal_volume_radius for e in s.elements) for s in shapes])
    pairs = find_body_pairs(position, bound, np.arange(len(particles), dtype=np.int64),
                            len(particles), 0.0)
    i, j = pairs[:, 0], pairs[:, 1]
    depth = bound[i] + bound[j] - np.linalg.norm(position[j] - position[i], axis=1)
    deep = depth > limit * np.minimum(smallest[i], smallest[j])
    worst = (0.0, -1, -1)
    for a, b in zip(i[deep].tolist(), j[deep].tolist()):  # the few suspects only
        radius = [[e.shape.equal_volume_radius for e in shapes[k].elements] for k in (a, b)]
        for found in contacts(shapes[a], particles[a].position, particles[a].orientation,
                              shapes[b], particles[b].position, particles[b].orientation):
            ratio = found.overlap / min(radius[0][found.element_i], radius[1][found.element_j])
            if ratio > limit and ratio > worst[0]:
                worst = (ratio, min(a, b), max(a, b))
    return worst


def initial_overlap_error(scene: Scene, moved: int, other: str, ratio: float,
                          limit: float) -> InputError:
    """The bad input of a body (id `moved`) that starts overlapping `other` ("particle
    i" or a wall) by `ratio`: it names the explicit particle's position (or the
    insertion), since the scene's positions are at fault, not the time step."""
    key = f"particles[{moved}].position" if moved < len(scene.particles) else "insert"
    return InputError(scene.file, key, f"overlaps {other} by {ratio:.2f} x the smaller equal-volume "
                      f"radius at the start (more than the blow-up limit {limit}); move them apart")
