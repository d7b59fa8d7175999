#!/bin/bash
# accrete workers as a Slurm job array: every array task runs one `accrete work` process
# (workers only, no HTTP) against the shared PostgreSQL database.
#
#   export ACCRETE_DATABASE_URL=postgres://accrete:PASSWORD@db.example.org:5432/accrete
#   sbatch --array=0-15 deploy/slurm/accrete-work.sbatch      # 16 workers
#
# Settings come from the environment at submission (sbatch exports it by default):
#   ACCRETE_DATABASE_URL  required
#   ACCRETE_BIN           the accrete binary (default: `accrete` on PATH)
#   ACCRETE_WORKERS       runs in parallel per task (default 1; threads are split among them)
# Threads per run follow --cpus-per-task; the node id is slurm-JOB-TASK, so a requeued task
# re-queues at once whatever its previous attempt left running.
#
# Before the time limit Slurm sends SIGTERM to this script (--signal=B:TERM@120); it is
# passed on to `accrete work`, which stops its runs at their next step and gives their claims
# back, so other tasks pick them up at once instead of after the lease (60 s). scancel does
# the same. The lead time must cover one step of a run plus a database round trip.
#
#SBATCH --job-name=accrete-work
#SBATCH --array=0-3
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --mem-per-cpu=1G
#SBATCH --time=08:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --output=accrete-work-%A_%a.log

set -uo pipefail

if [[ -z "${ACCRETE_DATABASE_URL:-}" ]]; then
  echo "accrete-work: set ACCRETE_DATABASE_URL (postgres://USER:PASSWORD@HOST:5432/DB) before sbatch" >&2
  exit 2
fi
bin="${ACCRETE_BIN:-accrete}"
if ! command -v "$bin" >/dev/null 2>&1; then
  echo "accrete-work: no accrete binary '$bin' (set ACCRETE_BIN or put accrete on PATH)" >&2
  exit 2
fi

job="${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-local}}"
task="${SLURM_ARRAY_TASK_ID:-0}"
export ACCRETE_NODE_ID="slurm-${job}-${task}"
export ACCRETE_WORKERS="${ACCRETE_WORKERS:-1}"
cpus="${SLURM_CPUS_PER_TASK:-1}"
threads=$(( cpus / ACCRETE_WORKERS ))
export ACCRETE_THREADS_PER_RUN=$(( threads > 0 ? threads : 1 ))
export RUST_LOG="${RUST_LOG:-info,sqlx=warn}"

echo "accrete-work: node ${ACCRETE_NODE_ID} on $(hostname), ${ACCRETE_WORKERS} worker(s) x ${ACCRETE_THREADS_PER_RUN} thread(s)"

# Run the worker in the background so that this shell can pass the signal on: bash runs
# a trap only between commands, never while a foreground child runs.
"$bin" work &
pid=$!
signalled=0
# shellcheck disable=SC2329  # called from the traps below
# Always as SIGTERM: a background job of a non-interactive shell starts with SIGINT ignored.
forward() {
  signalled=1
  echo "accrete-work: SIG$1 received, asking the worker to give its claims back"
  kill -s TERM "$pid" 2>/dev/null
}
trap 'forward TERM' TERM
trap 'forward INT' INT

wait "$pid"
status=$?
# A trapped signal makes `wait` return early (128 + signal) while the worker is still
# giving its claims back: wait again for its own exit status (127: already collected).
while (( signalled )); do
  signalled=0
  wait "$pid"
  s=$?
  (( s == 127 )) || status=$s
done
echo "accrete-work: worker exited with status ${status}"
exit "$status"
