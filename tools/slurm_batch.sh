#!/bin/bash
# A regiontrack Monte-Carlo study on a SLURM cluster: one MPI rank per core over every node of
# the allocation; rank 0 collects the runs and writes the output directory.
#
#   sbatch tools/slurm_batch.sh scenes/studies/disturbance2d.yaml runs/study-disturbance2d
#   sbatch --nodes=8 tools/slurm_batch.sh STUDY.yaml OUT_DIR --runs 5000
#
# Requeue-safe: every finished run is fsynced to OUT_DIR/journal.jsonl as it finishes, and the
# script passes --resume whenever that journal exists, so a job that is preempted, killed or
# runs out of time loses only the runs in flight; `sbatch` it again (or let --requeue do it)
# and it carries on. Needs: regiontrack built with MPI (libopenmpi-dev found by CMake), the
# study and base scene files readable on every node, OUT_DIR writable from the first node.
#SBATCH --job-name=regiontrack-study
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=32
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=regiontrack-study-%j.log
set -euo pipefail

if [[ $# -lt 1 ]]; then
  echo "usage: sbatch $0 STUDY.yaml [OUT_DIR] [regiontrack batch options...]" >&2
  exit 2
fi
study=$1
out=${2:-runs/study-$(basename "$study" .yaml)}
shift $(( $# >= 2 ? 2 : 1 ))
binary=${REGIONTRACK:-build/app/regiontrack}

resume=()
if [[ -s "$out/journal.jsonl" ]]; then
  resume=(--resume)
fi

# One rank per task; each rank runs --jobs threads (one per CPU of its task). OpenMPI's mpirun
# reads the allocation from SLURM; `srun --mpi=pmix "$binary" batch ...` works as well.
echo "$(date -Is) ${SLURM_JOB_ID:-}: ${SLURM_NTASKS:-?} ranks on ${SLURM_JOB_NUM_NODES:-?} nodes: $study -> $out ${resume[*]}"
mpirun -np "${SLURM_NTASKS:-1}" --bind-to core \
  "$binary" batch "$study" --out "$out" --jobs "${SLURM_CPUS_PER_TASK:-1}" "${resume[@]}" "$@"
