"""Warm midway-point solves in batches: the common case of a step, several pairs at a
time in SIMD (seed Eqs. 12-13).

In a bed most solves are warm pairs of plain elements (n1 = n2) that converge
within one or two Newton steps from the last step's midway point, followed by one or
two surface iterations each for gamma and tau. One such solve is a long chain of
dependent square roots and divisions; queued as columns of a structure-of-arrays batch,
the same arithmetic runs in straight-line loops that LLVM vectorises (four pairs per
AVX2 `vsqrtpd` / `vdivpd`), as forces.batch does for the contact laws.

A lane is exactly narrow.solve_element_pair_on's warm path for plain elements, on
scalars and without branches that leave it: plain_midway_newton's first two iterations
(the start evaluation; a Newton step through the closed-form bordered solve, taken as
the predicted exit when it is small, else in full, capped, behind the Armijo test, and
evaluated; a second step's predicted exit), then the separation estimate or at most two
surface iterations each (surface_distance). Every operation is the scalar path's, in
the same order, so a lane's result is the scalar solve's bit for bit
(tests/contact/test_warm_batch.py). A lane that would leave that path (a third Newton
step, a line search, a near-singular system, a third surface iteration, a failed warm
start) is flagged and re-solved by solve_element_pair itself: the batch is a fast path,
never a different answer. In the seed's bed it finishes 97 % of the solves while the
grains pour and all but 0.004 % once they have settled (benchmarks/README.md, "Warm
solves in SIMD batches").

Eligible pairs (`batchable`): both elements plain (superquadrics or poly-superquadrics:
a lane picks each octant's semi-axes by sign, as the scalar kernels do) with the same
blockiness n in {2, 4} and the distance-like exponent m = n
(contact.defaults.DISTANCE_MIN_BLOCKINESS <= n), so that every root is a square root
(narrow.blockiness_root) and every power a product (shapes.kernels._power); other pairs
keep the scalar solve.
"""
import math

from pardem.contact.narrow import (BORDERED_MIN_DET, DENSITY_FLOOR, LAMBDA_STEP_CAP,
                                   PREDICTED_STEP_FACTOR, SINGULAR_PIVOT, STEP_CAP,
                                   is_sphere, plain_taylor)
from pardem.jit import kernel
from pardem.shapes.kernels import octant_axes

# Pairs per batch: WB_ROWS (62) rows of WARM_BATCH float64, 15.5 KB, beside the contact
# laws' 15 KB queue in a 32 KB L1 data cache.
WARM_BATCH = 32

# Rows of the batch (WB_ROWS, WARM_BATCH), inputs: world origin and row-major rotation of
# each element, the warm start (world midway point, multiplier), the six semi-axes
# (r+x, r-x, r+y, r-y, r+z, r-z) and n of each element, the scale (the smaller
# equal-volume radius) ...
WB_OI = 0        # 0-2
WB_RI = 3        # 3-11
WB_OJ = 12       # 12-14
WB_RJ = 15       # 15-23
WB_X = 24        # 24-26
WB_LAM = 27
WB_AXES_I = 28   # 28-33, then WB_N_I
WB_N_I = 34
WB_AXES_J = 35   # 35-40, then WB_N_J
WB_N_J = 41
WB_SCALE = 42
# ... outputs
WB_OVERLAP = 43
WB_NORMAL = 44   # 44-46
WB_POINT = 47    # 47-49
WB_ITERATIONS = 50
WB_OK = 51       # 1.0: the lane's result stands; 0.0: re-solve with solve_element_pair
WB_MIDWAY = 52   # 52-54: the new midway point (world)
WB_NEW_LAM = 55  # |lambda| of the solution
# ... and between the two passes of solve_warm_batch
WB_STEP = 56     # 56-58: the point after the first full Newton step (i's frame)
WB_STEP_LAM = 59
WB_MERIT = 60    # |r|^2 at the start
WB_MORE = 61     # 1.0: the column needs the second pass
WB_ROWS = 62


@kernel(inline="always")
def batchable(p_i, p_j, distance_min_blockiness):
    """True when the pair's warm solve can run in a batch (module docstring)."""
    n = p_i[6]
    return (p_i[6] == p_i[7] and p_j[6] == p_j[7] and p_j[6] == n
            and (n == 2.0 or n == 4.0) and distance_min_blockiness <= n
            and not (is_sphere(p_i) and is_sphere(p_j)))  # two spheres: the closed form


@kernel(inline="always")
def queue_warm_pair(batch, column, o_i, R_i, o_j, R_j, X, lam, p_i, p_j, scale):
    """Queue one warm pair as `column` of the batch: solve_element_pair's arguments."""
    for a in range(3):
        batch[(WB_OI + a) * WARM_BATCH + column] = o_i[a]
        batch[(WB_OJ + a) * WARM_BATCH + column] = o_j[a]
        batch[(WB_X + a) * WARM_BATCH + column] = X[a]
        for b in range(3):
            batch[(WB_RI + 3 * a + b) * WARM_BATCH + column] = R_i[a, b]
            batch[(WB_RJ + 3 * a + b) * WARM_BATCH + column] = R_j[a, b]
    batch[WB_LAM * WARM_BATCH + column] = lam
    for a in range(6):
        batch[(WB_AXES_I + a) * WARM_BATCH + column] = p_i[a]
        batch[(WB_AXES_J + a) * WARM_BATCH + column] = p_j[a]
    batch[WB_N_I * WARM_BATCH + column] = p_i[6]
    batch[WB_N_J * WARM_BATCH + column] = p_j[6]
    batch[WB_SCALE * WARM_BATCH + column] = scale


# ------------------------------------------------ the scalar path's pieces, for n in {2, 4}


@kernel(inline="always")
def _grad_hess(x, y, z, axes, n, four):
    """shapes.kernels.plain_separable_grad_hess for n = 4 (four) or 2, where
    _power(t, n - 2, True) is 1.0 * t * t or 1.0 (written in place: each inlined helper
    costs Numba's front end compile time)."""
    ia, ib, ic = octant_axes(x, y, z, axes)
    X = abs(x) * ia
    Y = abs(y) * ib
    Z = abs(z) * ic
    xn2 = X * X if four else 1.0
    yn2 = Y * Y if four else 1.0
    zn2 = Z * Z if four else 1.0
    curvature = n * (n - 1.0)
    F = (xn2 * X) * X + (yn2 * Y) * Y + (zn2 * Z) * Z - 1.0
    return (F, n * xn2 * X * math.copysign(ia, x), n * yn2 * Y * math.copysign(ib, y),
            n * zn2 * Z * math.copysign(ic, z), curvature * xn2 * (ia * ia),
            curvature * yn2 * (ib * ib), curvature * zn2 * (ic * ic))


@kernel(inline="always")
def _grad(x, y, z, axes, n, four):
    """shapes.kernels.plain_separable_grad (n = 4 or 2, as _grad_hess)."""
    ia, ib, ic = octant_axes(x, y, z, axes)
    X = abs(x) * ia
    Y = abs(y) * ib
    Z = abs(z) * ic
    xn1 = (X * X if four else 1.0) * X
    yn1 = (Y * Y if four else 1.0) * Y
    zn1 = (Z * Z if four else 1.0) * Z
    F = xn1 * X + yn1 * Y + zn1 * Z - 1.0
    return (F, n * xn1 * math.copysign(ia, x), n * yn1 * math.copysign(ib, y),
            n * zn1 * math.copysign(ic, z))


@kernel(inline="always")
def _value_grad_diag(x, y, z, axes, n, four):
    """narrow.plain_value_grad_diag with the exponent m = n (> 1)."""
    F, g0, g1, g2, d0, d1, d2 = _grad_hess(x, y, z, axes, n, four)
    h = max(F + 1.0, DENSITY_FLOOR)
    inv_m = 1.0 / n
    root = math.sqrt(math.sqrt(h)) if four else math.sqrt(h)  # narrow.blockiness_root
    c = inv_m * root / h
    return root - 1.0, c * g0, c * g1, c * g2, c * d0, c * d1, c * d2, (inv_m - 1.0) / (h * c)


@kernel(inline="always")
def _own(x, y, z, axes, n, four):
    """narrow.plain_own."""
    G, g0, g1, g2, d0, d1, d2, w = _value_grad_diag(x, y, z, axes, n, four)
    return (G, g0, g1, g2, d0 + w * g0 * g0, w * g0 * g1, w * g0 * g2, d1 + w * g1 * g1,
            w * g1 * g2, d2 + w * g2 * g2)


@kernel(inline="always")
def _framed(x, y, z, ox, oy, oz, r00, r01, r02, r10, r11, r12, r20, r21, r22, axes, n,
            four):
    """narrow.plain_framed."""
    dx = x - ox
    dy = y - oy
    dz = z - oz
    G, g0, g1, g2, d0, d1, d2, w = _value_grad_diag(
        r00 * dx + r10 * dy + r20 * dz, r01 * dx + r11 * dy + r21 * dz,
        r02 * dx + r12 * dy + r22 * dz, axes, n, four)
    G0 = r00 * g0 + r01 * g1 + r02 * g2
    G1 = r10 * g0 + r11 * g1 + r12 * g2
    G2 = r20 * g0 + r21 * g1 + r22 * g2
    a0 = d0 * r00
    a1 = d1 * r01
    a2 = d2 * r02
    b0 = d0 * r10
    b1 = d1 * r11
    b2 = d2 * r12
    return (G, G0, G1, G2,
            a0 * r00 + a1 * r01 + a2 * r02 + w * G0 * G0,
            a0 * r10 + a1 * r11 + a2 * r12 + w * G0 * G1,
            a0 * r20 + a1 * r21 + a2 * r22 + w * G0 * G2,
            b0 * r10 + b1 * r11 + b2 * r12 + w * G1 * G1,
            b0 * r20 + b1 * r21 + b2 * r22 + w * G1 * G2,
            d0 * r20 * r20 + d1 * r21 * r21 + d2 * r22 * r22 + w * G2 * G2)


@kernel(inline="always")
def _surface_step(x0, y0, z0, nx, ny, nz, t, axes, n, inv_n, four):
    """One iteration of narrow.surface_distance: (t + dt, |dt|, slope != 0)."""
    F, g0, g1, g2 = _grad(x0 + t * nx, y0 + t * ny, z0 + t * nz, axes, n, four)
    h = max(F + 1.0, DENSITY_FLOOR)
    root = math.sqrt(math.sqrt(h)) if four else math.sqrt(h)
    slope = inv_n * root / h * (g0 * nx + g1 * ny + g2 * nz)
    dt = -(root - 1.0) / slope
    return t + dt, abs(dt), slope != 0.0


@kernel(inline="always")
def _surface_distance(x0, y0, z0, nx, ny, nz, t, length_tolerance, axes, n, four):
    """narrow.surface_distance from own-frame X0 and n, for at most two iterations:
    (t, settled) with settled False where the scalar loop would go on or fail."""
    inv_n = 1.0 / n
    previous = abs(t)
    t1, step1, ok1 = _surface_step(x0, y0, z0, nx, ny, nz, t, axes, n, inv_n, four)
    done1 = step1 <= length_tolerance or step1 * step1 * step1 <= length_tolerance * previous * previous
    t2, step2, ok2 = _surface_step(x0, y0, z0, nx, ny, nz, t1, axes, n, inv_n, four)
    done2 = step2 <= length_tolerance or step2 * step2 * step2 <= length_tolerance * step1 * step1
    settled = ok1 and (done1 or (ok2 and done2))
    t_end = t1 if done1 else t2
    return t_end, settled and t_end == t_end


# ------------------------------------------------------------------- one lane's steps


@kernel(inline="always")
def _lane_pose(batch, c):
    """Column c's world pose of element i, j's pose in i's frame (narrow.relative_pose),
    the reciprocal semi-axes of i and j (shapes.kernels.reciprocal_axes), n and the
    scale, as tuples of scalars."""
    oi0 = batch[(WB_OI + 0) * WARM_BATCH + c]
    oi1 = batch[(WB_OI + 1) * WARM_BATCH + c]
    oi2 = batch[(WB_OI + 2) * WARM_BATCH + c]
    i00 = batch[(WB_RI + 0) * WARM_BATCH + c]
    i01 = batch[(WB_RI + 1) * WARM_BATCH + c]
    i02 = batch[(WB_RI + 2) * WARM_BATCH + c]
    i10 = batch[(WB_RI + 3) * WARM_BATCH + c]
    i11 = batch[(WB_RI + 4) * WARM_BATCH + c]
    i12 = batch[(WB_RI + 5) * WARM_BATCH + c]
    i20 = batch[(WB_RI + 6) * WARM_BATCH + c]
    i21 = batch[(WB_RI + 7) * WARM_BATCH + c]
    i22 = batch[(WB_RI + 8) * WARM_BATCH + c]
    j00 = batch[(WB_RJ + 0) * WARM_BATCH + c]
    j01 = batch[(WB_RJ + 1) * WARM_BATCH + c]
    j02 = batch[(WB_RJ + 2) * WARM_BATCH + c]
    j10 = batch[(WB_RJ + 3) * WARM_BATCH + c]
    j11 = batch[(WB_RJ + 4) * WARM_BATCH + c]
    j12 = batch[(WB_RJ + 5) * WARM_BATCH + c]
    j20 = batch[(WB_RJ + 6) * WARM_BATCH + c]
    j21 = batch[(WB_RJ + 7) * WARM_BATCH + c]
    j22 = batch[(WB_RJ + 8) * WARM_BATCH + c]
    dx = batch[(WB_OJ + 0) * WARM_BATCH + c] - oi0
    dy = batch[(WB_OJ + 1) * WARM_BATCH + c] - oi1
    dz = batch[(WB_OJ + 2) * WARM_BATCH + c] - oi2
    world_i = (oi0, oi1, oi2, i00, i01, i02, i10, i11, i12, i20, i21, i22)
    relative = (i00 * dx + i10 * dy + i20 * dz, i01 * dx + i11 * dy + i21 * dz,
                i02 * dx + i12 * dy + i22 * dz,
                i00 * j00 + i10 * j10 + i20 * j20, i00 * j01 + i10 * j11 + i20 * j21,
                i00 * j02 + i10 * j12 + i20 * j22,
                i01 * j00 + i11 * j10 + i21 * j20, i01 * j01 + i11 * j11 + i21 * j21,
                i01 * j02 + i11 * j12 + i21 * j22,
                i02 * j00 + i12 * j10 + i22 * j20, i02 * j01 + i12 * j11 + i22 * j21,
                i02 * j02 + i12 * j12 + i22 * j22)
    axes = ((1.0 / batch[(WB_AXES_I + 0) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_I + 1) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_I + 2) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_I + 3) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_I + 4) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_I + 5) * WARM_BATCH + c]),
            (1.0 / batch[(WB_AXES_J + 0) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_J + 1) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_J + 2) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_J + 3) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_J + 4) * WARM_BATCH + c],
             1.0 / batch[(WB_AXES_J + 5) * WARM_BATCH + c]))
    return world_i, relative, axes, batch[WB_N_I * WARM_BATCH + c], batch[WB_SCALE * WARM_BATCH + c]


@kernel(inline="always")
def _lane_evaluate(x, y, z, lam, relative, axes, n, four, scale):
    """plain_midway_newton's evaluation at (x, y, z, lam): G, gradient and Hessian of
    both elements and the residual's |r|^2 and max |r| (plain_residual)."""
    ox, oy, oz, r00, r01, r02, r10, r11, r12, r20, r21, r22 = relative
    axes_i, axes_j = axes
    own_i = _own(x, y, z, axes_i, n, four)
    framed_j = _framed(x, y, z, ox, oy, oz, r00, r01, r02, r10, r11, r12, r20, r21, r22,
                       axes_j, n, four)
    G_i, gi0, gi1, gi2 = own_i[0], own_i[1], own_i[2], own_i[3]
    G_j, gj0, gj1, gj2 = framed_j[0], framed_j[1], framed_j[2], framed_j[3]
    l2 = lam * lam
    d = G_i - G_j
    total = d * d
    worst = abs(d)
    r = scale * (gi0 + l2 * gj0)
    total += r * r
    worst = max(worst, abs(r))
    r = scale * (gi1 + l2 * gj1)
    total += r * r
    worst = max(worst, abs(r))
    r = scale * (gi2 + l2 * gj2)
    total += r * r
    worst = max(worst, abs(r))
    return own_i, framed_j, total, worst


@kernel(inline="always")
def _lane_newton_step(own_i, framed_j, lam, scale):
    """plain_fill_system (mu = 0) and solve_bordered_4x4's closed form: (du0, du1, du2,
    dlambda, closed), closed False where the scalar solve would eliminate with pivoting
    or regularise."""
    G_i, gi0, gi1, gi2, hi0, hi1, hi2, hi3, hi4, hi5 = own_i
    G_j, gj0, gj1, gj2, hj0, hj1, hj2, hj3, hj4, hj5 = framed_j
    l2 = lam * lam
    s2 = scale * scale
    m00 = s2 * (hi0 + l2 * hj0) + 0.0  # + mu, as plain_fill_system: -0.0 becomes 0.0
    m01 = s2 * (hi1 + l2 * hj1)
    m02 = s2 * (hi2 + l2 * hj2)
    m11 = s2 * (hi3 + l2 * hj3) + 0.0
    m12 = s2 * (hi4 + l2 * hj4)
    m22 = s2 * (hi5 + l2 * hj5) + 0.0
    b0 = 2.0 * lam * scale * gj0
    b1 = 2.0 * lam * scale * gj1
    b2 = 2.0 * lam * scale * gj2
    c0 = scale * (gi0 - gj0)
    c1 = scale * (gi1 - gj1)
    c2 = scale * (gi2 - gj2)
    q0 = -scale * (gi0 + l2 * gj0)
    q1 = -scale * (gi1 + l2 * gj1)
    q2 = -scale * (gi2 + l2 * gj2)
    q3 = -(G_i - G_j)
    largest = max(0.0, abs(m00), abs(m01), abs(m02), abs(b0), abs(c0), abs(m11),
                  abs(m12), abs(b1), abs(c1), abs(m22), abs(b2), abs(c2))
    cc = c0 * c0 + c1 * c1 + c2 * c2
    kappa = largest / cc
    k0 = kappa * c0
    k1 = kappa * c1
    k2 = kappa * c2
    a00 = m00 + k0 * c0
    a01 = m01 + k0 * c1
    a02 = m02 + k0 * c2
    a11 = m11 + k1 * c1
    a12 = m12 + k1 * c2
    a22 = m22 + k2 * c2
    n00 = a11 * a22 - a12 * a12
    n01 = a02 * a12 - a01 * a22
    n02 = a01 * a12 - a02 * a11
    n11 = a00 * a22 - a02 * a02
    n12 = a01 * a02 - a00 * a12
    n22 = a00 * a11 - a01 * a01
    det_a = a00 * n00 + a01 * n01 + a02 * n02
    z0 = n00 * b0 + n01 * b1 + n02 * b2
    z1 = n01 * b0 + n11 * b1 + n12 * b2
    z2 = n02 * b0 + n12 * b1 + n22 * b2
    cz = c0 * z0 + c1 * z1 + c2 * z2
    size_a = max(abs(a00), abs(a11), abs(a22), abs(a01), abs(a02), abs(a12))
    scale4 = largest * largest * largest * largest
    closed = (cc > 0.0 and largest > 0.0
              and abs(det_a) >= BORDERED_MIN_DET * size_a * size_a * size_a
              and abs(cz) >= BORDERED_MIN_DET * scale4
              and not abs(cz) / (512.0 * scale4) < SINGULAR_PIVOT)
    r0 = q0 + k0 * q3
    r1 = q1 + k1 * q3
    r2 = q2 + k2 * q3
    y0 = n00 * r0 + n01 * r1 + n02 * r2
    y1 = n01 * r0 + n11 * r1 + n12 * r2
    y2 = n02 * r0 + n12 * r1 + n22 * r2
    cy = c0 * y0 + c1 * y1 + c2 * y2
    dlam = (cy - det_a * q3) / cz
    inverse_det = 1.0 / det_a
    return ((y0 - z0 * dlam) * inverse_det, (y1 - z1 * dlam) * inverse_det,
            (y2 - z2 * dlam) * inverse_det, dlam, closed)


@kernel(inline="always")
def _lane_predicted(own_i, framed_j, x, y, z, lam, du0, du1, du2, dlam, scale):
    """plain_midway_newton's exit on a predicted step: the Taylor model's values and
    gradients at the new point, and the point and multiplier."""
    e0 = scale * du0
    e1 = scale * du1
    e2 = scale * du2
    G_i, gi = plain_taylor(own_i[0], own_i[1:4], own_i[4:10], e0, e1, e2)
    G_j, gj = plain_taylor(framed_j[0], framed_j[1:4], framed_j[4:10], e0, e1, e2)
    return (G_i, gi[0], gi[1], gi[2], G_j, gj[0], gj[1], gj[2], x + e0, y + e1, z + e2,
            lam + dlam)


@kernel(inline="always")
def _lane_small(du0, du1, du2, dlam, lam, closed, predicted_step):
    """The step is finite and small enough for the predicted exit: (finite, small)."""
    step = math.sqrt(du0 * du0 + du1 * du1 + du2 * du2)
    finite = closed and step < math.inf and abs(dlam) < math.inf
    return finite, finite and step <= predicted_step and abs(dlam) <= predicted_step * abs(lam)


@kernel(inline="always")
def _lane_contact(x, y, z, G_i, gi0, gi1, gi2, G_j, gj0, gj1, gj2, relative, axes, n,
                  four, length_tolerance):
    """solve_element_pair_on after a converged midway point: the separation estimate
    (apart) or contact_from_midway's surface points (touching). Returns (overlap,
    normal, point in i's frame, settled)."""
    ox, oy, oz, r00, r01, r02, r10, r11, r12, r20, r21, r22 = relative
    axes_i, axes_j = axes
    norm_i = math.sqrt(gi0 ** 2 + gi1 ** 2 + gi2 ** 2)
    nx = gi0 / norm_i
    ny = gi1 / norm_i
    nz = gi2 / norm_i
    norm_j = math.sqrt(gj0 ** 2 + gj1 ** 2 + gj2 ** 2)
    apart_estimate = -G_i / norm_i + -G_j / norm_j
    slope_j = gj0 * nx + gj1 * ny + gj2 * nz
    # gamma: i's surface along n (its own frame: to_own_frame with the identity)
    gamma, settled_i = _surface_distance(
        1.0 * (x - 0.0) + 0.0 * (y - 0.0) + 0.0 * (z - 0.0),
        0.0 * (x - 0.0) + 1.0 * (y - 0.0) + 0.0 * (z - 0.0),
        0.0 * (x - 0.0) + 0.0 * (y - 0.0) + 1.0 * (z - 0.0),
        1.0 * nx + 0.0 * ny + 0.0 * nz, 0.0 * nx + 1.0 * ny + 0.0 * nz,
        0.0 * nx + 0.0 * ny + 1.0 * nz, -G_i / norm_i, length_tolerance, axes_i, n, four)
    # tau: j's surface, j posed by (o_ij, R_ij)
    dx = x - ox
    dy = y - oy
    dz = z - oz
    tau, settled_j = _surface_distance(
        r00 * dx + r10 * dy + r20 * dz, r01 * dx + r11 * dy + r21 * dz,
        r02 * dx + r12 * dy + r22 * dz, r00 * nx + r10 * ny + r20 * nz,
        r01 * nx + r11 * ny + r21 * nz, r02 * nx + r12 * ny + r22 * nz,
        -G_j / slope_j, length_tolerance, axes_j, n, four)
    half = 0.5 * (gamma + tau)
    if G_i < 0.0:
        return (gamma - tau, nx, ny, nz, x + half * nx, y + half * ny, z + half * nz,
                norm_i > 0.0 and slope_j < 0.0 and settled_i and settled_j)
    return apart_estimate, nx, ny, nz, x, y, z, True


@kernel(inline="always")
def _put(batch, row, c, value, keep):
    """batch[row, c] = value unless keep (then it is written back unchanged: no branch
    in the loop, so LLVM vectorises it)."""
    at = row * WARM_BATCH + c
    batch[at] = batch[at] if keep else value


@kernel(inline="always")
def _lane_store(batch, c, world_i, mid_x, mid_y, mid_z, mid_lam, contact, iterations, ok,
                keep):
    """Column c's outputs in world coordinates (narrow.to_parent_frame), unless keep."""
    oi0, oi1, oi2, i00, i01, i02, i10, i11, i12, i20, i21, i22 = world_i
    overlap, nx, ny, nz, px, py, pz, _ = contact
    _put(batch, WB_MIDWAY + 0, c, oi0 + i00 * mid_x + i01 * mid_y + i02 * mid_z, keep)
    _put(batch, WB_MIDWAY + 1, c, oi1 + i10 * mid_x + i11 * mid_y + i12 * mid_z, keep)
    _put(batch, WB_MIDWAY + 2, c, oi2 + i20 * mid_x + i21 * mid_y + i22 * mid_z, keep)
    _put(batch, WB_POINT + 0, c, oi0 + i00 * px + i01 * py + i02 * pz, keep)
    _put(batch, WB_POINT + 1, c, oi1 + i10 * px + i11 * py + i12 * pz, keep)
    _put(batch, WB_POINT + 2, c, oi2 + i20 * px + i21 * py + i22 * pz, keep)
    _put(batch, WB_NORMAL + 0, c, i00 * nx + i01 * ny + i02 * nz, keep)
    _put(batch, WB_NORMAL + 1, c, i10 * nx + i11 * ny + i12 * nz, keep)
    _put(batch, WB_NORMAL + 2, c, i20 * nx + i21 * ny + i22 * nz, keep)
    _put(batch, WB_NEW_LAM, c, abs(mid_lam), keep)
    _put(batch, WB_OVERLAP, c, overlap, keep)
    _put(batch, WB_ITERATIONS, c, iterations, keep)
    _put(batch, WB_OK, c, 1.0 if ok else 0.0, keep)


# ------------------------------------------------------------------------- the batch


@kernel
def solve_warm_batch(batch, count, tolerance, max_iterations):
    """The warm solves of the batch's first `count` columns (module docstring): writes
    the outputs WB_OVERLAP, WB_NORMAL, WB_POINT, WB_MIDWAY (world), WB_NEW_LAM,
    WB_ITERATIONS and WB_OK, as narrow.solve_element_pair returns them. A column with
    WB_OK = 0 is to be re-solved by solve_element_pair from its inputs, which stay.

    The first pass takes every column to the start evaluation and one Newton step
    (done when the start has converged or the step is small enough for the predicted
    exit). The second, run when some column needs it, takes such a column's full step,
    evaluates there (done when it has converged, after the Armijo test) and takes the
    predicted exit of a second step: plain_midway_newton's first two iterations. Both
    passes are one loop body (Numba's front end compiles each inlined helper per call
    site: one body halves the compile)."""
    predicted_step = PREDICTED_STEP_FACTOR * math.sqrt(tolerance)
    more_count = 0
    for second in range(2):
        if second == 1 and more_count == 0:
            break
        for c in range(count):
            world_i, relative, axes, n, scale = _lane_pose(batch, c)
            four = n == 4.0
            oi0, oi1, oi2, i00, i01, i02, i10, i11, i12, i20, i21, i22 = world_i
            dx = batch[(WB_X + 0) * WARM_BATCH + c] - oi0
            dy = batch[(WB_X + 1) * WARM_BATCH + c] - oi1
            dz = batch[(WB_X + 2) * WARM_BATCH + c] - oi2
            # the first pass starts from the warm start in i's own frame
            # (narrow.to_own_frame), the second from the first's full step; every load
            # is unconditional, a select picks (a load under a branch is not vectorised)
            first = second == 0
            later = not first
            x_step = batch[(WB_STEP + 0) * WARM_BATCH + c]
            y_step = batch[(WB_STEP + 1) * WARM_BATCH + c]
            z_step = batch[(WB_STEP + 2) * WARM_BATCH + c]
            lam_step = batch[WB_STEP_LAM * WARM_BATCH + c]
            x = i00 * dx + i10 * dy + i20 * dz if first else x_step
            y = i01 * dx + i11 * dy + i21 * dz if first else y_step
            z = i02 * dx + i12 * dy + i22 * dz if first else z_step
            lam_start = batch[WB_LAM * WARM_BATCH + c]
            lam = lam_start if first else lam_step
            own_i, framed_j, merit, worst = _lane_evaluate(x, y, z, lam, relative, axes, n,
                                                           four, scale)
            # the Armijo test on |r|^2 after a full step (alpha = 1)
            merit_start = batch[WB_MERIT * WARM_BATCH + c]
            accepted = first | (merit <= (1.0 - 1e-4 * 1.0) * merit_start)
            converged = accepted and worst < tolerance
            du0, du1, du2, dlam, closed = _lane_newton_step(own_i, framed_j, lam, scale)
            finite, small = _lane_small(du0, du1, du2, dlam, lam, closed, predicted_step)
            predicted = accepted and max_iterations >= 1 + second and small
            (G_i, gi0, gi1, gi2, G_j, gj0, gj1, gj2, xn, yn, zn,
             lamn) = _lane_predicted(own_i, framed_j, x, y, z, lam, du0, du1, du2, dlam,
                                     scale)
            if converged:
                G_i, gi0, gi1, gi2 = own_i[0], own_i[1], own_i[2], own_i[3]
                G_j, gj0, gj1, gj2 = framed_j[0], framed_j[1], framed_j[2], framed_j[3]
                xn, yn, zn, lamn = x, y, z, lam
            contact = _lane_contact(xn, yn, zn, G_i, gi0, gi1, gi2, G_j, gj0, gj1, gj2,
                                    relative, axes, n, four, scale * tolerance)
            done = converged or predicted
            waiting = batch[WB_MORE * WARM_BATCH + c] != 0.0
            _lane_store(batch, c, world_i, xn, yn, zn, lamn, contact,
                        float(second + (0 if converged else 1)), done and contact[7],
                        later and not waiting)
            # the first pass leaves, for the second (which keeps them), its capped full step
            # (plain_midway_newton) and |r|^2 where it is not done
            more = first and not done and max_iterations >= 1 and finite
            step = math.sqrt(du0 * du0 + du1 * du1 + du2 * du2)
            shrink = STEP_CAP / step if step > STEP_CAP else 1.0
            lam_cap = LAMBDA_STEP_CAP * abs(lam)
            dlam = min(max(dlam, -lam_cap), lam_cap)
            _put(batch, WB_STEP + 0, c, x + 1.0 * scale * (du0 * shrink), later)
            _put(batch, WB_STEP + 1, c, y + 1.0 * scale * (du1 * shrink), later)
            _put(batch, WB_STEP + 2, c, z + 1.0 * scale * (du2 * shrink), later)
            _put(batch, WB_STEP_LAM, c, lam + 1.0 * dlam, later)
            _put(batch, WB_MERIT, c, merit, later)
            _put(batch, WB_MORE, c, 1.0 if more else 0.0, later)
            more_count += 1 if more else 0
