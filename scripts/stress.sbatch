#!/usr/bin/env bash
# A traytwin stress run as a Slurm job array: task K of M runs the configurations with
# i mod M = K (traytwin reads SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT) into the shared
# campaign directory. Resubmitting resumes every shard. Join them when all are done:
#
#   mkdir -p out/slurm
#   jid=$(sbatch --parsable scripts/stress.sbatch scenes/default.yaml 1000 out/stress_slurm)
#   sbatch --dependency=afterok:$jid --wrap "build/apps/traytwin merge out/stress_slurm --out out/stress_slurm/merged"
#
# Arguments: scene (default scenes/default.yaml), configurations (1000), campaign directory
# (out/stress_slurm), scorer (geometric). TRAYTWIN overrides the binary.
#SBATCH --job-name=traytwin-stress
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=out/slurm/%x_%A_%a.log
set -euo pipefail
scene=${1:-scenes/default.yaml}
configs=${2:-1000}
out=${3:-out/stress_slurm}
scorer=${4:-geometric}
traytwin=${TRAYTWIN:-build/apps/traytwin}
echo "shard ${SLURM_ARRAY_TASK_ID} of ${SLURM_ARRAY_TASK_COUNT} on $(hostname)"
exec "$traytwin" stress --scene "$scene" --configs "$configs" --scorer "$scorer" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$out"
