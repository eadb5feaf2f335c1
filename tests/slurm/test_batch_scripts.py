"""The Slurm batch scripts: valid bash, and a dry run of the same job script locally
through mpirun on two ranks."""
import os
import pathlib
import subprocess

import h5py
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCRIPTS = sorted((REPO / "slurm").glob("*.sbatch")) + [REPO / "slurm" / "pardem-env.sh"]

TINY = """
[simulation]
dt = 1e-5
steps = 300
output_every = 1e-3
gravity = [0.0, 0.0, -9.81]
[shapes.ball]
kind = "superquadric"
semi_axes = [0.0025, 0.0025, 0.0025]
blockiness = [2.0, 2.0]
[[insert]]
shape = "ball"
count = 20
region = [[0.0, 0.0, 0.0], [0.03, 0.03, 0.03]]
seed = 4
[container]
box = [[0.0, 0.0, 0.0], [0.03, 0.03, 0.04]]
"""


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_is_valid_bash(script):
    result = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


@pytest.mark.skipif("OMPI_COMM_WORLD_SIZE" in os.environ, reason="spawns its own mpirun")
def test_dry_run_of_the_node_script_runs_two_ranks_into_the_job_folder(tmp_path):
    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY)
    job = tmp_path / "job"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "SLURM_"))}
    env.update(PARDEM_DRY_RUN="1", PARDEM_JOB_DIR=str(job), PARDEM_RANKS="2")
    result = subprocess.run(["bash", str(REPO / "slurm" / "pardem-node.sbatch"), str(scene)],
                            capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "dry run: 2 ranks" in result.stdout
    assert "kernels compiled and cached" in result.stdout
    with h5py.File(job / "tiny.h5") as f:
        assert int(f.attrs["ranks"]) == 2
        last = sorted(f["frames"])[-1]
        assert len(f["frames"][last]["id"]) == 20
        assert set(f["frames"][last]["rank"][...]) <= {0, 1}
    assert (job / "tiny.xdmf").is_file()


def test_missing_scene_exits_2(tmp_path):
    env = dict(os.environ, PARDEM_DRY_RUN="1", PARDEM_JOB_DIR=str(tmp_path / "job"))
    result = subprocess.run(["bash", str(REPO / "slurm" / "pardem-node.sbatch"),
                             str(tmp_path / "nothere.toml")], capture_output=True, text=True,
                            env=env, timeout=60)
    assert result.returncode == 2
    assert "nothere.toml: file not found" in result.stderr
