"""Numba kernels for the shape function of one (poly-)superquadric element.

Element parameters ``p`` (float64[8]) are ``[r_x+, r_x-, r_y+, r_y-, r_z+, r_z-, n1, n2]``
(docs/internals.md). In the element's own frame the octant of (x, y, z) picks the
semi-axes a, b, c, and (seed Eq. 1, poly-superquadric Eqs. 3-11)

    F(x, y, z) = (|x/a|^n2 + |y/b|^n2)^(n1/n2) + |z/c|^n1 - 1,

which is one smooth surface for n1, n2 >= 2. All kernels work on the scaled,
non-negative coordinates X = |x|/a, Y = |y|/b, Z = |z|/c and the homogeneous part
h(X, Y, Z) = F + 1 (degree n1). The in-plane pair (X, Y) is divided by m = max(X, Y)
before any power is taken, so the nested factor u^(n1/n2 - 1), u = X^n2 + Y^n2, is only
ever evaluated for u in [1, 2]: no 0 * inf or 0 / 0 on axes, planes or the origin.

Supported exponents: n1, n2 >= 2 (tested 2..10; larger n works until |x/a|^n1
overflows, at |x/a| ~ 10^(300/n1)). When an exponent is an integer (``e == floor(e)``)
its power is computed by repeated squaring instead of pow (a branch inside each kernel;
see benchmarks/bench_kernels.py for the measured saving). The private ``_``-prefixed
kernels take ``use_int`` so tests and benchmarks can force the general pow path.
With n1 == n2 (most particles) h = X^n + Y^n + Z^n is separable: the ``_separable_*``
kernels skip the in-plane scaling and nested power (Hessian diagonal); the ``_nested_*``
kernels serve n1 != n2. The small kernels are ``inline="always"``: as separate calls
their argument passing cost several times the separable arithmetic.
"""
from __future__ import annotations

import math

from pardem.jit import kernel, select


_MAX_INT_EXPONENT = 64.0


@kernel(inline="always")
def _int_power(t, n):
    """t**n for an integer n >= 0 by binary exponentiation (no exp/log)."""
    result = 1.0
    while n > 0:
        if n & 1:
            result *= t
        t *= t
        n >>= 1
    return result


@kernel(inline="always")
def _power(t, e, use_int):
    """t**e for t >= 0; by multiplication when e is a small non-negative integer."""
    if use_int and e == math.floor(e) and 0.0 <= e <= _MAX_INT_EXPONENT:
        return _int_power(t, int(e))
    return t**e


@kernel(inline="always")
def _octant_axis(coordinate, r_plus, r_minus):
    """Semi-axis of a poly-superquadric octant (seed Eqs. 3-11): r+ for coordinate >= 0."""
    return r_plus if coordinate >= 0.0 else r_minus


@kernel
def _scaled_plane(X, Y, n2, use_int):
    """Split (X, Y) >= 0 into m = max(X, Y) and (tx, ty) = (X, Y) / m.

    Returns (m, tx, ty, tx^(n2-2), ty^(n2-2)); one pow, since one of tx, ty is 1.
    On the z axis (m == 0) it returns the diagonal direction tx = ty = 1: every
    derivative then carries a factor m^(n1-1) or m^(n1-2) that is 0 for n1 > 2, and
    for n1 == 2 the in-plane Hessian (direction dependent when n2 > 2) takes its
    limit along the diagonals, which is exact for elliptic cross-sections (n2 == 2).
    """
    if X >= Y:
        if X == 0.0:
            return 0.0, 1.0, 1.0, 1.0, 1.0
        ty = Y / X
        return X, 1.0, ty, 1.0, _power(ty, n2 - 2.0, use_int)
    tx = X / Y
    return Y, tx, 1.0, _power(tx, n2 - 2.0, use_int), 1.0


@kernel
def _nested_value(X, Y, Z, n1, n2, use_int):
    """h = (X^n2 + Y^n2)^(n1/n2) + Z^n1 = F + 1 (seed Eq. 1) for X, Y, Z >= 0."""
    m, tx, ty, px, py = _scaled_plane(X, Y, n2, use_int)
    u = px * tx * tx + py * ty * ty
    return _power(m, n1, use_int) * _power(u, n1 / n2, use_int) + _power(Z, n1, use_int)


@kernel
def _nested_grad(X, Y, Z, n1, n2, use_int, dh):
    """h(X, Y, Z) (seed Eq. 1, F + 1) and its gradient in (X, Y, Z) written to dh.

    dh/dX = n1 u^(n1/n2 - 1) X^(n2-1), evaluated as n1 m^(n1-1) u'^(k-1) tx^(n2-1)
    with u' = u / m^n2 in [1, 2] and k = n1/n2; dh/dZ = n1 Z^(n1-1).
    """
    m, tx, ty, px, py = _scaled_plane(X, Y, n2, use_int)
    qx = px * tx
    qy = py * ty
    u = qx * tx + qy * ty
    uk1 = _power(u, n1 / n2 - 1.0, use_int)
    mn1 = _power(m, n1 - 2.0, use_int) * m
    zn1 = _power(Z, n1 - 2.0, use_int) * Z
    dh[0] = n1 * mn1 * uk1 * qx
    dh[1] = n1 * mn1 * uk1 * qy
    dh[2] = n1 * zn1
    return mn1 * m * uk1 * u + zn1 * Z


@kernel
def _nested_grad_hess(X, Y, Z, n1, n2, use_int, dh, d2h):
    """h(X, Y, Z) (seed Eq. 1, F + 1), gradient dh and Hessian d2h in (X, Y, Z).

    With k = n1/n2, u = X^n2 + Y^n2:
      d2h/dX2  = n1 [(k-1) n2 u^(k-2) X^(2n2-2) + (n2-1) u^(k-1) X^(n2-2)],
      d2h/dXdY = n1 (k-1) n2 u^(k-2) X^(n2-1) Y^(n2-1),   d2h/dZ2 = n1 (n1-1) Z^(n1-2),
    each evaluated in the m-scaled form (a common factor m^(n1-2)).
    """
    m, tx, ty, px, py = _scaled_plane(X, Y, n2, use_int)
    k = n1 / n2
    qx = px * tx
    qy = py * ty
    u = qx * tx + qy * ty
    uk1 = _power(u, k - 1.0, use_int)
    uk2 = uk1 / u
    mn2 = _power(m, n1 - 2.0, use_int)
    mn1 = mn2 * m
    zn2 = _power(Z, n1 - 2.0, use_int)
    zn1 = zn2 * Z
    dh[0] = n1 * mn1 * uk1 * qx
    dh[1] = n1 * mn1 * uk1 * qy
    dh[2] = n1 * zn1
    cross = (k - 1.0) * n2 * uk2
    d2h[0, 0] = n1 * mn2 * (cross * qx * qx + (n2 - 1.0) * uk1 * px)
    d2h[1, 1] = n1 * mn2 * (cross * qy * qy + (n2 - 1.0) * uk1 * py)
    # on the z axis the cross term is the mean of the four diagonal limits, i.e. 0
    d2h[0, 1] = n1 * mn2 * cross * qx * qy if m > 0.0 else 0.0
    d2h[1, 0] = d2h[0, 1]
    d2h[2, 2] = n1 * (n1 - 1.0) * zn2
    d2h[0, 2] = 0.0
    d2h[2, 0] = 0.0
    d2h[1, 2] = 0.0
    d2h[2, 1] = 0.0
    return mn1 * m * uk1 * u + zn1 * Z


# n1 == n2 (the common case): h = X^n + Y^n + Z^n is separable, with a diagonal Hessian;
# no nested power and no in-plane scaling (the "separable" kernels below).


@kernel(inline="always")
def _separable_value(X, Y, Z, n, use_int):
    """h = X^n + Y^n + Z^n (seed Eq. 1 with n1 = n2 = n) for X, Y, Z >= 0."""
    return _power(X, n, use_int) + _power(Y, n, use_int) + _power(Z, n, use_int)


@kernel(inline="always")
def _separable_grad(X, Y, Z, n, use_int, dh):
    """h = X^n + Y^n + Z^n and dh = n (X^(n-1), Y^(n-1), Z^(n-1))."""
    xn1 = _power(X, n - 2.0, use_int) * X
    yn1 = _power(Y, n - 2.0, use_int) * Y
    zn1 = _power(Z, n - 2.0, use_int) * Z
    dh[0] = n * xn1
    dh[1] = n * yn1
    dh[2] = n * zn1
    return xn1 * X + yn1 * Y + zn1 * Z


@kernel(inline="always")
def _separable_grad_hess(X, Y, Z, n, use_int, dh, d2h):
    """h = X^n + Y^n + Z^n, its gradient and its (diagonal) Hessian n (n-1) X^(n-2)."""
    xn2 = _power(X, n - 2.0, use_int)
    yn2 = _power(Y, n - 2.0, use_int)
    zn2 = _power(Z, n - 2.0, use_int)
    curvature = n * (n - 1.0)
    dh[0] = n * xn2 * X
    dh[1] = n * yn2 * Y
    dh[2] = n * zn2 * Z
    d2h[0, 0] = curvature * xn2
    d2h[1, 1] = curvature * yn2
    d2h[2, 2] = curvature * zn2
    d2h[0, 1] = 0.0
    d2h[1, 0] = 0.0
    d2h[0, 2] = 0.0
    d2h[2, 0] = 0.0
    d2h[1, 2] = 0.0
    d2h[2, 1] = 0.0
    return (xn2 * X) * X + (yn2 * Y) * Y + (zn2 * Z) * Z


# Plain elements, n1 = n2 = n: F is separable. The reciprocal semi-axes come
# precomputed as one tuple (x+, x-, y+, y-, z+, z-), r+ = r- for a superquadric, an
# octant's picked by the coordinate's sign for a poly-superquadric (seed Eqs. 3-11, as
# _octant_axis), and everything is returned as scalars (the narrow phase's fast path
# keeps them in registers, no arrays).


@kernel(inline="always")
def reciprocal_axes(p):
    """The plain kernels' axes tuple of an element's parameters: 1 / (r+x, r-x, r+y,
    r-y, r+z, r-z)."""
    return (1.0 / p[0], 1.0 / p[1], 1.0 / p[2], 1.0 / p[3], 1.0 / p[4], 1.0 / p[5])


@kernel(inline="always")
def octant_axes(x, y, z, axes):
    """The reciprocal semi-axes (ia, ib, ic) of the octant of own-frame (x, y, z): + for a
    coordinate >= 0, as _octant_axis (selects, not branches: jit.select)."""
    return (select(x >= 0.0, axes[0], axes[1]), select(y >= 0.0, axes[2], axes[3]),
            select(z >= 0.0, axes[4], axes[5]))


@kernel(inline="always")
def plain_separable_grad(x, y, z, axes, n):
    """F = |x ia|^n + |y ib|^n + |z ic|^n - 1 and its gradient, as (F, gx, gy, gz); ia,
    ib, ic the octant's reciprocal semi-axes from `axes` (reciprocal_axes)."""
    ia, ib, ic = octant_axes(x, y, z, axes)
    X = abs(x) * ia
    Y = abs(y) * ib
    Z = abs(z) * ic
    xn1 = _power(X, n - 2.0, True) * X
    yn1 = _power(Y, n - 2.0, True) * Y
    zn1 = _power(Z, n - 2.0, True) * Z
    F = xn1 * X + yn1 * Y + zn1 * Z - 1.0
    return F, n * xn1 * math.copysign(ia, x), n * yn1 * math.copysign(ib, y), n * zn1 * math.copysign(ic, z)


@kernel(inline="always")
def plain_separable_grad_hess(x, y, z, axes, n):
    """F, its gradient and its (diagonal) Hessian as (F, gx, gy, gz, hxx, hyy, hzz), on
    the octant's semi-axes as plain_separable_grad."""
    ia, ib, ic = octant_axes(x, y, z, axes)
    X = abs(x) * ia
    Y = abs(y) * ib
    Z = abs(z) * ic
    xn2 = _power(X, n - 2.0, True)
    yn2 = _power(Y, n - 2.0, True)
    zn2 = _power(Z, n - 2.0, True)
    curvature = n * (n - 1.0)
    F = (xn2 * X) * X + (yn2 * Y) * Y + (zn2 * Z) * Z - 1.0
    return (
        F,
        n * xn2 * X * math.copysign(ia, x),
        n * yn2 * Y * math.copysign(ib, y),
        n * zn2 * Z * math.copysign(ic, z),
        curvature * xn2 * (ia * ia),
        curvature * yn2 * (ib * ib),
        curvature * zn2 * (ic * ic),
    )


@kernel(inline="always")
def _homogeneous_value(X, Y, Z, n1, n2, use_int):
    """h = F + 1 (seed Eq. 1): separable when n1 == n2, nested otherwise."""
    if n1 == n2:
        return _separable_value(X, Y, Z, n1, use_int)
    return _nested_value(X, Y, Z, n1, n2, use_int)


@kernel(inline="always")
def _homogeneous_grad(X, Y, Z, n1, n2, use_int, dh):
    """h = F + 1 and its gradient in (X, Y, Z): separable when n1 == n2, nested otherwise."""
    if n1 == n2:
        return _separable_grad(X, Y, Z, n1, use_int, dh)
    return _nested_grad(X, Y, Z, n1, n2, use_int, dh)


@kernel(inline="always")
def _homogeneous_grad_hess(X, Y, Z, n1, n2, use_int, dh, d2h):
    """h = F + 1, gradient and Hessian in (X, Y, Z): separable when n1 == n2, nested otherwise."""
    if n1 == n2:
        return _separable_grad_hess(X, Y, Z, n1, use_int, dh, d2h)
    return _nested_grad_hess(X, Y, Z, n1, n2, use_int, dh, d2h)


@kernel(inline="always")
def _to_own_frame_derivatives(ex, ey, ez, grad, hess):
    """Chain rule X = |x|/a: d/dx = (sign(x)/a) d/dX, applied in place."""
    grad[0] *= ex
    grad[1] *= ey
    grad[2] *= ez
    hess[0, 0] *= ex * ex
    hess[1, 1] *= ey * ey
    hess[2, 2] *= ez * ez
    hess[0, 1] *= ex * ey
    hess[0, 2] *= ex * ez
    hess[1, 2] *= ey * ez
    hess[1, 0] = hess[0, 1]
    hess[2, 0] = hess[0, 2]
    hess[2, 1] = hess[1, 2]


@kernel(inline="always")
def _shape_function(p, x, y, z, use_int):
    a = _octant_axis(x, p[0], p[1])
    b = _octant_axis(y, p[2], p[3])
    c = _octant_axis(z, p[4], p[5])
    return _homogeneous_value(abs(x) / a, abs(y) / b, abs(z) / c, p[6], p[7], use_int) - 1.0


@kernel(inline="always")
def _shape_function_grad(p, x, y, z, grad, use_int):
    a = _octant_axis(x, p[0], p[1])
    b = _octant_axis(y, p[2], p[3])
    c = _octant_axis(z, p[4], p[5])
    h = _homogeneous_grad(abs(x) / a, abs(y) / b, abs(z) / c, p[6], p[7], use_int, grad)
    grad[0] *= math.copysign(1.0, x) / a
    grad[1] *= math.copysign(1.0, y) / b
    grad[2] *= math.copysign(1.0, z) / c
    return h - 1.0


@kernel(inline="always")
def _shape_function_grad_hess(p, x, y, z, grad, hess, use_int):
    a = _octant_axis(x, p[0], p[1])
    b = _octant_axis(y, p[2], p[3])
    c = _octant_axis(z, p[4], p[5])
    h = _homogeneous_grad_hess(abs(x) / a, abs(y) / b, abs(z) / c, p[6], p[7], use_int, grad, hess)
    _to_own_frame_derivatives(
        math.copysign(1.0, x) / a, math.copysign(1.0, y) / b, math.copysign(1.0, z) / c, grad, hess
    )
    return h - 1.0


@kernel
def _distance_function_grad_hess(p, x, y, z, grad, hess, use_int):
    a = _octant_axis(x, p[0], p[1])
    b = _octant_axis(y, p[2], p[3])
    c = _octant_axis(z, p[4], p[5])
    n1 = p[6]
    X = abs(x) / a
    Y = abs(y) / b
    Z = abs(z) / c
    size = max(X, Y, Z)
    if size == 0.0:
        # G is not differentiable at the centre: report G = -1 and zero derivatives.
        for i in range(3):
            grad[i] = 0.0
            for j in range(3):
                hess[i, j] = 0.0
        return -1.0
    # G + 1 is homogeneous of degree 1: evaluate at the scaled point (max coordinate 1,
    # h in [1, 3]) so nothing under- or overflows, then rescale by size.
    h = _homogeneous_grad_hess(X / size, Y / size, Z / size, n1, p[7], use_int, grad, hess)
    inv_n1 = 1.0 / n1
    radius = h**inv_n1
    d_radius = inv_n1 * radius / h  # d(h^(1/n1))/dh
    curvature = (inv_n1 - 1.0) / h  # second-derivative term of the chain rule
    for i in range(3):
        for j in range(3):
            hess[i, j] = d_radius * (hess[i, j] + curvature * grad[i] * grad[j]) / size
    for i in range(3):
        grad[i] *= d_radius
    _to_own_frame_derivatives(
        math.copysign(1.0, x) / a, math.copysign(1.0, y) / b, math.copysign(1.0, z) / c, grad, hess
    )
    return size * radius - 1.0


@kernel
def shape_function(p, x, y, z):
    """F(x, y, z) of seed Eq. 1 with octant semi-axes (Eqs. 3-11); F < 0 inside."""
    return _shape_function(p, x, y, z, True)


@kernel
def shape_function_grad(p, x, y, z, grad):
    """F (seed Eq. 1) and its gradient, written to grad (float64[3])."""
    return _shape_function_grad(p, x, y, z, grad, True)


@kernel
def shape_function_grad_hess(p, x, y, z, grad, hess):
    """F (seed Eq. 1), its gradient grad (float64[3]) and Hessian hess (float64[3, 3])."""
    return _shape_function_grad_hess(p, x, y, z, grad, hess, True)


@kernel
def distance_function_grad_hess(p, x, y, z, grad, hess):
    """G = (F + 1)^(1/n1) - 1 (physics.md, r = 1) with gradient and Hessian.

    G + 1 is homogeneous of degree 1 in (x/a, y/b, z/c), so |grad G| stays O(1/size)
    for large n where grad F explodes. At the exact centre (not differentiable) it
    returns G = -1 with zero gradient and Hessian.
    """
    return _distance_function_grad_hess(p, x, y, z, grad, hess, True)


@kernel
def _dual_exponent_split(A, B, n):
    """Maximiser of A s + B t on s^n + t^n = 1 (s, t >= 0), by Hoelder's inequality.

    Returns (s, t, P) with s = A^(1/(n-1)) / S^(1/n), S = A^q + B^q, q = n/(n-1), and
    the maximum P = S^(1/q). Requires max(A, B) > 0.
    """
    # (s, t) depend on A/B only and P is linear in (A, B): scale so that S is in [1, 2]
    largest = max(A, B)
    A /= largest
    B /= largest
    root = 1.0 / (n - 1.0)
    sa = A**root
    sb = B**root
    total = A * sa + B * sb
    norm = total ** (-1.0 / n)
    return sa * norm, sb * norm, largest * total * norm


@kernel
def support_point(p, dx, dy, dz, out):
    """Surface point (own frame) maximising d . x, written to out (float64[3]).

    Closed form by Lagrange multipliers on seed Eq. 1: with A = a|d_x|, B = b|d_y|,
    C = c|d_z| (semi-axes of the octant of sign(d), Eqs. 3-11) and X = rho s, Y = rho t,
    s^n2 + t^n2 = 1, the in-plane maximum of A s + B t is P = (A^q2 + B^q2)^(1/q2)
    (q = n/(n-1)), then P rho + C Z is maximised on rho^n1 + Z^n1 = 1 the same way.
    For n1 = n2 = n this is x_i = a_i sign(d_i) |a_i d_i|^(1/(n-1)) /
    (sum_j |a_j d_j|^(n/(n-1)))^(1/n), evaluated so (_equal_exponent_support; within each
    octant a poly-superquadric is a plain one). A zero component of d gives a zero coordinate;
    d = 0 (every point maximises) returns (r_x+, 0, 0).
    """
    a = _octant_axis(dx, p[0], p[1])
    b = _octant_axis(dy, p[2], p[3])
    c = _octant_axis(dz, p[4], p[5])
    n1 = p[6]
    n2 = p[7]
    A = a * abs(dx)
    B = b * abs(dy)
    C = c * abs(dz)
    if max(A, B, C) == 0.0:
        out[0] = p[0]
        out[1] = 0.0
        out[2] = 0.0
        return
    if n1 == n2:
        _equal_exponent_support(A, B, C, a, b, c, n1, dx, dy, dz, out)
        return
    if A == 0.0 and B == 0.0:
        s = 0.0
        t = 0.0
        rho = 0.0
        Z = 1.0
    else:
        s, t, P = _dual_exponent_split(A, B, n2)
        rho, Z, _ = _dual_exponent_split(P, C, n1)
    out[0] = math.copysign(a * rho * s, dx)
    out[1] = math.copysign(b * rho * t, dy)
    out[2] = math.copysign(c * Z, dz)


@kernel(inline="always")
def _equal_exponent_support(A, B, C, a, b, c, n, dx, dy, dz, out):
    """support_point for n1 = n2 = n in one split: x_i = a_i sign(d_i) w_i^(1/(n-1)) /
    S^(1/n), S = sum w_i^(n/(n-1)), with w = (A, B, C) / max (S in [1, 3]). Three pow
    and a root (square roots for n = 2 and 4, no pow for n = 2) instead of the nested
    splits' six pow. Requires max(A, B, C) > 0."""
    largest = max(A, B, C)
    A /= largest
    B /= largest
    C /= largest
    if n == 2.0:
        sa = A
        sb = B
        sc = C
    else:
        root = 1.0 / (n - 1.0)
        sa = A**root
        sb = B**root
        sc = C**root
    total = A * sa + B * sb + C * sc
    if n == 2.0:
        norm = 1.0 / math.sqrt(total)
    elif n == 4.0:
        norm = 1.0 / math.sqrt(math.sqrt(total))
    else:
        norm = total ** (-1.0 / n)
    out[0] = math.copysign(a * sa * norm, dx)
    out[1] = math.copysign(b * sb * norm, dy)
    out[2] = math.copysign(c * sc * norm, dz)


@kernel(inline="always")
def _interpolated_norm(l1, l2, n):
    """Upper bound of the dual norm ||u||_q, q = n/(n-1), from ||u||_1 and ||u||_2,
    without pow.

    Log-convexity of l^p norms in 1/p (Riesz-Thorin; Hoelder's inequality for q in
    [1, 2]): ||u||_q <= ||u||_1^theta ||u||_2^(1-theta) with 1/q = theta + (1-theta)/2,
    theta = (n-2)/n, and the right side grows with theta (||u||_1 >= ||u||_2). So theta
    is rounded up to the next of 0, 1/4, 1/2, 3/4, 7/8 (n = 2, 8/3, 4, 8, 16: square
    roots only) and 1 (the box) beyond. Exact for n = 2, and for those n where the
    non-zero |u_i| are equal.
    """
    if n == 2.0:
        return l2
    if n <= 8.0 / 3.0:
        return math.sqrt(l2 * math.sqrt(l1 * l2))
    if n <= 4.0:
        return math.sqrt(l1 * l2)
    if n <= 8.0:
        return math.sqrt(l1 * math.sqrt(l1 * l2))
    if n <= 16.0:
        return math.sqrt(l1 * math.sqrt(l1 * math.sqrt(l1 * l2)))
    return l1


@kernel
def support_bound(p, dx, dy, dz):
    """An upper bound of the support function h(d) = max_x d . x (own frame), without
    pow; between h(d) and the tight box's a|d_x| + b|d_y| + c|d_z|.

    The exact h(d) (support_point) is the nested dual norm ||(||(A, B)||_q2, C)||_q1 of
    A = a|d_x|, B = b|d_y|, C = c|d_z| (seed Eq. 1, octant semi-axes of Eqs. 3-11); each
    level is bounded by _interpolated_norm (the outer norm grows with each |argument|, so
    bounding the inner one first is valid); for n1 = n2 one three-term bound (tighter
    than nesting two). Exact for ellipsoids and along the face normals (for n1 = n2 = 4
    or 8 also where the non-zero a_i |d_i| are equal). Elsewhere, for n1, n2 in [2, 10], at
    most 3.2 % above h for n1 = n2 = 4, 2.2 % for 8 and 9.6 % at worst (n1 = n2 = 3,
    its exponent rounded up the most; tests/shapes/test_kernels.py).
    """
    A = _octant_axis(dx, p[0], p[1]) * abs(dx)
    B = _octant_axis(dy, p[2], p[3]) * abs(dy)
    C = _octant_axis(dz, p[4], p[5]) * abs(dz)
    n1 = p[6]
    n2 = p[7]
    if n1 == n2:
        return _interpolated_norm(A + B + C, math.sqrt(A * A + B * B + C * C), n1)
    in_plane = _interpolated_norm(A + B, math.sqrt(A * A + B * B), n2)
    return _interpolated_norm(in_plane + C, math.sqrt(in_plane * in_plane + C * C), n1)
