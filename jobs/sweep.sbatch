#!/bin/bash
# SLURM job array for a bie_mpi parameter sweep: array task i runs sweep task i on 2 MPI ranks.
# Submit from the repository root (the job finds .venv/ there, via $SLURM_SUBMIT_DIR):
#
#   N=$(.venv/bin/python -m bie_mpi.sweep list jobs/seed_figs.yaml --count)     # or: list SPEC | wc -l
#   sbatch --array=0-$((N-1)) --export=ALL,SPEC=jobs/seed_figs.yaml jobs/sweep.sbatch
#   .venv/bin/python -m bie_mpi.sweep merge jobs/seed_figs.yaml results/seed_figs.h5
#
# `--array=0-$((N-1))%8` keeps at most 8 tasks running. Re-submitting the same array is safe: a task
# whose file is up to date with the spec exits at once (a stale or damaged one is recomputed; files are
# written atomically, and a task being computed by another job is refused).
# A different checkout: --export=ALL,SPEC=...,BIE_MPI_ROOT=/path/to/bie_mpi.
# mpirun inside the allocation (OpenMPI reads SLURM's slot count: hence --ntasks=2); the .venv/bin/mpirun
# wrapper lets OpenMPI run as root. `srun --mpi=pmix` also works where libpmix-dev was installed
# before slurmd started.
#SBATCH --job-name=bie_sweep
#SBATCH --array=0
#SBATCH --ntasks=2
#SBATCH --cpus-per-task=1
#SBATCH --nodes=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

ROOT=${BIE_MPI_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}
PY="$ROOT/.venv/bin/python"
MPIRUN="$ROOT/.venv/bin/mpirun"
[ -x "$MPIRUN" ] || MPIRUN=mpirun
: "${SPEC:?export SPEC=path/to/spec.yaml (sbatch --export=ALL,SPEC=...)}"
: "${SLURM_ARRAY_TASK_ID:?submit as an array: sbatch --array=0-N ...}"
[ -x "$PY" ] || { echo "sweep.sbatch: no $PY (run 'make setup' in $ROOT, or set BIE_MPI_ROOT)" >&2; exit 2; }

export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
echo "sweep.sbatch: job ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID} on $(hostname), ${SLURM_NTASKS:-2} ranks, spec $SPEC"
exec "$MPIRUN" -n "${SLURM_NTASKS:-2}" "$PY" -m bie_mpi.sweep task "$SPEC" "$SLURM_ARRAY_TASK_ID"
