#!/usr/bin/env bash
# Scaling of the CGP-IP island model over Open MPI ranks on this machine (issue #12): the real
# engine on the bench_cgp workload (demo fingertips, 10 images of 320x240, 8 islands, K = 10),
# the same 8 islands on 1 rank and on 2 ranks, each with 1 and 2 threads per rank.
#   bash bench/cgp/mpi.sh                  needs a build with MPI (scripts/build.sh) in build/
#   HANDEYE_BENCH_MPI_EVALUATIONS=6400 RANKS="1 2 4" bash bench/cgp/mpi.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${BUILD_DIR:-$(pwd)/build}
bench="$build/bin/bench_cgp_mpi"
[[ -x "$bench" ]] || { echo "error: $bench: not built (needs Open MPI: libopenmpi-dev, openmpi-bin)" >&2; exit 1; }
command -v mpirun >/dev/null || { echo "error: mpirun: not installed (apt-get install openmpi-bin)" >&2; exit 1; }
# Open MPI refuses to run as root unless told (CI and containers run as root).
if [[ $(id -u) -eq 0 ]]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
export HANDEYE_BENCH_MPI_EVALUATIONS=${HANDEYE_BENCH_MPI_EVALUATIONS:-3200}
for ranks in ${RANKS:-1 2}; do
  echo "== $ranks rank(s), 8 islands, $HANDEYE_BENCH_MPI_EVALUATIONS evaluations"
  # --bind-to none: a rank's islands run on threads that may use every core.
  mpirun --oversubscribe --bind-to none -x HANDEYE_BENCH_MPI_EVALUATIONS -np "$ranks" "$bench" \
    --benchmark_counters_tabular=true --benchmark_color=false "$@"
done
