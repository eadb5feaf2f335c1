"""Normal contact law: Hertz elasticity (seed Eq. 14) with Hertz-type damping (Eq. 15).

Sign convention (pair.py): the normal n points from body i to body j, the overlap
delta > 0, and v_n = v_rel . n with v_rel the velocity of j relative to i at the contact
point (v_n < 0: approaching). The scalar normal force f_n acts on j along +n and on i
along -n (f_n > 0 pushes the bodies apart):

    f_n = 4/3 E* sqrt(R*) delta^(3/2) - C_n sqrt(8 m* E* sqrt(R* delta)) v_n

Clipping policy: by default (``clip_attraction=True`` in pair.py) the total normal force
is clipped at zero, f_n = max(f_n, 0), so that damping never pulls separating bodies
together (no cohesion). Without clipping the head-on restitution coefficient is exactly
e = exp(-pi |beta| / sqrt(1 - beta^2)), |beta| = C_n / sqrt(5/6) (LIGGGHTS's Hertz
damping); with clipping e is higher (C_n = 0.3: e = 0.4231 instead of 0.3352) and has no
closed form; ``restitution_from_damping(c_n, clipped=True)`` computes it from the
dimensionless impact ODE, which depends on C_n alone (the law is velocity-independent).
"""
import numpy as np

from pardem.jit import kernel

SQRT_5_6 = np.sqrt(5.0 / 6.0)
HERTZ_CONTACT_TIME_FACTOR = 2.9433  # t_c = 2.9433 delta_max / v for Hertz (physics.md)


# The policy pardem runs with: no attraction, so e > exp(-pi beta / sqrt(1 - beta^2)).
CLIP_NORMAL_FORCE = True
# The deepest overlap, as a fraction of the smaller equal-volume radius, Hertz's law is
# trusted with: a run stops at a deeper one (a blow-up, README "Blow-up detection").
MAX_OVERLAP_FRACTION = 0.3


@kernel(inline="always")
def hertz_elastic_force(delta, e_star, r_star):
    """F_n^e = 4/3 E* sqrt(R*) delta^(3/2) (seed Eq. 14)."""
    return (4.0 / 3.0) * e_star * np.sqrt(r_star) * delta * np.sqrt(delta)


@kernel(inline="always")
def hertz_damping_coefficient(delta, e_star, r_star, m_star, c_n):
    """c = C_n sqrt(8 m* E* sqrt(R* delta)) so that F_n^d = c v_n (seed Eq. 15 read as
    2 C_n sqrt(m* S_n), S_n = 2 E* sqrt(R* delta) the tangent normal stiffness)."""
    return c_n * np.sqrt(8.0 * m_star * e_star * np.sqrt(r_star * delta))


@kernel(inline="always")
def normal_force(delta, v_n, e_star, r_star, m_star, c_n, clip_attraction):
    """(f_n, f_n^e): total repulsive normal force on j along +n and its elastic part.

    f_n = F_n^e - c v_n (Eqs. 14-15); clipped at zero when clip_attraction is True."""
    elastic = hertz_elastic_force(delta, e_star, r_star)
    total = elastic - hertz_damping_coefficient(delta, e_star, r_star, m_star, c_n) * v_n
    if clip_attraction and total < 0.0:
        total = 0.0
    return total, elastic


@kernel
def hertz_max_overlap(speed, e_star, r_star, m_star):
    """Undamped head-on impact: delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)."""
    return (15.0 * m_star * speed * speed / (16.0 * e_star * np.sqrt(r_star))) ** 0.4


@kernel
def hertz_contact_time(speed, e_star, r_star, m_star):
    """Undamped head-on impact: t_c = 2.9433 delta_max / v."""
    return HERTZ_CONTACT_TIME_FACTOR * hertz_max_overlap(speed, e_star, r_star,
                                                         m_star) / speed


@kernel
def restitution_from_damping_unclipped(c_n):
    """e = exp(-pi |beta| / sqrt(1 - beta^2)), |beta| = C_n / sqrt(5/6), exact for the
    unclipped law; C_n >= sqrt(5/6) is overdamped (e = 0)."""
    beta = c_n / SQRT_5_6
    if beta >= 1.0:
        return 0.0
    return np.exp(-np.pi * beta / np.sqrt(1.0 - beta * beta))


@kernel
def damping_from_restitution_unclipped(e):
    """C_n = sqrt(5/6) |beta|, beta = ln e / sqrt(ln^2 e + pi^2) (inverse of the above)."""
    log_e = np.log(e)
    return SQRT_5_6 * abs(log_e) / np.sqrt(log_e * log_e + np.pi * np.pi)


@kernel
def _clipped_impact_restitution(c_n, steps_per_unit_time):
    """Restitution of the clipped law from the dimensionless impact ODE (m* = E* = R* =
    v = 1): x'' = -max(4/3 x^1.5 + C_n sqrt(8) x^0.25 x', 0), x(0) = 0, x'(0) = 1, by RK4;
    ends at the linearly interpolated return to x = 0."""
    h = 1.0 / steps_per_unit_time
    damping = c_n * np.sqrt(8.0)
    x, v = 0.0, 1.0
    for _ in range(100 * steps_per_unit_time):
        x0, v0 = x, v
        k1x, k1v = v, _clipped_acceleration(x, v, damping)
        k2x, k2v = v + 0.5 * h * k1v, _clipped_acceleration(x + 0.5 * h * k1x,
                                                            v + 0.5 * h * k1v, damping)
        k3x, k3v = v + 0.5 * h * k2v, _clipped_acceleration(x + 0.5 * h * k2x,
                                                            v + 0.5 * h * k2v, damping)
        k4x, k4v = v + h * k3v, _clipped_acceleration(x + h * k3x, v + h * k3v, damping)
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        if x <= 0.0 and v < 0.0:
            frac = x0 / (x0 - x)
            return -(v0 + frac * (v - v0))
    return 0.0


@kernel
def _clipped_acceleration(x, v, damping):
    """Overlap acceleration of the dimensionless clipped impact (x < 0 is free flight)."""
    if x <= 0.0:
        return 0.0
    force = (4.0 / 3.0) * x * np.sqrt(x) + damping * np.sqrt(np.sqrt(x)) * v
    return -force if force > 0.0 else 0.0


def restitution_from_damping(c_n, clipped):
    """Head-on restitution coefficient produced by damping coefficient C_n."""
    if clipped:
        return float(_clipped_impact_restitution(float(c_n), 20000))
    return float(restitution_from_damping_unclipped(float(c_n)))


def damping_from_restitution(e, clipped):
    """C_n that gives restitution e (0 < e <= 1); with clipping by bisection on the ODE
    (to 1e-10 in C_n)."""
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must lie in (0, 1], got {e}")
    if not clipped:
        return float(damping_from_restitution_unclipped(float(e)))
    low, high = 0.0, 5.0
    if restitution_from_damping(high, True) > e:
        raise ValueError(f"restitution {e} is below what the clipped law can reach")
    while high - low > 1e-10:
        mid = 0.5 * (low + high)
        if restitution_from_damping(mid, True) > e:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)
