"""Issue 4: random insertion ([[insert]]) places the requested count with no overlapping
pair (checked independently with pardem.contacts on every pair of bodies whose bounding
spheres overlap) and is deterministic for a seed."""
import itertools

import numpy as np

import pardem
from dem_scenes import make_sim

SHAPES = {
    "egg": {"kind": "superquadric", "semi_axes": [3e-3, 2e-3, 1.5e-3], "blockiness": [2.0, 2.0],
            "material": "grain"},
    "cube": {"kind": "superquadric", "semi_axes": [2e-3, 2e-3, 2e-3], "blockiness": [5.0, 5.0],
             "material": "grain"},
    "bell": {"kind": "multi-superquadric", "material": "grain", "elements": [
        {"semi_axes": [1.5e-3] * 3, "blockiness": [2.0, 2.0], "offset": [-1.2e-3, 0.0, 0.0]},
        {"semi_axes": [1.5e-3] * 3, "blockiness": [2.0, 2.0], "offset": [1.2e-3, 0.0, 0.0]}]},
}
COUNTS = {"egg": 40, "cube": 30, "bell": 30}


def build(seed):
    inserts = [{"shape": name, "count": n, "region": [[0.0, 0.0, 0.0], [0.03, 0.03, 0.03]],
                "seed": seed + k} for k, (name, n) in enumerate(COUNTS.items())]
    return make_sim(1e-6, shapes=SHAPES, inserts=inserts,
                    container={"box": [[0.0, 0.0, 0.0], [0.03, 0.03, 0.03]], "material": "wall"})


def test_insertion_count_no_overlap_and_determinism():
    sim = build(11)
    b = sim.bodies
    assert len(b) == sum(COUNTS.values())
    names = sim.shape_names
    assert [int((b.shape == names.index(s)).sum()) for s in COUNTS] == list(COUNTS.values())
    shapes = [sim.scene.shapes[n].shape for n in names]
    own = sim.own_orientations()
    near = 0
    for i, j in itertools.combinations(range(len(b)), 2):
        si, sj = shapes[b.shape[i]], shapes[b.shape[j]]
        reach = si.bounding_radius + sj.bounding_radius
        if np.linalg.norm(b.position[i] - b.position[j]) >= reach:
            continue
        near += 1
        # contacts() takes centres of mass and own-frame orientations
        found = pardem.contacts(si, b.position[i], own[i], sj, b.position[j], own[j])
        assert not found, (i, j, [c.overlap for c in found])
    assert near > 20  # the check did test close pairs
    # bodies lie inside the container (support extent within the box)
    for k in range(len(b)):
        assert np.all(b.position[k] > 0) and np.all(b.position[k] < 0.03)
    assert sim.stats.contacts == 0 and sim.stats.wall_contacts == 0
    again = build(11)
    assert np.array_equal(again.bodies.position, b.position)
    assert np.array_equal(again.bodies.quaternion, b.quaternion)
    other = build(12)
    assert not np.allclose(other.bodies.position, b.position)
