#!/usr/bin/env bash
# pardem on several nodes: slabs are cut along the scene's decomposition_axis, one per
# rank, so keep the rank count below the domain length / halo (pardem refuses more, with
# the largest usable count; see the README's "Cluster runs").
#
#   sbatch --nodes=4 slurm/pardem-multinode.sbatch SCENE.toml
#   PARDEM_DRY_RUN=1 bash slurm/pardem-multinode.sbatch SCENE.toml   # locally, 2 ranks
#
#SBATCH --job-name=pardem
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=16
#SBATCH --cpus-per-task=1
#SBATCH --time=12:00:00
#SBATCH --output=pardem-%j.log
# two minutes before the time limit: pardem writes a checkpoint and stops (exit 138);
# resubmit with --restart JOB_DIR/SCENE.restart.h5 --out JOB_DIR/SCENE-2.h5
#SBATCH --signal=USR1@120
set -euo pipefail
# sbatch runs a copy of this script from Slurm's spool folder, where its own path leads
# nowhere: the checkout is PARDEM_HOME if set, else where the script sbatch was given
# lies (scontrol's Command), else this file's folder (a local or dry run).
if [ -n "${PARDEM_HOME:-}" ]; then
  here=$PARDEM_HOME/slurm
elif submitted=$(scontrol show job "${SLURM_JOB_ID:-none}" 2>/dev/null | grep -o 'Command=[^ ]*') \
    && [ -f "${submitted#Command=}" ]; then
  here=$(cd "$(dirname "${submitted#Command=}")" && pwd)
else
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
fi
[ -f "$here/pardem-env.sh" ] || { echo "pardem: $here/pardem-env.sh: file not found; set PARDEM_HOME to the pardem checkout" >&2; exit 2; }
source "$here/pardem-env.sh"
scene=${1:?usage: pardem-multinode.sbatch SCENE.toml [pardem run options]}
shift
# Parallel HDF5 on a network file system: POSIX locks are slow or unsupported there.
export HDF5_USE_FILE_LOCKING=FALSE
pardem_prepare "$scene"
pardem_launch run "$scene_abs" --out "$job_dir/$(basename "${scene%.toml}").h5" "$@"
