"""Shape-function kernels against finite differences, closed forms and invariants."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from pardem.shapes import kernels as K

EXPONENTS = (2.0, 2.5, 3.0, 4.0, 6.0, 8.0, 10.0)
EXPONENT_PAIRS = list(itertools.product(EXPONENTS, EXPONENTS))
INTEGER_PAIRS = list(itertools.product((2.0, 3.0, 4.0, 6.0, 8.0, 10.0), repeat=2))
AXES_PLAIN = (1.0, 1.0, 0.7, 0.7, 1.4, 1.4)
AXES_POLY = (1.0, 0.3, 0.6, 1.5, 2.0, 0.4)  # r+ and r- differ up to 5x


def params(axes, n1, n2):
    return np.array([*axes, n1, n2], dtype=np.float64)


def reference_f(p, x, y, z):
    """Seed Eq. 1 with octant semi-axes, written out independently of the kernels."""
    a = p[0] if x >= 0 else p[1]
    b = p[2] if y >= 0 else p[3]
    c = p[4] if z >= 0 else p[5]
    n1, n2 = p[6], p[7]
    return (abs(x / a) ** n2 + abs(y / b) ** n2) ** (n1 / n2) + abs(z / c) ** n1 - 1.0


def surface_points(p, eta, omega):
    """Parametric (poly-)superquadric surface: F = 0 exactly in real arithmetic."""
    n1, n2 = p[6], p[7]
    ce, se, cw, sw = np.cos(eta), np.sin(eta), np.cos(omega), np.sin(omega)
    ux = np.sign(cw) * np.abs(ce) ** (2 / n1) * np.abs(cw) ** (2 / n2)
    uy = np.sign(sw) * np.abs(ce) ** (2 / n1) * np.abs(sw) ** (2 / n2)
    uz = np.sign(se) * np.abs(se) ** (2 / n1)
    return np.stack(
        [np.where(ux >= 0, p[0], p[1]) * ux, np.where(uy >= 0, p[2], p[3]) * uy, np.where(uz >= 0, p[4], p[5]) * uz],
        axis=-1,
    )


def points_off_planes(p, rng, count):
    """Random points in 1.3x the octant box, at least 5 % of a semi-axis from each plane."""
    s = rng.uniform(0.05, 1.3, (count, 3)) * rng.choice([-1.0, 1.0], (count, 3))
    r = np.where(s >= 0, p[[0, 2, 4]], p[[1, 3, 5]])
    return s * r


def grad_hess(kernel, p, point):
    g = np.zeros(3)
    h = np.zeros((3, 3))
    value = kernel(p, point[0], point[1], point[2], g, h)
    return value, g, h


def central_gradient(function, point, step):
    g = np.zeros(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = step
        g[i] = (function(point + e) - function(point - e)) / (2 * step)
    return g


def central_jacobian(vector_function, point, step):
    jac = np.zeros((3, 3))
    for i in range(3):
        e = np.zeros(3)
        e[i] = step
        jac[:, i] = (vector_function(point + e) - vector_function(point - e)) / (2 * step)
    return jac


def f_of(p):
    return lambda q: K.shape_function(p, q[0], q[1], q[2])


def grad_f_of(p):
    def grad(q):
        g = np.zeros(3)
        K.shape_function_grad(p, q[0], q[1], q[2], g)
        return g

    return grad


def g_of(p):
    return lambda q: grad_hess(K.distance_function_grad_hess, p, q)[0]


def grad_g_of(p):
    return lambda q: grad_hess(K.distance_function_grad_hess, p, q)[1]


@pytest.mark.parametrize("axes", [AXES_PLAIN, AXES_POLY], ids=["plain", "poly"])
@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS)
def test_shape_function_derivatives_match_finite_differences(axes, n1, n2):
    p = params(axes, n1, n2)
    rng = np.random.default_rng(int(10 * n1 + n2))
    step = 1e-6
    for point in points_off_planes(p, rng, 8):
        value, g, h = grad_hess(K.shape_function_grad_hess, p, point)
        g_only = np.zeros(3)
        assert K.shape_function_grad(p, *point, g_only) == pytest.approx(value, rel=1e-14, abs=1e-14)
        assert K.shape_function(p, *point) == pytest.approx(reference_f(p, *point), rel=1e-12, abs=1e-14)
        assert value == pytest.approx(reference_f(p, *point), rel=1e-12, abs=1e-14)
        np.testing.assert_allclose(g_only, g, rtol=1e-14, atol=1e-14 * np.abs(g).max())
        np.testing.assert_allclose(g, central_gradient(f_of(p), point, step), rtol=0, atol=1e-6 * (1 + np.abs(g).max()))
        np.testing.assert_allclose(h, h.T, rtol=0, atol=0)
        np.testing.assert_allclose(
            h, central_jacobian(grad_f_of(p), point, step), rtol=0, atol=1e-6 * (1 + np.abs(h).max())
        )


@pytest.mark.parametrize("axes", [AXES_PLAIN, AXES_POLY], ids=["plain", "poly"])
@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS)
def test_distance_function_derivatives_match_finite_differences(axes, n1, n2):
    p = params(axes, n1, n2)
    rng = np.random.default_rng(int(7 * n1 + n2))
    step = 1e-6
    for point in points_off_planes(p, rng, 6):
        value, g, h = grad_hess(K.distance_function_grad_hess, p, point)
        assert value == pytest.approx((reference_f(p, *point) + 1.0) ** (1.0 / n1) - 1.0, rel=1e-12, abs=1e-14)
        np.testing.assert_allclose(g, central_gradient(g_of(p), point, step), rtol=0, atol=1e-7 * (1 + np.abs(g).max()))
        np.testing.assert_allclose(h, h.T, rtol=0, atol=1e-15 * np.abs(h).max())
        np.testing.assert_allclose(
            h, central_jacobian(grad_g_of(p), point, step), rtol=0, atol=1e-6 * (1 + np.abs(h).max())
        )


@pytest.mark.parametrize("axes", [AXES_PLAIN, AXES_POLY], ids=["plain", "poly"])
@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS)
def test_euler_identities_of_homogeneous_functions(axes, n1, n2):
    """Within an octant F + 1 is homogeneous of degree n1 and G + 1 of degree 1 in x:
    x . grad F = n1 (F + 1), H_F x = (n1 - 1) grad F, x . grad G = G + 1, H_G x = 0."""
    p = params(axes, n1, n2)
    rng = np.random.default_rng(int(3 * n1 + n2))
    for point in points_off_planes(p, rng, 10):
        value, g, h = grad_hess(K.shape_function_grad_hess, p, point)
        assert point @ g == pytest.approx(n1 * (value + 1.0), rel=1e-12)
        np.testing.assert_allclose(h @ point, (n1 - 1.0) * g, rtol=0, atol=1e-12 * np.abs(h).max() * np.abs(point).max())
        value, g, h = grad_hess(K.distance_function_grad_hess, p, point)
        assert point @ g == pytest.approx(value + 1.0, rel=1e-12)
        # H_G is O(1 / (r (G + 1))) but small on flat faces: measure the error on that scale
        natural = np.abs(point).max() / (min(axes) * (value + 1.0))
        np.testing.assert_allclose(h @ point, 0.0, atol=1e-13 * natural)


@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS)
def test_continuity_across_octant_planes(n1, n2):
    p = params(AXES_POLY, n1, n2)
    rng = np.random.default_rng(int(5 * n1 + n2))
    for point in points_off_planes(p, rng, 6):
        for axis in range(3):
            values, grads = [], []
            for offset in (1e-7, 0.0, -0.0, -1e-7):
                q = point.copy()
                q[axis] = offset
                value, g, _ = grad_hess(K.shape_function_grad_hess, p, q)
                values.append(value)
                grads.append(g)
            scale = 1.0 + np.abs(grads[1]).max()
            np.testing.assert_allclose(values, values[1], rtol=0, atol=1e-12 * (1 + abs(values[1])))
            # grad F is C0 across the plane: over 2e-7 it changes by O(1e-7 / r^2) or less
            for g in grads:
                np.testing.assert_allclose(g, grads[1], rtol=0, atol=1e-5 * scale)
            assert grads[1][axis] == 0.0


def special_points():
    """Origin, axes, coordinate planes (signed zeros), underflowing and large coordinates."""
    points = [(0.0, 0.0, 0.0), (-0.0, -0.0, -0.0)]
    for t in (1e-300, 1e-40, 1e-7, 0.5, 1.0, 30.0):
        for sign in (1.0, -1.0):
            v = sign * t
            points += [(v, 0.0, 0.0), (0.0, v, 0.0), (0.0, 0.0, v)]
            points += [(v, 0.6, 0.0), (0.6, 0.0, v), (0.0, v, -0.6), (v, -0.0, 0.4), (-0.0, 0.3, v)]
            points += [(v, 1e-35 * v, 0.0), (0.8, v, v * 1e-30)]
    return np.array(points)


@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS + [(20.0, 20.0), (20.0, 2.0), (2.0, 20.0)])
def test_finite_everywhere_including_origin_axes_and_planes(n1, n2):
    for axes in (AXES_PLAIN, AXES_POLY):
        p = params(axes, n1, n2)
        for point in special_points():
            for kernel in (K.shape_function_grad_hess, K.distance_function_grad_hess):
                value, g, h = grad_hess(kernel, p, point)
                assert np.isfinite(value) and np.all(np.isfinite(g)) and np.all(np.isfinite(h)), (kernel, point)
            g_only = np.zeros(3)
            assert np.isfinite(K.shape_function_grad(p, *point, g_only)) and np.all(np.isfinite(g_only))
            assert np.isfinite(K.shape_function(p, *point))


@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS)
def test_values_on_axes_and_at_origin_match_closed_forms(n1, n2):
    p = params(AXES_POLY, n1, n2)
    value, g, h = grad_hess(K.shape_function_grad_hess, p, np.zeros(3))
    assert value == -1.0 and K.shape_function(p, 0.0, 0.0, 0.0) == -1.0
    np.testing.assert_array_equal(g, 0.0)
    # along each axis F = T^n1 - 1 (T = |t|/r): F', F'' follow in closed form
    for axis, (r_plus, r_minus) in enumerate(((1.0, 0.3), (0.6, 1.5), (2.0, 0.4))):
        for t in (0.37, -0.37, 1.2, -1.2):
            q = np.zeros(3)
            q[axis] = t
            r = r_plus if t >= 0 else r_minus
            T = abs(t) / r
            value, g, h = grad_hess(K.shape_function_grad_hess, p, q)
            assert value == pytest.approx(T**n1 - 1.0, rel=1e-13, abs=1e-15)
            assert g[axis] == pytest.approx(math.copysign(n1 * T ** (n1 - 1) / r, t), rel=1e-13)
            assert h[axis, axis] == pytest.approx(n1 * (n1 - 1) * T ** (n1 - 2) / r**2, rel=1e-13)
            np.testing.assert_array_equal(np.delete(g, axis), 0.0)
    # on the z axis the in-plane curvature vanishes for n1 > 2 and is 2/a^2 for n1 = n2 = 2
    _, _, h = grad_hess(K.shape_function_grad_hess, p, np.array([0.0, 0.0, 0.5]))
    assert h[0, 1] == 0.0 and h[2, 2] == pytest.approx(n1 * (n1 - 1) * 0.25 ** (n1 - 2) / 4.0, rel=1e-13)
    if n1 > 2:
        np.testing.assert_array_equal(h[:2, :2], 0.0)
    elif n2 == 2:
        np.testing.assert_allclose(h[:2, :2], np.diag([2.0, 2.0 / 0.6**2]), rtol=1e-14)


def test_sphere_values_are_exact():
    p = params((0.8,) * 6, 2.0, 2.0)
    q = np.array([0.3, -0.2, 0.5])
    value, g, h = grad_hess(K.shape_function_grad_hess, p, q)
    assert value == pytest.approx(q @ q / 0.64 - 1.0, rel=1e-15)
    np.testing.assert_allclose(g, 2 * q / 0.64, rtol=1e-15)
    np.testing.assert_allclose(h, 2 * np.eye(3) / 0.64, rtol=1e-15)
    value, g, h = grad_hess(K.distance_function_grad_hess, p, q)
    radius = np.linalg.norm(q) / 0.8
    assert value == pytest.approx(radius - 1.0, rel=1e-15)
    np.testing.assert_allclose(g, q / np.linalg.norm(q) / 0.8, rtol=1e-15)
    unit = q / np.linalg.norm(q)
    np.testing.assert_allclose(h, (np.eye(3) - np.outer(unit, unit)) / (0.8 * np.linalg.norm(q)), atol=1e-15)
    value, g, h = grad_hess(K.distance_function_grad_hess, p, np.zeros(3))
    assert value == -1.0
    np.testing.assert_array_equal(g, 0.0)
    np.testing.assert_array_equal(h, 0.0)


@pytest.mark.parametrize("axes", [AXES_PLAIN, AXES_POLY], ids=["plain", "poly"])
@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS)
def test_surface_points_have_zero_f_and_g(axes, n1, n2):
    p = params(axes, n1, n2)
    rng = np.random.default_rng(int(11 * n1 + n2))
    for point in surface_points(p, rng.uniform(-np.pi / 2, np.pi / 2, 40), rng.uniform(-np.pi, np.pi, 40)):
        assert abs(K.shape_function(p, *point)) < 1e-12
        value, _, _ = grad_hess(K.distance_function_grad_hess, p, point)
        assert abs(value) < 1e-12
    assert K.shape_function(p, 0.0, 0.0, 0.0) < 0.0


@settings(max_examples=60, deadline=None)
@given(
    n1=st.sampled_from(EXPONENTS),
    n2=st.sampled_from(EXPONENTS),
    # subnormal components lose relative precision when scaled, breaking the 1e-12 check
    direction=st.tuples(*[st.floats(-1, 1, allow_subnormal=False) for _ in range(3)]).filter(
        lambda d: max(map(abs, d)) > 0.05),
    scale=st.floats(1e-3, 1e3),
)
@example(n1=8.0, n2=2.0, direction=(0.0, 2.0538515182038453e-55, 0.375), scale=2.0)
def test_distance_function_is_homogeneous_of_degree_one(n1, n2, direction, scale):
    p = params(AXES_POLY, n1, n2)
    q = np.array(direction)
    value, g, h = grad_hess(K.distance_function_grad_hess, p, q)
    value_s, g_s, h_s = grad_hess(K.distance_function_grad_hess, p, scale * q)
    assert value_s + 1.0 == pytest.approx(scale * (value + 1.0), rel=1e-13)
    np.testing.assert_allclose(g_s, g, rtol=0, atol=1e-13 * np.abs(g).max())
    # the floor: a Hessian can be all subnormal (tiny components raised to n - 2), where
    # a double keeps only a few digits (hypothesis found max |h| = 3.6e-321)
    np.testing.assert_allclose(h_s * scale, h, rtol=0,
                               atol=1e-12 * np.abs(h).max() + 1e-300)


def test_distance_gradient_stays_order_one_where_f_gradient_explodes():
    p = params(AXES_PLAIN, 10.0, 10.0)
    q = np.array([1.5, 1.05, 2.1])  # 1.5x the corner of the box
    _, g_f, _ = grad_hess(K.shape_function_grad_hess, p, q)
    value, g_g, _ = grad_hess(K.distance_function_grad_hess, p, q)
    assert np.linalg.norm(g_f) > 500.0
    # Euler (x . grad G = G + 1) bounds it below; G + 1 is the gauge of a convex body that
    # contains the ball of radius min r, so it is (1 / min r)-Lipschitz
    assert (value + 1.0) / np.linalg.norm(q) <= np.linalg.norm(g_g) <= 1.0 / 0.7


@pytest.mark.parametrize("n1,n2", INTEGER_PAIRS)
def test_integer_fast_path_equals_general_path(n1, n2):
    rng = np.random.default_rng(int(13 * n1 + n2))
    for axes in (AXES_PLAIN, AXES_POLY):
        p = params(axes, n1, n2)
        points = np.vstack([points_off_planes(p, rng, 10), special_points()[2:40:3]])
        for point in points:
            fast = K._shape_function(p, *point, True)
            general = K._shape_function(p, *point, False)
            assert fast == pytest.approx(general, rel=1e-13, abs=1e-15)
            for kernel in (K._shape_function_grad_hess, K._distance_function_grad_hess):
                out = []
                for use_int in (True, False):
                    g, h = np.zeros(3), np.zeros((3, 3))
                    out.append((kernel(p, *point, g, h, use_int), g, h))
                (vf, gf, hf), (vg, gg, hg) = out
                assert vf == pytest.approx(vg, rel=1e-13, abs=1e-15)
                np.testing.assert_allclose(gf, gg, rtol=0, atol=1e-13 * np.abs(gg).max())
                np.testing.assert_allclose(hf, hg, rtol=0, atol=1e-13 * np.abs(hg).max())
            g_fast, g_general = np.zeros(3), np.zeros(3)
            K._shape_function_grad(p, *point, g_fast, True)
            K._shape_function_grad(p, *point, g_general, False)
            np.testing.assert_allclose(g_fast, g_general, rtol=0, atol=1e-13 * np.abs(g_general).max())


@pytest.mark.parametrize("n", EXPONENTS + (3.5,))
@pytest.mark.parametrize("use_int", [True, False], ids=["int", "pow"])
def test_separable_path_equals_nested_path(n, use_int):
    """n1 == n2 takes the separable kernels; the nested ones (n1 != n2) must agree there."""
    rng = np.random.default_rng(int(10 * n) + use_int)
    scaled = np.vstack([rng.uniform(0.0, 1.5, (40, 3)), np.abs(special_points()[::3])])
    for X, Y, Z in scaled:
        value_s = K._separable_value(X, Y, Z, n, use_int)
        assert value_s == pytest.approx(K._nested_value(X, Y, Z, n, n, use_int), rel=1e-13, abs=1e-15)
        gs, gn = np.zeros(3), np.zeros(3)
        assert K._separable_grad(X, Y, Z, n, use_int, gs) == pytest.approx(value_s, rel=1e-13, abs=1e-15)
        K._nested_grad(X, Y, Z, n, n, use_int, gn)
        np.testing.assert_allclose(gs, gn, rtol=0, atol=1e-13 * max(np.abs(gn).max(), 1.0))
        hs, hn = np.zeros((3, 3)), np.zeros((3, 3))
        assert K._separable_grad_hess(X, Y, Z, n, use_int, gs, hs) == pytest.approx(value_s, rel=1e-13, abs=1e-15)
        K._nested_grad_hess(X, Y, Z, n, n, use_int, gn, hn)
        np.testing.assert_allclose(gs, gn, rtol=0, atol=1e-13 * max(np.abs(gn).max(), 1.0))
        np.testing.assert_allclose(hs, hn, rtol=0, atol=1e-12 * max(np.abs(hn).max(), 1.0))


def support(p, d):
    out = np.zeros(3)
    K.support_point(p, d[0], d[1], d[2], out)
    return out


@settings(max_examples=80, deadline=None)
@given(
    n1=st.sampled_from(EXPONENTS),
    n2=st.sampled_from(EXPONENTS),
    poly=st.booleans(),
    direction=st.tuples(*[st.floats(-1, 1) for _ in range(3)]).filter(lambda d: max(map(abs, d)) > 1e-3),
    magnitude=st.floats(1e-6, 1e6),
)
def test_support_point_maximises_projection(n1, n2, poly, direction, magnitude):
    p = params(AXES_POLY if poly else AXES_PLAIN, n1, n2)
    d = magnitude * np.array(direction)
    x = support(p, d)
    assert abs(K.shape_function(p, *x)) < 1e-10
    g = np.zeros(3)
    K.shape_function_grad(p, *x, g)
    unit_d, unit_g = d / np.linalg.norm(d), g / np.linalg.norm(g)
    np.testing.assert_allclose(unit_g, unit_d, atol=1e-9)  # grad F parallel to d (Lagrange)
    rng = np.random.default_rng(0)
    others = surface_points(p, rng.uniform(-np.pi / 2, np.pi / 2, 2000), rng.uniform(-np.pi, np.pi, 2000))
    assert np.all(others @ d <= x @ d * (1 + 1e-12) + 1e-300)


@pytest.mark.parametrize("n", EXPONENTS)
def test_support_point_matches_superellipsoid_closed_form(n):
    p = params(AXES_PLAIN, n, n)
    semi = np.array([1.0, 0.7, 1.4])
    rng = np.random.default_rng(int(n * 10))
    for d in rng.normal(size=(20, 3)):
        weights = np.abs(semi * d)
        expected = semi * np.sign(d) * weights ** (1 / (n - 1)) / np.sum(weights ** (n / (n - 1))) ** (1 / n)
        np.testing.assert_allclose(support(p, d), expected, rtol=1e-13, atol=1e-15)


def test_support_point_of_sphere_is_exact():
    p = params((0.9,) * 6, 2.0, 2.0)
    rng = np.random.default_rng(3)
    for d in rng.normal(size=(50, 3)):
        np.testing.assert_allclose(support(p, d), 0.9 * d / np.linalg.norm(d), rtol=1e-14, atol=1e-16)


@pytest.mark.parametrize("n1,n2", [(2.0, 2.0), (4.0, 2.5), (2.5, 8.0), (10.0, 10.0)])
def test_support_point_with_zero_components(n1, n2):
    p = params(AXES_POLY, n1, n2)
    np.testing.assert_array_equal(support(p, [1.0, 0.0, 0.0]), [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(support(p, [-2.0, 0.0, 0.0]), [-0.3, 0.0, 0.0])
    np.testing.assert_array_equal(support(p, [0.0, -1.0, 0.0]), [0.0, -1.5, 0.0])
    np.testing.assert_array_equal(support(p, [0.0, 0.0, -5.0]), [0.0, 0.0, -0.4])
    np.testing.assert_array_equal(support(p, [0.0, 0.0, 0.0]), [1.0, 0.0, 0.0])
    for d in ([0.0, 1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0], [1e-300, 0.0, 1.0]):
        x = support(p, d)
        assert abs(K.shape_function(p, *x)) < 1e-12
        assert np.all(x[np.array(d) == 0.0] == 0.0)
        assert np.all(np.sign(x[np.array(d) != 0.0]) == np.sign(np.array(d)[np.array(d) != 0.0]))


@pytest.mark.parametrize("n1,n2", EXPONENT_PAIRS)
@pytest.mark.parametrize("poly", [False, True])
def test_support_bound_lies_between_the_support_function_and_the_box(n1, n2, poly):
    p = params(AXES_POLY if poly else AXES_PLAIN, n1, n2)
    rng = np.random.default_rng(int(10 * n1 + n2))
    samples = surface_points(p, rng.uniform(-np.pi / 2, np.pi / 2, 3000), rng.uniform(-np.pi, np.pi, 3000))
    worst = 0.0
    for d in rng.normal(size=(300, 3)) * 10.0 ** rng.uniform(-3, 3, size=(300, 1)):
        bound = K.support_bound(p, *d)
        exact = support(p, d) @ d
        box = sum(np.where(d >= 0, p[[0, 2, 4]], p[[1, 3, 5]]) * np.abs(d))
        assert bound >= exact * (1 - 1e-13)
        assert bound >= np.max(samples @ d) * (1 - 1e-13)  # independent of support_point
        assert bound <= box * (1 + 1e-13)
        worst = max(worst, bound / exact - 1.0)
    if n1 == n2 == 2.0:
        assert worst < 1e-13  # ellipsoids: exact
    else:
        assert worst < (0.033 if n1 == n2 == 4.0 else 0.097)  # the documented 3.2 % and 9.6 %
    # faces, edges and corners of the box: the non-zero |a_i d_i| equal, the bound exact
    for d in ([1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 0.5]):
        d = np.array(d)
        assert K.support_bound(p, *d) == pytest.approx(support(p, d) @ d, rel=1e-14)
    if n1 == n2 and n1 in (2.0, 4.0, 8.0):  # exponents the bound does not round up
        a = np.where(np.ones(3) > 0, p[[0, 2, 4]], 0)
        corner = 1.0 / a  # a_i d_i = 1 for every i
        assert K.support_bound(p, *corner) == pytest.approx(support(p, corner) @ corner, rel=1e-13)


def test_support_bound_for_n4_is_within_3_2_percent_everywhere():
    """The worst case of sqrt(l1 l2) against the 4/3-norm, over a fine grid of directions
    in the positive octant (the bound and the norm depend on |d| only)."""
    p = params((1.0,) * 6, 4.0, 4.0)
    u = np.linspace(0.0, np.pi / 2, 121)
    worst = 0.0
    for eta in u:
        for omega in u:
            d = np.array([np.cos(eta) * np.cos(omega), np.cos(eta) * np.sin(omega), np.sin(eta)])
            exact = np.sum(d ** (4 / 3)) ** 0.75
            worst = max(worst, K.support_bound(p, *d) / exact - 1.0)
    assert 0.030 < worst < 0.032
