"""Closed-form mass properties of superquadric and poly-superquadric elements.

All quantities are per unit density. An element is given by its parameter row
(r_x+, r_x-, r_y+, r_y-, r_z+, r_z-, n1, n2) (docs/internals.md); a plain superquadric
has r+ = r-. The building block is the first-octant moment of physics.md; a
poly-superquadric is the signed sum of its eight octants (seed Eqs. 3-11).
"""
from __future__ import annotations

import math

import numpy as np

# (sx, sy, sz) of the eight octants.
OCTANT_SIGNS = np.array(
    [(sx, sy, sz) for sx in (1.0, -1.0) for sy in (1.0, -1.0) for sz in (1.0, -1.0)]
)

# Exponents (i, j, k) of the monomials x^i y^j z^k needed for volume, first and second moments.
_FIRST_EXPONENTS = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def _log_beta(x: float, y: float) -> float:
    return math.lgamma(x) + math.lgamma(y) - math.lgamma(x + y)


def octant_moment(a: float, b: float, c: float, n1: float, n2: float, i: int, j: int, k: int) -> float:
    """int x^i y^j z^k dV over the first octant of the superquadric (a, b, c, n1, n2).

    physics.md's general first-octant moment with A = i+1, B = j+1, C = k+1:
    a^A b^B c^C G(A/n2) G(B/n2) / [n2^2 G((A+B)/n2 + 1)] * B(C/n1, (A+B)/n1 + 1) / n1.
    Evaluated in logarithms (lgamma) so that n up to 10 and any size stay in range.
    """
    big_a, big_b, big_c = i + 1.0, j + 1.0, k + 1.0
    log_moment = (
        big_a * math.log(a)
        + big_b * math.log(b)
        + big_c * math.log(c)
        + math.lgamma(big_a / n2)
        + math.lgamma(big_b / n2)
        - 2.0 * math.log(n2)
        - math.lgamma((big_a + big_b) / n2 + 1.0)
        + _log_beta(big_c / n1, (big_a + big_b) / n1 + 1.0)
        - math.log(n1)
    )
    return math.exp(log_moment)


def octant_semi_axes(params: np.ndarray, signs: np.ndarray) -> tuple[float, float, float]:
    """Semi-axes (a, b, c) a poly-superquadric uses in the octant of sign triple `signs`."""
    a = params[0] if signs[0] > 0 else params[1]
    b = params[2] if signs[1] > 0 else params[3]
    c = params[4] if signs[2] > 0 else params[5]
    return float(a), float(b), float(c)


def monomial_moment(params: np.ndarray, i: int, j: int, k: int) -> float:
    """int x^i y^j z^k dV over a whole (poly-)superquadric, about its own origin.

    Sum over the eight octants (physics.md): in octant (sx, sy, sz) the integral is
    sx^i sy^j sz^k times the first-octant moment with that octant's semi-axes.
    Summed axis by axis (z innermost, then y, then x), so that a moment odd in an axis
    whose two semi-axes are equal cancels exactly: a plain superquadric's centroid is
    0, not roundoff.
    """
    n1, n2 = float(params[6]), float(params[7])
    total = 0.0
    for sx in (1.0, -1.0):
        over_y = 0.0
        for sy in (1.0, -1.0):
            over_z = 0.0
            for sz in (1.0, -1.0):
                a, b, c = octant_semi_axes(params, (sx, sy, sz))
                over_z += sz**k * octant_moment(a, b, c, n1, n2, i, j, k)
            over_y += sy**j * over_z
        total += sx**i * over_y
    return total


def element_moments(params: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(volume, first moments (3,), second moments (3, 3)) about the element's own origin.

    first[i] = int x_i dV, second[i, j] = int x_i x_j dV, from `monomial_moment`.
    """
    volume = monomial_moment(params, 0, 0, 0)
    first = np.array([monomial_moment(params, *e) for e in _FIRST_EXPONENTS])
    second = np.empty((3, 3))
    for row in range(3):
        for col in range(row, 3):
            exponents = [0, 0, 0]
            exponents[row] += 1
            exponents[col] += 1
            second[row, col] = second[col, row] = monomial_moment(params, *exponents)
    return volume, first, second


def transform_moments(
    volume: float, first: np.ndarray, second: np.ndarray, rotation: np.ndarray, offset: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray]:
    """Moments of a body moved rigidly by X = R x + o (R = rotation, o = offset).

    int X dV = R m1 + V o;  int X X^T dV = R S R^T + (R m1) o^T + o (R m1)^T + V o o^T.
    """
    rotated_first = rotation @ first
    moved_first = rotated_first + volume * offset
    moved_second = (
        rotation @ second @ rotation.T
        + np.outer(rotated_first, offset)
        + np.outer(offset, rotated_first)
        + volume * np.outer(offset, offset)
    )
    return volume, moved_first, moved_second


def central_inertia(volume: float, first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centroid, inertia about the centroid) from moments about any origin.

    Parallel-axis theorem: the central second moment is S_c = S - V c c^T with
    c = m1 / V, and the inertia tensor is I = tr(S_c) 1 - S_c.
    """
    centroid = first / volume
    central_second = second - volume * np.outer(centroid, centroid)
    inertia = np.trace(central_second) * np.eye(3) - central_second
    return centroid, 0.5 * (inertia + inertia.T)


def principal_frame(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(principal moments ascending, principal axes as columns of a proper rotation).

    Each axis is signed so that its largest component is positive (a deterministic
    choice); the last one is flipped if needed so that det = +1.
    """
    moments, axes = np.linalg.eigh(inertia)
    largest = np.argmax(np.abs(axes), axis=0)
    axes = axes * np.sign(axes[largest, np.arange(3)])
    if np.linalg.det(axes) < 0.0:
        axes[:, 2] = -axes[:, 2]
    return moments, axes


def equal_volume_radius(volume: float) -> float:
    """Radius of the sphere of the same volume, (3 V / 4 pi)^(1/3)."""
    return (3.0 * volume / (4.0 * math.pi)) ** (1.0 / 3.0)
