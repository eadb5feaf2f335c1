"""Narrow phase: the midway-point contact of two superquadric elements (seed Eqs. 12-13).

For elements i and j with shape functions F_i, F_j in world coordinates,
F_k(X) = f_k(R_k^T (X - x_k)) (x_k, R_k: the element's world origin and rotation), the
midway point X0 and the multiplier lambda solve (Eq. 12)

    grad F_i(X) + lambda^2 grad F_j(X) = 0,     F_i(X) - F_j(X) = 0,

by Newton on (X, lambda) with the 4x4 system of Eq. 13. The elements touch when
F_i(X0) < 0 (then also F_j(X0) < 0). With n = grad F_i / |grad F_i| (from i towards j)
the surface points are X_i = X0 + gamma n (gamma > 0: leaving i along its outward
normal) and X_j = X0 + tau n (tau < 0: j's outward normal at X0 is -n); each comes from
a 1-D Newton iteration, and the overlap is delta = gamma - tau. The contact point is the
midpoint (X_i + X_j) / 2. A pair that does not touch (X0 outside both) skips the surface
iterations: its overlap is separation_estimate, a negative lower bound of the gap along
n, and its point is X0. The whole solve runs in element i's own frame.

Robustness (docs/physics.md, "Contact detection"):
- Newton runs on G_k = (F_k + 1)^(1/m) - 1 with ONE exponent m shared by both elements
  (m = min(n1_i, n1_j) when max(n1) >= `distance_min_blockiness`, else m = 1, raw F).
  G is a monotone function of F, the same for both, so G_i = G_j iff F_i = F_j and
  grad G_k is parallel to grad F_k: the solution X0 of Eq. 12 and even lambda are
  unchanged, only the iteration is better conditioned (G + 1 is near homogeneous of
  degree one, where grad F explodes as n grows).
- Unknowns scaled by the smaller equal-volume radius s, residual made dimensionless:
  r = (s (grad G_i + lambda^2 grad G_j), G_i - G_j); convergence when max |r| < tol.
- Newton steps capped (|dX| <= STEP_CAP * s, |dlambda| <= LAMBDA_STEP_CAP * lambda),
  then a backtracking line search on |r|^2.
- Near-singular 4x4 systems (flat face on flat face) are re-solved with the position
  block regularised, A + mu I (Levenberg-Marquardt-like).
- Warm start from the previous step's X0 and lambda; a new pair starts from the
  closed-form midway point of the equal-volume spheres, morphed towards the true shapes
  over `morph_steps` intermediate shapes (semi-axes from the sphere radius, blockiness
  from 2, linearly), each solved to the loose MORPH_TOLERANCE.
- Fallback chain, every step reported in the status code (never silently dropped):
  warm start fails -> cold morphed start (STATUS_RETRY_CONVERGED); cold fails -> a second
  cold start with RETRY_EXTRA_MORPH_STEPS more morph shapes and RETRY_ITERATION_FACTOR x
  the iteration cap (STATUS_RETRY_CONVERGED); that fails too -> the last iterate if both
  G < 0 there (STATUS_LAST_ITERATE), else the contact of the two equal-volume spheres
  (STATUS_SPHERE_FALLBACK).
Fast paths: two spheres (n1 = n2 = 2 and six equal semi-axes) are solved analytically;
two plain elements (n1 = n2: superquadrics, and poly-superquadrics with each octant's
semi-axes) run the same iteration on scalars (plain_midway_newton; selected by
is_plain_separable in solve_element_pair).
Integer blockiness uses the repeated-squaring branch inside pardem.shapes.kernels.
"""
from __future__ import annotations

import math

import numpy as np
from numba import typeof, types
from numba.extending import overload

from pardem.jit import allocating, kernel
from pardem.shapes.kernels import (plain_separable_grad, plain_separable_grad_hess, reciprocal_axes,
                                   shape_function_grad, shape_function_grad_hess)
from pardem.contact import defaults
from pardem.dynamics.rotation import quat_multiply
from pardem.shapes.quaternion import quat_to_matrix

STATUS_CONVERGED = 0
STATUS_LAST_ITERATE = 1
STATUS_SPHERE_FALLBACK = 2
STATUS_RETRY_CONVERGED = 3  # a retry converged: cold after a failed warm start, or the finer cold schedule

# Defaults chosen with benchmarks/bench_narrow.py (contact/defaults.py says why).
DEFAULT_TOLERANCE = defaults.NEWTON_TOLERANCE
DEFAULT_MAX_ITERATIONS = defaults.NEWTON_MAX_ITERATIONS
DEFAULT_MORPH_STEPS = defaults.MORPH_STEPS
DEFAULT_DISTANCE_MIN_BLOCKINESS = defaults.DISTANCE_MIN_BLOCKINESS

STEP_CAP = 0.5  # largest Newton step in X, in units of the smaller equal-volume radius
LAMBDA_STEP_CAP = 0.5  # largest relative change of lambda per step (keeps it > 0)
LINE_SEARCH_HALVINGS = 6
MORPH_TOLERANCE = 1e-3  # intermediate morph shapes need only a rough solution
MORPH_MAX_ITERATIONS = 8
SINGULAR_PIVOT = 1e-12  # |pivot| / max |entry| below this: regularise the 4x4 solve
REGULARISATION = 1e-8  # mu / max |entry| of the regularised solve
# a Newton step (scaled) at most this times sqrt(tolerance) leaves a residual of about
# step^2 << tolerance: it is taken without a confirming evaluation (midway_point_newton)
PREDICTED_STEP_FACTOR = 0.1
SURFACE_MAX_ITERATIONS = 60
# The second cold attempt after a failed first one (benchmarks/README.md, stress suite).
RETRY_EXTRA_MORPH_STEPS = 2
RETRY_ITERATION_FACTOR = 2
# spheres_apart: (r_i + r_j)^2 times this still exceeds the rounded square of a distance
# whose rounded root is r_i + r_j or below (a few ulps), so its "apart" is exact
APART_MARGIN = 1.0 + 1e-12
DENSITY_FLOOR = 1e-300  # keeps h^(1/m - 1) finite at an element's exact centre

# rows of the (WORK_ROWS, 3) scratch array: 0 own-frame gradient, 1 previous X, 2/3-5 and
# 6/7-9 gradient/Hessian of i and j, 10-12 j's own-frame Hessian, then these:
RELATIVE_ROT_ROWS = 13  # 13-15: R_i^T R_j
RELATIVE_ORIGIN_ROW = 16  # R_i^T (o_j - o_i)
X_OWN_ROW = 17  # the midway point in i's frame
NORMAL_OWN_ROW = 18
POINT_OWN_ROW = 19
ORIGIN_ROW = 20  # zeros: i's origin in its own frame
IDENTITY_ROWS = 21  # 21-23: i's rotation in its own frame
WORK_ROWS = 24


def make_workspace():
    """Scratch arrays for one solver instance: (work (WORK_ROWS, 3), system (4, 5), morph (2, 8)).

    Allocated once per sweep, so the per-pair code allocates nothing.
    """
    return np.zeros((WORK_ROWS, 3)), np.zeros((4, 5)), np.zeros((2, 8))


# --------------------------------------------------------------------------- poses


@kernel(inline="always")
def element_pose(position, body_quat, elem_offset, elem_quat, body_rot, quat_buf, origin, rot):
    """World origin and rotation of an element: x = position + R_b offset, R = R_b R_e.

    offset is relative to the body's centroid (ShapeTable.elem_offset), so position is
    the centre of mass (docs/internals.md conventions).
    """
    quat_to_matrix(body_quat, body_rot)
    for a in range(3):
        origin[a] = position[a] + body_rot[a, 0] * elem_offset[0] + body_rot[a, 1] * elem_offset[1] + body_rot[a, 2] * elem_offset[2]
    quat_multiply(body_quat, elem_quat, quat_buf)
    quat_to_matrix(quat_buf, rot)


@kernel(inline="always")
def pose_element(body_rot, position, elem_rot, offset, rot_out, origin_out):
    """World rotation R_b R_e and origin x + R_b offset of an element from its body's
    rotation matrix (element_pose without the quaternions)."""
    for r in range(3):
        for c in range(3):
            rot_out[r, c] = (body_rot[r, 0] * elem_rot[0, c] + body_rot[r, 1] * elem_rot[1, c]
                             + body_rot[r, 2] * elem_rot[2, c])
    for d in range(3):
        origin_out[d] = (position[d] + body_rot[d, 0] * offset[0] + body_rot[d, 1] * offset[1]
                         + body_rot[d, 2] * offset[2])


# ------------------------------------------------------------------ shape in world


@kernel(inline="always")
def to_own_frame(origin, rot, X):
    """R^T (X - origin) as a tuple (x, y, z)."""
    dx = X[0] - origin[0]
    dy = X[1] - origin[1]
    dz = X[2] - origin[2]
    return (
        rot[0, 0] * dx + rot[1, 0] * dy + rot[2, 0] * dz,
        rot[0, 1] * dx + rot[1, 1] * dy + rot[2, 1] * dz,
        rot[0, 2] * dx + rot[1, 2] * dy + rot[2, 2] * dz,
    )


@kernel(inline="always")
def blockiness_root(h, exponent):
    """h^(1/exponent) for h >= 0: square roots for exponent 2, 4 and 8 (within an ulp of
    pow: tests/contact/test_narrow.py; for n = 8 about 10 % faster pour steps than pow),
    pow otherwise."""
    if exponent == 2.0:
        return math.sqrt(h)
    if exponent == 4.0:
        return math.sqrt(math.sqrt(h))
    if exponent == 8.0:
        return math.sqrt(math.sqrt(math.sqrt(h)))
    return h ** (1.0 / exponent)


@kernel(inline="always")
def common_exponent_transform(F, grad, hess, exponent):
    """G = (F + 1)^(1/m) - 1 with grad G, Hess G in place (physics.md, distance-like G).

    grad G = c grad F, Hess G = c (Hess F + (1/m - 1) grad F grad F^T / h),
    c = h^(1/m - 1) / m, h = F + 1. m = 1 leaves F unchanged.
    """
    if exponent == 1.0:
        return F
    h = max(F + 1.0, DENSITY_FLOOR)
    inv_m = 1.0 / exponent
    root = blockiness_root(h, exponent)
    c = inv_m * root / h
    curvature = (inv_m - 1.0) / h
    for a in range(3):
        for b in range(3):
            hess[a, b] = c * (hess[a, b] + curvature * grad[a] * grad[b])
    for a in range(3):
        grad[a] *= c
    return root - 1.0


@kernel(inline="always")
def to_parent_frame(origin, rot, x, out):
    """out = origin + R x (inverse of to_own_frame)."""
    for a in range(3):
        out[a] = origin[a] + rot[a, 0] * x[0] + rot[a, 1] * x[1] + rot[a, 2] * x[2]


@kernel(inline="always")
def relative_pose(o_i, R_i, o_j, R_j, o_ij, R_ij):
    """Pose of element j in element i's own frame: o_ij = R_i^T (o_j - o_i), R_ij = R_i^T R_j."""
    x, y, z = to_own_frame(o_i, R_i, o_j)
    o_ij[0] = x
    o_ij[1] = y
    o_ij[2] = z
    for a in range(3):
        for b in range(3):
            R_ij[a, b] = R_i[0, a] * R_j[0, b] + R_i[1, a] * R_j[1, b] + R_i[2, a] * R_j[2, b]


@kernel(inline="always")
def own_value_grad_hess(params, X, exponent, grad, hess):
    """G(X) with X in the element's own frame: no rotation needed (element i)."""
    F = shape_function_grad_hess(params, X[0], X[1], X[2], grad, hess)
    return common_exponent_transform(F, grad, hess, exponent)


@kernel(inline="always")
def framed_value_grad_hess(params, origin, rot, X, exponent, g_own, h_own, grad, hess):
    """G(X) of an element posed (origin, rot) in the frame of X: grad = R g, hess = R H R^T."""
    x, y, z = to_own_frame(origin, rot, X)
    F = shape_function_grad_hess(params, x, y, z, g_own, h_own)
    G = common_exponent_transform(F, g_own, h_own, exponent)
    for a in range(3):
        grad[a] = rot[a, 0] * g_own[0] + rot[a, 1] * g_own[1] + rot[a, 2] * g_own[2]
    # hess = R (H R^T): T = H R^T column by column, then the upper triangle of R T
    t00 = h_own[0, 0] * rot[0, 0] + h_own[0, 1] * rot[0, 1] + h_own[0, 2] * rot[0, 2]
    t10 = h_own[1, 0] * rot[0, 0] + h_own[1, 1] * rot[0, 1] + h_own[1, 2] * rot[0, 2]
    t20 = h_own[2, 0] * rot[0, 0] + h_own[2, 1] * rot[0, 1] + h_own[2, 2] * rot[0, 2]
    t01 = h_own[0, 0] * rot[1, 0] + h_own[0, 1] * rot[1, 1] + h_own[0, 2] * rot[1, 2]
    t11 = h_own[1, 0] * rot[1, 0] + h_own[1, 1] * rot[1, 1] + h_own[1, 2] * rot[1, 2]
    t21 = h_own[2, 0] * rot[1, 0] + h_own[2, 1] * rot[1, 1] + h_own[2, 2] * rot[1, 2]
    t02 = h_own[0, 0] * rot[2, 0] + h_own[0, 1] * rot[2, 1] + h_own[0, 2] * rot[2, 2]
    t12 = h_own[1, 0] * rot[2, 0] + h_own[1, 1] * rot[2, 1] + h_own[1, 2] * rot[2, 2]
    t22 = h_own[2, 0] * rot[2, 0] + h_own[2, 1] * rot[2, 1] + h_own[2, 2] * rot[2, 2]
    hess[0, 0] = rot[0, 0] * t00 + rot[0, 1] * t10 + rot[0, 2] * t20
    hess[0, 1] = rot[0, 0] * t01 + rot[0, 1] * t11 + rot[0, 2] * t21
    hess[0, 2] = rot[0, 0] * t02 + rot[0, 1] * t12 + rot[0, 2] * t22
    hess[1, 1] = rot[1, 0] * t01 + rot[1, 1] * t11 + rot[1, 2] * t21
    hess[1, 2] = rot[1, 0] * t02 + rot[1, 1] * t12 + rot[1, 2] * t22
    hess[2, 2] = rot[2, 0] * t02 + rot[2, 1] * t12 + rot[2, 2] * t22
    hess[1, 0] = hess[0, 1]
    hess[2, 0] = hess[0, 2]
    hess[2, 1] = hess[1, 2]
    return G


# ---------------------------------------------------------------- 4x4 linear solve


@kernel
def solve_augmented_4x4(system):
    """Gaussian elimination with partial pivoting on system (4, 5) = [M | rhs], in place.

    The solution is left in system[:, 4]. Returns min |pivot| / max |M entry| (0 for an
    exactly singular M, when the solution is not written).
    """
    largest = 0.0
    for r in range(4):
        for c in range(4):
            largest = max(largest, abs(system[r, c]))
    if largest == 0.0:
        return 0.0
    smallest_pivot = math.inf
    for k in range(4):
        p = k
        for r in range(k + 1, 4):
            if abs(system[r, k]) > abs(system[p, k]):
                p = r
        if p != k:
            for c in range(k, 5):
                t = system[k, c]
                system[k, c] = system[p, c]
                system[p, c] = t
        pivot = system[k, k]
        smallest_pivot = min(smallest_pivot, abs(pivot))
        if pivot == 0.0:
            return 0.0
        for r in range(k + 1, 4):
            f = system[r, k] / pivot
            if f != 0.0:
                for c in range(k + 1, 5):
                    system[r, c] -= f * system[k, c]
    for k in range(3, -1, -1):
        s = system[k, 4]
        for c in range(k + 1, 4):
            s -= system[k, c] * system[c, 4]
        system[k, 4] = s / system[k, k]
    return smallest_pivot / largest


# solve_bordered_4x4 takes its closed form when |det M| >= BORDERED_MIN_DET max|M|^4
# (then partial pivoting's smallest pivot would be at least BORDERED_MIN_DET / 512 of
# max|M|, as its pivots are at most 8 max|M|: far above SINGULAR_PIVOT, so the closed
# form never hides a near-singular system) and |det A'| >= BORDERED_MIN_DET |A'|^3
BORDERED_MIN_DET = 1e-6


@kernel(inline="always")
def solve_bordered_4x4(system, largest):
    """solve_augmented_4x4 for Eq. 13's bordered system [[A, b], [c^T, 0]] (A symmetric
    3x3) in closed form; largest = max |M entry|.

    A is near singular: G's Hessian vanishes along the ray from its element's centre, and
    the two rays of a contact are nearly opposite. So first the last row, times
    kappa c, is added to the first three (an augmented Lagrangian: the same solution):
    A' = A + kappa c c^T, r' = r + kappa c r_4, kappa = max|M| / |c|^2, which is well
    conditioned because each ray has a positive component along the normal (Euler:
    x . grad h = n1 h > 0). Then by the Schur complement of A' with its adjugate:
    y = adj r', z = adj b, dlambda = (c.y - det(A') r_4) / (c.z), u = (y - z dlambda) /
    det(A'); c.z = -det M (a row operation keeps det M). Two divisions, no pivot search
    (benchmarks/README.md, "Narrow phase"). A system outside the thresholds above goes
    to solve_augmented_4x4. Returns what solve_augmented_4x4 returns, or for the closed
    form a lower bound of it."""
    c0 = system[3, 0]
    c1 = system[3, 1]
    c2 = system[3, 2]
    cc = c0 * c0 + c1 * c1 + c2 * c2
    if not (cc > 0.0 and largest > 0.0):
        return solve_augmented_4x4(system)
    kappa = largest / cc
    k0 = kappa * c0
    k1 = kappa * c1
    k2 = kappa * c2
    a00 = system[0, 0] + k0 * c0
    a01 = system[0, 1] + k0 * c1
    a02 = system[0, 2] + k0 * c2
    a11 = system[1, 1] + k1 * c1
    a12 = system[1, 2] + k1 * c2
    a22 = system[2, 2] + k2 * c2
    m00 = a11 * a22 - a12 * a12
    m01 = a02 * a12 - a01 * a22
    m02 = a01 * a12 - a02 * a11
    m11 = a00 * a22 - a02 * a02
    m12 = a01 * a02 - a00 * a12
    m22 = a00 * a11 - a01 * a01
    det_a = a00 * m00 + a01 * m01 + a02 * m02
    b0 = system[0, 3]
    b1 = system[1, 3]
    b2 = system[2, 3]
    z0 = m00 * b0 + m01 * b1 + m02 * b2
    z1 = m01 * b0 + m11 * b1 + m12 * b2
    z2 = m02 * b0 + m12 * b1 + m22 * b2
    cz = c0 * z0 + c1 * z1 + c2 * z2
    size_a = max(abs(a00), abs(a11), abs(a22), abs(a01), abs(a02), abs(a12))
    scale4 = largest * largest * largest * largest
    if not (abs(det_a) >= BORDERED_MIN_DET * size_a * size_a * size_a
            and abs(cz) >= BORDERED_MIN_DET * scale4):
        return solve_augmented_4x4(system)
    r4 = system[3, 4]
    r0 = system[0, 4] + k0 * r4
    r1 = system[1, 4] + k1 * r4
    r2 = system[2, 4] + k2 * r4
    y0 = m00 * r0 + m01 * r1 + m02 * r2
    y1 = m01 * r0 + m11 * r1 + m12 * r2
    y2 = m02 * r0 + m12 * r1 + m22 * r2
    cy = c0 * y0 + c1 * y1 + c2 * y2
    dlam = (cy - det_a * r4) / cz
    inverse_det = 1.0 / det_a
    system[0, 4] = (y0 - z0 * dlam) * inverse_det
    system[1, 4] = (y1 - z1 * dlam) * inverse_det
    system[2, 4] = (y2 - z2 * dlam) * inverse_det
    system[3, 4] = dlam
    return abs(cz) / (512.0 * scale4)


@kernel(inline="always")
def fill_newton_system(grad_i, hess_i, grad_j, hess_j, G_i, G_j, lam, scale, mu, system):
    """Scaled Eq. 13 in system (4, 5) for the unknowns (dX / scale, dlambda); returns max |M|.

    [[s^2 (H_i + l^2 H_j) + mu I, 2 l s g_j], [s (g_i - g_j)^T, 0]] | -[s (g_i + l^2 g_j), G_i - G_j]
    """
    l2 = lam * lam
    s2 = scale * scale
    for a in range(3):
        for b in range(3):
            system[a, b] = s2 * (hess_i[a, b] + l2 * hess_j[a, b])
        system[a, a] += mu
        system[a, 3] = 2.0 * lam * scale * grad_j[a]
        system[3, a] = scale * (grad_i[a] - grad_j[a])
        system[a, 4] = -scale * (grad_i[a] + l2 * grad_j[a])
    system[3, 3] = 0.0
    system[3, 4] = -(G_i - G_j)
    largest = 0.0
    for r in range(4):
        for c in range(4):
            largest = max(largest, abs(system[r, c]))
    return largest


@kernel(inline="always")
def residual_norm2(grad_i, grad_j, G_i, G_j, lam, scale):
    """|r|^2 and max |r| of the scaled residual of Eq. 12."""
    l2 = lam * lam
    d = G_i - G_j
    total = d * d
    worst = abs(d)
    for a in range(3):
        r = scale * (grad_i[a] + l2 * grad_j[a])
        total += r * r
        worst = max(worst, abs(r))
    return total, worst


# ------------------------------------------------------------------------- Newton


@kernel(inline="always")
def taylor_step(G, grad, hess, d0, d1, d2):
    """Second-order model of G at X + d from (G, grad, hess) at X; grad becomes grad + hess d.

    Returns G + grad . d + d . hess d / 2 (grad before the update).
    """
    h0 = hess[0, 0] * d0 + hess[0, 1] * d1 + hess[0, 2] * d2
    h1 = hess[1, 0] * d0 + hess[1, 1] * d1 + hess[1, 2] * d2
    h2 = hess[2, 0] * d0 + hess[2, 1] * d1 + hess[2, 2] * d2
    value = G + grad[0] * d0 + grad[1] * d1 + grad[2] * d2 + 0.5 * (h0 * d0 + h1 * d1 + h2 * d2)
    grad[0] += h0
    grad[1] += h1
    grad[2] += h2
    return value


@kernel
def midway_point_newton(p_i, p_j, o_ij, R_ij, exponent, scale, X, lam, tolerance, max_iterations, work, system):
    """Solve Eq. 12 by the capped, line-searched, regularised Newton iteration of Eq. 13.

    Works in element i's own frame (F_i needs no rotation); element j is posed there by
    (o_ij, R_ij) (relative_pose). X (float64[3], i's frame) holds the start and receives
    the last iterate; lam is the start multiplier. Returns (converged, iterations,
    lambda, G_i, G_j) at the last iterate; work rows 2/3-5 and 6/7-9 then hold the
    gradients/Hessians (i's frame) of i and j there.
    """
    g_own = work[0]
    h_own = work[10:13]
    grad_i = work[2]
    hess_i = work[3:6]
    grad_j = work[6]
    hess_j = work[7:10]
    X_old = work[1]
    predicted_step = PREDICTED_STEP_FACTOR * math.sqrt(tolerance)
    # One evaluation site for the start, every line-search trial and every accepted
    # point (plain_midway_newton: the inlined evaluations set the compile time); halving
    # is -1 at the start, else the trial's number (0: the full Newton step).
    iteration = 0
    halving = -1
    alpha = 1.0
    merit = 0.0
    lam_old = du0 = du1 = du2 = dlam = 0.0
    while True:
        G_i = own_value_grad_hess(p_i, X, exponent, grad_i, hess_i)
        G_j = framed_value_grad_hess(p_j, o_ij, R_ij, X, exponent, g_own, h_own, grad_j, hess_j)
        new_merit, worst = residual_norm2(grad_i, grad_j, G_i, G_j, lam, scale)
        # Armijo test on |r|^2; the last halving is taken anyway to keep moving
        if halving >= 0 and halving < LINE_SEARCH_HALVINGS and not new_merit <= (1.0 - 1e-4 * alpha) * merit:
            alpha *= 0.5
            halving += 1
            X[0] = X_old[0] + alpha * scale * du0
            X[1] = X_old[1] + alpha * scale * du1
            X[2] = X_old[2] + alpha * scale * du2
            lam = lam_old + alpha * dlam
            continue
        merit = new_merit
        if worst < tolerance:
            return True, iteration, lam, G_i, G_j
        if iteration == max_iterations:
            return False, max_iterations, lam, G_i, G_j
        iteration += 1
        largest = fill_newton_system(grad_i, hess_i, grad_j, hess_j, G_i, G_j, lam, scale, 0.0, system)
        regularised = solve_bordered_4x4(system, largest) < SINGULAR_PIVOT
        if regularised:
            # flat on flat: tangential curvature ~ 0; damp the position block
            fill_newton_system(grad_i, hess_i, grad_j, hess_j, G_i, G_j, lam, scale, REGULARISATION * largest, system)
            solve_augmented_4x4(system)
        du0 = system[0, 4]
        du1 = system[1, 4]
        du2 = system[2, 4]
        dlam = system[3, 4]
        step = math.sqrt(du0 * du0 + du1 * du1 + du2 * du2)
        if not (step < math.inf and abs(dlam) < math.inf):
            return False, iteration, lam, G_i, G_j
        if not regularised and step <= predicted_step and abs(dlam) <= predicted_step * abs(lam):
            # Newton converges quadratically: after this step the residual is O(step^2),
            # below tolerance, so take it and move G, grad along their Taylor model
            # instead of evaluating the shapes again (the last evaluation of a warm solve)
            G_i = taylor_step(G_i, grad_i, hess_i, scale * du0, scale * du1, scale * du2)
            G_j = taylor_step(G_j, grad_j, hess_j, scale * du0, scale * du1, scale * du2)
            X[0] += scale * du0
            X[1] += scale * du1
            X[2] += scale * du2
            return True, iteration, lam + dlam, G_i, G_j
        if step > STEP_CAP:
            f = STEP_CAP / step
            du0 *= f
            du1 *= f
            du2 *= f
        lam_cap = LAMBDA_STEP_CAP * abs(lam)
        if dlam > lam_cap:
            dlam = lam_cap
        elif dlam < -lam_cap:
            dlam = -lam_cap
        X_old[0] = X[0]
        X_old[1] = X[1]
        X_old[2] = X[2]
        lam_old = lam
        alpha = 1.0
        halving = 0
        X[0] = X_old[0] + alpha * scale * du0
        X[1] = X_old[1] + alpha * scale * du1
        X[2] = X_old[2] + alpha * scale * du2
        lam = lam_old + alpha * dlam


# ------------------------------------------------- plain n1 = n2 pairs on scalars
# The same Newton iteration as midway_point_newton, the same decisions and results to
# rounding, for two plain elements (n1 = n2; a poly-superquadric's octant semi-axes
# picked by sign): the separable kernel's diagonal Hessian is rotated once, reciprocal
# semi-axes are precomputed and values, gradients and Hessians stay in scalars
# (workspace rows and array views cost several times the separable arithmetic;
# benchmarks/README.md, "Narrow phase").


@kernel(inline="always")
def is_plain_separable(params):
    """n1 = n2: F is separable and the plain fast path applies (a poly-superquadric's
    octants too: the plain kernels pick each octant's semi-axes)."""
    return params[6] == params[7]


@kernel(inline="always")
def plain_value_grad_diag(x, y, z, axes, n, exponent):
    """G at own-frame (x, y, z) of a plain n1 = n2 element, axes = its reciprocal_axes.

    Returns (G, g0, g1, g2, d0, d1, d2, w): Hess G = diag(d) + w grad G grad G^T, the
    scalar form of common_exponent_transform (c (H + k gF gF^T) = c H + (k / c) gG gG^T).
    """
    F, g0, g1, g2, d0, d1, d2 = plain_separable_grad_hess(x, y, z, axes, n)
    if exponent == 1.0:
        return F, g0, g1, g2, d0, d1, d2, 0.0
    h = max(F + 1.0, DENSITY_FLOOR)
    inv_m = 1.0 / exponent
    root = blockiness_root(h, exponent)
    c = inv_m * root / h
    return root - 1.0, c * g0, c * g1, c * g2, c * d0, c * d1, c * d2, (inv_m - 1.0) / (h * c)


@kernel(inline="always")
def plain_own(x, y, z, axes, n, exponent):
    """(G, gradient, Hessian upper triangle h00 h01 h02 h11 h12 h22) of element i, own frame."""
    G, g0, g1, g2, d0, d1, d2, w = plain_value_grad_diag(x, y, z, axes, n, exponent)
    return G, g0, g1, g2, d0 + w * g0 * g0, w * g0 * g1, w * g0 * g2, d1 + w * g1 * g1, w * g1 * g2, d2 + w * g2 * g2


@kernel(inline="always")
def plain_framed(x, y, z, pose, axes, n, exponent):
    """As plain_own for element j posed by pose = (o_ij, R_ij row-major) in i's frame."""
    ox, oy, oz, r00, r01, r02, r10, r11, r12, r20, r21, r22 = pose
    dx = x - ox
    dy = y - oy
    dz = z - oz
    G, g0, g1, g2, d0, d1, d2, w = plain_value_grad_diag(
        r00 * dx + r10 * dy + r20 * dz, r01 * dx + r11 * dy + r21 * dz, r02 * dx + r12 * dy + r22 * dz, axes, n, exponent)
    G0 = r00 * g0 + r01 * g1 + r02 * g2
    G1 = r10 * g0 + r11 * g1 + r12 * g2
    G2 = r20 * g0 + r21 * g1 + r22 * g2
    # R diag(d) R^T + w G G^T
    a0 = d0 * r00
    a1 = d1 * r01
    a2 = d2 * r02
    b0 = d0 * r10
    b1 = d1 * r11
    b2 = d2 * r12
    return (
        G, G0, G1, G2,
        a0 * r00 + a1 * r01 + a2 * r02 + w * G0 * G0,
        a0 * r10 + a1 * r11 + a2 * r12 + w * G0 * G1,
        a0 * r20 + a1 * r21 + a2 * r22 + w * G0 * G2,
        b0 * r10 + b1 * r11 + b2 * r12 + w * G1 * G1,
        b0 * r20 + b1 * r21 + b2 * r22 + w * G1 * G2,
        d0 * r20 * r20 + d1 * r21 * r21 + d2 * r22 * r22 + w * G2 * G2,
    )


@kernel(inline="always")
def plain_residual(gi, gj, G_i, G_j, lam, scale):
    """residual_norm2 on gradient tuples."""
    l2 = lam * lam
    d = G_i - G_j
    total = d * d
    worst = abs(d)
    for a in range(3):
        r = scale * (gi[a] + l2 * gj[a])
        total += r * r
        worst = max(worst, abs(r))
    return total, worst


@kernel(inline="always")
def plain_fill_system(gi, hi, gj, hj, G_i, G_j, lam, scale, mu, system):
    """fill_newton_system from gradient and Hessian (upper triangle) tuples; returns max |M|."""
    l2 = lam * lam
    s2 = scale * scale
    system[0, 0] = s2 * (hi[0] + l2 * hj[0]) + mu
    system[0, 1] = system[1, 0] = s2 * (hi[1] + l2 * hj[1])
    system[0, 2] = system[2, 0] = s2 * (hi[2] + l2 * hj[2])
    system[1, 1] = s2 * (hi[3] + l2 * hj[3]) + mu
    system[1, 2] = system[2, 1] = s2 * (hi[4] + l2 * hj[4])
    system[2, 2] = s2 * (hi[5] + l2 * hj[5]) + mu
    largest = 0.0
    for a in range(3):
        system[a, 3] = 2.0 * lam * scale * gj[a]
        system[3, a] = scale * (gi[a] - gj[a])
        system[a, 4] = -scale * (gi[a] + l2 * gj[a])
        for b in range(4):
            largest = max(largest, abs(system[a, b]), abs(system[b, a]))
    system[3, 3] = 0.0
    system[3, 4] = -(G_i - G_j)
    return largest


@kernel(inline="always")
def plain_taylor(G, g, h, d0, d1, d2):
    """taylor_step on tuples: (G + g.d + d.H d / 2, g + H d)."""
    h0 = h[0] * d0 + h[1] * d1 + h[2] * d2
    h1 = h[1] * d0 + h[3] * d1 + h[4] * d2
    h2 = h[2] * d0 + h[4] * d1 + h[5] * d2
    value = G + g[0] * d0 + g[1] * d1 + g[2] * d2 + 0.5 * (h0 * d0 + h1 * d1 + h2 * d2)
    return value, (g[0] + h0, g[1] + h1, g[2] + h2)


@kernel(inline="always")
def plain_store(X, x, y, z, gi, gj, work):
    """Last iterate to X and the gradients to work rows 2 and 6 (midway_point_newton's contract)."""
    X[0] = x
    X[1] = y
    X[2] = z
    for a in range(3):
        work[2, a] = gi[a]
        work[6, a] = gj[a]


@kernel
def plain_midway_newton(p_i, p_j, o_ij, R_ij, exponent, scale, X, lam, tolerance, max_iterations, work, system):
    """midway_point_newton for two plain n1 = n2 elements (is_plain_separable), on scalars.

    Same arguments, iteration and return; work rows 2 and 6 receive the gradients of i
    and j at the last iterate (the Hessians are not kept: the surface step needs none).
    """
    axes_i = reciprocal_axes(p_i)
    axes_j = reciprocal_axes(p_j)
    n_i = p_i[6]
    n_j = p_j[6]
    pose = (o_ij[0], o_ij[1], o_ij[2], R_ij[0, 0], R_ij[0, 1], R_ij[0, 2],
            R_ij[1, 0], R_ij[1, 1], R_ij[1, 2], R_ij[2, 0], R_ij[2, 1], R_ij[2, 2])
    x = X[0]
    y = X[1]
    z = X[2]
    predicted_step = PREDICTED_STEP_FACTOR * math.sqrt(tolerance)
    # One evaluation site for the start, every line-search trial and every accepted
    # point: the inlined evaluation is most of this kernel's compile time. halving is -1
    # at the start, else the trial's number (0: the full Newton step).
    iteration = 0
    halving = -1
    alpha = 1.0
    merit = 0.0
    x_old = y_old = z_old = lam_old = du0 = du1 = du2 = dlam = 0.0
    while True:
        r = plain_own(x, y, z, axes_i, n_i, exponent)
        G_i, gi, hi = r[0], (r[1], r[2], r[3]), (r[4], r[5], r[6], r[7], r[8], r[9])
        r = plain_framed(x, y, z, pose, axes_j, n_j, exponent)
        G_j, gj, hj = r[0], (r[1], r[2], r[3]), (r[4], r[5], r[6], r[7], r[8], r[9])
        new_merit, worst = plain_residual(gi, gj, G_i, G_j, lam, scale)
        # Armijo test on |r|^2; the last halving is taken anyway to keep moving
        if halving >= 0 and halving < LINE_SEARCH_HALVINGS and not new_merit <= (1.0 - 1e-4 * alpha) * merit:
            alpha *= 0.5
            halving += 1
            x = x_old + alpha * scale * du0
            y = y_old + alpha * scale * du1
            z = z_old + alpha * scale * du2
            lam = lam_old + alpha * dlam
            continue
        merit = new_merit
        if worst < tolerance:
            plain_store(X, x, y, z, gi, gj, work)
            return True, iteration, lam, G_i, G_j
        if iteration == max_iterations:
            plain_store(X, x, y, z, gi, gj, work)
            return False, max_iterations, lam, G_i, G_j
        iteration += 1
        largest = plain_fill_system(gi, hi, gj, hj, G_i, G_j, lam, scale, 0.0, system)
        regularised = solve_bordered_4x4(system, largest) < SINGULAR_PIVOT
        if regularised:
            plain_fill_system(gi, hi, gj, hj, G_i, G_j, lam, scale, REGULARISATION * largest, system)
            solve_augmented_4x4(system)
        du0 = system[0, 4]
        du1 = system[1, 4]
        du2 = system[2, 4]
        dlam = system[3, 4]
        step = math.sqrt(du0 * du0 + du1 * du1 + du2 * du2)
        if not (step < math.inf and abs(dlam) < math.inf):
            plain_store(X, x, y, z, gi, gj, work)
            return False, iteration, lam, G_i, G_j
        if not regularised and step <= predicted_step and abs(dlam) <= predicted_step * abs(lam):
            e0 = scale * du0
            e1 = scale * du1
            e2 = scale * du2
            G_i, gi = plain_taylor(G_i, gi, hi, e0, e1, e2)
            G_j, gj = plain_taylor(G_j, gj, hj, e0, e1, e2)
            plain_store(X, x + e0, y + e1, z + e2, gi, gj, work)
            return True, iteration, lam + dlam, G_i, G_j
        if step > STEP_CAP:
            f = STEP_CAP / step
            du0 *= f
            du1 *= f
            du2 *= f
        lam_cap = LAMBDA_STEP_CAP * abs(lam)
        if dlam > lam_cap:
            dlam = lam_cap
        elif dlam < -lam_cap:
            dlam = -lam_cap
        x_old = x
        y_old = y
        z_old = z
        lam_old = lam
        alpha = 1.0
        halving = 0
        x = x_old + alpha * scale * du0
        y = y_old + alpha * scale * du1
        z = z_old + alpha * scale * du2
        lam = lam_old + alpha * dlam


@kernel(inline="always")
def midway_solve(plain, p_i, p_j, o_ij, R_ij, exponent, scale, X, lam, tolerance, max_iterations, work, system):
    """plain_midway_newton when plain (True or PLAIN_ONLY), else midway_point_newton."""
    if plain is None:  # PLAIN_ONLY: the general solver is not even compiled
        return plain_midway_newton(p_i, p_j, o_ij, R_ij, exponent, scale, X, lam, tolerance, max_iterations, work, system)
    elif plain:
        return plain_midway_newton(p_i, p_j, o_ij, R_ij, exponent, scale, X, lam, tolerance, max_iterations, work, system)
    return midway_point_newton(p_i, p_j, o_ij, R_ij, exponent, scale, X, lam, tolerance, max_iterations, work, system)


@kernel(inline="always")
def sphere_midway_point(c_i, r_i, c_j, r_j, X):
    """Closed-form Eq. 12 for two spheres: X on the centre line at r_i / (r_i + r_j).

    F_k = |X - c_k|^2 / r_k^2 - 1 are equal there, and lambda^2 = r_j / r_i.
    Returns lambda. Coincident centres: X = c_i.
    """
    f = r_i / (r_i + r_j)
    for a in range(3):
        X[a] = c_i[a] + f * (c_j[a] - c_i[a])
    return math.sqrt(r_j / r_i)


@kernel
def morph_params(params, radius, t, out):
    """Shape at morph parameter t in [0, 1]: semi-axes radius + t (r - radius), n = 2 + t (n - 2)."""
    for a in range(6):
        out[a] = radius + t * (params[a] - radius)
    out[6] = 2.0 + t * (params[6] - 2.0)
    out[7] = 2.0 + t * (params[7] - 2.0)


@kernel(inline="always")
def pair_exponent(p_i, p_j, distance_min_blockiness):
    """Shared exponent m of G = (F + 1)^(1/m) - 1: min(n1) if max(n1) >= the switch, else 1."""
    if max(p_i[6], p_j[6]) >= distance_min_blockiness:
        return min(p_i[6], p_j[6])
    return 1.0


@kernel
def cold_start_newton(plain, p_i, r_i, p_j, o_ij, R_ij, r_j, scale, X, tolerance, max_iterations, morph_steps, distance_min_blockiness, work, system, morph):
    """Sphere start (sphere_midway_point) morphed over morph_steps shapes, then the true pair.

    plain: both elements is_plain_separable (so are their morph shapes).

    In element i's own frame, as midway_point_newton. Returns (converged, iterations,
    lambda, G_i, G_j) of the final (true-shape) solve.
    """
    own_origin = work[ORIGIN_ROW]
    lam = sphere_midway_point(own_origin, r_i, o_ij, r_j, X)
    total = 0
    m_i = morph[0]
    m_j = morph[1]
    for k in range(1, morph_steps + 1):
        t = k / (morph_steps + 1.0)
        morph_params(p_i, r_i, t, m_i)
        morph_params(p_j, r_j, t, m_j)
        exponent = pair_exponent(m_i, m_j, distance_min_blockiness)
        # int(): a runtime value; a literal constant in the signature would compile the
        # Newton kernels once more
        ok, its, lam_k, G_i, G_j = midway_solve(plain, m_i, m_j, o_ij, R_ij, exponent, scale, X, lam, MORPH_TOLERANCE, int(MORPH_MAX_ITERATIONS), work, system)
        total += its
        if lam_k == lam_k and X[0] == X[0] and X[1] == X[1] and X[2] == X[2]:
            lam = abs(lam_k)
        else:  # a stage blew up: restart the next one from the spheres
            lam = sphere_midway_point(own_origin, r_i, o_ij, r_j, X)
    exponent = pair_exponent(p_i, p_j, distance_min_blockiness)
    ok, its, lam, G_i, G_j = midway_solve(plain, p_i, p_j, o_ij, R_ij, exponent, scale, X, lam, tolerance, max_iterations, work, system)
    return ok, total + its, lam, G_i, G_j


# ------------------------------------------------------------------ surface points


@kernel(inline="always")
def own_gauge_step(G, slope, exponent, n1):
    """First Newton step towards the surface on the element's own gauge g = h^(1/n1) - 1.

    G is the shared-exponent value (G + 1 = h^(1/m), m = exponent) at X0 and slope its
    derivative along the line; g + 1 = (G + 1)^(m/n1) and dg = (m/n1)(g + 1)/(G + 1) dG.
    Returns -g / dg (the gauge is homogeneous of degree one, so this step is a distance).
    """
    ratio = exponent / n1
    if ratio == 1.0:
        return -G / slope
    base = max(G + 1.0, DENSITY_FLOOR)
    gauge = base**ratio
    return -(gauge - 1.0) / (ratio * gauge / base * slope)


@kernel
def surface_distance(params, origin, rot, X0, n, t, length_tolerance, grad, plain):
    """t with X0 + t n on the surface, by 1-D Newton on the own gauge g = h^(1/n1) - 1.

    The seed's gamma/tau iteration (after Eq. 13) on g instead of F. The start t is the
    first Newton step from X0 (own_gauge_step, from the midway data): g is convex, so it
    lands beyond the root and the rest converge monotonically and quadratically. Stops
    when the step, or the error predicted for the next iterate, K dt^2 with
    K = |dt| / dt_prev^2 measured from the last two steps, is below length_tolerance
    (saves the confirming evaluation; error in benchmarks/bench_narrow.py). Returns
    (t, ok); ok is False if the iteration does not settle. plain (is_plain_separable):
    the scalar kernel with reciprocal semi-axes instead of shape_function_grad.
    """
    x0, y0, z0 = to_own_frame(origin, rot, X0)
    nx = rot[0, 0] * n[0] + rot[1, 0] * n[1] + rot[2, 0] * n[2]
    ny = rot[0, 1] * n[0] + rot[1, 1] * n[1] + rot[2, 1] * n[2]
    nz = rot[0, 2] * n[0] + rot[1, 2] * n[1] + rot[2, 2] * n[2]
    inv_n1 = 1.0 / params[6]
    axes = reciprocal_axes(params)
    previous = abs(t)
    for iteration in range(SURFACE_MAX_ITERATIONS):
        if plain is None:  # PLAIN_ONLY (midway_solve)
            F, g0, g1, g2 = plain_separable_grad(x0 + t * nx, y0 + t * ny, z0 + t * nz, axes, params[6])
        elif plain:
            F, g0, g1, g2 = plain_separable_grad(x0 + t * nx, y0 + t * ny, z0 + t * nz, axes, params[6])
        else:
            F = shape_function_grad(params, x0 + t * nx, y0 + t * ny, z0 + t * nz, grad)
            g0 = grad[0]
            g1 = grad[1]
            g2 = grad[2]
        h = max(F + 1.0, DENSITY_FLOOR)
        root = blockiness_root(h, params[6])
        slope = inv_n1 * root / h * (g0 * nx + g1 * ny + g2 * nz)
        if slope == 0.0:
            return t, False
        dt = -(root - 1.0) / slope
        t += dt
        step = abs(dt)
        if step <= length_tolerance or step * step * step <= length_tolerance * previous * previous:
            return t, t == t
        previous = step
    return t, False


@kernel
def contact_from_midway(plain, p_i, p_j, o_ij, R_ij, exponent, X0, G_i, grad_i, G_j, grad_j, length_tolerance, normal, point, work):
    """Normal, overlap gamma - tau and midpoint contact point from a midway point X0
    inside both elements (i's frame; G, grad at X0 from the Newton solve).

    Returns (overlap, ok); ok is False when j's slope along n has the wrong sign (X0 is
    not a solution of Eq. 12) or a surface iteration does not settle.
    """
    norm = math.sqrt(grad_i[0] ** 2 + grad_i[1] ** 2 + grad_i[2] ** 2)
    if not norm > 0.0:
        return 0.0, False
    for a in range(3):
        normal[a] = grad_i[a] / norm
    slope_j = grad_j[0] * normal[0] + grad_j[1] * normal[1] + grad_j[2] * normal[2]
    if not slope_j < 0.0:
        return 0.0, False
    own_rot = work[IDENTITY_ROWS:IDENTITY_ROWS + 3]
    gamma, ok_i = surface_distance(p_i, work[ORIGIN_ROW], own_rot, X0, normal, own_gauge_step(G_i, norm, exponent, p_i[6]), length_tolerance, work[0], plain)
    tau, ok_j = surface_distance(p_j, o_ij, R_ij, X0, normal, own_gauge_step(G_j, slope_j, exponent, p_j[6]), length_tolerance, work[0], plain)
    half = 0.5 * (gamma + tau)
    for a in range(3):
        point[a] = X0[a] + half * normal[a]
    return gamma - tau, ok_i and ok_j


@kernel(inline="always")
def separation_estimate(p_i, p_j, exponent, G_i, grad_i, G_j, grad_j, normal):
    """Negative separation estimate at a converged midway point outside both elements.

    The gap along n is gamma_dist + tau_dist; each is estimated by one Newton step on the
    element's own gauge (own_gauge_step). The gauge is convex, so the step never passes
    the surface: the estimate is a lower bound of the true gap along n, second-order
    accurate as the gap closes (error measured in benchmarks/bench_narrow.py). No surface
    iteration is run: most candidate pairs in a simulation do not touch. Writes the unit
    normal grad G_i / |grad G_i|.
    """
    norm_i = math.sqrt(grad_i[0] ** 2 + grad_i[1] ** 2 + grad_i[2] ** 2)
    norm_j = math.sqrt(grad_j[0] ** 2 + grad_j[1] ** 2 + grad_j[2] ** 2)
    for a in range(3):
        normal[a] = grad_i[a] / norm_i
    # own_gauge_step returns -gap for a point outside, slope > 0 away from the element
    return own_gauge_step(G_i, norm_i, exponent, p_i[6]) + own_gauge_step(G_j, norm_j, exponent, p_j[6])


@kernel(inline="always")
def sphere_contact(c_i, r_i, c_j, r_j, normal, point):
    """Analytic sphere-sphere contact: overlap r_i + r_j - d, normal (c_j - c_i)/d,
    point midway between the surface points c_i + r_i n and c_j - r_j n.

    Coincident centres take the normal +x.
    """
    d0 = c_j[0] - c_i[0]
    d1 = c_j[1] - c_i[1]
    d2 = c_j[2] - c_i[2]
    d = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if d > 0.0:
        inverse = 1.0 / d  # one division, not three: within 1 ulp of d0 / d
        normal[0] = d0 * inverse
        normal[1] = d1 * inverse
        normal[2] = d2 * inverse
    else:
        normal[0] = 1.0
        normal[1] = 0.0
        normal[2] = 0.0
    half = 0.5 * (r_i - r_j + d)
    for a in range(3):
        point[a] = c_i[a] + half * normal[a]
    return r_i + r_j - d


@kernel(inline="always")
def spheres_apart(c_i, r_i, c_j, r_j):
    """True when two spheres are certainly apart: the squared centre distance exceeds
    (r_i + r_j)^2 by more than its rounding, so sphere_contact's overlap is negative too."""
    d0 = c_j[0] - c_i[0]
    d1 = c_j[1] - c_i[1]
    d2 = c_j[2] - c_i[2]
    reach = r_i + r_j
    return d0 * d0 + d1 * d1 + d2 * d2 > APART_MARGIN * reach * reach


@kernel(inline="always")
def is_sphere(params):
    """n1 = n2 = 2 and all six semi-axes equal."""
    if params[6] != 2.0 or params[7] != 2.0:
        return False
    for a in range(1, 6):
        if params[a] != params[0]:
            return False
    return True


def all_spheres(elem_params: np.ndarray) -> bool:
    """is_sphere for every row of an element table (numpy, for choosing a scene's
    kernels in Python)."""
    p = np.asarray(elem_params).reshape(-1, 8)
    return bool(np.all((p[:, 6] == 2.0) & (p[:, 7] == 2.0) & np.all(p[:, 1:6] == p[:, :1], axis=1)))


# The `paths` argument of solve_element_pair: the element table holds only plain
# elements (PLAIN_ONLY, i.e. None: Numba prunes every branch to the general solver, which
# is then never compiled, about a sixth of a cold start) or any (SOME_GENERAL: each pair
# picks its path). A type, not a value, so that the pruning crosses kernel calls.
PLAIN_ONLY = None
SOME_GENERAL = False


def solver_paths(elem_params: np.ndarray):
    """PLAIN_ONLY when every element of the table is_plain_separable, else SOME_GENERAL
    (numpy, for choosing a scene's kernels in Python)."""
    rows = np.asarray(elem_params, dtype=np.float64).reshape(-1, 8)
    # the kernel's own test, row by row: a table has one row per shape element, not per body
    return PLAIN_ONLY if all(is_plain_separable(row) for row in rows) else SOME_GENERAL


def solver_entry_signature(paths, work: np.ndarray, system: np.ndarray,
                           morph: np.ndarray) -> tuple:
    """The argument types solve_element_pair_on is compiled for: as solve_element_pair
    calls it from the pair sweep and from insertion's overlap test (rows of C-contiguous
    tables and workspaces, float64 scalars, int64 counts), with plain None for
    PLAIN_ONLY. pardem.compile_ahead compiles the solver by it in a helper process;
    tests/test_stepping.py's cold compiles find one signature per kernel, so it matches."""
    vector = typeof(np.zeros(3))  # also a parameter row: float64[8], 1-d, C
    matrix = typeof(np.zeros((3, 3)))
    real, count = types.float64, types.int64
    plain = types.none if paths is PLAIN_ONLY else types.boolean
    return (plain, vector, vector, matrix, real, vector, vector, matrix, real, vector, real,
            types.boolean, real, count, count, real, vector, vector, typeof(work),
            typeof(system), typeof(morph))


@kernel(inline="always")
def solve_element_pair(p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, lam, warm, tolerance, max_iterations, morph_steps, distance_min_blockiness, normal, point, work, system, morph, paths):
    """Contact of one element pair in world coordinates (solve_element_pair_on), on the
    plain scalar path when both elements are is_plain_separable; paths: PLAIN_ONLY or
    SOME_GENERAL (solver_paths of the element table)."""
    return solve_element_pair_on(plain_path(paths, p_i, p_j), p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, lam, warm, tolerance, max_iterations, morph_steps, distance_min_blockiness, normal, point, work, system, morph)


def plain_path(paths, p_i, p_j):
    """solve_element_pair_on's `plain` for a pair: None under PLAIN_ONLY, else whether
    both elements are is_plain_separable. In a kernel it is chosen by the type of
    `paths` (the overload below): an `if paths is None` inside the inlined
    solve_element_pair is not pruned for a bool `paths`, so a scene with general
    elements compiled the solver for None as well (four kernels, ~15 s of a cold start)."""
    if paths is None:
        return None
    return bool(is_plain_separable(p_i) and is_plain_separable(p_j))


@overload(plain_path, inline="always")
def _plain_path_by_type(paths, p_i, p_j):
    if isinstance(paths, types.NoneType):
        return lambda paths, p_i, p_j: None

    def per_pair(paths, p_i, p_j):
        return is_plain_separable(p_i) and is_plain_separable(p_j)
    return per_pair


@kernel
def solve_element_pair_on(plain, p_i, o_i, R_i, r_i, p_j, o_j, R_j, r_j, X, lam, warm, tolerance, max_iterations, morph_steps, distance_min_blockiness, normal, point, work, system, morph):
    """Contact of one element pair in world coordinates, with the full fallback chain.

    p: parameters (float64[8]), o/R: world origin and rotation, r: equal-volume radius.
    X, lam: warm-start midway point (world) and multiplier, used when warm is True; X
    receives the new midway point. normal and point (float64[3]) receive the results.
    Returns (overlap, status, iterations, lambda). overlap > 0: touching (gamma - tau,
    point midway between the surface points). overlap <= 0: apart; a converged midway
    point outside both gives separation_estimate (a lower bound of the gap along n) and
    point = X0; the sphere fallback gives the equal-volume spheres' gap.
    The solve runs in element i's own frame; X, normal and point are world. plain: run
    the scalar path (valid only when both elements are is_plain_separable; tests compare
    it with plain = False, the general path); None (PLAIN_ONLY) as True, with the general
    path not compiled.
    """
    if is_sphere(p_i) and is_sphere(p_j):
        overlap = sphere_contact(o_i, p_i[0], o_j, p_j[0], normal, point)
        lam = sphere_midway_point(o_i, p_i[0], o_j, p_j[0], X)
        return overlap, STATUS_CONVERGED, 0, lam
    scale = min(r_i, r_j)
    length_tolerance = tolerance * scale
    grad_i = work[2]
    grad_j = work[6]
    R_ij = work[RELATIVE_ROT_ROWS:RELATIVE_ROT_ROWS + 3]
    o_ij = work[RELATIVE_ORIGIN_ROW]
    X_own = work[X_OWN_ROW]
    normal_own = work[NORMAL_OWN_ROW]
    point_own = work[POINT_OWN_ROW]
    relative_pose(o_i, R_i, o_j, R_j, o_ij, R_ij)
    for a in range(3):
        work[ORIGIN_ROW, a] = 0.0
        for b in range(3):
            work[IDENTITY_ROWS + a, b] = 1.0 if a == b else 0.0
    exponent = pair_exponent(p_i, p_j, distance_min_blockiness)
    iterations = 0
    status = STATUS_CONVERGED
    overlap = 0.0
    ok = False
    if warm:
        x, y, z = to_own_frame(o_i, R_i, X)
        X_own[0] = x
        X_own[1] = y
        X_own[2] = z
        ok, its, lam, G_i, G_j = midway_solve(plain, p_i, p_j, o_ij, R_ij, exponent, scale, X_own, lam, tolerance, max_iterations, work, system)
        iterations += its
        if ok and G_i >= 0.0:
            overlap = separation_estimate(p_i, p_j, exponent, G_i, grad_i, G_j, grad_j, normal_own)
            for a in range(3):
                point_own[a] = X_own[a]
        elif ok:
            overlap, ok = contact_from_midway(plain, p_i, p_j, o_ij, R_ij, exponent, X_own, G_i, grad_i, G_j, grad_j, length_tolerance, normal_own, point_own, work)
        if not ok:
            status = STATUS_RETRY_CONVERGED
    if not ok:
        converged, its, lam, G_i, G_j = cold_start_newton(plain, p_i, r_i, p_j, o_ij, R_ij, r_j, scale, X_own, tolerance, max_iterations, morph_steps, distance_min_blockiness, work, system, morph)
        iterations += its
        if not converged:
            # finer morph, longer cap: rescues the rare cold pair (large size and aspect
            # ratios) that the default schedule leaves short of tolerance
            converged, its, lam, G_i, G_j = cold_start_newton(plain, p_i, r_i, p_j, o_ij, R_ij, r_j, scale, X_own, tolerance, RETRY_ITERATION_FACTOR * max_iterations, morph_steps + RETRY_EXTRA_MORPH_STEPS, distance_min_blockiness, work, system, morph)
            iterations += its
            status = STATUS_RETRY_CONVERGED
        if converged and G_i >= 0.0:
            overlap = separation_estimate(p_i, p_j, exponent, G_i, grad_i, G_j, grad_j, normal_own)
            for a in range(3):
                point_own[a] = X_own[a]
            ok = True
        elif converged:
            overlap, ok = contact_from_midway(plain, p_i, p_j, o_ij, R_ij, exponent, X_own, G_i, grad_i, G_j, grad_j, length_tolerance, normal_own, point_own, work)
        elif G_i < 0.0 and G_j < 0.0 and lam == lam:
            # not converged, but inside both: the last iterate still gives a contact
            overlap, ok = contact_from_midway(plain, p_i, p_j, o_ij, R_ij, exponent, X_own, G_i, grad_i, G_j, grad_j, length_tolerance, normal_own, point_own, work)
            ok = ok and overlap > 0.0
            status = STATUS_LAST_ITERATE
    if not ok:
        overlap = sphere_contact(o_i, r_i, o_j, r_j, normal, point)
        lam = sphere_midway_point(o_i, r_i, o_j, r_j, X)
        return overlap, STATUS_SPHERE_FALLBACK, iterations, lam
    to_parent_frame(o_i, R_i, X_own, X)
    to_parent_frame(o_i, R_i, point_own, point)
    for a in range(3):
        normal[a] = R_i[a, 0] * normal_own[0] + R_i[a, 1] * normal_own[1] + R_i[a, 2] * normal_own[2]
    return overlap, status, iterations, abs(lam)


# ---------------------------------------------------------------------- the sweep


@allocating
def narrow_phase_sweep(
    pair_body_i,
    pair_body_j,
    pair_elem_i,
    pair_elem_j,
    position,
    quaternion,
    elem_params,
    elem_offset,
    elem_quat,
    elem_equal_radius,
    warm_point,
    warm_lambda,
    warm_valid,
    overlap,
    normal,
    point,
    status,
    iterations,
    tolerance,
    max_iterations,
    morph_steps,
    distance_min_blockiness,
):
    """Midway-point contact of every candidate element pair (P pairs).

    Inputs: pair_body_i/j (P,) int64 rows of position (N, 3) (centre of mass) and
    quaternion (N, 4); pair_elem_i/j (P,) int64 rows of the ShapeTable arrays
    elem_params (E, 8), elem_offset (E, 3), elem_quat (E, 4), elem_equal_radius (E,).
    Warm start, read and written in place: warm_point (P, 3) midway point in body i's
    frame relative to its centre of mass, warm_lambda (P,), warm_valid (P,) int64 (1:
    use it; set to 1 on return). Outputs: overlap (P,) (> 0 touching, < 0 separation
    estimate), normal (P, 3) unit from i towards j, point (P, 3) world contact point,
    status (P,) int64 (STATUS_*), iterations (P,) int64 (Newton iterations, all stages).
    """
    work = np.zeros((WORK_ROWS, 3))
    system = np.zeros((4, 5))
    morph = np.zeros((2, 8))
    body_rot = np.zeros((3, 3))
    quat_buf = np.zeros(4)
    o_i = np.zeros(3)
    o_j = np.zeros(3)
    R_i = np.zeros((3, 3))
    R_j = np.zeros((3, 3))
    R_bi = np.zeros((3, 3))
    X = np.zeros(3)
    for k in range(pair_body_i.shape[0]):
        bi = pair_body_i[k]
        bj = pair_body_j[k]
        ei = pair_elem_i[k]
        ej = pair_elem_j[k]
        element_pose(position[bj], quaternion[bj], elem_offset[ej], elem_quat[ej], body_rot, quat_buf, o_j, R_j)
        element_pose(position[bi], quaternion[bi], elem_offset[ei], elem_quat[ei], R_bi, quat_buf, o_i, R_i)
        warm = warm_valid[k] != 0
        if warm:
            w = warm_point[k]
            for a in range(3):
                X[a] = position[bi, a] + R_bi[a, 0] * w[0] + R_bi[a, 1] * w[1] + R_bi[a, 2] * w[2]
        d, st, its, lam = solve_element_pair(
            elem_params[ei], o_i, R_i, elem_equal_radius[ei],
            elem_params[ej], o_j, R_j, elem_equal_radius[ej],
            X, warm_lambda[k], warm, tolerance, max_iterations, morph_steps, distance_min_blockiness,
            normal[k], point[k], work, system, morph, SOME_GENERAL,
        )
        overlap[k] = d
        status[k] = st
        iterations[k] = its
        # store the new midway point in body i's frame: R_bi^T (X - position_i)
        x, y, z = to_own_frame(position[bi], R_bi, X)
        warm_point[k, 0] = x
        warm_point[k, 1] = y
        warm_point[k, 2] = z
        warm_lambda[k] = lam
        warm_valid[k] = 1
