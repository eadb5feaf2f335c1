"""Effective pair properties of a contact (physics.md, "Contact forces").

A rigid wall is a body with E = inf, R = inf and m = inf; every formula below is
written as a sum of reciprocals so that those limits come out exactly (1/inf = 0):
E* -> E_i / (1 - nu_i^2), R* -> R_i, m* -> m_i.
"""
from pardem.jit import kernel


@kernel
def effective_modulus(e_i, nu_i, e_j, nu_j):
    """E* from 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j (seed Eq. 14's E*; equal
    materials give E / [2 (1 - nu^2)])."""
    return 1.0 / ((1.0 - nu_i * nu_i) / e_i + (1.0 - nu_j * nu_j) / e_j)


@kernel
def effective_shear_modulus(e_i, nu_i, e_j, nu_j):
    """Mindlin's G* from 1/G* = (2 - nu_i)/G_i + (2 - nu_j)/G_j, G = E / [2 (1 + nu)]."""
    g_i = e_i / (2.0 * (1.0 + nu_i))
    g_j = e_j / (2.0 * (1.0 + nu_j))
    return 1.0 / ((2.0 - nu_i) / g_i + (2.0 - nu_j) / g_j)


@kernel
def slip_ratio(e_i, nu_i, e_j, nu_j):
    """delta_t,max / (mu_s delta_n) = E* / (4 G*), the inverse of Mindlin's stiffness ratio
    k_t / k_n. Equal materials (and any material on a rigid wall) give the seed's
    (2 - nu) / [2 (1 - nu)] (Eq. 16-17's delta_t,max, dimensionally corrected)."""
    return effective_modulus(e_i, nu_i, e_j, nu_j) / (
        4.0 * effective_shear_modulus(e_i, nu_i, e_j, nu_j))


@kernel
def effective_radius(r_i, r_j):
    """R* = R_i R_j / (R_i + R_j) of the volume-equivalent radii; R_j = inf -> R_i."""
    return 1.0 / (1.0 / r_i + 1.0 / r_j)


@kernel
def effective_mass(m_i, m_j):
    """m* = m_i m_j / (m_i + m_j) of the two bodies' masses; m_j = inf -> m_i."""
    return 1.0 / (1.0 / m_i + 1.0 / m_j)
