"""Independent reference for the midway-point contact (seed Eqs. 12-13), numpy + scipy only.

Written without the production kernels: its own F and grad F (seed Eq. 1 with octant
semi-axes, Eqs. 3-11), the midway point as the minimiser of max(F_i, F_j) (for convex
F, the KKT conditions of min t s.t. F_i <= t, F_j <= t are exactly Eq. 12 with
lambda^2 = mu_j / mu_i), polished by scipy.optimize.root on Eq. 12 itself, and the
surface points along n by brentq. Used by tests/contact and benchmarks/*_narrow.py.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, minimize, root


def rotation(q):
    """Rotation matrix of a unit quaternion (w, x, y, z), own frame -> world."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def own_value_grad(params, p):
    """F and grad F at own-frame points p (..., 3); params = (rx+, rx-, ry+, ry-, rz+, rz-, n1, n2)."""
    p = np.asarray(p, dtype=float)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    a = np.where(x >= 0, params[0], params[1])
    b = np.where(y >= 0, params[2], params[3])
    c = np.where(z >= 0, params[4], params[5])
    n1, n2 = params[6], params[7]
    X, Y, Z = np.abs(x) / a, np.abs(y) / b, np.abs(z) / c
    u = X**n2 + Y**n2
    F = u ** (n1 / n2) + Z**n1 - 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        outer = np.where(u > 0, n1 * u ** (n1 / n2 - 1.0), 0.0)
    gx = outer * X ** (n2 - 1.0) * np.sign(x) / a
    gy = outer * Y ** (n2 - 1.0) * np.sign(y) / b
    gz = n1 * Z ** (n1 - 1.0) * np.sign(z) / c
    return F, np.stack([gx, gy, gz], axis=-1)


class Element:
    """One element placed in the world: params, origin, rotation."""

    def __init__(self, params, origin, quat):
        self.params = np.asarray(params, dtype=float)
        self.origin = np.asarray(origin, dtype=float)
        self.rot = rotation(quat)

    def value_grad(self, X):
        F, g = own_value_grad(self.params, (np.asarray(X) - self.origin) @ self.rot)
        return F, g @ self.rot.T

    def value(self, X):
        return self.value_grad(X)[0]

    @property
    def equal_radius(self):
        p = self.params
        return float(np.prod([0.5 * (p[0] + p[1]), 0.5 * (p[2] + p[3]), 0.5 * (p[4] + p[5])]) ** (1 / 3))


def midway_point(e_i: Element, e_j: Element, xtol=1e-14):
    """(X0, lambda) of Eq. 12, high precision; raises RuntimeError if the polish fails."""
    r_i, r_j = e_i.equal_radius, e_j.equal_radius
    scale = min(r_i, r_j)
    start = e_i.origin + r_i / (r_i + r_j) * (e_j.origin - e_i.origin)
    # stage 1: min t s.t. F_i <= t, F_j <= t (t scaled as G-like, F + 1 > 0)
    cons = [
        {"type": "ineq", "fun": lambda v, e=e: v[3] - e.value(start + scale * v[:3])}
        for e in (e_i, e_j)
    ]
    v0 = np.array([0.0, 0.0, 0.0, max(e_i.value(start), e_j.value(start))])
    res = minimize(lambda v: v[3], v0, constraints=cons, method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
    X = start + scale * res.x[:3]
    gi = e_i.value_grad(X)[1]
    gj = e_j.value_grad(X)[1]
    lam = np.sqrt(max(np.linalg.norm(gi) / max(np.linalg.norm(gj), 1e-300), 1e-12))

    # stage 2: polish on Eq. 12 itself, unknowns scaled as in the production solver
    def eq12(v):
        Xv = X + scale * v[:3]
        Fi, gi = e_i.value_grad(Xv)
        Fj, gj = e_j.value_grad(Xv)
        return np.concatenate([scale * (gi + v[3] ** 2 * gj), [Fi - Fj]])

    sol = root(eq12, np.array([0.0, 0.0, 0.0, lam]), method="hybr", options={"xtol": xtol})
    if np.max(np.abs(eq12(sol.x))) > 1e-11:
        raise RuntimeError(f"reference polish failed: residual {np.max(np.abs(eq12(sol.x)))}")
    return X + scale * sol.x[:3], abs(sol.x[3])


def surface_distance(element: Element, X0, n, direction):
    """t with F(X0 + t n) = 0, t of sign `direction`: first sign change on a fine sample,
    then brentq. NaN when the line misses the element."""
    reach = 4.0 * float(np.max(element.params[:6])) + 4.0 * np.linalg.norm(X0 - element.origin)
    f = lambda t: element.value(X0 + direction * t * n)
    ts = np.linspace(0.0, reach, 4001)
    values = element.value(X0[None, :] + direction * ts[:, None] * n[None, :])
    change = np.nonzero(np.sign(values[1:]) != np.sign(values[:-1]))[0]
    if len(change) == 0:
        return np.nan
    k = change[0]
    t = brentq(f, ts[k], ts[k + 1], xtol=1e-16 * reach, rtol=1e-15, maxiter=500)
    return direction * t


def contact(e_i: Element, e_j: Element):
    """(overlap, normal, point, X0) by the seed's construction; overlap < 0 means apart."""
    X0, _ = midway_point(e_i, e_j)
    g = e_i.value_grad(X0)[1]
    n = g / np.linalg.norm(g)
    if e_i.value(X0) < 0:
        gamma = surface_distance(e_i, X0, n, +1.0)
        tau = surface_distance(e_j, X0, n, -1.0)
    else:  # apart: X0 outside both; surfaces lie back towards each centre
        gamma = surface_distance(e_i, X0, n, -1.0)
        tau = surface_distance(e_j, X0, n, +1.0)
    return gamma - tau, n, X0 + 0.5 * (gamma + tau) * n, X0


def random_quaternion(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)
