"""``pardem render FILE.h5 -o IMAGE.png``: a real PNG of the requested size with particles in it."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_cli_analyze import write_lattice  # noqa: E402

from pardem.analysis.render import RendererUnavailable, render_shape  # noqa: E402
from pardem.cli import main  # noqa: E402
from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric  # noqa: E402

Image = pytest.importorskip("PIL.Image", reason="Pillow reads the PNG back")


@pytest.fixture(scope="module")
def renderer_starts(tmp_path_factory) -> None:
    try:
        render_shape(Superquadric(1.0, 1.0, 1.0, 2.0, 2.0), tmp_path_factory.mktemp("probe") / "p.png", size=(32, 32))
    except RendererUnavailable as exc:
        pytest.skip(f"the renderer cannot start on this machine: {exc}")


def _foreground_fraction(path: Path, size: tuple[int, int]) -> float:
    with Image.open(path) as image:
        assert image.format == "PNG" and image.size == size
        pixels = np.asarray(image.convert("RGB"), dtype=np.int64)
    return float(np.mean(np.any(np.abs(pixels - 255) > 24, axis=2)))


def test_render_writes_a_png_of_the_requested_size_showing_the_bed(renderer_starts, tmp_path, capsys):
    path = write_lattice(tmp_path / "bed.h5")
    image = tmp_path / "bed.png"
    assert main(["render", str(path), "-o", str(image), "--size", "160x120"]) == 0
    assert capsys.readouterr().out == f"pardem: wrote {image} (160 x 120, step 0, 252 particles)\n"
    assert 0.1 < _foreground_fraction(image, (160, 120)) < 0.95


def _body_pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        pixels = np.asarray(image.convert("RGB"), dtype=np.int64)
    return np.any(np.abs(pixels - 255) > 24, axis=2)


def test_a_convex_poly_superquadric_renders_without_holes(renderer_starts, tmp_path):
    shape = PolySuperquadric(plus=(0.003, 0.0025, 0.0025), minus=(0.002, 0.0025, 0.0018), n1=3.0, n2=3.0)
    body = _body_pixels(render_shape(shape, tmp_path / "shape.png", size=(96, 96)))
    assert body.mean() > 0.05
    # A closed convex surface leaves no background pixel between body pixels of a row.
    for row in body:
        columns = np.flatnonzero(row)
        if len(columns):
            assert row[columns[0]:columns[-1] + 1].all()


def test_a_multi_superquadric_renders(renderer_starts, tmp_path):
    shape = MultiSuperquadric([Element(Superquadric(0.002, 0.002, 0.002, 2.0, 2.0), offset=(-0.0015, 0.0, 0.0)),
                               Element(Superquadric(0.001, 0.001, 0.003, 8.0, 8.0), offset=(0.0015, 0.0, 0.0))])
    assert _body_pixels(render_shape(shape, tmp_path / "shape.png", size=(96, 96))).mean() > 0.05


def test_render_needs_a_png_name_and_a_valid_size(tmp_path, capsys):
    path = write_lattice(tmp_path / "bed.h5")
    assert main(["render", str(path), "-o", str(tmp_path / "bed.jpg")]) == 2
    assert capsys.readouterr().err == f"{tmp_path / 'bed.jpg'}: -o: the image must be a .png file\n"
    assert main(["render", str(path), "-o", str(tmp_path / "bed.png"), "--size", "big"]) == 2
    assert "--size must be WxH" in capsys.readouterr().err


def test_render_into_a_missing_folder_or_onto_a_folder_exits_2_before_drawing(tmp_path, capsys,
                                                                              monkeypatch):
    import pardem.cli.render as command

    monkeypatch.setattr(command, "render_bodies", lambda *args, **kwargs: pytest.fail("drawn"))
    path = write_lattice(tmp_path / "bed.h5")
    image = tmp_path / "no" / "bed.png"
    assert main(["render", str(path), "-o", str(image)]) == 2
    assert capsys.readouterr().err == f"{image}: -o: cannot write: folder '{image.parent}' does not exist\n"
    (tmp_path / "taken.png").mkdir()
    assert main(["render", str(path), "-o", str(tmp_path / "taken.png")]) == 2
    assert "is a folder; name a file" in capsys.readouterr().err


def test_render_of_a_missing_frame_exits_2(tmp_path, capsys):
    path = write_lattice(tmp_path / "bed.h5")
    assert main(["render", str(path), "--frame", "-2", "-o", str(tmp_path / "bed.png")]) == 2
    assert capsys.readouterr().err == f"{path}: --frame: no frame -2; frames 0..0 (or -1 for the last)\n"
