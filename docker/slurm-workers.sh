#!/usr/bin/env bash
# Many prism-workers as a Slurm job array, all pulling from one prism-server:
#   PRISM_SERVER=http://head-node:8080 PRISM_WORKER_TOKEN=... sbatch --array=0-63 docker/slurm-workers.sh
# Each array task runs one worker until the queue is empty. Workers keep no state, so tasks may be
# preempted or requeued freely (the server re-leases their jobs). Slurm sends SIGTERM before killing
# a task: the worker finishes its current sub-batch and releases its lease.
#SBATCH --job-name=prism-workers
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --signal=TERM@60
#SBATCH --output=prism-worker-%A_%a.log
set -euo pipefail
: "${PRISM_SERVER:?set PRISM_SERVER to the server URL, e.g. http://head-node:8080}"
: "${PRISM_WORKER_TOKEN:?set PRISM_WORKER_TOKEN}"
PRISM_BIN=${PRISM_BIN:-prism-worker}
# Node-local evaluation-set cache: each node generates it once (under a file lock), identically.
DATA_DIR=${PRISM_DATA_DIR:-${TMPDIR:-/tmp}/prism-data}
exec "$PRISM_BIN" --server "$PRISM_SERVER" --threads "${SLURM_CPUS_PER_TASK:-1}" --exit-when-idle \
  --name "slurm-${SLURM_ARRAY_JOB_ID:-0}-${SLURM_ARRAY_TASK_ID:-0}" \
  --data-dir "$DATA_DIR" --models-dir "${PRISM_MODELS_DIR:-models}"
