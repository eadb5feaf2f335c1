"""Element against plane walls (support point in -normal)."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.contact.walls import box_walls, wall_sweep
import narrow_reference as ref


def sweep(params, position, quat, wall_points, wall_normals):
    """One body of one element (offset 0) against every wall."""
    W = len(wall_points)
    out = np.zeros(W), np.zeros((W, 3)), np.zeros((W, 3))
    wall_sweep(
        np.zeros(W, dtype=np.int64), np.zeros(W, dtype=np.int64), np.arange(W, dtype=np.int64),
        np.array([position], float), np.array([quat], float) / np.linalg.norm(quat),
        np.array([params], float), np.zeros((1, 3)), np.array([[1.0, 0, 0, 0]]),
        np.ascontiguousarray(wall_points, float), np.ascontiguousarray(wall_normals, float),
        *out,
    )
    return out


def test_sphere_resting_on_floor_exact():
    r = 0.4
    for height in (0.39, 0.4 - 1e-9, 0.45):
        overlap, normal, point = sweep([r] * 6 + [2, 2], [1.0, -2.0, height], [1, 0, 0, 0], [[0, 0, 0]], [[0, 0, 1.0]])
        assert overlap[0] == pytest.approx(r - height, abs=1e-15)
        np.testing.assert_allclose(normal[0], [0, 0, -1])
        np.testing.assert_allclose(point[0], [1.0, -2.0, 0.5 * (height - r)], atol=1e-15)


@pytest.mark.parametrize("n", [2.0, 4.0, 7.3, 10.0])
def test_aligned_cube_like_superquadric_in_a_box(n):
    params = [0.3, 0.3, 0.2, 0.2, 0.5, 0.5, n, n]
    points, normals = box_walls([0, 0, 0], [1, 1, 1])
    centre = np.array([0.25, 0.85, 0.48])
    overlap, normal, point = sweep(params, centre, [1, 0, 0, 0], points, normals)
    expected = [0.3 - 0.25, 0.25 + 0.3 - 1, 0.2 - 0.85, 0.85 + 0.2 - 1, 0.5 - 0.48, 0.48 + 0.5 - 1]
    np.testing.assert_allclose(overlap, expected, atol=1e-14)
    np.testing.assert_allclose(normal, -normals)


def test_open_top_box_has_five_planes():
    points, normals = box_walls([0, 0, 0], [1, 2, 3], open_top=True)
    assert len(points) == 5
    assert not np.any(np.all(normals == [0, 0, -1], axis=1))
    with pytest.raises(ValueError):
        box_walls([0, 0, 0], [1, 0, 1])


@pytest.mark.parametrize("params", [[0.5, 0.5, 0.3, 0.3, 0.2, 0.2, 2.0, 2.0],
                                    [0.5, 0.3, 0.3, 0.4, 0.2, 0.35, 3.5, 6.0]])
def test_rotated_element_against_plane_vs_surface_sampling(params):
    """Deepest point against a dense sampling of the surface (own-frame rays scaled onto F = 0)."""
    rng = np.random.default_rng(3)
    params = np.array(params)
    u = rng.normal(size=(400000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    # F + 1 is homogeneous of degree n1 in each octant: p / (F(p) + 1)^(1/n1) lies on F = 0
    F, _ = ref.own_value_grad(params, u)
    surface = u / (F + 1.0)[:, None] ** (1.0 / params[6])
    for _ in range(5):
        q = ref.random_quaternion(rng)
        R = ref.rotation(q)
        centre = rng.uniform(-1, 1, 3)
        wall_normal = rng.normal(size=3)
        wall_normal /= np.linalg.norm(wall_normal)
        wall_point = centre - 0.25 * wall_normal
        heights = (centre + surface @ R.T - wall_point) @ wall_normal
        overlap, normal, point = sweep(params, centre, q, [wall_point], [wall_normal])
        sampled = -heights.min()
        # the closed-form support point is at least as deep as any sample, and barely deeper
        assert overlap[0] >= sampled - 1e-12
        assert overlap[0] - sampled < 2e-4
        np.testing.assert_allclose(normal[0], -wall_normal)
        # the deepest point is on the surface: point - overlap/2 m
        deepest = point[0] - 0.5 * overlap[0] * wall_normal
        F_deep, _ = ref.own_value_grad(params, (deepest - centre) @ R)
        assert abs(F_deep) < 1e-10


def test_sphere_wall_closed_form_matches_the_support_point_contact():
    from pardem.contact.walls import element_wall_contact, sphere_wall_contact
    rng = np.random.default_rng(7)
    params = np.array([0.3] * 6 + [2.0, 2.0])
    for _ in range(20):
        centre = rng.uniform(-1.0, 1.0, 3)
        wall_normal = rng.standard_normal(3)
        wall_normal /= np.linalg.norm(wall_normal)
        wall_point = centre - wall_normal * rng.uniform(-0.1, 0.5)
        rot = np.linalg.qr(rng.standard_normal((3, 3)))[0]
        if np.linalg.det(rot) < 0:
            rot[:, 0] *= -1.0
        normal, point = np.zeros(3), np.zeros(3)
        expected = element_wall_contact(params, centre, rot, wall_point, wall_normal, np.zeros(3), normal, point)
        n2, p2 = np.zeros(3), np.zeros(3)
        got = sphere_wall_contact(centre, 0.3, wall_point, wall_normal, n2, p2)
        assert got == pytest.approx(expected, abs=1e-12)
        assert got == pytest.approx(0.3 - (centre - wall_point) @ wall_normal, abs=1e-14)
        np.testing.assert_allclose(n2, normal, atol=1e-14)
        np.testing.assert_allclose(p2, point, atol=1e-12)


def test_wall_candidates_are_every_element_of_every_body_near_a_wall_in_key_order():
    """Against a brute-force listing: bodies of three shapes (1, 3 and 2 elements) in a
    box, rows not in id order."""
    from pardem.contact.broad import ELEMENT_BITS
    from pardem.contact.walls import wall_candidates

    rng = np.random.default_rng(12)
    n = 300
    position = rng.uniform(0.0, 1.0, (n, 3))
    bound = rng.uniform(0.01, 0.08, n)
    ids = rng.permutation(5 * n)[:n].astype(np.int64)
    shape = rng.integers(0, 3, n).astype(np.int64)
    shape_elem_start = np.array([0, 1, 4, 6], dtype=np.int64)
    wall_point, wall_normal = box_walls(np.zeros(3), np.ones(3))
    skin = 0.02
    candidates, keys = wall_candidates(position, bound, ids, np.argsort(ids), shape,
                                       shape_elem_start, wall_point, wall_normal, skin)
    expected = []
    for b in range(n):
        for w in range(len(wall_point)):
            if (position[b] - wall_point[w]) @ wall_normal[w] < bound[b] + skin:
                first = shape_elem_start[shape[b]]
                for local in range(shape_elem_start[shape[b] + 1] - first):
                    expected.append(((ids[b] << ELEMENT_BITS) | local, w, b, first + local))
    expected.sort()
    assert len(expected) > 100
    np.testing.assert_array_equal(keys, [(k0, w) for k0, w, _, _ in expected])
    np.testing.assert_array_equal(candidates, [(b, e, w) for _, w, b, e in expected])
