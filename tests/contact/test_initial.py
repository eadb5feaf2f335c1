"""pardem.contact.initial: the deepest overlap of a scene's explicit particles, before a
run, measured as the run's set-up measures it."""
import pytest

from pardem.cli import main
from pardem.contact.initial import deepest_initial_overlap
from pardem.errors import InputError
from pardem.scene import parse_scene
from pardem.simulation import Simulation

SCENE = """
[simulation]
steps = 10
gravity = [0.0, 0.0, 0.0]
[shapes.ball]
kind = "superquadric"
semi_axes = [0.002, 0.002, 0.002]
blockiness = [2.0, 2.0]
[shapes.rod]
kind = "superquadric"
semi_axes = [0.001, 0.001, 0.006]
blockiness = [2.0, 2.0]
"""


def _particle(shape: str, x: float, y: float = 0.0, orientation=(1.0, 0.0, 0.0, 0.0)) -> str:
    return (f"[[particles]]\nshape = \"{shape}\"\nposition = [{x}, {y}, 0.0]\n"
            f"orientation = {list(orientation)}\n")


def test_two_balls_overlap_by_the_lens_depth_over_the_radius():
    # centres 2.5 mm apart: overlap 4 - 2.5 = 1.5 mm = 0.75 R; a third ball far off
    scene = parse_scene(SCENE + _particle("ball", 0.0) + _particle("ball", 0.0025) + _particle("ball", 0.02))
    ratio, first, second = deepest_initial_overlap(scene, 0.3)
    assert (first, second) == (0, 1)
    assert ratio == pytest.approx(0.75, rel=1e-6)
    assert deepest_initial_overlap(scene, 0.8) == (0.0, -1, -1)  # within that limit


def test_bodies_whose_bounding_spheres_overlap_but_not_their_shapes_pass():
    # two parallel rods 3 mm apart side by side: bounding spheres (6 mm) overlap deeply
    scene = parse_scene(SCENE + _particle("rod", 0.0) + _particle("rod", 0.003))
    assert deepest_initial_overlap(scene, 0.3) == (0.0, -1, -1)
    # crossed, 1.5 mm apart: where they cross both are 1 mm thick, so they interpenetrate
    # by 2 x 1 - 1.5 = 0.5 mm, over the equal-volume radius (1 x 1 x 6)^(1/3) mm
    crossed = parse_scene(SCENE + _particle("rod", 0.0) +
                          _particle("rod", 0.0015, orientation=(0.7071067811865476, 0.7071067811865476, 0.0, 0.0)))
    ratio, first, second = deepest_initial_overlap(crossed, 0.0)
    assert (first, second) == (0, 1)
    assert ratio == pytest.approx(0.5e-3 / 6e-9 ** (1 / 3), rel=1e-6)


ALONG_X = (0.7071067811865476, 0.0, 0.7071067811865476, 0.0)  # the rod's axis along x
ALONG_Y = (0.7071067811865476, 0.7071067811865476, 0.0, 0.0)


@pytest.mark.parametrize("gap, orientation, refused", [
    (0.0025, ALONG_X, True),    # the rod's tip 3.5 mm into the ball
    (0.0072, ALONG_X, True),    # 0.8 mm in: 0.44 of the rod's 1.817 mm radius
    (0.0077, ALONG_X, False),   # 0.3 mm: the bounding spheres tell, no solve
    (0.0022, ALONG_Y, True),    # side on, 0.8 mm in
    (0.0025, ALONG_Y, False),   # side on, 0.5 mm: 0.275 (the bounding spheres 5.5 mm)
])
def test_check_refuses_what_the_run_refuses_with_the_same_line(tmp_path, capsys, gap, orientation, refused):
    text = SCENE + _particle("ball", 0.0) + _particle("rod", gap, orientation=orientation)
    path = tmp_path / "scene.toml"
    path.write_text(text)
    scene = parse_scene(text, file=str(path))
    try:
        Simulation(scene)
        by_run = None
    except InputError as exc:
        by_run = str(exc)
    assert (by_run is not None) == refused
    assert main(["check", str(path)]) == (2 if refused else 0)
    err = capsys.readouterr().err
    assert err == (by_run + "\n" if refused else "")
