"""runs/beds: every bed scene passes `pardem check`, and study.py runs end to end on a tiny
configuration (2 beds, 30 grains, 1 seed, a relaxed rest threshold) into a temporary folder."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BEDS = REPO / "runs" / "beds"
BED_SCENES = sorted(BEDS.glob("*.toml"))


def test_the_study_has_every_family() -> None:
    names = {path.stem for path in BED_SCENES}
    assert {"sphere", "rounded-cube", "asymmetric-block", "dumbbell"} <= names
    assert len(names) >= 7


@pytest.mark.parametrize("scene", BED_SCENES, ids=[path.stem for path in BED_SCENES])
def test_bed_scene_passes_check(scene: Path) -> None:
    completed = subprocess.run([sys.executable, "-m", "pardem", "-q", "check", str(scene)],
                               cwd=REPO, capture_output=True, text=True, timeout=60)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert "count = 1500" in scene.read_text()


def test_study_end_to_end(tmp_path: Path) -> None:
    beds = ["sphere", "dumbbell"]
    # A relaxed rest threshold: the pipeline is under test here, not the settling.
    keep = tmp_path / "runs"
    command = [sys.executable, str(BEDS / "study.py"), "--beds", *beds, "--count", "30", "--box-width",
               "0.025", "--t-end", "0.1", "--seeds", "1", "--rest-threshold", "1e3", "--margin", "0.5",
               "--no-render", "--docs", str(tmp_path), "--keep", str(keep)]
    completed = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=150)
    assert completed.returncode == 0, completed.stdout[-3000:] + completed.stderr[-3000:]
    report = (tmp_path / "packing.md").read_text()
    # --reuse takes the finished runs: no new output, the same rows
    outputs = sorted(keep.glob("*.h5"))
    again = subprocess.run(command + ["--reuse"], cwd=REPO, capture_output=True, text=True, timeout=150)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    assert sorted(keep.glob("*.h5")) == outputs
    rows = [line for line in report.splitlines() if line.startswith(("| sphere |", "| dumbbell |"))]
    assert rows == [line for line in (tmp_path / "packing.md").read_text().splitlines()
                    if line.startswith(("| sphere |", "| dumbbell |"))]
    assert (tmp_path / "packing.png").stat().st_size > 1000
    assert "Reduced study" in report and "Total wall time of the study" in report
    for bed in beds:
        row = next(line for line in report.splitlines() if line.startswith(f"| {bed} |"))
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        bulk, global_fraction = (float(re.match(r"[0-9.]+", cells[k]).group()) for k in (3, 4))
        assert 0.0 < bulk < 1.0 and 0.0 < global_fraction < 1.0, row
        assert cells[7] == "1/1", row  # at rest under the relaxed threshold
        assert float(cells[9]) > 0.0  # wall time per run
