"""Closed-form superquadric / poly-superquadric mass properties against theory and an
independent tanh-sinh quadrature of the region F < 0."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import optimize

from pardem.shapes import massprops
from pardem.shapes.quaternion import quaternion_to_matrix
from pardem.shapes.superquadric import (
    BOUNDING_RADIUS_MARGIN,
    MAX_BLOCKINESS,
    MIN_BLOCKINESS,
    PolySuperquadric,
    Superquadric,
    surface_points,
)

SECOND_ORDER = [(i, j, k) for i in range(3) for j in range(3) for k in range(3) if i + j + k <= 2]


def tanh_sinh_unit(step=1.0 / 24.0, t_max=3.5):
    """Nodes and weights of the double-exponential rule on [0, 1] (endpoint singularities)."""
    t = np.arange(-t_max, t_max + step / 2, step)
    u = 0.5 * np.pi * np.sinh(t)
    return 1.0 / (1.0 + np.exp(-2.0 * u)), 0.25 * step * np.pi * np.cosh(t) / np.cosh(u) ** 2


def quadrature_moment(params, i, j, k):
    """int x^i y^j z^k over F < 0 by direct quadrature: for each x-y quadrant, x = a X,
    y = b (1 - X^n2)^(1/n2) eta, and the z-extent of the column integrated exactly."""
    rxp, rxm, ryp, rym, rzp, rzm, n1, n2 = params
    nodes, weights = tanh_sinh_unit()
    big_x, eta = np.meshgrid(nodes, nodes, indexing="ij")
    weight = np.outer(weights, weights)
    half_width = (1.0 - big_x**n2) ** (1.0 / n2)
    big_y = half_width * eta
    height = np.maximum(1.0 - (big_x**n2 + big_y**n2) ** (n1 / n2), 0.0) ** (1.0 / n1)
    column = ((rzp * height) ** (k + 1) - (-rzm * height) ** (k + 1)) / (k + 1)
    total = 0.0
    for sx, a in ((1.0, rxp), (-1.0, rxm)):
        for sy, b in ((1.0, ryp), (-1.0, rym)):
            total += np.sum(weight * a * b * half_width * (sx * a * big_x) ** i * (sy * b * big_y) ** j * column)
    return total


def quadrature_inertia(params):
    volume = quadrature_moment(params, 0, 0, 0)
    first = np.array([quadrature_moment(params, *e) for e in ((1, 0, 0), (0, 1, 0), (0, 0, 1))])
    second = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            e = [0, 0, 0]
            e[r] += 1
            e[c] += 1
            second[r, c] = quadrature_moment(params, *e)
    return volume, *massprops.central_inertia(volume, first, second)


BLOCKINESS_PAIRS = [(2, 2), (3, 3), (4, 4), (6, 6), (8, 8), (10, 10), (2, 3), (3, 2), (4, 6), (6, 4), (8, 10), (10, 8), (2, 10), (10, 2)]


@pytest.mark.parametrize("n1,n2", BLOCKINESS_PAIRS)
def test_moments_match_quadrature(n1, n2):
    params = np.array([1.3, 1.3, 0.8, 0.8, 0.6, 0.6, n1, n2])
    scale = massprops.monomial_moment(params, 0, 0, 0)
    for exponents in SECOND_ORDER:
        closed = massprops.monomial_moment(params, *exponents)
        numeric = quadrature_moment(params, *exponents)
        assert closed == pytest.approx(numeric, rel=1e-10, abs=1e-14 * scale)


def test_volume_matches_jaklic_beta_formula():
    for n1, n2 in BLOCKINESS_PAIRS:
        e1, e2 = 2.0 / n1, 2.0 / n2
        beta = lambda x, y: math.exp(math.lgamma(x) + math.lgamma(y) - math.lgamma(x + y))
        expected = 2 * 1.3 * 0.8 * 0.6 * e1 * e2 * beta(e1 / 2 + 1, e1) * beta(e2 / 2, e2 / 2)
        assert Superquadric(1.3, 0.8, 0.6, n1, n2).volume == pytest.approx(expected, rel=1e-12)


def test_sphere_and_ellipsoid():
    sphere = Superquadric(0.7, 0.7, 0.7, 2, 2)
    mass = 4.0 / 3.0 * math.pi * 0.7**3
    assert sphere.volume == pytest.approx(mass, rel=1e-13)
    np.testing.assert_allclose(sphere.inertia, 0.4 * mass * 0.49 * np.eye(3), rtol=1e-12, atol=1e-16)
    a, b, c = 3.0, 2.0, 1.0
    ellipsoid = Superquadric(a, b, c, 2, 2)
    mass = 4.0 / 3.0 * math.pi * a * b * c
    expected = mass / 5.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(ellipsoid.inertia, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ellipsoid.centroid, 0.0, atol=1e-15)


@pytest.mark.parametrize("n", [2.0, 3.0, 4.5, 6.0, 10.0])
def test_superball_dirichlet_integrals(n):
    """|x|^n + |y|^n + |z|^n <= 1 scaled by (a, b, c): Dirichlet's integral in one stage."""
    a, b, c = 1.1, 0.9, 0.5
    shape = Superquadric(a, b, c, n, n)
    volume = 8 * a * b * c * math.gamma(1 + 1 / n) ** 3 / math.gamma(1 + 3 / n)
    x2_unit = 8 * math.gamma(3 / n) * math.gamma(1 / n) ** 2 / (n**3 * math.gamma(5 / n + 1))
    assert shape.volume == pytest.approx(volume, rel=1e-12)
    second = np.array([a * a, b * b, c * c]) * a * b * c * x2_unit
    expected = np.diag([second[1] + second[2], second[0] + second[2], second[0] + second[1]])
    np.testing.assert_allclose(shape.inertia, expected, rtol=1e-12, atol=1e-14)


def test_cube_like_limit():
    volumes = [Superquadric(1, 1, 1, n, n).volume for n in (2, 4, 6, 8, 10)]
    assert np.all(np.diff(volumes) > 0) and 0.95 * 8 < volumes[-1] < 8
    # Far beyond the supported range the formula approaches the unit cube [-1, 1]^3.
    cube = np.array([1, 1, 1, 1, 1, 1, 2000.0, 2000.0])
    assert massprops.monomial_moment(cube, 0, 0, 0) == pytest.approx(8.0, rel=3e-3)
    assert massprops.monomial_moment(cube, 2, 0, 0) == pytest.approx(8.0 / 3.0, rel=5e-3)


def test_poly_with_equal_sides_is_the_plain_superquadric():
    plain = Superquadric(1.2, 0.7, 0.5, 3.5, 6.0)
    poly = PolySuperquadric(plus=(1.2, 0.7, 0.5), minus=(1.2, 0.7, 0.5), n1=3.5, n2=6.0)
    np.testing.assert_array_equal(plain.params(), poly.params())
    assert poly.volume == pytest.approx(plain.volume, rel=1e-12)
    np.testing.assert_allclose(poly.centroid, plain.centroid, atol=1e-12)
    np.testing.assert_allclose(poly.inertia, plain.inertia, rtol=1e-12, atol=1e-12)
    assert poly.bounding_radius == pytest.approx(plain.bounding_radius, rel=1e-12)


def test_a_symmetric_axis_has_its_centroid_coordinate_and_products_exactly_zero():
    """By symmetry, not to roundoff: a plain superquadric's centroid is the origin and
    its inertia diagonal (`pardem check` printed a sphere's centroid as 2.4e-20 m), and a
    poly-superquadric asymmetric along x only keeps y = z = 0."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        a, b, c = rng.uniform(1e-4, 1e-2, 3)
        n1, n2 = rng.uniform(2.0, 10.0, 2)
        plain = Superquadric(a, b, c, n1, n2)
        assert plain.centroid.tolist() == [0.0, 0.0, 0.0]
        inertia = plain.inertia
        assert inertia[0, 1] == inertia[0, 2] == inertia[1, 2] == 0.0
        poly = PolySuperquadric(plus=(a, b, c), minus=(0.6 * a, b, c), n1=n1, n2=n2)
        assert poly.centroid[0] > 0.0 and poly.centroid[1:].tolist() == [0.0, 0.0]


ASYMMETRIC_POLY = PolySuperquadric(plus=(1.3, 0.8, 0.6), minus=(0.7, 1.1, 0.9), n1=3.0, n2=5.0)


def test_asymmetric_poly_against_quadrature():
    volume, centroid, inertia = quadrature_inertia(ASYMMETRIC_POLY.params())
    assert ASYMMETRIC_POLY.volume == pytest.approx(volume, rel=1e-10)
    np.testing.assert_allclose(ASYMMETRIC_POLY.centroid, centroid, rtol=1e-10)
    np.testing.assert_allclose(ASYMMETRIC_POLY.inertia, inertia, rtol=1e-10)
    # Off-origin centroid towards the longer sides, and non-zero products of inertia.
    assert ASYMMETRIC_POLY.centroid[0] > 0.05 and ASYMMETRIC_POLY.centroid[1] < -0.05
    assert ASYMMETRIC_POLY.centroid[2] < -0.05
    off_diagonal = ASYMMETRIC_POLY.inertia[np.triu_indices(3, 1)]
    assert np.all(np.abs(off_diagonal) > 3e-4 * np.trace(ASYMMETRIC_POLY.inertia))


def test_contains_agrees_with_volume_and_centroid_by_monte_carlo():
    rng = np.random.default_rng(7)
    lo, hi = -np.array([0.7, 1.1, 0.9]), np.array([1.3, 0.8, 0.6])
    points = lo + (hi - lo) * rng.random((400_000, 3))
    inside = ASYMMETRIC_POLY.contains(points)
    box = np.prod(hi - lo)
    fraction = inside.mean()
    sigma = box * math.sqrt(fraction * (1 - fraction) / len(points))
    assert abs(box * fraction - ASYMMETRIC_POLY.volume) < 5 * sigma
    centroid = points[inside].mean(axis=0)
    spread = points[inside].std(axis=0) / math.sqrt(inside.sum())
    assert np.all(np.abs(centroid - ASYMMETRIC_POLY.centroid) < 5 * spread)


def test_principal_frame_is_a_proper_rotation_diagonalising_inertia():
    for shape in (ASYMMETRIC_POLY, Superquadric(1.0, 2.0, 3.0, 4, 2)):
        axes, moments = shape.principal_axes, shape.principal_moments
        assert np.all(np.diff(moments) >= 0)
        assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(axes @ np.diag(moments) @ axes.T, shape.inertia, atol=1e-12)
        np.testing.assert_allclose(quaternion_to_matrix(shape.principal_quaternion), axes, atol=1e-12)


def _dense_surface_distances(params, center, count=400_000, seed=3):
    rng = np.random.default_rng(seed)
    signs = massprops.OCTANT_SIGNS[rng.integers(0, 8, count)]
    s, t = rng.random(count), rng.random(count)
    points = np.concatenate([surface_points(params, sg, s[m], t[m]) for sg, m in _octant_masks(signs)])
    return np.linalg.norm(points - center, axis=1)


def _octant_masks(signs):
    for octant in massprops.OCTANT_SIGNS:
        yield octant, np.all(signs == octant, axis=1)


def test_bounding_radius_exact_cases():
    margin = 1 + 2 * BOUNDING_RADIUS_MARGIN
    assert 0.7 <= Superquadric(0.7, 0.7, 0.7, 2, 2).bounding_radius <= 0.7 * margin
    assert 3.0 <= Superquadric(3.0, 2.0, 1.0, 2, 2).bounding_radius <= 3.0 * margin
    corner = math.sqrt(3) * 3 ** (-1 / 10)  # x = y = z on |x|^10 + |y|^10 + |z|^10 = 1
    assert corner <= Superquadric(1, 1, 1, 10, 10).bounding_radius <= corner * margin


@pytest.mark.parametrize(
    "shape", [ASYMMETRIC_POLY, Superquadric(1.0, 0.4, 2.0, 10, 3), PolySuperquadric((1, 1, 1), (0.3, 0.5, 2), 8, 10)]
)
def test_bounding_radius_bounds_the_surface_tightly(shape):
    params, center = shape.params(), shape.centroid
    distances = _dense_surface_distances(params, center)
    assert distances.max() <= shape.bounding_radius
    # An independent bounded optimiser started from the best octant samples.
    best = 0.0
    for signs in massprops.OCTANT_SIGNS:
        def negative(st, signs=signs):
            return -np.linalg.norm(surface_points(params, signs, st[0], st[1]) - center)
        grid = np.linspace(0.0, 1.0, 41)
        for start in sorted(((s, t) for s in grid for t in grid), key=negative)[:2]:
            result = optimize.minimize(negative, start, method="Powell", bounds=[(0, 1), (0, 1)],
                                       options={"xtol": 1e-14, "ftol": 1e-15, "maxiter": 4000})
            best = max(best, -result.fun)
    assert best <= shape.bounding_radius <= best * (1 + 2 * BOUNDING_RADIUS_MARGIN)


def test_surface_points_lie_on_the_surface():
    rng = np.random.default_rng(1)
    params = ASYMMETRIC_POLY.params()
    for signs in massprops.OCTANT_SIGNS:
        points = surface_points(params, signs, rng.random(50), rng.random(50))
        x, y, z = points.T
        a = np.where(x >= 0, params[0], params[1])
        b = np.where(y >= 0, params[2], params[3])
        c = np.where(z >= 0, params[4], params[5])
        f = (np.abs(x / a) ** 5 + np.abs(y / b) ** 5) ** (3 / 5) + np.abs(z / c) ** 3 - 1
        np.testing.assert_allclose(f, 0.0, atol=1e-13)


def test_scaled_to_equal_volume_diameter():
    for shape in (ASYMMETRIC_POLY, Superquadric(1.0, 2.0, 3.0, 4, 2)):
        scaled = shape.scaled_to_equal_volume_diameter(0.005)
        assert 2 * scaled.equal_volume_radius == pytest.approx(0.005, rel=1e-13)
        assert (scaled.n1, scaled.n2) == (shape.n1, shape.n2)
        ratio = scaled.params()[:6] / shape.params()[:6]
        np.testing.assert_allclose(ratio, ratio[0], rtol=1e-14)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_invalid_sizes_raise(bad):
    with pytest.raises(ValueError, match="finite length"):
        Superquadric(bad, 1, 1, 2, 2)
    with pytest.raises(ValueError, match="finite length"):
        PolySuperquadric(plus=(1, 1, 1), minus=(1, bad, 1), n1=2, n2=2)


@pytest.mark.parametrize("bad", [MIN_BLOCKINESS - 0.1, MAX_BLOCKINESS + 0.1, math.nan])
def test_invalid_blockiness_raises(bad):
    with pytest.raises(ValueError, match="blockiness"):
        Superquadric(1, 1, 1, bad, 2)
    with pytest.raises(ValueError, match="blockiness"):
        PolySuperquadric(plus=(1, 1, 1), minus=(1, 1, 1), n1=2, n2=bad)
    with pytest.raises(ValueError, match="3 semi-axes"):
        PolySuperquadric(plus=(1, 1), minus=(1, 1, 1), n1=2, n2=2)


def test_params_order_and_immutability():
    poly = PolySuperquadric(plus=(1, 2, 3), minus=(4, 5, 6), n1=7, n2=8)
    np.testing.assert_array_equal(poly.params(), [1, 4, 2, 5, 3, 6, 7, 8])
    np.testing.assert_array_equal(poly.box_lo, [-4, -5, -6])
    np.testing.assert_array_equal(poly.box_hi, [1, 2, 3])
    with pytest.raises(dataclasses.FrozenInstanceError):
        poly.n1 = 3.0
    with pytest.raises(ValueError):
        poly.inertia[0, 0] = 1.0
    (element,) = poly.elements
    assert element.shape is poly and element.offset == (0, 0, 0) and element.orientation == (1, 0, 0, 0)
