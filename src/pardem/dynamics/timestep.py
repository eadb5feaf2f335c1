"""The time step: Rayleigh step, Hertz contact time, and the choice for dt = "auto".

physics.md: dt_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu));
a head-on Hertz impact at speed v lasts t_c = 2.9433 delta_max / v with
delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).

dt = "auto" is min(dt_safety x dt_R, t_c / HERTZ_STEPS_PER_CONTACT): the Rayleigh bound
resolves the elastic waves of the softest, smallest element; the Hertz bound resolves
the hardest impact the scene can produce.  That impact speed is the free fall from the
highest insertion-region corner or particle to the nearest floor (a wall whose normal
opposes gravity) below it, plus twice the largest given speed (two bodies head-on,
surface speed from spin included).  Written in plain Python (no Numba) so that
``pardem check`` starts fast.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pardem.errors import InputError
from pardem.forces import normal
from pardem.forces.effective import effective_modulus

if TYPE_CHECKING:
    from pardem.scene import Scene

HERTZ_STEPS_PER_CONTACT = 50.0


def rayleigh_time_step(radius: float, density: float, youngs_modulus: float, poisson_ratio: float) -> float:
    """Rayleigh-wave transit time across a sphere of this radius [s]."""
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    return math.pi * radius * math.sqrt(density / shear_modulus) / (0.1631 * poisson_ratio + 0.8766)


def _harmonic(x: float, y: float) -> float:
    """x y / (x + y) written so that y = inf gives x (a wall)."""
    return 1.0 / (1.0 / x + 1.0 / y)


def hertz_max_overlap(effective_mass: float, effective_modulus: float, effective_radius: float, speed: float) -> float:
    """Largest overlap of an undamped head-on Hertz impact at this speed [m]."""
    return float(normal.hertz_max_overlap(speed, effective_modulus, effective_radius, effective_mass))


def hertz_contact_time(effective_mass: float, effective_modulus: float, effective_radius: float, speed: float) -> float:
    """Duration of an undamped head-on Hertz impact at this speed [s]."""
    return float(normal.hertz_contact_time(speed, effective_modulus, effective_radius, effective_mass))


def hertz_max_force(effective_modulus: float, effective_radius: float, max_overlap: float) -> float:
    """Peak force of the impact: 4/3 E* sqrt(R*) delta_max^1.5 [N]."""
    return 4.0 / 3.0 * effective_modulus * math.sqrt(effective_radius) * max_overlap**1.5


@dataclass(frozen=True)
class TimeStepChoice:
    dt: float  # the step in use
    safe_dt: float  # what dt = "auto" gives
    rayleigh_dt: float  # smallest Rayleigh step over the shapes in use
    contact_time: float  # shortest Hertz contact time (inf: nothing moves)
    impact_speed: float  # the impact speed contact_time was computed for [m/s]
    reason: str  # why dt is what it is, one line
    warning: str | None  # set when a given dt exceeds safe_dt
    # set when that impact would overlap deeper than the blow-up limit (too soft a material)
    impact_warning: str | None = None


@dataclass(frozen=True)
class _Body:
    shape: str
    radius: float  # smallest element equal-volume radius
    mass: float
    youngs_modulus: float
    poisson_ratio: float
    material: str


def choose_time_step(scene: Scene) -> TimeStepChoice:
    """The step for this scene: the given dt, or the safe one for dt = "auto"."""
    bodies = _bodies_in_use(scene)
    given = scene.simulation.dt
    if not bodies:
        if given == "auto":
            raise InputError(scene.file, "simulation.dt", '"auto" needs at least one shape to size the step')
        return TimeStepChoice(given, math.inf, math.inf, math.inf, 0.0, "given in simulation.dt (no shapes)", None)

    rayleigh = [
        (rayleigh_time_step(b.radius, scene.materials[b.material].density, b.youngs_modulus, b.poisson_ratio), b)
        for b in bodies
    ]
    rayleigh_dt, rayleigh_body = min(rayleigh, key=lambda item: item[0])
    rayleigh_bound = scene.simulation.dt_safety * rayleigh_dt
    speed, fall, given_speed = _impact_speed(scene)
    contact_time, contact_what = min(_contacts(scene, bodies, speed), key=lambda c: c[0],
                                     default=(math.inf, "nothing"))[:2]
    hertz_bound = contact_time / HERTZ_STEPS_PER_CONTACT
    # against a wall only one body moves: the fall and the given speed once
    wall_speed = speed - given_speed
    impact_warning = _impact_warning(scene, bodies, speed, wall_speed)

    if rayleigh_bound <= hertz_bound:
        safe_reason = (
            f"{scene.simulation.dt_safety:g} x Rayleigh step {rayleigh_dt:.3g} s of shape '{rayleigh_body.shape}' "
            f"(R = {rayleigh_body.radius:.3g} m, material '{rayleigh_body.material}')"
        )
    else:
        sources = [f"free fall {fall:.3g} m"] if fall > 0.0 else []
        sources += [f"twice the largest given speed {given_speed:.3g} m/s"] if given_speed > 0.0 else []
        safe_reason = (
            f"Hertz contact time {contact_time:.3g} s / {HERTZ_STEPS_PER_CONTACT:g} for {contact_what} "
            f"at {speed:.3g} m/s ({' plus '.join(sources)})"
        )
    safe_dt = min(rayleigh_bound, hertz_bound)
    if given == "auto":
        return TimeStepChoice(safe_dt, safe_dt, rayleigh_dt, contact_time, speed, "auto: " + safe_reason, None,
                              impact_warning)
    warning = None
    if given > safe_dt:
        warning = (
            f"{scene.file}: simulation.dt: warning: {given:g} s exceeds the safe step {safe_dt:.3g} s "
            f"({safe_reason}); the run may be inaccurate or unstable"
        )
    return TimeStepChoice(given, safe_dt, rayleigh_dt, contact_time, speed, "given in simulation.dt", warning,
                          impact_warning)


def _bodies_in_use(scene: Scene) -> list[_Body]:
    """One entry per shape that bodies use (every shape when the scene has no bodies)."""
    names = [name for name, n in scene.bodies_per_shape().items() if n] or list(scene.shapes)
    return [_body(scene, name) for name in names]


def _body(scene: Scene, name: str) -> _Body:
    spec = scene.shapes[name]
    material = scene.materials[spec.material]
    return _Body(
        shape=name,
        radius=min(e.shape.equal_volume_radius for e in spec.shape.elements),
        mass=material.density * spec.shape.volume,
        youngs_modulus=material.youngs_modulus,
        poisson_ratio=material.poisson_ratio,
        material=material.name,
    )


def _wall(scene: Scene, material_name: str) -> _Body:
    """A rigid-body stand-in for a wall of this material: infinite mass and radius."""
    material = scene.materials[material_name]
    return _Body(f"a '{material_name}' wall", math.inf, math.inf, material.youngs_modulus,
                 material.poisson_ratio, material_name)


def _pair(a: _Body, b: _Body) -> tuple[float, float, float]:
    """(m*, E*, R*) of a contact of a with b (physics.md, "Contact forces")."""
    return (_harmonic(a.mass, b.mass),
            effective_modulus(a.youngs_modulus, a.poisson_ratio, b.youngs_modulus, b.poisson_ratio),
            _harmonic(a.radius, b.radius))


def impact_speed_for_overlap(scene: Scene, shape: str, other: str, overlap_fraction: float,
                             on_wall: bool = False) -> float:
    """The speed of an undamped head-on Hertz impact of `shape` on `other` (a shape, or
    with on_wall a wall material) whose deepest overlap is `overlap_fraction` x the
    smaller equal-volume radius: delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) for v."""
    a = _body(scene, shape)
    b = _wall(scene, other) if on_wall else _body(scene, other)
    m_star, e_star, r_star = _pair(a, b)
    overlap = overlap_fraction * min(a.radius, b.radius)
    return math.sqrt(16.0 * e_star * math.sqrt(r_star) * overlap**2.5 / (15.0 * m_star))


def _impact_speed(scene: Scene) -> tuple[float, float, float]:
    """(largest expected impact speed, the free-fall height and the given speed in it)."""
    g = math.sqrt(sum(c * c for c in scene.simulation.gravity))
    sources = [p.position for p in scene.particles]
    for ins in scene.insertions:
        lo, hi = ins.region
        sources += [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    fall = 0.0
    if g > 0.0 and sources:
        down = tuple(c / g for c in scene.simulation.gravity)
        floors = [w for w in scene.all_walls() if sum(n * d for n, d in zip(w.normal, down)) < 0.0]
        if floors:
            fall = max(
                min(w.signed_distance(x) / -sum(n * d for n, d in zip(w.normal, down)) for w in floors)
                for x in sources
            )
        else:  # no floor: bodies can only fall onto each other
            heights = [-sum(c * d for c, d in zip(x, down)) for x in sources]
            fall = max(heights) - min(heights)
    given = [_norm(p.velocity) + _norm(p.angular_velocity) * scene.shapes[p.shape].shape.bounding_radius
             for p in scene.particles]
    given += [_norm(ins.velocity) for ins in scene.insertions]
    given_speed = max(given, default=0.0)
    return math.sqrt(2.0 * g * fall) + 2.0 * given_speed, fall, given_speed


def _contacts(scene: Scene, bodies: list[_Body], speed: float,
              wall_speed: float | None = None) -> list[tuple[float, str, float, float]]:
    """(Hertz contact time, which pair, its deepest overlap / the smaller equal-volume
    radius, the impact speed) of every body-body pair at this impact speed and every
    body-wall pair at wall_speed (default: the same)."""
    wall_speed = speed if wall_speed is None else wall_speed
    walls = [_wall(scene, name) for name in sorted({w.material for w in scene.all_walls()})]
    found = []
    counts = scene.bodies_per_shape()
    for i, a in enumerate(bodies):
        # a shape meets itself only where the scene has two bodies of it (or none at all)
        others = [(b, f"shapes '{a.shape}' and '{b.shape}'", speed) for b in bodies[i:]
                  if b is not a or counts[a.shape] != 1]
        others += [(w, f"shape '{a.shape}' on {w.shape}", wall_speed) for w in walls]
        for b, what, v in others:
            if v <= 0.0:
                continue
            m_star, e_star, r_star = _pair(a, b)
            time = hertz_contact_time(m_star, e_star, r_star, v)
            depth = hertz_max_overlap(m_star, e_star, r_star, v) / min(a.radius, b.radius)
            found.append((time, what, depth, v))
    return found


def _impact_warning(scene: Scene, bodies: list[_Body], speed: float, wall_speed: float) -> str | None:
    """A warning when the hardest expected impact (two bodies head-on at `speed`, one on
    a wall at `wall_speed`) overlaps deeper than a run allows."""
    deepest = max(_contacts(scene, bodies, speed, wall_speed), key=lambda c: c[2], default=None)
    if deepest is None or not deepest[2] > normal.MAX_OVERLAP_FRACTION:
        return None
    _, what, depth, v = deepest
    return (f"{scene.file}: materials: warning: an impact of {what} at {v:.3g} m/s overlaps by "
            f"{depth:.2f} x the smaller equal-volume radius (Hertz), beyond the blow-up limit "
            f"{normal.MAX_OVERLAP_FRACTION}, where the run stops: raise youngs_modulus or lower "
            f"the speeds")


def _norm(v) -> float:
    return math.sqrt(sum(c * c for c in v))
