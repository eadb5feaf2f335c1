#!/usr/bin/env bash
# pardem on one node: one MPI rank per core, output in the job's folder.
#
#   sbatch slurm/pardem-node.sbatch SCENE.toml            # on a Slurm cluster
#   PARDEM_DRY_RUN=1 bash slurm/pardem-node.sbatch SCENE.toml   # locally, 2 ranks
#
#SBATCH --job-name=pardem
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=16
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=pardem-%j.log
# two minutes before the time limit: pardem writes a checkpoint and stops (exit 138);
# resubmit with --restart JOB_DIR/SCENE.restart.h5 --out JOB_DIR/SCENE-2.h5
#SBATCH --signal=USR1@120
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/pardem-env.sh"
scene=${1:?usage: pardem-node.sbatch SCENE.toml [pardem run options]}
shift
pardem_prepare "$scene"
pardem_launch run "$scene_abs" --out "$job_dir/$(basename "${scene%.toml}").h5" "$@"
