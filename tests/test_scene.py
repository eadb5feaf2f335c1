"""pardem.scene: good scenes parse into the right objects; every bad input is one InputError
naming the file and the exact key path."""
from __future__ import annotations

import dataclasses
import math

import pytest

from pardem.errors import InputError
from pardem.scene import (
    DT_SAFETY_DEFAULT,
    NEWTON_MAX_ITERATIONS_DEFAULT,
    NEWTON_TOLERANCE_DEFAULT,
    SKIN_FRACTION_DEFAULT,
    load_scene,
    normal_damping_from_restitution,
    parse_scene,
)

SIM = "[simulation]\nt_end = 0.1\n"
GRAIN = """
[shapes.grain]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0035]
blockiness = [4.0, 4.0]
"""
BOX = """
[container]
box = [[0.0, 0.0, 0.0], [0.06, 0.06, 0.06]]
open_top = true
"""

# The example of docs/interface.md, its second element's inline table over two lines as
# there (TOML 1.1).
INTERFACE_EXAMPLE = """
[simulation]
dt = 1e-5
t_end = 1.0
gravity = [0.0, 0.0, -9.81]
output = "bed.h5"
output_every = 0.01
checkpoint_every = 0.1
decomposition_axis = "x"
balance_every = 0.05

[materials.glass]
density = 2500.0
youngs_modulus = 1e8
poisson_ratio = 0.25

[materials.steel]
density = 7800.0
poisson_ratio = 0.3
rigid = true

[[interactions]]
materials = ["glass", "glass"]
friction = 0.3
rolling_friction = 0.0
damping_normal = 0.3
damping_tangential = 0.3

[shapes.grain]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0035]
blockiness = [4.0, 4.0]
material = "glass"

[shapes.pebble]
kind = "poly-superquadric"
semi_axes_plus = [0.003, 0.0025, 0.0025]
semi_axes_minus = [0.002, 0.0025, 0.0018]
blockiness = [3.0, 3.0]

[shapes.peanut]
kind = "multi-superquadric"
elements = [
  { semi_axes = [0.002, 0.002, 0.002], blockiness = [2.0, 2.0], offset = [-0.0015, 0, 0] },
  { semi_axes = [0.002, 0.002, 0.002], blockiness = [2.0, 2.0], offset = [0.0015, 0, 0],
    orientation = [1, 0, 0, 0] },
]

[[particles]]
shape = "grain"
position = [0.03, 0.03, 0.01]
velocity = [0.0, 0.0, -1.0]
orientation = [2.0, 0.0, 0.0, 0.0]
angular_velocity = [0.0, 0.0, 0.0]

[[insert]]
shape = "grain"
count = 100
region = [[0.0, 0.0, 0.02], [0.06, 0.06, 0.06]]
seed = 1

[[walls]]
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 3.0]
material = "steel"

[container]
box = [[0.0, 0.0, 0.0], [0.06, 0.06, 0.06]]
open_top = true
"""


def test_interface_example_parses_into_validated_objects():
    scene = parse_scene(INTERFACE_EXAMPLE, file="bed.toml")
    assert scene.file == "bed.toml" and scene.text == INTERFACE_EXAMPLE
    assert scene.simulation.dt == 1e-5 and scene.simulation.t_end == 1.0 and scene.simulation.steps is None
    assert scene.shape_names == ("grain", "pebble", "peanut")
    assert [s.index for s in scene.shapes.values()] == [0, 1, 2]
    assert scene.shapes["peanut"].kind == "multi-superquadric" and len(scene.shapes["peanut"].shape.elements) == 2
    assert [e.offset[0] for e in scene.shapes["peanut"].shape.elements] == [-0.0015, 0.0015]
    assert scene.shapes["pebble"].material == "default"
    assert scene.particle_count == 101
    assert scene.particles[0].orientation == (1.0, 0.0, 0.0, 0.0)  # normalised
    assert scene.walls[0].normal == (0.0, 0.0, 1.0)
    assert math.isinf(scene.materials["steel"].youngs_modulus) and scene.materials["steel"].rigid
    assert len(scene.all_walls()) == 1 + 5  # the open box has no top
    assert scene.contact.newton_tolerance == NEWTON_TOLERANCE_DEFAULT
    assert scene.contact.newton_max_iterations == NEWTON_MAX_ITERATIONS_DEFAULT
    smallest = min(s.shape.equal_volume_radius for s in scene.shapes.values())
    assert scene.contact.skin == pytest.approx(SKIN_FRACTION_DEFAULT * 2 * smallest)
    assert scene.simulation.dt_safety == DT_SAFETY_DEFAULT


def test_defaults_are_table1_of_the_seed():
    scene = parse_scene(SIM + GRAIN)
    material = scene.material_of("grain")
    assert (material.name, material.density, material.youngs_modulus, material.poisson_ratio) == (
        "default", 2500.0, 1e8, 0.25)
    pair = scene.interaction("default", "default")
    assert (pair.friction, pair.rolling_friction, pair.damping_normal, pair.damping_tangential) == (0.3, 0.0, 0.3, 0.3)
    assert scene.simulation.dt == "auto" and scene.simulation.gravity == (0.0, 0.0, -9.81)
    assert scene.simulation.output == "pardem.h5" and scene.simulation.decomposition_axis == "x"


def test_output_defaults_to_the_scene_name(tmp_path):
    path = tmp_path / "bed.toml"
    path.write_text(SIM + GRAIN)
    assert load_scene(path).simulation.output == "bed.h5"


def test_interaction_lookup_is_symmetric_and_falls_back_to_the_default():
    text = SIM + """
[materials.a]
density = 1000.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[[interactions]]
materials = ["a", "default"]
friction = 0.5
restitution = 0.5
"""
    scene = parse_scene(text)
    assert scene.interaction("default", "a").friction == 0.5
    assert scene.interaction("a", "default").restitution == 0.5
    assert scene.interaction("a", "a") is scene.default_interaction


def test_restitution_conversion_matches_physics_md():
    # physics.md: C_n = 0.3 gives e = 0.3352 for an unclipped head-on impact.
    # the clipped law pardem runs with: C_n = 0.3 rebounds with e = 0.4231 (forces.normal)
    assert normal_damping_from_restitution(0.4231) == pytest.approx(0.3, abs=5e-4)
    assert normal_damping_from_restitution(1.0) == 0.0


def test_equal_volume_diameter_scales_every_kind():
    text = SIM + """
[shapes.s]
kind = "superquadric"
semi_axes = [1.0, 2.0, 3.0]
blockiness = [3.0, 2.0]
equal_volume_diameter = 0.004
[shapes.p]
kind = "poly-superquadric"
semi_axes_plus = [1.0, 2.0, 3.0]
semi_axes_minus = [0.5, 1.0, 1.0]
blockiness = [2.0, 4.0]
equal_volume_diameter = 0.004
[shapes.m]
kind = "multi-superquadric"
equal_volume_diameter = 0.004
elements = [
  { semi_axes = [1.0, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [-3.0, 0, 0] },
  { semi_axes_plus = [1.0, 1.0, 1.0], semi_axes_minus = [0.5, 1.0, 1.0], blockiness = [2.0, 2.0], offset = [3.0, 0, 0] },
]
"""
    scene = parse_scene(text)
    for spec in scene.shapes.values():
        assert spec.shape.equal_volume_radius == pytest.approx(0.002, rel=1e-9)
    s = scene.shapes["s"].shape
    assert (s.b / s.a, s.c / s.a) == pytest.approx((2.0, 3.0))
    offsets = [e.offset[0] for e in scene.shapes["m"].shape.elements]
    assert offsets[1] / scene.shapes["m"].shape.elements[1].shape.plus[0] == pytest.approx(3.0)


def test_scene_objects_are_immutable():
    scene = parse_scene(INTERFACE_EXAMPLE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.simulation.t_end = 2.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        scene.materials["x"] = scene.materials["default"]  # type: ignore[index]


def test_steps_instead_of_t_end():
    scene = parse_scene("[simulation]\nsteps = 1000\ndt = 1e-6\n")
    assert scene.simulation.steps == 1000 and scene.simulation.t_end is None


def test_insertion_centre_region_shrinks_by_the_radius():
    scene = parse_scene(SIM + GRAIN + BOX + """
[[insert]]
shape = "grain"
count = 10
region = [[0.0, 0.0, 0.0], [0.06, 0.06, 0.06]]
""")
    lo, hi = scene.insertions[0].centre_region(0.01)
    assert lo == pytest.approx((0.01, 0.01, 0.01)) and hi == pytest.approx((0.05, 0.05, 0.05))


def _particle(extra: str) -> str:
    return SIM + GRAIN + BOX + '\n[[particles]]\nshape = "grain"\nposition = [0.03, 0.03, 0.03]\n' + extra


def _insert(region: str, count: int = 10) -> str:
    return SIM + GRAIN + BOX + f'\n[[insert]]\nshape = "grain"\ncount = {count}\nregion = {region}\n'


def _material(body: str) -> str:
    return SIM + "[materials.glass]\n" + body


# (scene text, expected "KEY: MESSAGE" start) for every bad input the scene rejects.
BAD_SCENES = {
    "toml syntax": ("[simulation]\nt_end = = 1\n", "line 2, column 9: TOML syntax error"),
    "unknown top-level key": ("[simulaton]\nt_end = 1.0\n", "simulaton: unknown key; did you mean 'simulation'?"),
    "missing simulation": (GRAIN, "simulation: missing table"),
    "unknown nested key": (
        SIM + GRAIN.replace("blockiness", "blockines"), "shapes.grain.blockines: unknown key; did you mean 'blockiness'?"),
    "string for a number": ('[simulation]\nt_end = "1.0"\n', "simulation.t_end: expected a number, got the string '1.0'"),
    "bool for a number": (
        _material("density = true\nyoungs_modulus = 1e8\npoisson_ratio = 0.25\n"),
        "materials.glass.density: expected a number, got a boolean"),
    "t_end and steps": ("[simulation]\nt_end = 1.0\nsteps = 10\n", "simulation: give exactly one of 't_end' and 'steps'"),
    "neither t_end nor steps": ("[simulation]\ndt = 1e-5\n", "simulation: give exactly one"),
    "dt string": ('[simulation]\nt_end = 1.0\ndt = "fast"\n', 'simulation.dt: expected a number or "auto"'),
    "zero dt": ("[simulation]\nt_end = 1.0\ndt = 0\n", "simulation.dt: must be > 0, got 0"),
    "non-integer steps": ("[simulation]\nsteps = 10.5\n", "simulation.steps: expected an integer"),
    "negative stop_at_rest": ("[simulation]\nt_end = 1.0\nstop_at_rest = -1e-6\n",
                              "simulation.stop_at_rest: must be >= 0, got -1e-06"),
    "stop_at_rest without gravity": (
        "[simulation]\nt_end = 1.0\ngravity = [0, 0, 0]\nstop_at_rest = 1e-6\n",
        "simulation.stop_at_rest: needs gravity"),
    "negative rest_hold": ("[simulation]\nt_end = 1.0\nrest_hold = -0.1\n", "simulation.rest_hold: must be >= 0"),
    "bad axis": ('[simulation]\nt_end = 1.0\ndecomposition_axis = "w"\n', "simulation.decomposition_axis: must be one of"),
    "gravity length": ("[simulation]\nt_end = 1.0\ngravity = [0, -9.81]\n", "simulation.gravity: expected a list of 3 values, got 2"),
    "non-finite": ("[simulation]\nt_end = inf\n", "simulation.t_end: must be finite, got inf"),
    "nan": ("[simulation]\nt_end = nan\n", "simulation.t_end: must be finite, got nan"),
    "negative modulus": (
        _material("density = 1.0\nyoungs_modulus = -1e8\npoisson_ratio = 0.25\n"),
        "materials.glass.youngs_modulus: must be > 0, got -1e+08"),
    "missing modulus": (_material("density = 1.0\npoisson_ratio = 0.25\n"), "materials.glass.youngs_modulus: missing"),
    "poisson out of range": (
        _material("density = 1.0\nyoungs_modulus = 1e8\npoisson_ratio = 0.7\n"),
        "materials.glass.poisson_ratio: must be in (-1, 0.5], got 0.7"),
    "zero semi-axis": (SIM + GRAIN.replace("0.0025, 0.0025", "0.0025, 0.0"), "shapes.grain.semi_axes[1]: must be > 0, got 0"),
    "negative semi-axis": (SIM + GRAIN.replace("0.0035", "-0.0035"), "shapes.grain.semi_axes[2]: must be > 0"),
    "semi-axes length": (SIM + GRAIN.replace("0.0025, 0.0025, 0.0035", "0.0025, 0.0025"),
                         "shapes.grain.semi_axes: expected a list of 3 values, got 2"),
    "blockiness below 2": (
        SIM + GRAIN.replace("[4.0, 4.0]", "[1.5, 4.0]"), "shapes.grain.blockiness[0]: must be between 2 and 10, got 1.5"),
    "blockiness above max": (
        SIM + GRAIN.replace("[4.0, 4.0]", "[4.0, 12.0]"), "shapes.grain.blockiness[1]: must be between 2 and 10, got 12"),
    "bad kind": (SIM + GRAIN.replace('"superquadric"', '"superquadrik"'),
                 "shapes.grain.kind: must be one of 'superquadric', 'poly-superquadric', 'multi-superquadric', got "
                 "'superquadrik'; did you mean 'superquadric'?"),
    "shape not a table": (SIM + "[shapes]\ngrain = 3\n", "shapes.grain: expected a table, got the number 3"),
    "undefined material": (SIM + GRAIN + 'material = "glas"\n[materials.glass]\ndensity = 1.0\n'
                           'youngs_modulus = 1e8\npoisson_ratio = 0.2\n',
                           "shapes.grain.material: undefined material 'glas'; did you mean 'glass'?"),
    "rigid shape": (SIM + GRAIN + 'material = "steel"\n[materials.steel]\ndensity = 1.0\npoisson_ratio = 0.2\nrigid = true\n',
                    "shapes.grain.material: 'steel' is rigid"),
    "empty multi": (SIM + '[shapes.m]\nkind = "multi-superquadric"\nelements = []\n', "shapes.m.elements: a multi-superquadric needs"),
    "element both kinds": (
        SIM + '[shapes.m]\nkind = "multi-superquadric"\nelements = [{ semi_axes = [1, 1, 1], semi_axes_plus = [1, 1, 1], '
        'semi_axes_minus = [1, 1, 1], blockiness = [2, 2] }]\n', "shapes.m.elements[0]: give 'semi_axes' or"),
    "element zero quaternion": (
        SIM + '[shapes.m]\nkind = "multi-superquadric"\nelements = [{ semi_axes = [1, 1, 1], blockiness = [2, 2], '
        'orientation = [0, 0, 0, 0] }]\n', "shapes.m.elements[0].orientation: a zero quaternion"),
    "element blockiness": (
        SIM + '[shapes.m]\nkind = "multi-superquadric"\nelements = [{ semi_axes = [1, 1, 1], blockiness = [2, 2] }, '
        '{ semi_axes = [1, 1, 1], blockiness = [2, 11] }]\n', "shapes.m.elements[1].blockiness[1]: must be between"),
    "undefined shape": (_particle("").replace('shape = "grain"\nposition', 'shape = "grian"\nposition'),
                        "particles[0].shape: undefined shape 'grian'; did you mean 'grain'?"),
    "quaternion length 3": (_particle("orientation = [1.0, 0.0, 0.0]\n"),
                            "particles[0].orientation: expected a list of 4 values, got 3"),
    "zero quaternion": (_particle("orientation = [0.0, 0.0, 0.0, 0.0]\n"), "particles[0].orientation: a zero quaternion"),
    "quaternion string": (_particle('orientation = [1.0, "0", 0.0, 0.0]\n'), "particles[0].orientation[1]: expected a number"),
    "particle outside container": (_particle("").replace("[0.03, 0.03, 0.03]", "[0.03, 0.07, 0.03]"),
                                   "particles[0].position: is outside the container box"),
    "particle behind a wall": (
        SIM + GRAIN + '[[walls]]\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n[[particles]]\nshape = "grain"\n'
        'position = [0.0, 0.0, -0.01]\n', "particles[0].position: is behind walls[0]"),
    "zero wall normal": (SIM + "[[walls]]\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n", "walls[0].normal: a zero vector"),
    "container lo >= hi": (SIM + "[container]\nbox = [[0, 0, 0], [1, 1, 0]]\n",
                           "container.box: the lower corner must be below the upper one on every axis; on z"),
    "region lo >= hi": (_insert("[[0.0, 0.05, 0.0], [0.06, 0.01, 0.06]]"), "insert[0].region: the lower corner must be"),
    "region too small": (_insert("[[0.0, 0.0, 0.0], [0.06, 0.06, 0.06]]", count=2000),
                         "insert[0].region: too small for 2000 bodies of shape 'grain'"),
    "region too narrow": (_insert("[[0.0, 0.0, 0.0], [0.06, 0.005, 0.06]]"),
                          "insert[0].region: 0.005 m wide on y, narrower than the bounding diameter"),
    "region outside container": (_insert("[[0.0, 0.0, -0.01], [0.06, 0.06, 0.06]]"),
                                 "insert[0].region: extends outside the container box"),
    "zero count": (_insert("[[0.0, 0.0, 0.0], [0.06, 0.06, 0.06]]", count=0), "insert[0].count: must be at least 1, got 0"),
    "both damping and restitution": (
        SIM + '[[interactions]]\nmaterials = ["default", "default"]\ndamping_normal = 0.3\nrestitution = 0.5\n',
        "interactions[0]: give either 'damping_normal' or 'restitution', not both"),
    "restitution out of range": (
        SIM + '[[interactions]]\nmaterials = ["default", "default"]\nrestitution = 1.2\n',
        "interactions[0].restitution: must be in (0, 1], got 1.2"),
    "zero restitution": (
        SIM + '[[interactions]]\nmaterials = ["default", "default"]\nrestitution = 0\n',
        "interactions[0].restitution: must be in (0, 1], got 0"),
    "undefined interaction material": (
        SIM + '[[interactions]]\nmaterials = ["default", "glass"]\n', "interactions[0].materials[1]: undefined material 'glass'"),
    "duplicate interaction": (
        SIM + '[[interactions]]\nmaterials = ["default", "default"]\n[[interactions]]\nmaterials = ["default", "default"]\n',
        "interactions[1].materials: pair ['default', 'default'] already given in interactions[0]"),
}


@pytest.mark.parametrize("text, expected", BAD_SCENES.values(), ids=BAD_SCENES.keys())
def test_bad_input_names_file_and_key(text, expected):
    with pytest.raises(InputError) as caught:
        parse_scene(text, file="scene.toml")
    line = str(caught.value)
    assert line.startswith("scene.toml: " + expected), line
    assert "\n" not in line


def test_missing_file(tmp_path):
    with pytest.raises(InputError) as caught:
        load_scene(tmp_path / "nothere.toml")
    assert str(caught.value) == f"{tmp_path / 'nothere.toml'}: file not found"


def test_non_utf8_file(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b"[simulation]\nt_end = 1.0 # \xe9\n")
    with pytest.raises(InputError, match="not UTF-8"):
        load_scene(path)
