"""The scene file (TOML, docs/interface.md) parsed into validated, immutable objects.

``load_scene(path)`` and ``parse_scene(text, file)`` return a ``Scene`` or raise
``InputError`` whose one line names the file, the key path and the problem.  Every
value is checked where it is read, so the key path in an error is exact
(``shapes.grain.blockiness[0]``, ``particles[3].orientation``).

Conventions beyond interface.md, fixed here:
- A material ``default`` (Table 1 of the seed) always exists; a shape or wall that names
  no material uses it; a scene may redefine it.  ``rigid = true`` means E = inf and is
  for walls only.
- A default interaction (Table 1: mu_s = 0.3, mu_r = 0, C_n = C_t = 0.3) applies to every
  pair of materials not listed in ``[[interactions]]``; a listed pair takes Table 1
  values for the keys it leaves out.  ``restitution = e`` is converted to the C_n that
  gives e under the force law pardem runs (normal force clipped at zero; forces.normal).
- An insertion region holds the whole inserted bodies: body centres are drawn from the
  region shrunk by the shape's bounding radius (``Insertion.centre_region``).  A region
  is accepted when it is at least one bounding diameter wide on every axis and the
  bodies fill at most ``INSERT_MAX_FILL`` of its volume (random sequential insertion of
  spheres jams near 0.38; pardem.insertion tests the true shapes, not bounding spheres).
- ``[container]`` is shorthand for axis-aligned walls on the faces of ``box``;
  ``open_top`` leaves out the +z face.  Particle centres and insertion regions must lie
  inside the container (above it is allowed when the top is open) and on the inner
  side of every wall.
"""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Literal, Mapping

import tomli  # TOML 1.1 (multi-line inline tables); the standard tomllib reads 1.0 only

from pardem.contact import defaults as contact_defaults
from pardem.errors import InputError
from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric
from pardem.shapes.superquadric import MAX_BLOCKINESS, MIN_BLOCKINESS

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Shape = Superquadric | PolySuperquadric | MultiSuperquadric

# Defaults the contact and time-step code may tune; documented in the README.
NEWTON_TOLERANCE_DEFAULT = contact_defaults.NEWTON_TOLERANCE
NEWTON_MAX_ITERATIONS_DEFAULT = contact_defaults.NEWTON_MAX_ITERATIONS
SKIN_FRACTION_DEFAULT = 0.1  # skin = this x the smallest equal-volume diameter
DT_SAFETY_DEFAULT = 0.2  # dt = "auto": this x the Rayleigh step (dynamics/timestep.py)
OUTPUT_EVERY_DEFAULT = 0.01
CHECKPOINT_EVERY_DEFAULT = 0.1
BALANCE_EVERY_DEFAULT = 0.05
STOP_AT_REST_DEFAULT = 0.0  # off: run to t_end / steps
REST_HOLD_DEFAULT = 0.06  # simulated seconds the kinetic energy must stay below the threshold
GRAVITY_DEFAULT: Vec3 = (0.0, 0.0, -9.81)
INSERT_MAX_FILL = 0.25

DEFAULT_MATERIAL_NAME = "default"
# Table 1 of the seed.
TABLE1_DENSITY = 2500.0
TABLE1_YOUNGS_MODULUS = 1e8
TABLE1_POISSON_RATIO = 0.25
TABLE1_FRICTION = 0.3
TABLE1_ROLLING_FRICTION = 0.0
TABLE1_DAMPING_NORMAL = 0.3
TABLE1_DAMPING_TANGENTIAL = 0.3

SHAPE_KINDS = ("superquadric", "poly-superquadric", "multi-superquadric")
AXES = ("x", "y", "z")
_IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)
_ZERO: Vec3 = (0.0, 0.0, 0.0)


# ----------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class SimulationSettings:
    dt: float | Literal["auto"]
    t_end: float | None  # exactly one of t_end and steps is set
    steps: int | None
    gravity: Vec3
    output: str
    output_every: float  # simulated seconds between frames
    checkpoint_every: float  # simulated seconds between restart points; 0: never
    decomposition_axis: Literal["x", "y", "z"]
    balance_every: float  # simulated seconds between load balancing; 0: never
    dt_safety: float  # fraction of the Rayleigh step that dt = "auto" uses
    # stop once the kinetic energy per body stays below stop_at_rest x m g d_eq (mean
    # body) at every frame for rest_hold simulated seconds; 0: never stop early
    stop_at_rest: float = STOP_AT_REST_DEFAULT
    rest_hold: float = REST_HOLD_DEFAULT

    def step_count(self, dt: float) -> int:
        """The run's steps: `steps`, or t_end in steps of dt (rounded up, but not past a
        whole number of steps that t_end / dt misses by roundoff)."""
        if self.steps is not None:
            return int(self.steps)
        return int(math.ceil(self.t_end / dt - 1e-9))

    def steps_between_frames(self, dt: float) -> int:
        """output_every in steps of dt (at least one)."""
        return max(1, int(round(self.output_every / dt)))

    def frame_count(self, steps: int, dt: float) -> int:
        """Frames a run of `steps` writes: the start, every steps_between_frames, and the
        last step when it is off that schedule."""
        every = self.steps_between_frames(dt)
        return 1 + steps // every + (1 if steps % every else 0)


@dataclass(frozen=True)
class ContactSettings:
    newton_tolerance: float
    newton_max_iterations: int
    skin: float  # neighbour-list skin [m]


@dataclass(frozen=True)
class Material:
    name: str
    density: float
    youngs_modulus: float  # inf for a rigid material
    poisson_ratio: float

    @property
    def rigid(self) -> bool:
        return math.isinf(self.youngs_modulus)

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class Interaction:
    materials: tuple[str, str]
    friction: float  # mu_s
    rolling_friction: float  # mu_r
    damping_normal: float  # C_n (derived from restitution when that was given)
    damping_tangential: float  # C_t
    restitution: float | None  # as given in the scene, else None


@dataclass(frozen=True)
class ShapeSpec:
    name: str
    index: int  # shape id: position in the scene's shape list
    kind: str
    shape: Shape
    material: str


@dataclass(frozen=True)
class Particle:
    shape: str
    position: Vec3
    velocity: Vec3
    orientation: Quat  # unit
    angular_velocity: Vec3  # world frame


@dataclass(frozen=True)
class Insertion:
    shape: str
    count: int
    region: tuple[Vec3, Vec3]  # (lo, hi): holds the whole bodies
    seed: int
    velocity: Vec3

    def centre_region(self, bounding_radius: float) -> tuple[Vec3, Vec3]:
        """The box the body centres are drawn from: the region shrunk by the radius."""
        lo, hi = self.region
        return (
            tuple(v + bounding_radius for v in lo),  # type: ignore[return-value]
            tuple(v - bounding_radius for v in hi),
        )


@dataclass(frozen=True)
class Wall:
    point: Vec3
    normal: Vec3  # unit, into the domain
    material: str

    def signed_distance(self, x: Vec3) -> float:
        return sum((x[k] - self.point[k]) * self.normal[k] for k in range(3))


@dataclass(frozen=True)
class Container:
    lo: Vec3
    hi: Vec3
    open_top: bool
    material: str

    def walls(self) -> tuple[Wall, ...]:
        """The box's faces as walls with inward normals; +z is the top."""
        faces = []
        for axis in range(3):
            for corner, sign in ((self.lo, 1.0), (self.hi, -1.0)):
                if axis == 2 and sign < 0 and self.open_top:
                    continue
                normal = tuple(sign if k == axis else 0.0 for k in range(3))
                faces.append(Wall(point=corner, normal=normal, material=self.material))  # type: ignore[arg-type]
        return tuple(faces)

    def holds(self, x: Vec3) -> bool:
        """Whether x is inside the box (or above it, when the top is open)."""
        for k in range(3):
            if x[k] < self.lo[k] or (x[k] > self.hi[k] and not (k == 2 and self.open_top)):
                return False
        return True


@dataclass(frozen=True)
class Scene:
    file: str  # the file name as given, for messages
    path: Path | None  # None for a scene parsed from a string
    text: str  # the scene file's text, stored in the output
    simulation: SimulationSettings
    contact: ContactSettings
    materials: Mapping[str, Material]
    default_interaction: Interaction
    interactions: tuple[Interaction, ...]
    shapes: Mapping[str, ShapeSpec]  # in shape-id order
    particles: tuple[Particle, ...]
    insertions: tuple[Insertion, ...]
    walls: tuple[Wall, ...]  # the explicit [[walls]] only; see all_walls()
    container: Container | None

    @property
    def shape_names(self) -> tuple[str, ...]:
        return tuple(self.shapes)

    @property
    def particle_count(self) -> int:
        return len(self.particles) + sum(ins.count for ins in self.insertions)

    def bodies_per_shape(self) -> dict[str, int]:
        """Every shape's number of bodies, explicit and inserted (0 for an unused one)."""
        counts = {name: 0 for name in self.shapes}
        for particle in self.particles:
            counts[particle.shape] += 1
        for insertion in self.insertions:
            counts[insertion.shape] += insertion.count
        return counts

    def require_particles(self) -> None:
        """Bad input for a run: a scene that defines shapes but no body (a scene file
        may leave them out, e.g. to check its shapes, but there is nothing to run)."""
        if self.particle_count == 0:
            raise InputError(self.file, "particles", "the scene has no particles to run: "
                             "give [[particles]] or [[insert]]")

    def all_walls(self) -> tuple[Wall, ...]:
        """Explicit walls followed by the container's faces."""
        return self.walls + (self.container.walls() if self.container else ())

    def material_of(self, shape_name: str) -> Material:
        return self.materials[self.shapes[shape_name].material]

    def interaction(self, material_a: str, material_b: str) -> Interaction:
        """The pair parameters of two materials (in either order)."""
        for entry in self.interactions:
            if sorted(entry.materials) == sorted((material_a, material_b)):
                return entry
        return self.default_interaction


def normal_damping_from_restitution(restitution: float) -> float:
    """C_n that makes a head-on impact rebound with `restitution` under the force law
    pardem uses: the total normal force clipped at zero (forces.normal, CLIP_NORMAL_FORCE).
    With clipping there is no closed form; the relation is solved numerically."""
    from pardem.forces.normal import CLIP_NORMAL_FORCE, damping_from_restitution

    if restitution >= 1.0:
        return 0.0
    return damping_from_restitution(restitution, clipped=CLIP_NORMAL_FORCE)


# ----------------------------------------------------------------------------- entry points


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; InputError on any problem, missing file included."""
    file = str(path)
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(file, "", "file not found") from None
    except IsADirectoryError:
        raise InputError(file, "", "is a directory, not a scene file") from None
    except OSError as exc:
        raise InputError(file, "", f"cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(file, f"byte {exc.start}", "not UTF-8 text (a TOML file must be)") from None
    return parse_scene(text, file=file, path=path)


def parse_scene(text: str, file: str = "<string>", path: Path | None = None) -> Scene:
    """Parse and validate scene text; ``file`` names it in error messages."""
    try:
        document = tomli.loads(text)
    except tomli.TOMLDecodeError as exc:
        raise _syntax_error(file, exc) from None
    return _SceneReader(file, path).read(document, text, path)


_TOML_LOCATION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def _syntax_error(file: str, exc: tomli.TOMLDecodeError) -> InputError:
    message = str(exc)
    found = _TOML_LOCATION.search(message)
    if found:
        location = f"line {found.group(1)}, column {found.group(2)}"
        message = message[: found.start()]
    else:
        location = "end of file" if "end of document" in message else "TOML"
        message = message.replace("(at end of document)", "").strip()
    return InputError(file, location, f"TOML syntax error: {message}")


# ----------------------------------------------------------------------------- key paths

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _join(path: str, key: str) -> str:
    key = key if _BARE_KEY.match(key) else '"' + key.replace('"', '\\"') + '"'
    return f"{path}.{key}" if path else key


def _index(path: str, i: int) -> str:
    return f"{path}[{i}]"


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return f"a {type(value).__name__}"


def _suggest(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def _fmt(x: float) -> str:
    return f"{x:g}"


# ----------------------------------------------------------------------------- reader


class _SceneReader:
    """Validates one parsed TOML document; ``self.file`` names it in every error."""

    def __init__(self, file: str, path: Path | None) -> None:
        self.file = file
        # Without an output key the frames go to SCENE.h5 in the working directory.
        self.default_output = path.with_suffix(".h5").name if path is not None else "pardem.h5"

    def error(self, key: str, message: str) -> InputError:
        return InputError(self.file, key, message)

    # --- typed values ---------------------------------------------------------------

    def table(self, value: Any, path: str, allowed: tuple[str, ...] | None) -> dict:
        """A table whose keys are all in ``allowed`` (None: any key)."""
        if not isinstance(value, dict):
            raise self.error(path, f"expected a table, got {_type_name(value)}")
        if allowed is not None:
            for key in value:
                if key not in allowed:
                    raise self.error(_join(path, key), "unknown key" + _suggest(key, allowed))
        return value

    def number(
        self,
        value: Any,
        path: str,
        *,
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        high_open: bool = False,
        allow_inf: bool = False,
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(path, f"expected a number, got {_type_name(value)}")
        x = float(value)
        if math.isnan(x) or (math.isinf(x) and not allow_inf):
            raise self.error(path, f"must be finite, got {x!r}")
        too_low = low is not None and (x <= low if low_open else x < low)
        too_high = high is not None and (x >= high if high_open else x > high)
        if too_low or too_high:
            raise self.error(path, f"must be {_range_text(low, high, low_open, high_open)}, got {_fmt(x)}")
        return x

    def positive(self, value: Any, path: str) -> float:
        return self.number(value, path, low=0.0, low_open=True)

    def non_negative(self, value: Any, path: str) -> float:
        return self.number(value, path, low=0.0)

    def integer(self, value: Any, path: str, *, low: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(path, f"expected an integer, got {_type_name(value)}")
        if value < low:
            raise self.error(path, f"must be at least {low}, got {value}")
        return value

    def string(self, value: Any, path: str, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(value, str):
            raise self.error(path, f"expected a string, got {_type_name(value)}")
        if choices is not None and value not in choices:
            options = ", ".join(f"'{c}'" for c in choices)
            raise self.error(path, f"must be one of {options}, got '{value}'" + _suggest(value, choices))
        return value

    def boolean(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(path, f"expected true or false, got {_type_name(value)}")
        return value

    def array(self, value: Any, path: str, length: int | None = None) -> list:
        if not isinstance(value, list):
            raise self.error(path, f"expected a list, got {_type_name(value)}")
        if length is not None and len(value) != length:
            raise self.error(path, f"expected a list of {length} values, got {len(value)}")
        return value

    def vector(self, value: Any, path: str, check: Callable[[Any, str], float] | None = None) -> Vec3:
        items = self.array(value, path, 3)
        check = check or self.number
        return tuple(check(v, _index(path, i)) for i, v in enumerate(items))  # type: ignore[return-value]

    def quaternion(self, value: Any, path: str) -> Quat:
        items = self.array(value, path, 4)
        q = [self.number(v, _index(path, i)) for i, v in enumerate(items)]
        norm = math.sqrt(sum(v * v for v in q))
        if not norm > 1e-12 or not math.isfinite(norm):
            raise self.error(path, "a zero quaternion is not a rotation")
        return tuple(v / norm for v in q)  # type: ignore[return-value]

    def direction(self, value: Any, path: str) -> Vec3:
        v = self.vector(value, path)
        norm = math.sqrt(sum(c * c for c in v))
        if not norm > 0.0 or not math.isfinite(norm):
            raise self.error(path, "a zero vector has no direction")
        return tuple(c / norm for c in v)  # type: ignore[return-value]

    def box(self, value: Any, path: str) -> tuple[Vec3, Vec3]:
        corners = self.array(value, path, 2)
        lo = self.vector(corners[0], _index(path, 0))
        hi = self.vector(corners[1], _index(path, 1))
        for k, axis in enumerate(AXES):
            if not lo[k] < hi[k]:
                raise self.error(
                    path, f"the lower corner must be below the upper one on every axis; on {axis}: "
                    f"{_fmt(lo[k])} >= {_fmt(hi[k])}"
                )
        return lo, hi

    def blockiness(self, value: Any, path: str) -> tuple[float, float]:
        items = self.array(value, path, 2)
        return tuple(  # type: ignore[return-value]
            self.number(v, _index(path, i), low=MIN_BLOCKINESS, high=MAX_BLOCKINESS) for i, v in enumerate(items)
        )

    def name_ref(self, value: Any, path: str, defined: Mapping[str, Any], what: str) -> str:
        name = self.string(value, path)
        if name not in defined:
            raise self.error(path, f"undefined {what} '{name}'" + _suggest(name, defined))
        return name

    # --- the document ---------------------------------------------------------------

    def read(self, document: dict, text: str, path: Path | None) -> Scene:
        top = self.table(
            document,
            "",
            ("simulation", "contact", "materials", "interactions", "shapes", "particles", "insert", "walls", "container"),
        )
        if "simulation" not in top:
            raise self.error("simulation", "missing table [simulation] (it needs t_end or steps)")
        simulation = self.read_simulation(top["simulation"])
        materials = self.read_materials(top.get("materials", {}))
        default_interaction = Interaction(
            (DEFAULT_MATERIAL_NAME, DEFAULT_MATERIAL_NAME),
            TABLE1_FRICTION,
            TABLE1_ROLLING_FRICTION,
            TABLE1_DAMPING_NORMAL,
            TABLE1_DAMPING_TANGENTIAL,
            None,
        )
        interactions = self.read_interactions(top.get("interactions", []), materials)
        shapes = self.read_shapes(top.get("shapes", {}), materials)
        contact = self.read_contact(top.get("contact", {}), shapes)
        container = self.read_container(top["container"], materials) if "container" in top else None
        walls = self.read_walls(top.get("walls", []), materials)
        particles = self.read_particles(top.get("particles", []), shapes, container, walls)
        insertions = self.read_insertions(top.get("insert", []), shapes, container, walls)
        return Scene(
            file=self.file,
            path=path,
            text=text,
            simulation=simulation,
            contact=contact,
            materials=MappingProxyType(materials),
            default_interaction=default_interaction,
            interactions=interactions,
            shapes=MappingProxyType(shapes),
            particles=particles,
            insertions=insertions,
            walls=walls,
            container=container,
        )

    def read_simulation(self, value: Any) -> SimulationSettings:
        p = "simulation"
        keys = (
            "dt", "t_end", "steps", "gravity", "output", "output_every", "checkpoint_every",
            "decomposition_axis", "balance_every", "dt_safety", "stop_at_rest", "rest_hold",
        )  # fmt: skip
        t = self.table(value, p, keys)
        dt: float | Literal["auto"] = "auto"
        if "dt" in t:
            dt = "auto" if t["dt"] == "auto" else self.positive_or_auto(t["dt"], _join(p, "dt"))
        if ("t_end" in t) == ("steps" in t):
            raise self.error(p, "give exactly one of 't_end' and 'steps'")
        t_end = self.positive(t["t_end"], _join(p, "t_end")) if "t_end" in t else None
        steps = self.integer(t["steps"], _join(p, "steps"), low=1) if "steps" in t else None
        gravity = self.vector(t["gravity"], _join(p, "gravity")) if "gravity" in t else GRAVITY_DEFAULT
        output = self.string(t.get("output", self.default_output), _join(p, "output"))
        if not output.strip():
            raise self.error(_join(p, "output"), "must name a file")
        stop_at_rest = self.non_negative(t.get("stop_at_rest", STOP_AT_REST_DEFAULT), _join(p, "stop_at_rest"))
        if stop_at_rest > 0.0 and not any(gravity):
            raise self.error(_join(p, "stop_at_rest"), "needs gravity: the threshold is a multiple of m g d_eq")
        return SimulationSettings(
            dt=dt,
            t_end=t_end,
            steps=steps,
            gravity=gravity,
            output=output,
            output_every=self.positive(t.get("output_every", OUTPUT_EVERY_DEFAULT), _join(p, "output_every")),
            checkpoint_every=self.non_negative(
                t.get("checkpoint_every", CHECKPOINT_EVERY_DEFAULT), _join(p, "checkpoint_every")
            ),
            decomposition_axis=self.string(t.get("decomposition_axis", "x"), _join(p, "decomposition_axis"), AXES),  # type: ignore[arg-type]
            balance_every=self.non_negative(t.get("balance_every", BALANCE_EVERY_DEFAULT), _join(p, "balance_every")),
            dt_safety=self.number(
                t.get("dt_safety", DT_SAFETY_DEFAULT), _join(p, "dt_safety"), low=0.0, low_open=True, high=1.0
            ),
            stop_at_rest=stop_at_rest,
            rest_hold=self.non_negative(t.get("rest_hold", REST_HOLD_DEFAULT), _join(p, "rest_hold")),
        )

    def positive_or_auto(self, value: Any, path: str) -> float:
        if isinstance(value, str):
            raise self.error(path, f"expected a number or \"auto\", got {_type_name(value)}")
        return self.positive(value, path)

    def read_contact(self, value: Any, shapes: dict[str, ShapeSpec]) -> ContactSettings:
        p = "contact"
        t = self.table(value, p, ("newton_tolerance", "newton_max_iterations", "skin"))
        if "skin" in t:
            skin = self.positive(t["skin"], _join(p, "skin"))
        elif shapes:
            skin = SKIN_FRACTION_DEFAULT * 2.0 * min(s.shape.equal_volume_radius for s in shapes.values())
        else:
            skin = 0.0  # no shapes, no bodies: nothing to list
        return ContactSettings(
            newton_tolerance=self.positive(
                t.get("newton_tolerance", NEWTON_TOLERANCE_DEFAULT), _join(p, "newton_tolerance")
            ),
            newton_max_iterations=self.integer(
                t.get("newton_max_iterations", NEWTON_MAX_ITERATIONS_DEFAULT), _join(p, "newton_max_iterations"), low=1
            ),
            skin=skin,
        )

    def read_materials(self, value: Any) -> dict[str, Material]:
        materials = {
            DEFAULT_MATERIAL_NAME: Material(
                DEFAULT_MATERIAL_NAME, TABLE1_DENSITY, TABLE1_YOUNGS_MODULUS, TABLE1_POISSON_RATIO
            )
        }
        for name, entry in self.table(value, "materials", None).items():
            p = _join("materials", name)
            t = self.table(entry, p, ("density", "youngs_modulus", "poisson_ratio", "rigid"))
            rigid = self.boolean(t["rigid"], _join(p, "rigid")) if "rigid" in t else False
            for key in ("density", "poisson_ratio") + (() if rigid else ("youngs_modulus",)):
                if key not in t:
                    raise self.error(_join(p, key), "missing" + (" (or give rigid = true)" if key == "youngs_modulus" else ""))
            if rigid and "youngs_modulus" in t:
                raise self.error(_join(p, "youngs_modulus"), "a rigid material has no Young's modulus; drop one of the two")
            youngs = math.inf if rigid else self.positive(t["youngs_modulus"], _join(p, "youngs_modulus"))
            materials[name] = Material(
                name=name,
                density=self.positive(t["density"], _join(p, "density")),
                youngs_modulus=youngs,
                poisson_ratio=self.number(t["poisson_ratio"], _join(p, "poisson_ratio"), low=-1.0, low_open=True, high=0.5),
            )
        return materials

    def read_interactions(self, value: Any, materials: dict[str, Material]) -> tuple[Interaction, ...]:
        entries = self.array(value, "interactions")
        seen: dict[tuple[str, str], int] = {}
        result = []
        for i, entry in enumerate(entries):
            p = _index("interactions", i)
            t = self.table(
                entry, p,
                ("materials", "friction", "rolling_friction", "damping_normal", "restitution", "damping_tangential"),
            )  # fmt: skip
            if "materials" not in t:
                raise self.error(_join(p, "materials"), "missing: the pair of material names")
            pair_path = _join(p, "materials")
            pair = self.array(t["materials"], pair_path, 2)
            names = tuple(self.name_ref(v, _index(pair_path, k), materials, "material") for k, v in enumerate(pair))
            key = tuple(sorted(names))
            if key in seen:
                raise self.error(pair_path, f"pair {list(names)} already given in interactions[{seen[key]}]")
            seen[key] = i  # type: ignore[index]
            if "damping_normal" in t and "restitution" in t:
                raise self.error(p, "give either 'damping_normal' or 'restitution', not both")
            restitution = None
            if "restitution" in t:
                restitution = self.number(t["restitution"], _join(p, "restitution"), low=0.0, low_open=True, high=1.0)
                damping_normal = normal_damping_from_restitution(restitution)
            else:
                damping_normal = self.non_negative(t.get("damping_normal", TABLE1_DAMPING_NORMAL), _join(p, "damping_normal"))
            result.append(
                Interaction(
                    materials=names,  # type: ignore[arg-type]
                    friction=self.non_negative(t.get("friction", TABLE1_FRICTION), _join(p, "friction")),
                    rolling_friction=self.non_negative(
                        t.get("rolling_friction", TABLE1_ROLLING_FRICTION), _join(p, "rolling_friction")
                    ),
                    damping_normal=damping_normal,
                    damping_tangential=self.non_negative(
                        t.get("damping_tangential", TABLE1_DAMPING_TANGENTIAL), _join(p, "damping_tangential")
                    ),
                    restitution=restitution,
                )
            )
        return tuple(result)

    # --- shapes ---------------------------------------------------------------------

    def read_shapes(self, value: Any, materials: dict[str, Material]) -> dict[str, ShapeSpec]:
        shapes: dict[str, ShapeSpec] = {}
        for name, entry in self.table(value, "shapes", None).items():
            p = _join("shapes", name)
            t = self.table(entry, p, None)
            if "kind" not in t:
                raise self.error(_join(p, "kind"), "missing: one of " + ", ".join(f"'{k}'" for k in SHAPE_KINDS))
            kind = self.string(t["kind"], _join(p, "kind"), SHAPE_KINDS)
            common = ("kind", "material", "equal_volume_diameter")
            if kind == "superquadric":
                self.table(t, p, common + ("semi_axes", "blockiness"))
                build = self.single_builder(t, p, plain=True)
            elif kind == "poly-superquadric":
                self.table(t, p, common + ("semi_axes_plus", "semi_axes_minus", "blockiness"))
                build = self.single_builder(t, p, plain=False)
            else:
                self.table(t, p, common + ("elements",))
                build = self.multi_builder(t, p)
            material = self.name_ref(t.get("material", DEFAULT_MATERIAL_NAME), _join(p, "material"), materials, "material")
            if materials[material].rigid:
                raise self.error(_join(p, "material"), f"'{material}' is rigid; only walls may be rigid")
            shape = self.construct(build, 1.0, p)
            if "equal_volume_diameter" in t:
                diameter = self.positive(t["equal_volume_diameter"], _join(p, "equal_volume_diameter"))
                shape = self.construct(build, diameter / (2.0 * shape.equal_volume_radius), p)
            shapes[name] = ShapeSpec(name=name, index=len(shapes), kind=kind, shape=shape, material=material)
        return shapes

    def construct(self, build: Callable[[float], Shape], scale: float, path: str) -> Shape:
        # The values were checked already; a ValueError left is a geometric one.
        try:
            return build(scale)
        except ValueError as exc:
            raise self.error(path, str(exc)) from None

    def required(self, t: dict, path: str, key: str) -> Any:
        if key not in t:
            raise self.error(_join(path, key), "missing")
        return t[key]

    def single_builder(self, t: dict, p: str, *, plain: bool) -> Callable[[float], Superquadric | PolySuperquadric]:
        """Check a (poly-)superquadric's keys; return a function building it at a scale."""
        n1, n2 = self.blockiness(self.required(t, p, "blockiness"), _join(p, "blockiness"))
        if plain:
            a, b, c = self.vector(self.required(t, p, "semi_axes"), _join(p, "semi_axes"), self.positive)
            return lambda s: Superquadric(s * a, s * b, s * c, n1, n2)
        plus = self.vector(self.required(t, p, "semi_axes_plus"), _join(p, "semi_axes_plus"), self.positive)
        minus = self.vector(self.required(t, p, "semi_axes_minus"), _join(p, "semi_axes_minus"), self.positive)
        return lambda s: PolySuperquadric(
            plus=tuple(s * r for r in plus), minus=tuple(s * r for r in minus), n1=n1, n2=n2
        )

    def multi_builder(self, t: dict, p: str) -> Callable[[float], MultiSuperquadric]:
        elements_path = _join(p, "elements")
        entries = self.array(self.required(t, p, "elements"), elements_path)
        if not entries:
            raise self.error(elements_path, "a multi-superquadric needs at least one element")
        parts = []
        for i, entry in enumerate(entries):
            ep = _index(elements_path, i)
            e = self.table(entry, ep, ("semi_axes", "semi_axes_plus", "semi_axes_minus", "blockiness", "offset", "orientation"))
            has_plain = "semi_axes" in e
            has_poly = "semi_axes_plus" in e or "semi_axes_minus" in e
            if has_plain and has_poly:
                raise self.error(ep, "give 'semi_axes' or 'semi_axes_plus'/'semi_axes_minus', not both")
            if not has_plain and not has_poly:
                raise self.error(_join(ep, "semi_axes"), "missing (or give semi_axes_plus and semi_axes_minus)")
            build = self.single_builder(e, ep, plain=has_plain)
            offset = self.vector(e["offset"], _join(ep, "offset")) if "offset" in e else _ZERO
            orientation = self.quaternion(e["orientation"], _join(ep, "orientation")) if "orientation" in e else _IDENTITY
            parts.append((build, offset, orientation))
        return lambda s: MultiSuperquadric(
            [Element(build(s), offset=tuple(s * v for v in offset), orientation=q) for build, offset, q in parts]
        )

    # --- bodies and boundaries -------------------------------------------------------

    def read_container(self, value: Any, materials: dict[str, Material]) -> Container:
        p = "container"
        t = self.table(value, p, ("box", "open_top", "material"))
        lo, hi = self.box(self.required(t, p, "box"), _join(p, "box"))
        return Container(
            lo=lo,
            hi=hi,
            open_top=self.boolean(t["open_top"], _join(p, "open_top")) if "open_top" in t else False,
            material=self.name_ref(t.get("material", DEFAULT_MATERIAL_NAME), _join(p, "material"), materials, "material"),
        )

    def read_walls(self, value: Any, materials: dict[str, Material]) -> tuple[Wall, ...]:
        walls = []
        for i, entry in enumerate(self.array(value, "walls")):
            p = _index("walls", i)
            t = self.table(entry, p, ("point", "normal", "material"))
            walls.append(
                Wall(
                    point=self.vector(self.required(t, p, "point"), _join(p, "point")),
                    normal=self.direction(self.required(t, p, "normal"), _join(p, "normal")),
                    material=self.name_ref(t.get("material", DEFAULT_MATERIAL_NAME), _join(p, "material"), materials, "material"),
                )
            )
        return tuple(walls)

    def read_particles(
        self, value: Any, shapes: dict[str, ShapeSpec], container: Container | None, walls: tuple[Wall, ...]
    ) -> tuple[Particle, ...]:
        particles = []
        for i, entry in enumerate(self.array(value, "particles")):
            p = _index("particles", i)
            t = self.table(entry, p, ("shape", "position", "velocity", "orientation", "angular_velocity"))
            shape = self.name_ref(self.required(t, p, "shape"), _join(p, "shape"), shapes, "shape")
            position = self.vector(self.required(t, p, "position"), _join(p, "position"))
            self.check_inside([position], _join(p, "position"), "is", container, walls)
            particles.append(
                Particle(
                    shape=shape,
                    position=position,
                    velocity=self.vector(t["velocity"], _join(p, "velocity")) if "velocity" in t else _ZERO,
                    orientation=self.quaternion(t["orientation"], _join(p, "orientation")) if "orientation" in t else _IDENTITY,
                    angular_velocity=(
                        self.vector(t["angular_velocity"], _join(p, "angular_velocity")) if "angular_velocity" in t else _ZERO
                    ),
                )
            )
        return tuple(particles)

    def read_insertions(
        self, value: Any, shapes: dict[str, ShapeSpec], container: Container | None, walls: tuple[Wall, ...]
    ) -> tuple[Insertion, ...]:
        insertions = []
        for i, entry in enumerate(self.array(value, "insert")):
            p = _index("insert", i)
            t = self.table(entry, p, ("shape", "count", "region", "seed", "velocity"))
            shape_name = self.name_ref(self.required(t, p, "shape"), _join(p, "shape"), shapes, "shape")
            count = self.integer(self.required(t, p, "count"), _join(p, "count"), low=1)
            region_path = _join(p, "region")
            lo, hi = self.box(self.required(t, p, "region"), region_path)
            corners = [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
            self.check_inside(corners, region_path, "extends", container, walls)
            self.check_capacity(shapes[shape_name], count, lo, hi, region_path)
            insertions.append(
                Insertion(
                    shape=shape_name,
                    count=count,
                    region=(lo, hi),
                    seed=self.integer(t.get("seed", 0), _join(p, "seed"), low=0),
                    velocity=self.vector(t["velocity"], _join(p, "velocity")) if "velocity" in t else _ZERO,
                )
            )
        return tuple(insertions)

    def check_capacity(self, spec: ShapeSpec, count: int, lo: Vec3, hi: Vec3, path: str) -> None:
        radius = spec.shape.bounding_radius
        for k, axis in enumerate(AXES):
            if hi[k] - lo[k] < 2.0 * radius:
                raise self.error(
                    path, f"{_fmt(hi[k] - lo[k])} m wide on {axis}, narrower than the bounding diameter "
                    f"{_fmt(2.0 * radius)} m of shape '{spec.name}'"
                )
        region_volume = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])
        bodies_volume = count * spec.shape.volume
        if bodies_volume > INSERT_MAX_FILL * region_volume:
            raise self.error(
                path, f"too small for {count} bodies of shape '{spec.name}': they would fill "
                f"{bodies_volume / region_volume:.3g} of its volume, more than {INSERT_MAX_FILL}; "
                f"enlarge the region to at least {_fmt(bodies_volume / INSERT_MAX_FILL)} m^3 or lower the count"
            )

    def check_inside(
        self, points: list[Vec3], path: str, verb: str, container: Container | None, walls: tuple[Wall, ...]
    ) -> None:
        if container is not None and not all(container.holds(x) for x in points):
            box = f"[{list(container.lo)}, {list(container.hi)}]"
            raise self.error(path, f"{verb} outside the container box {box}")
        for i, wall in enumerate(walls):
            if any(wall.signed_distance(x) < 0.0 for x in points):
                raise self.error(path, f"{verb} behind walls[{i}] (its normal points into the domain)")


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is not None and high is not None:
        if not low_open and not high_open:
            return f"between {_fmt(low)} and {_fmt(high)}"
        return f"in {'(' if low_open else '['}{_fmt(low)}, {_fmt(high)}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {_fmt(low)}"
    return f"{'<' if high_open else '<='} {_fmt(high)}"
