#!/usr/bin/env bash
# One CGP-IP evolution run of handeye over a Slurm allocation through Open MPI (README: "Evolution
# on a cluster"). One rank per node, the node's cores as threads for its islands; rank 0 (the
# first node) opens the project and stores every epoch, the other nodes need neither the project
# nor a display. Submit from a folder every node sees (for the log), e.g.
#   PROJECT=$HOME/robot.handeye CLASS=hand sbatch docs/slurm/handeye-evolve.sbatch
#   PROJECT=$HOME/robot.handeye RUN=3 sbatch docs/slurm/handeye-evolve.sbatch   # resume run 3
# Variables: PROJECT (required), CLASS (new runs), RUN (resume this run instead), ISLANDS
# (default 8 per node), HANDEYE (the binary, default `handeye` on PATH; the same build on every
# node), EVOLVE_ARGS (more `evolve run` options, e.g. "--seed 7 --max-evaluations 6000000").
#SBATCH --job-name=handeye-evolve
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=8
#SBATCH --time=12:00:00
#SBATCH --output=handeye-evolve-%j.log
set -euo pipefail

: "${PROJECT:?set PROJECT to the .handeye file (visible to the first node)}"
HANDEYE=${HANDEYE:-handeye}
ranks=${SLURM_NTASKS:-1}
threads=${SLURM_CPUS_PER_TASK:-1}
islands=${ISLANDS:-$((8 * ranks))}
export QT_QPA_PLATFORM=offscreen
# A rank silent for this long beyond its own epoch's duration counts as lost: the run then
# stops, resumable from its last checkpoint (RUN=<id> sbatch ... continues it, on any node count).
timeout=${MPI_TIMEOUT:-60}

# mpirun takes the hosts and the task count from the allocation; --bind-to none leaves all of a
# node's cores to its rank's island threads.
launch=(mpirun --bind-to none -np "$ranks")
if [[ -n "${RUN:-}" ]]; then
  exec "${launch[@]}" "$HANDEYE" evolve resume "$PROJECT" "$RUN" --mpi --mpi-timeout "$timeout"
fi
: "${CLASS:?set CLASS to the label class to learn (or RUN to resume a run)}"
# shellcheck disable=SC2086
exec "${launch[@]}" "$HANDEYE" evolve run "$PROJECT" --class "$CLASS" --islands "$islands" \
  --threads "$threads" --mpi --mpi-timeout "$timeout" ${EVOLVE_ARGS:-}
