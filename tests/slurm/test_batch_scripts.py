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


@pytest.mark.parametrize("script", ["pardem-node.sbatch", "pardem-multinode.sbatch"])
def test_a_copy_in_slurms_spool_folder_finds_the_checkout(tmp_path, script):
    """sbatch runs a copy from its spool folder: the script finds pardem-env.sh from
    PARDEM_HOME, else from scontrol's Command (a stand-in scontrol here), and says what
    to set when it can do neither. A missing scene after that proves the env was read."""
    spool = tmp_path / "spool" / "job42"
    spool.mkdir(parents=True)
    copy = spool / "slurm_script"
    copy.write_text((REPO / "slurm" / script).read_text())
    fake_bin = tmp_path / "bin"
    fake_bin.mkdir()
    scontrol = fake_bin / "scontrol"
    scontrol.write_text(f"#!/bin/sh\necho 'JobId=42 JobName=pardem'\n"
                        f"echo '   Command={REPO / 'slurm' / script} tiny.toml'\n")
    scontrol.chmod(0o755)
    base = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "SLURM_", "PARDEM_"))}
    base.update(PARDEM_DRY_RUN="1", PARDEM_JOB_DIR=str(tmp_path / "job"))
    cases = [
        (dict(base, PARDEM_HOME=str(REPO)), 2, "nothere.toml: file not found"),
        (dict(base, SLURM_JOB_ID="42", PATH=f"{fake_bin}:{base['PATH']}"), 2, "nothere.toml: file not found"),
        (dict(base), 2, "pardem-env.sh: file not found; set PARDEM_HOME to the pardem checkout"),
    ]
    for env, code, message in cases:
        result = subprocess.run(["bash", str(copy), str(tmp_path / "nothere.toml")],
                                capture_output=True, text=True, env=env, timeout=60)
        assert result.returncode == code, result.stderr
        assert message in result.stderr
