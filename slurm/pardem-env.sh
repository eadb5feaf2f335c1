# Shared by the pardem batch scripts: environment, job folder, cache warm-up, launcher.
# Sourced, not run. Set-up notes (README "Cluster runs"):
#   - PARDEM_HOME: the pardem checkout whose .venv to use (default: this script's parent);
#     on a cluster with modules, `module load openmpi hdf5/parallel python` before
#     `bash scripts/setup` so mpi4py and h5py build against the site's MPI;
#   - H5PY_ALWAYS_USE_MPI=1 selects the MPI build where h5py is Debian-style
#     (python3-h5py-mpi installed beside the serial one);
#   - HDF5_USE_FILE_LOCKING=FALSE on network file systems (Lustre, GPFS, NFS).
PARDEM_HOME=${PARDEM_HOME:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}
PARDEM_PYTHON=${PARDEM_PYTHON:-$PARDEM_HOME/.venv/bin/python}
export H5PY_ALWAYS_USE_MPI=1
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# One thread per rank: ranks are the parallelism, not BLAS or Numba threads.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1

pardem_prepare() {
  local scene=$1
  [ -f "$scene" ] || { echo "pardem: $scene: file not found" >&2; exit 2; }
  scene_abs=$(cd "$(dirname "$scene")" && pwd)/$(basename "$scene")
  # Output into the job's own folder (Slurm's submit folder by default).
  job_dir=${PARDEM_JOB_DIR:-${SLURM_SUBMIT_DIR:-$PWD}/pardem-${SLURM_JOB_ID:-local-$$}}
  mkdir -p "$job_dir"
  cd "$job_dir"
  echo "pardem: job folder $job_dir"
  # Compile the Numba kernels once, on one process, before the ranks start: otherwise
  # every rank compiles the same kernels at once and they race on the cache files.
  "$PARDEM_PYTHON" -m pardem check --compile "$scene_abs"
}

pardem_launch() {
  if [ -n "${PARDEM_DRY_RUN:-}" ] || [ -z "${SLURM_JOB_ID:-}" ]; then
    echo "pardem: dry run: ${PARDEM_RANKS:-2} ranks through mpirun on this machine"
    "$PARDEM_HOME/scripts/mpirun" -n "${PARDEM_RANKS:-2}" "$PARDEM_PYTHON" -m pardem "$@"
  else
    srun --mpi="${PARDEM_SRUN_MPI:-pmix}" "$PARDEM_PYTHON" -m pardem "$@"
  fi
}
